"""Rerun the search of the shipped `walk` set from `paper_params()`, every step of its chain.

1. The kept stages of `fitting/search_walk.py` (1, 2, 3 and 6, `STAGES`, the settings of its
   docstring), then the standing schedule (`fitting/search_standing.py`, stages A, B) and the
   initiation pulse (`fitting/search_initiation.py`, stages A, B) of stage 6's set: the set
   shipped before session 5 (`stage6/walk.json`).
2. The refinements after stage 6 (`REFINEMENTS`, each from the previous one's best; search_walk's
   docstring, the calibration and floquet notebooks): gk_COM x4 on stage 6's knobs, two runs
   with the lesion term (`humanlike`, 20 s then 30 s) and the initiation pulse searched again
   for the second one's set (with stage 6's standing schedule), the trunk-pitch term
   (`trunk-w50`, the set shipped in sessions 5-12), the tangent-growth term from gk_COM x1.05
   and the COM channel's F2 x1.15 (`lyapunov-c`), the regularity hinge (`regularity-c`, its
   pulse searched at a quarter of the generations), and the stride map's radii with the keep
   hinges (`radius-*`; the last at radius weight 100, its own pulse searched in full). Its
   knobs exported with its pulse are the counterpart of the set shipped in sessions 13-26
   (`walk.json`); `fitting/reproduce_sets.py` goes on from its knobs (`--start
   OUT/radius-r6.npy`) to today's `walk` and `walk_fow`.

Writes each stage's knobs and cost history, the exported sets (`walk.json`, `changes.txt`,
`standing.changes.txt`, `initiation.changes.txt`; `stage6/` and `NAME-init/`, NAME each
refinement whose pulse is searched, for the intermediate ones), a plot of the cost curves
against wall time (`cost_curves.png`) and `summary.json` (wall time per stage, final costs,
distance of the rerun's knobs from `SHIPPED_KNOBS`, the shipped walking knobs, and from stage
6's record). A rerun finds a gait of the same kind, not the same bits (the search is chaotic).
Assess the result with `python fitting/assess_walk.py --params OUT/walk.json --out OUT/assess`.

Usage: python fitting/reproduce_walk.py --out fitting/out/reproduce [--scale 1.0]
  (`--scale` multiplies every stage's generation count; 0.05 is a smoke run.) An interrupted
  run resumes where it stopped when rerun with the same `--out`: each finished search or
  export leaves a marker in `OUT/done/` (its wall time) and is skipped, and a search cut off
  resumes from its checkpoint (`cma_stage.run`).
"""

import argparse
import dataclasses
import json
import pathlib
import shutil
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).parent))
import fit_walk  # noqa: E402
import sbbw_jax  # noqa: E402
import search_initiation  # noqa: E402
import search_standing  # noqa: E402
import search_walk  # noqa: E402
from sbbw_jax import compile_cache, report  # noqa: E402

RECORDS = pathlib.Path(__file__).parent / "records"
SHIPPED_KNOBS = RECORDS / "2026-12-20-radius-r6.npy"
STAGE6_KNOBS = RECORDS / "2026-12-12-search-walk-stage6-humanlike.npy"

# (name, horizon [s], cost, generations, sigma, seed): search_walk's docstring, stages 1-3, 6
STAGES = (
    ("stage1", 5.0, fit_walk.stepping, 98, 0.15, 0),
    ("stage2", 10.0, fit_walk.gait, 110, 0.05, 1),
    ("stage3-quality", 10.0, fit_walk.quality, 120, 0.04, 2),
    ("stage6-humanlike", 20.0, fit_walk.humanlike, 100, 0.03, 6),
)
ROBUST = 0.002  # search_walk --robust of every refinement
PRINTED = ("swing_GM", "swing_phase", "swing_width", "W_5_0")  # held: the printed structure
REFINED_KNOBS = 36  # the knobs of sessions 4-5 (stage 6's 32 and 4 knee flexors)


@dataclasses.dataclass(frozen=True)
class Refinement:
    """One `search_walk.py --refine` run of the chain (`humanlike` cost), from the previous
    run's best with `scale` applied to it first, (knob, factor) pairs for `times_knob`."""

    name: str
    seconds: float  # horizon
    generations: int
    sigma: float
    seed: int
    options: dict  # `search_walk.search` keywords besides `robust` (the command's flags)
    scale: tuple = ()
    pulse: float = 0.0  # > 0: search the initiation pulse for this run's set, at this scale


