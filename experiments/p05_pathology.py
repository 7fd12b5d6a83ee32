"""P5: the 7 sagittal pathological features of Perry (1992) (paper Fig. 10: none present).

Each feature has a quantitative criterion (`metrics.PATHOLOGICAL_CRITERIA`), evaluated over the
analysed cycles by `gait_metrics`. A run on another set also measures the extended set
`EXTENDED` (terminal-swing hamstring braking and a softer heel: README) on the same protocol,
as a note.

Usage: python experiments/p05_pathology.py [--seconds 10] [--params FILE_OR_NAME] [--quick]
"""

import numpy as np

import sbbw_jax
from sbbw_jax import analysis, costs, metrics, report
from sbbw_jax.constants import TA

EXTENDED = "walk_braking"


def main(argv=None):
    run = report.experiment_args(__doc__, "P5", seconds=10.0, argv=argv)
    tr, m = analysis.walk(run.params, run.seconds)
    features, measures = m["pathological_features"], m["pathological_measures"]
    names = list(metrics.PATHOLOGICAL_CRITERIA)
    fig = report.new_figure(figsize=(9, 4))
    ax = fig.add_subplot()
    ratios = []
    for name in names:
        sense, limit = metrics._THRESHOLDS[name]
        v = measures.get(name)
        # margin: > 0 means the feature is present
        ratios.append(np.nan if v is None else sense * (v - limit) / max(abs(limit), 1e-9))
    colors = ["0.7" if not np.isfinite(r) else ("tab:red" if r > 0 else "tab:green")
              for r in ratios]
    ax.bar(range(len(names)), np.nan_to_num(ratios), color=colors)
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(range(len(names)), [n.replace("_", "\n") for n in names], fontsize="x-small")
    ax.set_ylabel("relative margin to the criterion\n(> 0: feature present)")
    ax.set_title("P5 pathological features (grey: not measurable)", fontsize="small")
    fig.savefig(run.figure_path("pathological_features.png"), dpi=100)
    verdict = analysis.no_cycles_verdict(m)
    present = [n for n in names if features.get(n)]
    missing = [n for n in names if features.get(n) is None]
    if verdict is None:
        verdict = ("reproduced" if not present and not missing else
                   f"differs: present {', '.join(present)}" if present else
                   f"partly: not measurable {', '.join(missing)}")
    return report.finish(run, {
        "id": "P5", "result": "none of 7 sagittal pathological features (Fig. 10)",
        "paper": "none",
        "ours": ("present: " + (", ".join(present) or "none")
                 + (f"; not measurable: {len(missing)}" if missing else "")
                 if m["cycles_analyzed"] else analysis.fell_text(m) or "no complete cycle"),
        "verdict": verdict, "criterion": "; ".join(f"{k}: {v}" for k, v in
                                                    metrics.PATHOLOGICAL_CRITERIA.items()),
        "features": features, "measures": measures,
        "notes": ([foot_slap_note(tr, m)] if features.get("foot_slap") else [])
                 + ([] if run.args.params == EXTENDED else [extended_note(run.seconds)]),
    })


def extended_note(seconds: float) -> str:
    """The features of the extended set `EXTENDED` over the same `seconds` of walking."""
    _, m = analysis.walk(sbbw_jax.load_params(EXTENDED), seconds)
    head = (f"The extended set '{EXTENDED}' (FOW hamstring braking, softer heel; `--params "
            f"{EXTENDED}`), the same {seconds:g} s: ")
    if not m["cycles_analyzed"]:
        return head + (analysis.fell_text(m) or "no complete cycle") + "."
    present = [n for n, on in m["pathological_features"].items() if on]
    measures = m["pathological_measures"]
    share = {k: "-" if measures[k] is None else f"{measures[k]:.2f}"
             for k in ("foot_slap", "flat_foot_contact")}
    return head + (f"present: {', '.join(present) or 'none'} (foot_slap {share['foot_slap']}, "
                   f"flat_foot_contact {share['flat_foot_contact']} of the landings; each is "
                   f"present above 0.5).")


def foot_slap_note(tr: dict, m: dict) -> str:
    """Why the foot slaps: TA (the dorsiflexor that lowers the foot under control after heel
    contact) at the right heel strike, against its peak over the cycle, model and human."""
    n = analysis.valid_length(tr)
    avg = analysis.cycle_average(tr["t"][:n], tr["activation"][:n, 0], m["cycle_times_s"],
                                 n_points=100)
    model = avg["mean"][:, TA]
    human = costs.human_emg_reference(m["stance_fraction"] or 0.6, 100)[TA]
    return (f"Why the foot slaps: at heel strike (0 % of the cycle) the model's TA activation "
            f"is {model[0] / model.max():.0%} of its peak over the cycle (peak at "
            f"{int(np.argmax(model))} %), the human TA envelope's {human[0] / human.max():.0%} "
            f"(peak at {int(np.argmax(human))} %): the foot is lowered with little dorsiflexor "
            f"braking (foot_slap measure {m['pathological_measures']['foot_slap']:.2f}, the "
            f"fraction of landings whose toe-lowering speed peaks above "
            f"{metrics.SLAP_SPEED:g} rad/s).")


if __name__ == "__main__":
    main()
