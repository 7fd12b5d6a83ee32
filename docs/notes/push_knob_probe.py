"""Probe for the calibration notebook (session 42): P10's pushes against one value scaled.
One `sweep.run_sweep` batch of 15 s hard walks (P10's horizon): SET with PATH (a sweep target,
e.g. `cerebellum.gk[0]`) scaled by each of SCALES, unpushed, +60 N and +70 N at 0 % and -90 N at
50 % of the 4th cycle; prints each rollout's fall time (F) or speed over the sweep's last second.

Usage: python docs/notes/push_knob_probe.py walk_fow "cerebellum.gk[0]" 0.98,0.99,1,1.01,1.02
"""
import sys

import numpy as np

import sbbw_jax
from sbbw_jax import sweep

SECONDS = 15.0
PUSHES = {"none": (0.0, 0.0), "+60@0": (60.0, 0.0), "+70@0": (70.0, 0.0),
          "-90@0.5": (-90.0, 0.5)}  # label: (N, forward +; onset phase, cycle fraction)

params = sbbw_jax.load_params(sys.argv[1])
path, scales = sys.argv[2], [float(s) for s in sys.argv[3].split(",")]
knob = sweep.Axis("knob", tuple(f"x{s:g}" for s in scales), (path,), np.asarray(scales)[:, None],
                  mode="scale")
push = sweep.Axis("push", tuple(PUSHES), ("push_newtons", "push_phase"),
                  np.asarray(list(PUSHES.values())))
res = sweep.run_sweep(params, [knob, push], SECONDS, progress=False)
shape = (len(scales), len(PUSHES))
fell, fall_s, speed = (np.asarray(res.summary[k]).reshape(shape)
                       for k in ("fell", "fall_time_s", "speed_mps"))
for i, label in enumerate(knob.labels):
    cells = [f"F {fall_s[i, j]:.1f} s" if fell[i, j] else f"{speed[i, j]:.2f}"
             for j in range(len(PUSHES))]
    print(f"{path} {label:6s}", "  ".join(f"{p}: {c}" for p, c in zip(PUSHES, cells)))
