"""Session 18's gradient refinement of the shipped walk (calibration notebook).

`fit.fit_gradient` from `walk` in smooth mode (eps 0.3, the contact mode held), over
`fit_walk.trainables`, with truncated gradients, on the mean |stop torque| plus hinges that
keep the gait (speed, stance, double support, symmetry, trunk, staying up, torque); then the
best iterate in hard mode over 30 s (`assess_walk.walk_points`).

Usage: python docs/notes/gradient_refinement_probe.py HORIZON TRUNCATE ITERATIONS LR SPEED_W OUT
  e.g. 5 1.0 60 0.002 200 /tmp/refine (the notebook's run 3)
"""

import json
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "fitting"))

import sbbw_jax  # noqa: E402
from sbbw_jax import analysis, fit  # noqa: E402

import fit_walk  # noqa: E402
from assess_walk import walk_points  # noqa: E402


def main(horizon, truncate, iterations, learning_rate, speed_weight, out):
    params = analysis.smooth(sbbw_jax.load_params("walk"), 0.3)
    weights = {"stops": 1.0, "speed": speed_weight, "upright": 100.0, "staying_up": 10.0,
               "stance": 20.0, "double_support": 20.0, "lean": 100.0, "torque": 1.0,
               "symmetry": 50.0}
    problem = fit.make_problem(params, fit_walk.trainables(params), weights,
                               truncate_s=truncate)
    result = fit.fit_gradient(problem, [(horizon, iterations)], learning_rate=learning_rate,
                              clip_norm=1.0, checkpoint_dir=out, checkpoint_every=10)
    for entry in result.history[::5]:
        print(entry["iteration"], f"{entry['cost']:.4f}",
              {k: round(v, 4) for k, v in entry["terms"].items()}, flush=True)
    best = sbbw_jax.with_config(result.best_params, hard=True)
    sbbw_jax.save_params(best, pathlib.Path(out) / "best_hard.json")
    for name, p in (("walk", sbbw_jax.load_params("walk")), ("best", best)):
        points = walk_points(p, 30.0)
        print(name, json.dumps({k: v for k, v in points.items()
                                if not isinstance(v, list | dict)}), flush=True)


if __name__ == "__main__":
    h, tr, it, lr, sw = (float(x) for x in sys.argv[1:6])
    main(h, tr, int(it), lr, sw, sys.argv[6])
