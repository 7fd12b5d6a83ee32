"""Example calibration: config (top of file) + script, using `sbbw_jax.fit`.

Runs a gradient fit, a CMA-ES fit, or both (`--method compare`) of the pattern generator's
synergy magnitudes and phases, the long-loop gains and the tonic drive against the gait cost
terms, with checkpoints, a JSON-lines log and a text progress bar; writes the best parameters
(`best_params.json`, loadable with `sbbw_jax.param_io.load_params`), the list of changed values
(`changes.json`, `changes.txt`) and the cost history (`history.json`) to `--out`.

    python fitting/fit_example.py --method gradient --out fit_out            # ~minutes
    python fitting/fit_example.py --method gradient --out fit_out --resume   # after a crash
    python fitting/fit_example.py --smoke --out /tmp/fit_smoke               # 0.1 s, 2 steps

The paper's printed parameters fall at about 0.8 s: start with horizons below that and grow
them (the curriculum), and weigh staying up and trunk posture heavily first.
"""

import argparse
import json
import os

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

import sbbw_jax  # noqa: E402
from sbbw_jax import fit, param_io  # noqa: E402
from sbbw_jax.checkpoint import dumps_json  # noqa: E402

# ------------------------------------------------------------------ config


def trainables(params):
    """What is fitted: nonzero synergy weights, pulse phases, loop gains, tonic drive."""
    return [
        fit.Trainable("pattern.synergy", lower=0.0, upper=2.0,
                      mask=np.asarray(params.pattern.synergy) > 0),
        fit.Trainable("pattern.phase", scale=0.05),  # cycles
        fit.Trainable("pattern.command_gain", lower=0.05, upper=2.0),
        fit.Trainable("cerebellum.gk", lower=0.0),
        fit.Trainable("cerebellum.i_a", lower=0.0),
        fit.Trainable("motor.tonic", lower=-0.05, upper=0.1, scale=1.0),  # m of activation
    ]


WEIGHTS = {
    "staying_up": 10.0, "upright": 20.0, "lean": 100.0, "speed": 1.0, "stance": 2.0,
    "double_support": 2.0, "flight": 2.0, "symmetry": 5.0, "regularity": 1.0, "emg": 0.2,
    "joint_angles": 0.5, "heel_first": 1.0, "grf_biphasic": 0.5, "torque": 1.0, "stops": 1e-3,
}
CURRICULUM = [(0.4, 40), (0.8, 40), (1.5, 40)]  # (seconds, iterations or generations)
GRADIENT = dict(learning_rate=2e-2, clip_norm=1.0, checkpoint_every=5)
CMAES = dict(sigma0=0.3, population_size=16, checkpoint_every=2)
SMOKE_CURRICULUM = [(0.1, 2)]

# ------------------------------------------------------------------ script


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--method", choices=["gradient", "cmaes", "compare"],
                        default="gradient")
    parser.add_argument("--out", default="fit_out")
    parser.add_argument("--resume", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--params", help="starting parameter file (default: the paper's)")
    parser.add_argument("--smoke", action="store_true", help="0.1 s horizon, 2 iterations")
    args = parser.parse_args(argv)

    params = (param_io.load_params(args.params) if args.params else sbbw_jax.paper_params())
    params = sbbw_jax.with_config(params, hard=False)  # smooth thresholds for gradients
    problem = fit.make_problem(params, trainables(params), WEIGHTS)
    curriculum = SMOKE_CURRICULUM if args.smoke else CURRICULUM
    os.makedirs(args.out, exist_ok=True)

    def folder(name):
        return os.path.join(args.out, name)

    results = {}
    if args.method in ("gradient", "compare"):
        results["gradient"] = fit.fit_gradient(
            problem, curriculum, seed=args.seed, checkpoint_dir=folder("gradient"),
            resume=args.resume, **GRADIENT)
    if args.method in ("cmaes", "compare"):
        results["cmaes"] = fit.fit_cmaes(
            problem, curriculum, seed=args.seed, checkpoint_dir=folder("cmaes"),
            resume=args.resume, **CMAES)
    for name, result in results.items():
        param_io.save_params(sbbw_jax.with_config(result.best_params, hard=True),
                             folder(f"{name}_best_params.json"))
        with open(folder(f"{name}_changes.json"), "w") as f:
            f.write(dumps_json(result.changes))
        with open(folder(f"{name}_changes.txt"), "w") as f:
            f.write(fit.format_changes(result.changes) + "\n")
        with open(folder(f"{name}_history.json"), "w") as f:
            f.write(dumps_json(result.history))
        curve = result.cost_curve()
        print(f"{name}: best cost {result.best_cost:.6g} at the final horizon, "
              f"{len(result.changes)} values changed, {curve['evaluations'][-1]:.0f} "
              f"evaluations, {curve['wall_s'][-1]:.1f} s")
    if len(results) == 2:
        curves = {k: {c: v.tolist() for c, v in r.cost_curve().items()}
                  for k, r in results.items()}
        with open(folder("comparison.json"), "w") as f:
            json.dump(curves, f)


if __name__ == "__main__":
    main()
