"""Long-loop gains against the lesion falls and the slow gait, in two vmapped sweeps.

A grid over the long-loop gains (scale factors on gk_COM = `cerebellum.gk[0]`, gk_trunk =
`cerebellum.gk[1]`, optionally F2_trunk = `cerebellum.f2[1]`), rolled out twice: the
gains crossed with `sweep.lesion_axis` (the grid point itself, `none`, and its `no_com_loop`
and `weak_trunk_loop` lesions, point 9's `search_walk.LESIONED`: scale factors, so applied on
top of the grid point), and the gains on the set's slow variant (f_PG 0.8, eta_PG 0.9 set
exactly: issue 3 point 3, `search_walk.slow_params`). Every member is rolled out for `--seconds` by
`sweep.run_sweep` (hard mode as the set's config, each from its own walking start, which a
variant shares with its grid point: the start does not depend on gk or the pattern);
the speed is the mean COM speed over the last `--window` seconds. Per grid point it prints:
the nominal walks `--seconds`? its speed and max trunk pitch; the slow variant walks? its
speed; each lesion's fall time and whether it falls within `LESION_S` (10 s); and whether all
four hold. Table to stdout and `OUT/loop_gains.json` (summary rows: `OUT/sweep.json`,
`sweep_slow.json`). `--trajectories` rolls out with full trajectories instead, vmapped or
(`--unbatched`) one member at a time (`trajectory_rows`): the same model, other roundings.

Usage:
  python fitting/probe_loop_gains.py --params SET.json [--gk-com 1,1.5,2,3]
      [--gk-trunk 0.7,1,1.5] [--f2-trunk 1] [--seconds 30] [--window 10]
      [--trajectories [--unbatched]] [--out fitting/out/loop-gains]
"""

import argparse
import json
import pathlib
import sys
import time

import jax
import numpy as np

import sbbw_jax
from sbbw_jax import analysis, sweep
from sbbw_jax.metrics import trajectory_to_numpy

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from search_walk import LESIONED, slow_params  # noqa: E402

LESION_S = 10.0  # s: point 9 asks that each lesion trips or falls within this
GAINS = {"gk_com": "cerebellum.gk[0]", "gk_trunk": "cerebellum.gk[1]",
         "f2_trunk": "cerebellum.f2[1]"}


def trajectory_rows(params, axes, seconds: float, window_s: float,
                    batched: bool = True) -> list[dict]:
    """Rows like `sweep.run_sweep`'s (the fields `verdicts` reads), from full trajectories:
    `analysis.simulate_members` (one vmapped rollout: P13's and `probe_channels`' path) or,
    with `batched=False`, one `sbbw_jax.simulate` per member (`assess_walk`'s path). A chaotic
    gait can fall on one path and not on another: their rounding differs."""
    rows = []
    members = sweep.grid_members(params, axes)
    if batched:
        trs = analysis.simulate_members(members, seconds)
    else:
        def one(i):
            p = jax.tree_util.tree_map(lambda x: x[i], members.params)
            return trajectory_to_numpy(sbbw_jax.simulate(p, sbbw_jax.initial_state(p), seconds))
        trs = [one(i) for i in range(sweep.grid_size(axes))]
    for labels, tr in zip(sweep.grid_rows(axes), trs, strict=True):
        n = analysis.valid_length(tr)
        fell = n < len(tr["t"])
        k = int(round(window_s / float(params.config.dt)))
        rows.append({**labels, "status": "fell" if fell else "ok", "fell": fell,
                     "fall_time_s": float(tr["t"][n]) if fell else None,
                     "speed_mps": None if fell else
                     float(tr["com"][-1, 0] - tr["com"][-1 - k, 0]) / window_s,
                     "max_abs_trunk_pitch_deg": float(np.rad2deg(np.abs(tr["q"][:n, 2]).max()))})
    return rows


