"""P4: stance and double support per cycle (paper: 59 % / 9 %; human 60 / 10, Perry 1992).

Usage: python experiments/p04_stance.py [--seconds 10] [--params FILE_OR_NAME] [--quick]
"""

from sbbw_jax import analysis, report

PAPER = (0.59, 0.09)
TOLERANCE = 0.03  # absolute fraction


def main(argv=None):
    run = report.experiment_args(__doc__, "P4", seconds=10.0, argv=argv)
    tr, m = analysis.walk(run.params, run.seconds)
    stance, ds = m["stance_fraction"], m["double_support_fraction"]
    fig = report.new_figure(figsize=(5, 3.5))
    ax = fig.add_subplot()
    x = [0, 1]
    ax.bar([v - 0.2 for v in x], [100 * PAPER[0], 100 * PAPER[1]], 0.4, label="paper")
    ax.bar([v + 0.2 for v in x], [100 * (stance or 0), 100 * (ds or 0)], 0.4, label="ours")
    ax.set_xticks(x, ["stance", "double support"])
    ax.set_ylabel("% of the cycle")
    ax.legend(fontsize="small")
    ax.set_title("P4" + ("" if stance is not None else ": no complete cycle"), fontsize="small")
    fig.savefig(run.figure_path("stance_double_support.png"), dpi=100)
    verdict = analysis.no_cycles_verdict(m)
    if verdict is None:
        ok = abs(stance - PAPER[0]) <= TOLERANCE and abs(ds - PAPER[1]) <= TOLERANCE
        verdict = "reproduced" if ok else "differs"
    return report.finish(run, {
        "id": "P4", "result": "stance / double support per cycle",
        "paper": "59 % / 9 % (human 60 / 10)",
        "ours": (f"{100 * stance:.1f} % / {100 * ds:.1f} % over {m['cycles_analyzed']} cycles"
                 if stance is not None else analysis.fell_text(m) or "no complete cycle"),
        "verdict": verdict,
        "criterion": "both within 3 percentage points of the paper's; double support is the "
                     "mean length of one of the cycle's two double-support periods "
                     "(gait_metrics.double_support_fraction)",
        "stance_fraction": stance, "double_support_fraction": ds,
        "cycles_analyzed": m["cycles_analyzed"],
    })


if __name__ == "__main__":
    main()
