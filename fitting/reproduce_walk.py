"""Rerun the search of the `walk` set shipped before session 5 (stage 6), from `paper_params()`.

Chains the kept stages of `fitting/search_walk.py` (1, 2, 3 and 6, with the settings of its
docstring), then the standing schedule (`fitting/search_standing.py`, stages A, B) and the
initiation pulse (`fitting/search_initiation.py`, stages A, B) of the result. The set shipped
since session 5 keeps that standing schedule (but for `standing.phase`) and continues from stage
6 (gk_COM x4, then three `--refine` runs with the lesion term, the last also with the
trunk-pitch term), with the initiation pulse searched for the second of them: those steps
(search_walk's docstring) are not rerun here. Writes each
stage's knobs and cost history, the exported set (`walk.json`, `changes.txt`,
`standing.changes.txt`, `initiation.changes.txt`), a plot of the cost curves against wall time
(`cost_curves.png`) and `summary.json` (wall time per stage, final costs, distance of the
rerun's knobs from the stage-6 knobs, `SHIPPED_KNOBS`: the set shipped before session 5).
Assess the result with `python fitting/assess_walk.py --params OUT/walk.json --out OUT/assess`.

Usage: python fitting/reproduce_walk.py --out fitting/out/reproduce [--scale 1.0]
  (`--scale` multiplies every stage's generation count; 0.05 is a smoke run.)
"""

import argparse
import json
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).parent))
import fit_walk  # noqa: E402
import search_initiation  # noqa: E402
import search_standing  # noqa: E402
import search_walk  # noqa: E402

import sbbw_jax  # noqa: E402
from sbbw_jax import report  # noqa: E402

RECORDS = pathlib.Path(__file__).parent / "records"
SHIPPED_KNOBS = RECORDS / "2026-12-12-search-walk-stage6-humanlike.npy"

# (name, horizon [s], cost, generations, sigma, seed): search_walk's docstring, stages 1-3, 6
STAGES = (
    ("stage1", 5.0, fit_walk.stepping, 98, 0.15, 0),
    ("stage2", 10.0, fit_walk.gait, 110, 0.05, 1),
    ("stage3-quality", 10.0, fit_walk.quality, 120, 0.04, 2),
    ("stage6-humanlike", 20.0, fit_walk.humanlike, 100, 0.03, 6),
)


def plot_curves(out: pathlib.Path, histories):
    """Best cost so far against wall time, one panel per stage."""
    columns = 4
    rows = -(-len(histories) // columns)
    fig = report.new_figure(figsize=(3.2 * columns, 3 * rows))
    for i, (name, history) in enumerate(histories.items()):
        ax = fig.add_subplot(rows, columns, i + 1)
        wall = [h["wall_s"] / 60 for h in history]
        ax.plot(wall, [h["generation_min"] for h in history], ".", ms=2, color="0.6",
                label="generation best")
        ax.plot(wall, [h["best"] for h in history], color="tab:blue", label="best so far")
        ax.set_title(name, fontsize="small")
        ax.set_xlabel("wall time [min]")
        if i == 0:
            ax.set_ylabel("cost")
            ax.legend(fontsize="x-small")
        low = min(h["best"] for h in history)
        ax.set_ylim(low - 0.1 * abs(low) - 0.5, max(h["best"] for h in history[:1]) + 1)
    fig.tight_layout()
    fig.savefig(out / "cost_curves.png", dpi=100)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="fitting/out/reproduce")
    parser.add_argument("--scale", type=float, default=1.0,
                        help="multiplies every stage's generations (0 < scale <= 1)")
    args = parser.parse_args(argv)
    if not 0 < args.scale <= 1:
        parser.error(f"--scale must be in (0, 1], got {args.scale}")
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    knobs = search_walk.to_unit([k[3] for k in search_walk.KNOBS])
    stages, histories, t0 = [], {}, time.time()
    for name, seconds, cost, generations, sigma, seed in STAGES:
        n = max(1, round(generations * args.scale))
        start = time.time()
        knobs = search_walk.search(seconds, cost, n, knobs, sigma, seed, out / f"{name}.npy",
                                   n_free=search_walk.ORIGINAL_KNOBS)
        histories[name] = json.loads((out / f"{name}.history.json").read_text())
        stages.append({"stage": name, "horizon_s": seconds, "cost": cost.__name__,
                       "generations": n, "wall_s": round(time.time() - start, 1),
                       "final_cost": histories[name][-1]["best"]})
        print(f"{name}: {stages[-1]['wall_s']:.0f} s, cost {stages[-1]['final_cost']:.4f}",
              file=sys.stderr, flush=True)
    search_walk.export(knobs, out)
    for name, module, search in (("standing", search_standing, search_standing.search_both),
                                 ("initiation", search_initiation, search_initiation.search)):
        start, base = time.time(), sbbw_jax.load_params(out / "walk.json")
        folder = out / name
        folder.mkdir(exist_ok=True)
        module.export(base, search(base, folder, args.scale), out, ship=False)
        for stage in sorted(folder.glob("*.history.json")):
            histories[f"{name}-{stage.name.split('.')[0]}"] = json.loads(stage.read_text())
        stages.append({"stage": name, "wall_s": round(time.time() - start, 1),
                       "final_cost": histories[next(reversed(histories))][-1]["best"]})
        print(f"{name}: {stages[-1]['wall_s']:.0f} s", file=sys.stderr, flush=True)
    plot_curves(out, histories)
    shipped = search_walk.load_knobs(SHIPPED_KNOBS)
    summary = {"total_wall_s": round(time.time() - t0, 1), "stages": stages,
               "knob_distance_to_shipped": {
                   "max_abs_unit": float(np.max(np.abs(knobs - shipped))),
                   "rms_unit": float(np.sqrt(np.mean((knobs - shipped) ** 2)))}}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