SESSION_4_5 = dict(n_free=REFINED_KNOBS, lesion_weight=5.0)
RADIUS = dict(lesion_weight=5.0, regularity_weight=10.0, radius_weight=50.0, hold=PRINTED)
# The refinements after stage 6, in the order run (search_walk's docstring; the floquet
# notebook, sessions 9-13): sessions 4-5 (the lesion and trunk-pitch terms; `trunk-w50` was
# the set shipped in sessions 5-12), then the growth, regularity and radius terms.
REFINEMENTS = (
    Refinement("lesion-gk1x4-w5", 20.0, 15, 0.04, 11, SESSION_4_5, scale=(("gk1", 4.0),)),
    Refinement("lesion-30s-w5", 30.0, 12, 0.02, 12, SESSION_4_5, pulse=1.0),
    Refinement("trunk-w50", 30.0, 25, 0.02, 20, {**SESSION_4_5, "pitch_weight": 50.0}),
    Refinement("lyapunov-c", 30.0, 20, 0.02, 92,
               dict(lesion_weight=5.0, pitch_weight=50.0, lyapunov_weight=20.0,
                    orbit_weight=2.0, hold=PRINTED), scale=(("gk1", 1.05), ("f2_com", 1.15))),
    Refinement("regularity-c", 30.0, 20, 0.02, 93,
               dict(lesion_weight=5.0, pitch_weight=50.0, lyapunov_weight=20.0,
                    regularity_weight=10.0, hold=PRINTED), pulse=0.25),
    Refinement("radius-r2", 30.0, 20, 0.01, 104, {**RADIUS, "pitch_weight": 50.0,
                                                  "keep_weight": 2.0}),
    Refinement("radius-r3", 30.0, 12, 0.005, 105, {**RADIUS, "pitch_weight": 50.0,
                                                   "keep_weight": 3.0}),
    Refinement("radius-r5", 30.0, 10, 0.005, 107, {**RADIUS, "pitch_weight": 100.0,
                                                   "keep_weight": 3.0}),
    Refinement("radius-r6", 30.0, 15, 0.005, 108, {**RADIUS, "pitch_weight": 100.0,
                                                   "keep_weight": 3.0, "radius_weight": 100.0},
               pulse=1.0),
)


def times_knob(knobs, name: str, factor: float) -> np.ndarray:
    """Unit-cube knobs with knob `name`'s value multiplied by `factor`."""
    i = [k[0] for k in search_walk.KNOBS].index(name)
    lo, hi = search_walk._scaled(search_walk.LOWER)[i], search_walk._scaled(search_walk.UPPER)[i]
    knobs = np.array(knobs, dtype=float)
    if search_walk.IS_LOG[i]:
        knobs[i] += np.log(factor) / (hi - lo)
    else:
        knobs[i] = (factor * (lo + knobs[i] * (hi - lo)) - lo) / (hi - lo)
    return knobs


