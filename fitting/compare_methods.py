"""Gradient (optax Adam) against CMA-ES on one and the same fit, in one comparison run.

The fit: the walking calibration's first job, from `fit_walk.starting_params()` (the paper's
model with W_PG rescaled to physiological torques) and `fit_walk.trainables`, on the
differentiable gait cost of `sbbw_jax.costs` (`fit_example.WEIGHTS`) in smooth mode at
`--eps`, over a horizon curriculum. Each method gets the same wall-clock budget per horizon
stage. Writes `OUT/comparison.json` (both cost curves, final costs, the time each method took
to reach the other's final cost) and `OUT/comparison.png` (cost against wall time).

Usage: python fitting/compare_methods.py --out fitting/out/compare [--budget 240] [--eps 0.3]
       python fitting/compare_methods.py --out fitting/out/compare --replot
"""

import argparse
import json
import pathlib
import sys

import jax

jax.config.update("jax_enable_x64", True)  # as fit_example: gradients in float64

import equinox as eqx  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import sbbw_jax  # noqa: E402
from sbbw_jax import fit, report  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).parent))
import fit_example  # noqa: E402
import fit_walk  # noqa: E402

HORIZONS = (1.0, 2.0, 5.0)  # s, the curriculum's stages
ITERATIONS = 10_000  # per stage: the wall-clock budget ends each stage first
GRADIENT = dict(learning_rate=2e-2, clip_norm=1.0)
CMAES = dict(sigma0=0.3, population_size=16)


def first_time_at_or_below(curve, level):
    """Wall time [s] at which the last stage's best-so-far cost first reaches `level`."""
    last = curve["stage"] == curve["stage"].max()
    hit = last & (curve["best_so_far"] <= level)
    return float(curve["wall_s"][hit][0]) if hit.any() else None


def run(method, params, trainables, budget_s, seed, out: pathlib.Path):
    """One method over `HORIZONS`, `budget_s` each, each stage from the last one's best.

    **Returns:** the last stage's best cost and the whole cost curve (`FitResult.cost_curve`
    with `stage` added and `wall_s` counted from the first stage's start)."""
    curves, offset = [], 0.0
    for stage, seconds in enumerate(HORIZONS):
        problem = fit.make_problem(params, trainables, fit_example.WEIGHTS)
        if method == "gradient":
            result = fit.fit_gradient(problem, [(seconds, ITERATIONS)], seed=seed,
                                      checkpoint_dir=str(out / f"{method}-{stage}"),
                                      time_limit_s=budget_s, **GRADIENT)
        else:
            result = fit.fit_cmaes(problem, [(seconds, ITERATIONS)], seed=seed,
                                   checkpoint_dir=str(out / f"{method}-{stage}"),
                                   time_limit_s=budget_s, **CMAES)
        curve = result.cost_curve()
        curve["stage"] = np.full(len(curve["cost"]), stage)
        curve["wall_s"] = curve["wall_s"] + offset
        offset = curve["wall_s"][-1]
        curves.append(curve)
        params = result.best_params
    return result.best_cost, {k: np.concatenate([c[k] for c in curves]) for k in curves[0]}


def plot(out: pathlib.Path, curves):
    """`OUT/comparison.png`: best-so-far cost of each method against wall time (log cost)."""
    fig = report.new_figure(figsize=(6, 3.5))
    ax = fig.add_subplot()
    for name, curve in curves.items():
        ax.semilogy(np.asarray(curve["wall_s"]) / 60, curve["best_so_far"],
                    label=f"{name} (best so far)")
    stage, wall = np.asarray(curves["cmaes"]["stage"]), np.asarray(curves["cmaes"]["wall_s"])
    for k in range(1, len(HORIZONS)):
        ax.axvline(wall[stage == k][0] / 60, color="0.7", lw=0.8)
    ax.set_xlabel("wall time [min] (grey: CMA-ES's next horizon)")
    ax.set_ylabel("cost (fit_example.WEIGHTS)")
    ax.set_title(f"same fit, same budget: horizons {HORIZONS} s", fontsize="small")
    ax.legend(fontsize="small")
    fig.savefig(out / "comparison.png", dpi=100)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="fitting/out/compare")
    parser.add_argument("--budget", type=float, default=240.0,
                        help="wall-clock seconds per method and horizon stage")
    parser.add_argument("--eps", type=float, default=0.3, help="smoothing.eps of the fit")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--replot", action="store_true",
                        help="only redraw OUT/comparison.png from OUT/comparison.json")
    args = parser.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.replot:
        plot(out, json.loads((out / "comparison.json").read_text())["curves"])
        return
    start = fit_walk.starting_params()
    params = eqx.tree_at(lambda p: p.smoothing.eps, sbbw_jax.with_config(start, hard=False),
                         jnp.asarray(args.eps))
    trainables = fit_walk.trainables(start)
    final, curves = {}, {}
    for method in ("gradient", "cmaes"):
        final[method], curves[method] = run(method, params, trainables, args.budget, args.seed,
                                            out)
    summary = {
        "horizons_s": HORIZONS, "budget_s_per_stage": args.budget, "eps": args.eps,
        "final_cost": final,
        "evaluations": {m: float(curves[m]["evaluations"][-1]) for m in curves},
        "time_to_other_final_s": {
            m: first_time_at_or_below(curves[m], final[other])
            for m, other in (("gradient", "cmaes"), ("cmaes", "gradient"))},
        "curves": {m: {k: v.tolist() for k, v in c.items()} for m, c in curves.items()},
    }
    (out / "comparison.json").write_text(json.dumps(summary))
    plot(out, curves)
    print(json.dumps({k: v for k, v in summary.items() if k != "curves"}, indent=1))


if __name__ == "__main__":
    main()
