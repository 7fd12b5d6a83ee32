"""P1: standing with ankle co-activation (paper: stable stance).

Pattern generator and initiation pulse off, tonic co-activation of TA and SO at several levels,
from `initial_state(params, "standing")`; one vmapped batch of rollouts (`sweep.run_sweep`).

Usage: python experiments/p01_standing.py [--seconds 10] [--params FILE_OR_NAME] [--quick]
"""

import numpy as np

from sbbw_jax import report, sweep
from sbbw_jax.constants import MUSCLES

LEVELS = (0.0, 0.02, 0.05, 0.1, 0.15, 0.2)  # m of tonic activation on TA and SO


def main(argv=None):
    run = report.experiment_args(__doc__, "P1", seconds=10.0, quick_seconds=1.0, argv=argv)
    levels = LEVELS[::2] if run.quick else LEVELS
    tonic = np.zeros((len(levels), 9))
    targets = [f"motor.tonic[{MUSCLES.index('TA')}]", f"motor.tonic[{MUSCLES.index('SO')}]",
               "pattern.intensity", "pattern.initiation_amplitude"]
    values = np.stack([levels, levels, 0 * tonic[:, 0], 0 * tonic[:, 0]], axis=1)
    axis = sweep.Axis("tonic_ta_so_m", tuple(f"{v:g}" for v in levels), tuple(targets), values)
    res = sweep.run_sweep(run.params, [axis], run.seconds, kind="standing",
                          window_s=min(1.0, run.seconds))
    rows = [{"tonic_ta_so_m": lv, "stood_s": run.seconds if not f else ft, "fell": bool(f),
             "max_abs_trunk_pitch_deg": p}
            for lv, f, ft, p in zip(levels, res.summary["fell"], res.summary["fall_time_s"],
                                    res.summary["max_abs_trunk_pitch_deg"], strict=True)]
    fig = report.new_figure(figsize=(6, 3.5))
    ax = fig.add_subplot()
    ax.bar([f"{r['tonic_ta_so_m']:g}" for r in rows], [r["stood_s"] for r in rows],
           color=["tab:red" if r["fell"] else "tab:green" for r in rows])
    ax.axhline(run.seconds, color="0.3", ls="--", label="rollout length")
    ax.set_xlabel("tonic TA = SO activation [m]")
    ax.set_ylabel("time standing [s]")
    ax.legend(fontsize="small")
    ax.set_title("P1 standing (red: fell)", fontsize="small")
    fig.savefig(run.figure_path("standing.png"), dpi=100)
    best = max(rows, key=lambda r: r["stood_s"])
    stands = best["stood_s"] >= run.seconds and not best["fell"]
    return report.finish(run, {
        "id": "P1", "result": "stands with ankle co-activation", "paper": "stable stance",
        "ours": (f"stands {run.seconds:g} s at tonic {best['tonic_ta_so_m']:g} m" if stands else
                 f"every level falls; longest {best['stood_s']:.2f} s (tonic "
                 f"{best['tonic_ta_so_m']:g} m)"),
        "verdict": "reproduced" if stands else
                   f"not reproduced: fell at {best['stood_s']:.2f} s at best",
        "criterion": f"some co-activation level stands the whole {run.seconds:g} s rollout",
        "levels": rows,
        "notes": ["One batched rollout over the tonic levels (pattern generator off)."]
                 + ([] if stands else
                    ["The standing posture (ankles at the paper's 0.05 rad) tips forward: at "
                     "the printed gains the COM loop's static gain is too small to hold it "
                     "(see docs/notes)."]),
    })


if __name__ == "__main__":
    main()
