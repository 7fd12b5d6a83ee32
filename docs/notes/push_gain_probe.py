"""Probe for the calibration notebook (session 40): P10's forward push at toe-off against the
trunk loop's gain gk_trunk and x_com_ref (a grid of scales), 7 s hard walks in one `run_sweep`
batch: walks unpushed, survives +70 N and +80 N at 0 % and -75 N at 50 %, speed.

Usage: python docs/notes/push_gain_probe.py SET
"""
import sys
import time

import numpy as np

import sbbw_jax
from sbbw_jax import sweep

p = sbbw_jax.load_params(sys.argv[1])
g = [1.0, 1.2, 1.3, 1.4, 1.5]
r = [1.0, 1.1, 1.2, 1.3, 1.4]
rows = [[a, b] for a in g for b in r]
ka = sweep.Axis("knob", tuple(f"gk_trunk x{a} ref x{b}" for a, b in rows),
                ("cerebellum.gk[1]", "cerebellum.reference[0]"), np.asarray(rows), mode="scale")
pushes = np.array([[0.0, 0.0], [70.0, 0.0], [-75.0, 0.5], [80.0, 0.0]])
pa = sweep.Axis("push", ("none", "+70@0", "-75@0.5", "+80@0"), ("push_newtons", "push_phase"),
                pushes)
t0 = time.time()
res = sweep.run_sweep(p, [ka, pa], 7.0, progress=False)
print(f"{time.time()-t0:.0f} s")
fell = np.asarray(res.summary["fell"]).reshape(len(rows), 4)
sp = np.asarray(res.summary["speed_mps"]).reshape(len(rows), 4)
for i, k in enumerate(ka.labels):
    marks = ["ok" if not f else "FELL" for f in fell[i, 1:]]
    print(f"{k:26s} walks {not fell[i, 0]!s:5s} +70 {marks[0]:4s} -75 {marks[1]:4s} "
          f"+80 {marks[2]:4s} speed {sp[i, 0]:.2f}")
