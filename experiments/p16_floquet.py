"""F1 (beyond the paper): orbital stability, the largest Floquet multiplier of the stride map,
for the nominal set, the +-30 % sensitivity variants (Fig. 18) and the lesions (Fig. 19).

`floquet.model_floquet`: the map from the state at one pattern-generator phase crossing to the
next, its largest multipliers by Arnoldi on forward-mode products of the one-stride rollout
w.r.t. the whole section vector (plant, contact anchors, delay-line history: about 6300
numbers), one member after another, from the section after `--strides` - 1 strides (default
12: t = 9.2 s at f_PG 1.3, past the start's transient). In the parameter set's own mode (hard
thresholds: the set that walks; the multipliers are those of the fixed-step map, which a small
enough perturbation cannot switch differently), or smooth with `--smooth EPS` (exact for the
smoothed model, which may not walk: the shipped walk set smoothed with eps 10 falls).
The nominal set's map is also linearized at later sections (`--sections`, default 20, 30,
40): a walk that is only near a periodic orbit has multipliers that depend on where it is
linearized, and the orbit counts as stable only if it is inside the circle at each section.
Beyond the linearization, `floquet.orbit_response` kicks the nominal walk's plant state by
0.1-3 % in random directions and follows it 12 strides (one vmapped batch).

Usage: python experiments/p16_floquet.py [--strides 13] [--sections 20,30,40] [--smooth 10]
                                          [--params FILE] [--quick]
"""

import jax
import jax.numpy as jnp
import numpy as np

from sbbw_jax import analysis, floquet, report, sweep


def _extra(parser):
    parser.add_argument("--strides", type=int, default=None)
    parser.add_argument("--smooth", type=float, default=None, metavar="EPS")
    parser.add_argument("--sections", default=None, metavar="K,...",
                        help="later sections of the nominal map (default 20,30,40; --quick none)")


def along_orbit(params, sections):
    """The nominal set's `model_floquet` row at each section k (a map from the state after k
    strides), with `section` k added."""
    one = jax.tree.map(lambda x: x[None], params)
    return [{"section": k, **floquet.model_floquet(one, strides=k + 1)[0]} for k in sections]


STABLE = "computed: stable limit cycle"  # `orbit_verdict` of a stable orbit


def orbit_verdict(rows):
    """F1's verdict from the nominal's `model_floquet` rows at each section (all valid): a
    stable orbit is periodic (residual < 10 %) and inside the circle at every section."""
    periodic = all((r["residual"] or 1) < 0.1 for r in rows)
    if periodic and all(r["stable"] for r in rows):
        return STABLE
    if periodic:
        return "computed: unstable (largest |multiplier| > 1)"
    return "computed: orbit not periodic at a section (residual >= 10 %)"


