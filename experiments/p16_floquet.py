"""F1 (beyond the paper): orbital stability, the largest Floquet multiplier of the stride map,
for the nominal set, the +-30 % sensitivity variants (Fig. 18) and the lesions (Fig. 19).

`floquet.model_floquet`: the map from the state at one pattern-generator phase crossing to the
next, Jacobian by `jax.jacfwd` of the one-stride rollout w.r.t. the continuous state (q but the
hip's x, qd, activation filters, cerebellar filters; 57 numbers), all 13 members in one vmapped call. In the
parameter set's own mode (hard thresholds: the set that walks; the Jacobian then omits the
saltation terms of the contact and threshold switches), or smooth with `--smooth EPS` (exact
for the smoothed model, which may not walk: the shipped walk set smoothed with eps 10 falls).

Usage: python experiments/p16_floquet.py [--strides 4] [--smooth 10] [--params FILE] [--quick]
"""

import jax
import jax.numpy as jnp

from sbbw_jax import analysis, floquet, report, sweep


def _extra(parser):
    parser.add_argument("--strides", type=int, default=None)
    parser.add_argument("--smooth", type=float, default=None, metavar="EPS")


def main(argv=None):
    run = report.experiment_args(__doc__, "F1", seconds=0.0, quick_seconds=0.0, argv=argv,
                                 extra=_extra)
    p = run.params if run.args.smooth is None else analysis.smooth(run.params, run.args.smooth)
    strides = run.args.strides or (1 if run.quick else 4)
    sens = sweep.sensitivity_axis() if not run.quick else sweep.sensitivity_axis(["gk2"], [1.3])
    les = sweep.lesion_axis(["no_com_loop", "weak_trunk_loop", "weak_i2", "no_reflex"]
                            if not run.quick else ["no_reflex"])
    a = sweep.grid_members(p, [sens]).params
    b = sweep.grid_members(p, [les]).params
    batch = jax.tree.map(lambda x, y: jnp.concatenate([x, y]), a, b)
    labels = list(sens.labels) + [f"lesion {n}" for n in les.labels]
    res = floquet.model_floquet(batch, strides=strides)
    rows = [{"variant": k, **r} for k, r in zip(labels, res, strict=True)]
    fig = report.new_figure(figsize=(9, 4))
    ax = fig.add_subplot()
    radii = [r["spectral_radius"] for r in rows]
    ax.bar(range(len(rows)), radii, color=["tab:green" if r["stable"] else
                                           "tab:blue" if r["valid"] else "0.6" for r in rows])
    ax.axhline(1, color="k", ls="--", lw=0.8)
    ax.set_yscale("log")
    ax.set_xticks(range(len(rows)), labels, rotation=40, ha="right", fontsize="x-small")
    ax.set_ylabel("largest |multiplier|")
    ax.set_title("F1 stride-map spectral radius (green: stable orbit, blue: unstable, grey: "
                 "no stride, finite-time map)", fontsize="small")
    fig.savefig(run.figure_path("floquet.png"), dpi=100)
    nominal = rows[0]
    if nominal["valid"]:
        ours = (f"nominal largest |multiplier| {nominal['spectral_radius']:.3f} "
                f"({'stable' if nominal['stable'] else 'unstable'}, residual "
                f"{analysis.fmt(nominal['residual'])})")
        periodic = (nominal["residual"] or 1) < 0.1
        verdict = ("computed: stable limit cycle" if nominal["stable"] and periodic else
                   "computed: unstable (largest |multiplier| > 1)" if periodic else
                   "computed: orbit not periodic at the section (residual >= 10 %)")
    else:
        ours = (f"no periodic orbit ({nominal['note']}); finite-time spectral radius "
                f"{nominal['spectral_radius']:.3g}")
        verdict = "computed: no periodic orbit (the model falls within the first stride)"
    valid = sum(r["valid"] for r in rows)
    return report.finish(run, {
        "id": "F1", "result": "orbital stability: largest Floquet multiplier (beyond the paper)",
        "paper": "(not in the paper; a stable limit cycle implied by Fig. 9)",
        "ours": ours + f"; {valid}/{len(rows)} variants complete a stride",
        "verdict": verdict,
        "criterion": "stable orbit: stride-map residual |P(x) - x| / |x| < 10 % and all |multipliers| < 1",
        "variants": rows,
        "settings": {"strides": strides, "mode": "as the set (hard)" if run.args.smooth is None
                     else f"smooth eps {run.args.smooth:g}"},
        "notes": ["Mode: " + ("the set's hard thresholds; the forward-mode Jacobian omits the "
                              "saltation terms at contact/threshold switches, so the multipliers "
                              "are those of the smooth flow between events"
                              if run.args.smooth is None else
                              f"smooth, eps {run.args.smooth:g}") + ".",
                  "The multipliers are the eigenvalues of the 57 x 57 block of the continuous "
                  "state only: the full stride map also has the delay-line history (~6000 "
                  "numbers) as coordinates, and a block's eigenvalues need not bound the full "
                  "map's. A largest |multiplier| > 1 here while the hard-mode walk repeats its "
                  "stride for 10 s (P3: cycle spread < 1 %) points at these two omissions "
                  "(saltation, delay history) rather than at an unstable gait.",
                  "Delay lines and contact anchors at the section are held at the nominal "
                  "orbit's values (see sbbw_jax/floquet.py); the pattern-generator phase is the "
                  "section coordinate."],
    })


if __name__ == "__main__":
    main()
