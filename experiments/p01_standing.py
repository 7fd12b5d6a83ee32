"""P1: standing with ankle co-activation (paper: stable stance).

From `initial_state(params, "standing")` with the trigger never reached, so the set's standing
schedule holds throughout (`sbbw_jax.standing`: its tonic drive and long-loop gains, pattern
generator off). One vmapped batch (`sweep.run_sweep`): the set's own schedule, then the same
schedule with TA and SO tonic replaced by equal levels (a sensitivity sweep).

Usage: python experiments/p01_standing.py [--seconds 10] [--params FILE_OR_NAME] [--quick]
"""

import numpy as np

from sbbw_jax import report, sweep
from sbbw_jax.constants import SO, TA

LEVELS = (0.0, 0.02, 0.05, 0.1, 0.15, 0.2)  # m of tonic activation on TA and SO
NEVER_S = 1e6  # s, a trigger time beyond any rollout


def main(argv=None):
    run = report.experiment_args(__doc__, "P1", seconds=10.0, quick_seconds=1.0, argv=argv)
    levels = LEVELS[::2] if run.quick else LEVELS
    own = np.asarray(run.params.standing.tonic)[[TA, SO]]
    labels = ["set"] + [f"{v:g}" for v in levels]
    ta = [own[0], *levels]
    so = [own[1], *levels]
    targets = [f"standing.tonic[{TA}]", f"standing.tonic[{SO}]", "pattern.initiation_onset"]
    values = np.stack([ta, so, np.full(len(ta), NEVER_S)], axis=1)
    axis = sweep.Axis("tonic_ta_so_m", tuple(labels), tuple(targets), values)
    res = sweep.run_sweep(run.params, [axis], run.seconds, kind="standing",
                          window_s=min(1.0, run.seconds))
    rows = [{"schedule": lab, "tonic_ta_m": float(a), "tonic_so_m": float(b),
             "stood_s": run.seconds if not f else float(ft), "fell": bool(f),
             "max_abs_trunk_pitch_deg": float(p)}
            for lab, a, b, f, ft, p in zip(labels, ta, so, res.summary["fell"],
                                           res.summary["fall_time_s"],
                                           res.summary["max_abs_trunk_pitch_deg"], strict=True)]
    fig = report.new_figure(figsize=(6, 3.5))
    ax = fig.add_subplot()
    ax.bar([r["schedule"] for r in rows], [r["stood_s"] for r in rows],
           color=["tab:red" if r["fell"] else "tab:green" for r in rows])
    ax.axhline(run.seconds, color="0.3", ls="--", label="rollout length")
    ax.set_xlabel("standing schedule: the set's own, or TA = SO tonic [m]")
    ax.set_ylabel("time standing [s]")
    ax.legend(fontsize="small")
    ax.set_title("P1 standing (red: fell)", fontsize="small")
    fig.savefig(run.figure_path("standing.png"), dpi=100)
    own_row = rows[0]
    stands = not own_row["fell"]
    others = [r for r in rows[1:] if not r["fell"]]
    return report.finish(run, {
        "id": "P1", "result": "stands with ankle co-activation", "paper": "stable stance",
        "ours": (f"the set's standing schedule (tonic TA {own[0]:.3g} m, SO {own[1]:.3g} m) "
                 f"stands {run.seconds:g} s, trunk within "
                 f"{own_row['max_abs_trunk_pitch_deg']:.1f} deg" if stands else
                 f"the set's standing schedule falls at {own_row['stood_s']:.2f} s"),
        "verdict": "reproduced" if stands else
                   f"not reproduced: fell at {own_row['stood_s']:.2f} s",
        "criterion": f"the set's standing schedule stands the whole {run.seconds:g} s rollout",
        "levels": rows,
        "notes": ["One batched rollout: the set's schedule, then TA = SO levels in its place. "
                  f"{len(others)} of {len(rows) - 1} equal-level variants also stand."]
                 + ([] if stands else
                    ["With the walking gains the COM loop's static gain is too small to hold "
                     "the posture and no tonic level stands: standing needs its own gain set "
                     "(docs/notes/2026-12-12-calibration.md, session 3)."]),
    })


if __name__ == "__main__":
    main()
