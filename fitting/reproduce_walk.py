"""Rerun the search of the shipped `walk` set from `paper_params()`, every step of its chain.

1. The kept stages of `fitting/search_walk.py` (1, 2, 3 and 6, `STAGES`, the settings of its
   docstring), then the standing schedule (`fitting/search_standing.py`, stages A, B) and the
   initiation pulse (`fitting/search_initiation.py`, stages A, B) of stage 6's set: the set
   shipped before session 5 (`stage6/walk.json`).
2. Sessions 4-5 (`REFINEMENTS`, search_walk's docstring): gk_COM x4 on stage 6's knobs, two
   `--refine` runs with the lesion term (`humanlike`, 20 s then 30 s), the initiation pulse
   searched again for the second one's set (with stage 6's standing schedule), and a third
   refinement that adds the trunk-pitch term. Its knobs exported with that pulse are the
   shipped set's counterpart (`walk.json`).

Writes each stage's knobs and cost history, the exported sets (`walk.json`, `changes.txt`,
`standing.changes.txt`, `initiation.changes.txt`; `stage6/` and `lesion2-init/` for the
intermediate ones), a plot of the cost curves against wall time (`cost_curves.png`) and
`summary.json` (wall time per stage, final costs, distance of the rerun's knobs from
`SHIPPED_KNOBS`, the shipped walking knobs, and from stage 6's record). A rerun finds a gait of
the same kind, not the same bits (the search is chaotic). Assess the result with
`python fitting/assess_walk.py --params OUT/walk.json --out OUT/assess`.

Usage: python fitting/reproduce_walk.py --out fitting/out/reproduce [--scale 1.0]
  (`--scale` multiplies every stage's generation count; 0.05 is a smoke run.)
"""

import argparse
import json
import pathlib
import shutil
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
SHIPPED_KNOBS = RECORDS / "2026-12-12-trunk-w50.npy"
STAGE6_KNOBS = RECORDS / "2026-12-12-search-walk-stage6-humanlike.npy"

# (name, horizon [s], cost, generations, sigma, seed): search_walk's docstring, stages 1-3, 6
STAGES = (
    ("stage1", 5.0, fit_walk.stepping, 98, 0.15, 0),
    ("stage2", 10.0, fit_walk.gait, 110, 0.05, 1),
    ("stage3-quality", 10.0, fit_walk.quality, 120, 0.04, 2),
    ("stage6-humanlike", 20.0, fit_walk.humanlike, 100, 0.03, 6),
)
COM_GAIN_STEP = ("gk1", 4.0)  # gk_COM x4 on stage 6's knobs (session 4, the lesion probe)
ROBUST = 0.002  # search_walk --robust of every refinement
# (name, horizon [s], generations, sigma, seed, lesion weight, pitch weight): the `humanlike`
# refinements of sessions 4-5, each from the previous one's best; the initiation pulse is
# searched again after the second (`PULSE_AFTER`).
REFINEMENTS = (
    ("lesion-gk1x4-w5", 20.0, 15, 0.04, 11, 5.0, 0.0),
    ("lesion-30s-w5", 30.0, 12, 0.02, 12, 5.0, 0.0),
    ("trunk-w50", 30.0, 25, 0.02, 20, 5.0, 50.0),
)
PULSE_AFTER = "lesion-30s-w5"
REFINED_KNOBS = 36  # the knobs searched by the refinements (stage 6's 32 and 4 knee flexors)