def once(out: pathlib.Path, name: str, work) -> float:
    """Run `work()` unless a run of the chain into `out` finished it before (its marker
    `OUT/done/NAME.json`); returns the wall time [s] of the run that did it. A step interrupted
    before its marker is written runs again (its CMA-ES searches resume from their
    checkpoints)."""
    marker = out / "done" / f"{name}.json"
    if marker.exists():
        print(f"{name}: done before, skipped", file=sys.stderr, flush=True)
        return json.loads(marker.read_text())["wall_s"]
    began = time.time()
    work()
    wall = round(time.time() - began, 1)
    marker.parent.mkdir(exist_ok=True)
    marker.write_text(json.dumps({"wall_s": wall}))
    return wall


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
    fig.savefig(out / "cost_curves.png", dpi=100)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="fitting/out/reproduce")
    parser.add_argument("--scale", type=float, default=1.0,
                        help="multiplies every stage's generations (0 < scale <= 1)")
    args = parser.parse_args(argv)
    if not 0 < args.scale <= 1:
        parser.error(f"--scale must be in (0, 1], got {args.scale}")
    compile_cache.enable()  # a rerun after an interruption loads its compiled functions
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    knobs = search_walk.to_unit([k[3] for k in search_walk.KNOBS])
    stages, histories, t0 = [], {}, time.time()

    def searched(name, run_search, **info):
        """One knob search (`run_search(path)`), skipped if done before; its best knobs."""
        wall = once(out, name, lambda: run_search(out / f"{name}.npy"))
        histories[name] = json.loads((out / f"{name}.history.json").read_text())
        stages.append({"stage": name, **info, "wall_s": wall,
                       "final_cost": histories[name][-1]["best"]})
        print(f"{name}: {wall:.0f} s, cost {stages[-1]['final_cost']:.4f}", file=sys.stderr,
              flush=True)
        return search_walk.load_knobs(out / f"{name}.npy")

    def start_up(folder: pathlib.Path, searches, scale: float):
        """The start-up searches on folder/walk.json at `scale`; their set overwrites it."""
        for name, module, search in searches:
            def work():
                base = sbbw_jax.load_params(folder / "walk.json")
                (folder / name).mkdir(exist_ok=True)
                module.export(base, search(base, folder / name, scale), folder, ship=False)
            wall = once(out, f"{folder.name}-{name}", work)
            for stage in sorted((folder / name).glob("*.history.json")):
                histories[f"{folder.name}-{name}-{stage.name.split('.')[0]}"] = \
                    json.loads(stage.read_text())
            stages.append({"stage": f"{folder.name}-{name}", "wall_s": wall,
                           "final_cost": histories[next(reversed(histories))][-1]["best"]})
            print(f"{folder.name}-{name}: {wall:.0f} s", file=sys.stderr, flush=True)

    def export_into(folder: pathlib.Path, knobs, **options):
        """`search_walk.export` once: the start-up searches then overwrite the set."""
        folder.mkdir(exist_ok=True)
        once(out, f"{folder.name}-export", lambda: search_walk.export(knobs, folder, **options))

    for name, seconds, cost, generations, sigma, seed in STAGES:
        n = max(1, round(generations * args.scale))
        knobs = searched(name, lambda path: search_walk.search(
            seconds, cost, n, knobs, sigma, seed, path, n_free=search_walk.ORIGINAL_KNOBS),
            horizon_s=seconds, cost=cost.__name__, generations=n)
    stage6 = knobs
    export_into(out / "stage6", knobs)
    start_up(out / "stage6", (("standing", search_standing, search_standing.search_both),
                              ("initiation", search_initiation, search_initiation.search)),
             args.scale)
    pulse_from = out / "stage6" / "walk.json"
    for step in REFINEMENTS:
        for name, factor in step.scale:
            knobs = times_knob(knobs, name, factor)
        n = max(1, round(step.generations * args.scale))
        knobs = searched(step.name, lambda path: search_walk.search(
            step.seconds, fit_walk.humanlike, n, knobs, step.sigma, step.seed, path,
            robust=ROBUST, **step.options),
            horizon_s=step.seconds, cost="humanlike", generations=n,
            **{k: v for k, v in step.options.items() if k.endswith("_weight")})
        if step.pulse:
            folder = out / f"{step.name}-init"
            export_into(folder, knobs, start_from=pulse_from)
            start_up(folder, (("initiation", search_initiation, search_initiation.search),),
                     step.pulse * args.scale)
            pulse_from = folder / "walk.json"
    search_walk.export(knobs, out, start_from=pulse_from)
    shutil.copy(pulse_from.parent / "initiation.changes.txt", out / "initiation.changes.txt")
    shutil.copy(out / "stage6" / "standing.changes.txt", out / "standing.changes.txt")
    plot_curves(out, histories)
    summary = {"total_wall_s": round(sum(s["wall_s"] for s in stages), 1),
               "this_run_wall_s": round(time.time() - t0, 1), "stages": stages}
    for label, path, mine in (("shipped", SHIPPED_KNOBS, knobs), ("stage6", STAGE6_KNOBS, stage6)):
        theirs = search_walk.load_knobs(path)
        summary[f"knob_distance_to_{label}"] = {
            "record": path.name, "max_abs_unit": float(np.max(np.abs(mine - theirs))),
            "rms_unit": float(np.sqrt(np.mean((mine - theirs) ** 2)))}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