def verdicts(rows: list[dict], slow_rows: list[dict], gain_names: list[str],
             lesion_s: float = LESION_S) -> list[dict]:
    """One dict per grid point from the sweep rows of the gains x `lesion` (none, then
    `LESIONED`) batch and of the slow batch (gains only; both C order): the nominal and slow
    outcomes (walks: status ok at the end), each lesion's fall time and whether it falls
    within `lesion_s`, and `all_four` (nominal and slow walk, both lesions fall in time)."""
    points = {}
    for r in rows:
        points.setdefault(tuple(r[g] for g in gain_names), {})[r["lesion"]] = r
    out = []
    for (key, v), slow in zip(points.items(), slow_rows, strict=True):
        assert tuple(slow[g] for g in gain_names) == key
        nominal = v["none"]
        walks, slow_walks = nominal["status"] == "ok", slow["status"] == "ok"
        falls = {n: bool(v[n]["fell"]) and v[n]["fall_time_s"] < lesion_s for n in LESIONED}
        out.append({**dict(zip(gain_names, key)),
                    "nominal_walks": walks, "nominal_fall_s": nominal["fall_time_s"],
                    "nominal_speed_mps": nominal["speed_mps"],
                    "nominal_max_pitch_deg": nominal["max_abs_trunk_pitch_deg"],
                    "slow_walks": slow_walks, "slow_fall_s": slow["fall_time_s"],
                    "slow_speed_mps": slow["speed_mps"],
                    **{f"{n}_fall_s": v[n]["fall_time_s"] for n in LESIONED},
                    **{f"{n}_falls": falls[n] for n in LESIONED},
                    "all_four": walks and slow_walks and all(falls.values())})
    return out


def _numbers(text):
    return [float(x) for x in text.split(",")]


def _fmt(x):
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    return f"{x:.3g}" if isinstance(x, float) else str(x)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", default="walk")
    parser.add_argument("--gk-com", default="1,1.5,2,3", help="scales of gk_COM")
    parser.add_argument("--gk-trunk", default="0.7,1,1.5", help="scales of gk_trunk")
    parser.add_argument("--f2-trunk", default="1", help="scales of F2_trunk")
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--window", type=float, default=10.0, help="speed window [s]")
    parser.add_argument("--trajectories", action="store_true",
                        help="roll out with full trajectories (analysis.simulate_members) "
                             "instead of sweep.run_sweep's summaries")
    parser.add_argument("--unbatched", action="store_true",
                        help="with --trajectories: one unbatched simulate per member")
    parser.add_argument("--out", default="fitting/out/loop-gains")
    args = parser.parse_args(argv)
    params = sbbw_jax.load_params(args.params)
    scales = {"gk_com": _numbers(args.gk_com), "gk_trunk": _numbers(args.gk_trunk),
              "f2_trunk": _numbers(args.f2_trunk)}
    gains = [g for g in GAINS if scales[g] != [1.0]] or ["gk_com"]
    axes = [sweep.param_axis(GAINS[g], scales[g], scale=True, name=g) for g in gains]
    lesioned = [*axes, sweep.lesion_axis(("none", *LESIONED))]
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.monotonic()
    if args.trajectories:
        batched = not args.unbatched
        rows = trajectory_rows(params, lesioned, args.seconds, args.window, batched)
        slow_rows = trajectory_rows(slow_params(params), axes, args.seconds, args.window,
                                    batched)
        wall = time.monotonic() - start
    else:
        result = sweep.run_sweep(params, lesioned, args.seconds, window_s=args.window)
        slow = sweep.run_sweep(slow_params(params), axes, args.seconds, window_s=args.window)
        wall = time.monotonic() - start
        rows, slow_rows = result.rows, slow.rows
        sweep.write_json(result, out / "sweep.json", wall_s=wall, params=args.params)
        sweep.write_json(slow, out / "sweep_slow.json", wall_s=wall, params=args.params)
    table = verdicts(rows, slow_rows, gains)
    (out / "loop_gains.json").write_text(json.dumps(
        {"params": args.params, "seconds": args.seconds, "window_s": args.window,
         "trajectories": args.trajectories, "unbatched": args.unbatched, "lesion_s": LESION_S,
         "members": len(rows) + len(slow_rows), "wall_s": wall, "points": table},
        indent=1))
    columns = [*gains, "nominal_walks", "nominal_speed_mps", "nominal_max_pitch_deg",
               "slow_walks", "slow_fall_s", "slow_speed_mps",
               *[f"{n}_fall_s" for n in LESIONED], "all_four"]
    path = ("sweep summaries" if not args.trajectories
            else "unbatched trajectories" if args.unbatched else "vmapped trajectories")
    print(f"{len(rows)} + {len(slow_rows)} members x {args.seconds:g} s ({path}): {wall:.1f} s")
    print(" | ".join(columns))
    for r in table:
        print(" | ".join(_fmt(r[c]) for c in columns))


if __name__ == "__main__":
    main()
