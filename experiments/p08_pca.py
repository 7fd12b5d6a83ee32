"""P8: PCA of the muscle activations (paper Fig. 14: 4 PCs > 98 %: 52.2, 36, 5.6, 5.1 %).

PCA (`analysis.pca`) of the right leg's 9 activations `act` over the analysed cycles, each
sample a time step.

Usage: python experiments/p08_pca.py [--seconds 10] [--params FILE_OR_NAME] [--quick]
"""

import numpy as np

from sbbw_jax import analysis, report
from sbbw_jax.constants import MUSCLES

PAPER = (0.522, 0.36, 0.056, 0.051)


def main(argv=None):
    run = report.experiment_args(__doc__, "P8", seconds=10.0, argv=argv)
    tr, m = analysis.walk(run.params, run.seconds)
    n = analysis.valid_length(tr)
    window = analysis.analysis_window(tr, m)
    cycles = window is not None
    x = tr["activation"][window if cycles else slice(0, n), 0]
    res = analysis.pca(x)
    ex = res["explained"]
    fig = report.new_figure(figsize=(11, 4))
    a1, a2 = fig.subplots(1, 2)
    k = min(4, len(ex))
    a1.bar(np.arange(k) - 0.2, 100 * np.asarray(PAPER[:k]), 0.4, label="paper")
    a1.bar(np.arange(k) + 0.2, 100 * ex[:k], 0.4, label="ours")
    a1.set_xticks(range(k), [f"PC{i + 1}" for i in range(k)])
    a1.set_ylabel("variance explained [%]")
    a1.legend(fontsize="small")
    t = tr["t"][window if cycles else slice(0, n)]
    for i in range(k):
        a2.plot(t, res["scores"][:, i], lw=0.8, label=f"PC{i + 1}")
    a2.set_xlabel("time [s]")
    a2.set_ylabel("score [m]")
    a2.legend(fontsize="x-small")
    fig.suptitle("P8 PCA of right-leg activations, " + (
        "analysed cycles" if cycles else "pre-fall samples (no cycle)"), fontsize="small")
    fig.savefig(run.figure_path("pca.png"), dpi=100)
    top4 = float(ex[:4].sum())
    verdict = analysis.no_cycles_verdict(m)
    if verdict is None:
        verdict = "reproduced" if top4 > 0.98 else f"differs: 4 PCs {100 * top4:.1f} %"
    pcts = ", ".join(f"{100 * v:.1f}" for v in ex[:4])
    return report.finish(run, {
        "id": "P8", "result": "PCA of activations (Fig. 14)",
        "paper": "4 PCs > 98 % (52.2, 36, 5.6, 5.1)",
        "ours": f"4 PCs {100 * top4:.1f} % ({pcts})" + (
            "" if cycles else f" over the pre-fall transient; {analysis.fell_text(m)}"),
        "verdict": verdict, "criterion": "first 4 components explain > 98 % of the variance",
        "explained": ex, "components": res["components"][:4], "muscles": list(MUSCLES),
    })


if __name__ == "__main__":
    main()