def main(argv=None):
    run = report.experiment_args(__doc__, "F1", seconds=0.0, quick_seconds=0.0, argv=argv,
                                 extra=_extra)
    p = run.params if run.args.smooth is None else analysis.smooth(run.params, run.args.smooth)
    strides = run.args.strides or (1 if run.quick else 13)
    sens = sweep.sensitivity_axis() if not run.quick else sweep.sensitivity_axis(["gk2"], [1.3])
    les = sweep.lesion_axis(["no_com_loop", "weak_trunk_loop", "weak_i2", "no_reflex"]
                            if not run.quick else ["no_reflex"])
    a = sweep.grid_members(p, [sens]).params
    b = sweep.grid_members(p, [les]).params
    batch = jax.tree.map(lambda x, y: jnp.concatenate([x, y]), a, b)
    labels = list(sens.labels) + [f"lesion {n}" for n in les.labels]
    res = floquet.model_floquet(batch, strides=strides)
    rows = [{"variant": k, **r} for k, r in zip(labels, res, strict=True)]
    sections = run.args.sections or ("" if run.quick else "20,30,40")
    later = along_orbit(p, [int(k) for k in sections.split(",") if k])
    kicks = floquet.orbit_response(p, section=strides - 1, strides=2 if run.quick else 12,
                                   directions=2 if run.quick else 4)
    fig = report.new_figure(figsize=(13, 4))
    ax = fig.add_subplot(1, 2, 1)
    radii = [r["spectral_radius"] for r in rows]
    ax.bar(range(len(rows)), radii, color=["tab:green" if r["stable"] else
                                           "tab:blue" if r["valid"] else "0.6" for r in rows])
    ax.axhline(1, color="k", ls="--", lw=0.8)
    ax.set_yscale("log")
    ax.set_xticks(range(len(rows)), labels, rotation=40, ha="right", fontsize="x-small")
    ax.set_ylabel("largest |multiplier|")
    ax.set_title("F1 stride-map spectral radius (green: stable orbit, blue: unstable, grey: "
                 "no stride, finite-time map)", fontsize="small")
    ax = fig.add_subplot(1, 2, 2)
    k = range(1, kicks["jitter"].shape[0] + 1)
    for a, dev, fell in zip(kicks["amplitudes"], kicks["deviation"], kicks["fell"],
                            strict=True):
        ax.plot(k, np.median(dev, axis=0), marker=".",
                label=f"kick {a:.1%} of |x| ({fell.sum()}/{fell.size} fell)")
    ax.plot(k, kicks["jitter"], "k--", lw=0.8, label="unkicked stride-to-stride change")
    ax.set_yscale("log")
    ax.set_xlabel("strides after the kick")
    ax.set_ylabel("|x - x unkicked| / |x| (median over directions)")
    ax.set_title(f"nominal walk kicked at t = {kicks['section_time_s']:.1f} s", fontsize="small")
    ax.legend(fontsize="x-small")
    fig.savefig(run.figure_path("floquet.png"), dpi=100)
    nominal = rows[0]
    if nominal["valid"]:
        ours = (f"nominal largest |multiplier| {nominal['spectral_radius']:.3f} "
                f"({'stable' if nominal['stable'] else 'unstable'}, residual "
                f"{analysis.fmt(nominal['residual'])})")
        if later:
            ours += ("; at section " + "/".join(str(r["section"]) for r in later) + ": "
                     + "/".join(f"{r['spectral_radius']:.3f}" for r in later)
                     + " (residuals " + "/".join(analysis.fmt(r["residual"]) for r in later)
                     + ")")
        verdict = orbit_verdict([nominal] + later)
    else:
        ours = (f"no periodic orbit ({nominal['note']}); finite-time spectral radius "
                f"{nominal['spectral_radius']:.3g}")
        verdict = "computed: no periodic orbit (the model falls within the first stride)"
    valid = sum(r["valid"] for r in rows)
    response = [{"amplitude": float(a), "fell": int(f.sum()), "kicked": int(f.size),
                 "median_deviation_last_stride": float(np.median(d[:, -1]))}
                for a, d, f in zip(kicks["amplitudes"], kicks["deviation"], kicks["fell"],
                                   strict=True)]
    return report.finish(run, {
        "id": "F1", "result": "orbital stability: largest Floquet multiplier (beyond the paper)",
        "paper": "(not in the paper; a stable limit cycle implied by Fig. 9)",
        "ours": ours + f"; {valid}/{len(rows)} variants complete a stride",
        "verdict": verdict,
        "criterion": "stable orbit: stride-map residual |P(x) - x| / |x| < 10 % and all "
                     "|multipliers| < 1, at the section and at each later one of the nominal",
        "variants": rows, "nominal_later_sections": later,
        "kicks": response, "unkicked_stride_change": kicks["jitter"],
        "settings": {"strides": strides, "sections": sections,
                     "mode": "as the set (hard)" if run.args.smooth is None
                     else f"smooth eps {run.args.smooth:g}"},
        "notes": ["Mode: " + ("the set's hard thresholds; the fixed-step map is smooth near the "
                              "orbit (a switch that happens at a step keeps happening there under "
                              "a small enough perturbation), so these are its multipliers; what a "
                              "larger perturbation does by moving a switch by whole steps is not "
                              "in them (the kick rows are)"
                              if run.args.smooth is None else
                              f"smooth, eps {run.args.smooth:g}") + ".",
                  "The multipliers are those of the whole stride map: plant, contact anchors "
                  "and the delay lines' history are its coordinates (sbbw_jax/floquet.py); "
                  "the pattern-generator phase is the section coordinate.",
                  kick_note(response, kicks["jitter"], verdict == STABLE)],
    })


def kick_note(response, jitter, stable: bool) -> str:
    """What the kick rows measured, and for a walk whose orbit is not stable, what that means."""
    text = ("Kicks of the nominal walk along its leading directions (`floquet.orbit_response`, "
            "median over directions): " + "; ".join(
                f"{r['amplitude']:.1%} of |x|: {r['fell']}/{r['kicked']} fell, deviation "
                f"{r['median_deviation_last_stride']:.2g} of |x| after the last stride"
                for r in response)
            + f"; the unkicked walk's stride-to-stride change is {np.median(jitter):.2g}.")
    if not stable:
        text += (" An orbit that is not stable under a walk that goes on is a bounded attractor "
                 "near it: kicks grow to the attractor's spread or fell it "
                 "(docs/notes/2026-12-12-floquet.md).")
    return text


if __name__ == "__main__":
    main()