def times_knob(knobs, name: str, factor: float) -> np.ndarray:
    """Unit-cube knobs with the log-scale knob `name` multiplied by `factor`."""
    i = [k[0] for k in search_walk.KNOBS].index(name)
    if not search_walk.IS_LOG[i]:
        raise ValueError(f"knob {name!r} is not on a log scale")
    lo, hi = search_walk._scaled(search_walk.LOWER), search_walk._scaled(search_walk.UPPER)
    knobs = np.array(knobs, dtype=float)
    knobs[i] += np.log(factor) / (hi[i] - lo[i])
    return knobs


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

    def record(name, start, **info):
        histories[name] = json.loads((out / f"{name}.history.json").read_text())
        stages.append({"stage": name, **info, "wall_s": round(time.time() - start, 1),
                       "final_cost": histories[name][-1]["best"]})
        print(f"{name}: {stages[-1]['wall_s']:.0f} s, cost {stages[-1]['final_cost']:.4f}",
              file=sys.stderr, flush=True)

    def start_up(folder: pathlib.Path, searches):
        """The start-up searches on folder/walk.json; their set overwrites it."""
        for name, module, search in searches:
            start, base = time.time(), sbbw_jax.load_params(folder / "walk.json")
            sub = folder / name
            sub.mkdir(exist_ok=True)
            module.export(base, search(base, sub, args.scale), folder, ship=False)
            for stage in sorted(sub.glob("*.history.json")):
                histories[f"{folder.name}-{name}-{stage.name.split('.')[0]}"] = \
                    json.loads(stage.read_text())
            stages.append({"stage": f"{folder.name}-{name}",
                           "wall_s": round(time.time() - start, 1),
                           "final_cost": histories[next(reversed(histories))][-1]["best"]})
            print(f"{folder.name}-{name}: {stages[-1]['wall_s']:.0f} s", file=sys.stderr,
                  flush=True)

    for name, seconds, cost, generations, sigma, seed in STAGES:
        n, start = max(1, round(generations * args.scale)), time.time()
        knobs = search_walk.search(seconds, cost, n, knobs, sigma, seed, out / f"{name}.npy",
                                   n_free=search_walk.ORIGINAL_KNOBS)
        record(name, start, horizon_s=seconds, cost=cost.__name__, generations=n)
    stage6 = knobs
    (out / "stage6").mkdir(exist_ok=True)
    search_walk.export(knobs, out / "stage6")
    start_up(out / "stage6", (("standing", search_standing, search_standing.search_both),
                              ("initiation", search_initiation, search_initiation.search)))
    knobs, pulse_from = times_knob(knobs, *COM_GAIN_STEP), out / "stage6" / "walk.json"
    for name, seconds, generations, sigma, seed, lesion_weight, pitch_weight in REFINEMENTS:
        n, start = max(1, round(generations * args.scale)), time.time()
        knobs = search_walk.search(seconds, fit_walk.humanlike, n, knobs, sigma, seed,
                                   out / f"{name}.npy", n_free=REFINED_KNOBS, robust=ROBUST,
                                   lesion_weight=lesion_weight, pitch_weight=pitch_weight)
        record(name, start, horizon_s=seconds, cost="humanlike", generations=n,
               lesion_weight=lesion_weight, pitch_weight=pitch_weight)
        if name == PULSE_AFTER:
            folder = out / f"{name}-init"
            folder.mkdir(exist_ok=True)
            search_walk.export(knobs, folder, start_from=pulse_from)
            start_up(folder, (("initiation", search_initiation, search_initiation.search),))
            pulse_from = folder / "walk.json"
    search_walk.export(knobs, out, start_from=pulse_from)
    shutil.copy(pulse_from.parent / "initiation.changes.txt", out / "initiation.changes.txt")
    shutil.copy(out / "stage6" / "standing.changes.txt", out / "standing.changes.txt")
    plot_curves(out, histories)
    summary = {"total_wall_s": round(time.time() - t0, 1), "stages": stages}
    for label, path, mine in (("shipped", SHIPPED_KNOBS, knobs), ("stage6", STAGE6_KNOBS, stage6)):
        theirs = search_walk.load_knobs(path)
        summary[f"knob_distance_to_{label}"] = {
            "record": path.name, "max_abs_unit": float(np.max(np.abs(mine - theirs))),
            "rms_unit": float(np.sqrt(np.mean((mine - theirs) ** 2)))}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
