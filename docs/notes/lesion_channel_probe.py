"""Probe for the calibration notebook (session 40): I2 of the COM and of the trunk channel
scaled apart (x0.1-x0.7), 10 s hard walks in one vmapped batch: fall time and failure mode.

Usage: python docs/notes/lesion_channel_probe.py SET
"""
import sys

import numpy as np

import sbbw_jax
from sbbw_jax import analysis, sweep

SCALES = (0.1, 0.3, 0.5, 0.7)


def main(name: str) -> None:
    p = sbbw_jax.load_params(name)
    labels, rows = [], []
    for j, channel in enumerate(("COM", "trunk")):
        for s in SCALES:
            row = np.ones(2)
            row[j] = s
            labels.append(f"I2 {channel} x{s:g}")
            rows.append(row)
    axis = sweep.Axis(name="i2", labels=tuple(labels),
                      targets=("cerebellum.i2[0]", "cerebellum.i2[1]"), values=np.asarray(rows),
                      mode="scale")
    for label, tr in zip(labels, analysis.simulate_members(sweep.grid_members(p, [axis]), 10.0),
                         strict=True):
        n = analysis.valid_length(tr)
        fall = f"{tr['t'][n]:.2f} s" if n < len(tr["t"]) else "-"
        print(f"{label:14s} fall {fall:>7s}  {analysis.failure_mode(tr, p)}")


if __name__ == "__main__":
    main(sys.argv[1])
