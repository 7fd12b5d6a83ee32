"""Probe for the calibration notebook (session 40): which pulse's magnitude sets the walking
speed. Each W_PG column (REG, LOA, RET, THR), the FOW swing synergy and eta_PG x0.9 / x1.1,
10 s hard walks from the walking start in one `run_sweep` batch; speed over the last 3 s.

Usage: python docs/notes/pulse_magnitude_probe.py SET
"""
import sys

import numpy as np

import sbbw_jax
from sbbw_jax import sweep
from sbbw_jax.constants import PULSES

p = sbbw_jax.load_params(sys.argv[1])
targets = ([f"pattern.synergy[{i}, {j}]" for j in range(4) for i in range(9)]
           + ["extensions.swing_synergy", "pattern.intensity"])
labels, rows = ["nominal"], [np.ones(len(targets))]
for j, name in enumerate([*PULSES, "FOW", "eta"]):
    for s in (0.9, 1.1):
        r = np.ones(len(targets))
        if j < 4:
            r[9 * j: 9 * j + 9] = s
        else:
            r[36 + j - 4] = s
        labels.append(f"{name} x{s}")
        rows.append(r)
axis = sweep.Axis("k", tuple(labels), tuple(targets), np.asarray(rows), mode="scale")
res = sweep.run_sweep(p, [axis], 10.0, window_s=3.0, progress=False)
for lab, f, s in zip(labels, np.asarray(res.summary["fell"]), np.asarray(res.summary["speed_mps"])):
    print(f"{lab:12s} {'FELL' if f else 'walks'} {s:.3f}")
