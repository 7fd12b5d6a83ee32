"""Probe for the calibration notebook (session 40): the weak-I2 lesion, taken apart.

`SET`: I2 of the COM and of the trunk channel scaled apart (x0.1-x0.7).
`SET gains`: around the COM loop's own gains (F2_COM x0.5-1.25 by gk_COM x0.5-1.5), each point
with both channels' I2 x1 (the nominal) and x0.3 (the lesion).
10 s hard walks in one vmapped batch; prints each member's fall time and failure mode.

Usage: python docs/notes/lesion_channel_probe.py SET [gains]
"""
import itertools
import sys

import numpy as np

import sbbw_jax
from sbbw_jax import analysis, sweep

SCALES = (0.1, 0.3, 0.5, 0.7)
F2_COM, GK_COM = (0.5, 0.75, 1.0, 1.25), (0.5, 0.75, 1.0, 1.5)


def channels() -> sweep.Axis:
    labels, rows = [], []
    for j, channel in enumerate(("COM", "trunk")):
        for s in SCALES:
            row = np.ones(2)
            row[j] = s
            labels.append(f"I2 {channel} x{s:g}")
            rows.append(row)
    return sweep.Axis(name="i2", labels=tuple(labels),
                      targets=("cerebellum.i2[0]", "cerebellum.i2[1]"),
                      values=np.asarray(rows), mode="scale")


def loop_gains() -> sweep.Axis:
    labels, rows = [], []
    for f2, gk, i2 in itertools.product(F2_COM, GK_COM, (1.0, 0.3)):
        labels.append(f"F2_COM x{f2:g} gk_COM x{gk:g} I2 x{i2:g}")
        rows.append([f2, gk, i2, i2])
    return sweep.Axis(name="gains", labels=tuple(labels),
                      targets=("cerebellum.f2[0]", "cerebellum.gk[0]", "cerebellum.i2[0]",
                               "cerebellum.i2[1]"), values=np.asarray(rows), mode="scale")


def main(name: str, mode: str = "channels") -> None:
    p = sbbw_jax.load_params(name)
    axis = loop_gains() if mode == "gains" else channels()
    trs = analysis.simulate_members(sweep.grid_members(p, [axis]), 10.0)
    for label, tr in zip(axis.labels, trs, strict=True):
        n = analysis.valid_length(tr)
        fall = f"{tr['t'][n]:.2f} s" if n < len(tr["t"]) else "-"
        print(f"{label:34s} fall {fall:>7s}  {analysis.failure_mode(tr, p)}")


if __name__ == "__main__":
    main(*sys.argv[1:3])
