"""P12: +-30 % of gk1, gk2, F2, I2 (paper Fig. 18: unstable for gk1+, gk2+, F2+, I2-, gk2-;
stable otherwise), and exact local sensitivities of speed and of a stability measure with
respect to every neural parameter.

1. One batched `sweep.run_sweep` over `sweep.sensitivity_axis()` (nominal + 8 variants):
   stable = no fall in the rollout. Trunk pitch of each variant over time (Fig. 18).
2. `jax.grad` in smooth mode (`with_config(hard=False)`, smoothing eps 10) over a horizon H
   (at most `--grad-seconds`, and 90 % of the smooth nominal's fall time if it falls) of
   speed S = (COM x(H) - COM x(0)) / H and stability measure U = mean over the horizon of the
   squared trunk pitch [rad^2] (lower = more upright), w.r.t. every leaf of the neural groups
   (pattern, reflex, cerebellum, delays, motor). Reported as elasticities p dS/dp (summed over
   a leaf's elements).

Usage: python experiments/p12_sensitivity.py [--seconds 8] [--grad-seconds 2] [--params FILE]
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from sbbw_jax import analysis, report, sweep
from sbbw_jax.params import NEURAL_GROUPS
from sbbw_jax.simulate import simulate

PAPER_UNSTABLE = {"gk1 x1.3", "gk2 x1.3", "F2 x1.3", "I2 x0.7", "gk2 x0.7"}
MAX_CHANGE = (3.0, 0.95)  # |scale - 1| searched for an instability onset: up to x4, down to x0.05


def _extra(parser):
    parser.add_argument("--grad-seconds", type=float, default=None)
    parser.add_argument("--eps", type=float, default=10.0)


def _leaves(tree, prefix):
    out = {}
    for path, leaf in jax.tree_util.tree_leaves_with_path(tree):
        out[prefix + jax.tree_util.keystr(path)] = np.asarray(leaf)
    return out


def gradients(params, horizon: float):
    def measures(neural):
        p = eqx.tree_at(lambda q: tuple(getattr(q, g) for g in NEURAL_GROUPS), params, neural)
        from sbbw_jax.state import initial_state
        tr = simulate(p, initial_state(p), horizon)
        speed = (tr.com[-1, 0] - tr.com[0, 0]) / horizon
        upright = jnp.mean(tr.q[:, 2] ** 2)
        return jnp.stack([speed, upright])
    neural = tuple(getattr(params, g) for g in NEURAL_GROUPS)
    value = measures(neural)
    jac = jax.jacrev(measures)(neural)
    return np.asarray(value), jac, neural


def instability_onsets(params, labels, seconds: float, rounds: int) -> dict:
    """For variants (labels like `gk2 x1.3`) that stay up here: the change of the same
    parameter in the same direction at which the walk first falls within `seconds`, by batched
    bisection of |scale - 1| up to `MAX_CHANGE` (x4 up, x0.05 down); label -> (status,
    largest surviving scale, first falling scale or None)."""
    names, scales = zip(*((name, float(x)) for name, x in
                          (label.split(" x") for label in labels)), strict=True)
    signs = np.sign(np.asarray(scales) - 1)
    targets = tuple(dict.fromkeys(names))
    paths = tuple(sweep.SENSITIVITY[n] for n in targets)

    def survives(changes):
        rows = np.ones((changes.size, len(paths)))
        for i, (name, sign) in enumerate(zip(names, signs, strict=True)):
            rows[i * changes.shape[1]:(i + 1) * changes.shape[1], targets.index(name)] = \
                1 + sign * changes[i]
        axis = sweep.Axis(name="onset", labels=tuple(f"m{i}" for i in range(len(rows))),
                          targets=paths, values=rows, mode="scale")
        fell = sweep.run_sweep(params, [axis], seconds, progress=False).summary["fell"]
        return ~np.asarray(fell, bool).reshape(changes.shape)

    lo = np.abs(np.asarray(scales) - 1)
    hi = np.where(signs > 0, MAX_CHANGE[0], MAX_CHANGE[1])
    found = analysis.bisect_batched(survives, lo, hi, rounds, points=5)
    return {label: (status, 1 + sign * best, None if np.isnan(fail) else 1 + sign * fail)
            for label, sign, status, best, fail in zip(labels, signs, found["status"],
                                                       found["best"], found["first_fail"],
                                                       strict=True)}


def onsets_note(onsets: dict) -> str:
    """One sentence on where the paper's instabilities that do not appear at +-30 % lie."""
    parts = []
    for label, (status, best, fail) in onsets.items():
        if status == "hi survives":
            parts.append(f"{label}: stays up to x{best:.2f}")
        elif status == "bracketed":
            parts.append(f"{label}: falls from x{fail:.2f} (x{best:.2f} stays up)")
        else:
            parts.append(f"{label}: falls in this batch though it stayed up in the "
                         f"+-30 % sweep (marginal: batches round differently)")
    every = all(status == "bracketed" for status, _, _ in onsets.values())
    return ("Where the paper's other instabilities lie here (the same rollouts, the same "
            "parameter changed further in the same direction, batched bisection): "
            + "; ".join(parts) + "."
            + (" So each instability the paper reports appears here in the paper's direction, "
               "at a larger change." if every else ""))


def main(argv=None):
    run = report.experiment_args(__doc__, "P12", seconds=8.0, argv=argv, extra=_extra)
    p = run.params
    res = sweep.run_sweep(p, [sweep.sensitivity_axis()], run.seconds)
    labels = list(res.axes[0].labels)
    fell = dict(zip(labels, res.summary["fell"].tolist(), strict=True))
    members = sweep.grid_members(p, [sweep.sensitivity_axis()])
    trs = analysis.simulate_members(members, run.seconds)
    fig = report.new_figure(figsize=(8, 4))
    ax = fig.add_subplot()
    for label, tr in zip(labels, trs, strict=True):
        n = analysis.valid_length(tr)
        ax.plot(tr["t"][:n], np.rad2deg(tr["q"][:n, 2]), lw=0.8, label=label,
                ls="-" if label == "nominal" else "--" if "0.7" in label else ":")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("trunk pitch [deg] (until the fall)")
    ax.legend(fontsize="x-small", ncol=3)
    ax.set_title("P12 +-30 % of gk1, gk2, F2, I2", fontsize="small")
    fig.savefig(run.figure_path("sensitivity_pitch.png"), dpi=100)
    # exact local sensitivities, smooth mode
    ps = analysis.smooth(p, run.args.eps)
    grad_s = run.args.grad_seconds or (0.2 if run.quick else 2.0)
    _, ms = analysis.walk(ps, grad_s)
    horizon = grad_s if not ms["fell"] else round(0.9 * ms["fall_time_s"], 3)
    rows = []
    if run.quick:  # smoke configuration: the reverse-mode compile alone takes ~1 min
        value, jac, neural = np.full(2, np.nan), (), ()
    else:
        value, jac, neural = gradients(ps, horizon)
    for g, leaf_tree, d_group in zip(NEURAL_GROUPS[:len(neural)], neural, jac, strict=True):
        vals = _leaves(leaf_tree, g)
        ds = _leaves(jax.tree.map(lambda x: x[0], d_group), g)
        du = _leaves(jax.tree.map(lambda x: x[1], d_group), g)
        for k, v in vals.items():
            rows.append({"parameter": k, "value": v, "d_speed": ds[k], "d_stability": du[k],
                         "elasticity_speed": float(np.sum(v * ds[k])),
                         "elasticity_stability": float(np.sum(v * du[k]))})
    rows.sort(key=lambda r: -abs(r["elasticity_speed"]))
    top = rows[:12] or [{"parameter": "(skipped in --quick)", "elasticity_speed": 0.0,
                         "elasticity_stability": 0.0}]
    fig = report.new_figure(figsize=(9, 4.5))
    a1, a2 = fig.subplots(1, 2)
    names = [r["parameter"] for r in top]
    a1.barh(names, [r["elasticity_speed"] for r in top])
    a1.set_xlabel("p dS/dp [m/s]")
    a1.invert_yaxis()
    a2.barh(names, [r["elasticity_stability"] for r in top])
    a2.set_xlabel("p dU/dp [rad^2]")
    a2.invert_yaxis()
    a2.set_yticks([])
    fig.suptitle(f"P12 exact local sensitivities (smooth, eps {run.args.eps:g}, horizon "
                 f"{horizon:g} s)", fontsize="small")
    fig.savefig(run.figure_path("local_sensitivities.png"), dpi=100)
    nominal_falls = fell["nominal"]
    unstable = {k for k, v in fell.items() if v and k != "nominal"}
    variants = [k for k in labels if k != "nominal"]
    agree = sum((k in unstable) == (k in PAPER_UNSTABLE) for k in variants)
    notes = []
    missing = [k for k in variants if k in PAPER_UNSTABLE and k not in unstable]
    if missing and not nominal_falls:
        notes.append(onsets_note(instability_onsets(p, missing, run.seconds,
                                                    rounds=0 if run.quick else 2)))
    for k in variants:
        if k in unstable and k not in PAPER_UNSTABLE:
            notes.append(f"{k} falls here, where the paper's model is stable: "
                         f"{analysis.failure_mode(trs[labels.index(k)], p)}.")
    if nominal_falls:
        verdict = (f"not reproduced: the nominal falls at "
                   f"{res.summary['fall_time_s'][0]:.2f} s, so stability changes cannot be "
                   f"attributed")
    else:
        verdict = "reproduced" if agree == len(variants) else f"partly: {agree}/8 agree"
    return report.finish(run, {
        "id": "P12", "result": "+-30 % of gk1, gk2, F2, I2 (Fig. 18) and local sensitivities",
        "paper": "unstable: gk1+, gk2+, F2+, I2-, gk2-",
        "ours": ("unstable: " + (", ".join(sorted(unstable)) or "none")
                 + (" (nominal falls too)" if nominal_falls else "")
                 + f"; {agree}/8 agree with the paper; largest speed elasticity "
                 f"{top[0]['parameter']}"),
        "verdict": verdict,
        "criterion": f"each variant falls (unstable) or not within {run.seconds:g} s as the paper "
                     f"says",
        "variants": [{"variant": k, "fell": fell[k], "fall_time_s": ft}
                     for k, ft in zip(labels, res.summary["fall_time_s"], strict=True)],
        "gradients": {"horizon_s": horizon, "smooth_eps": run.args.eps,
                      "speed_mps": float(value[0]), "stability_rad2": float(value[1]),
                      "smooth_nominal_fell_at_s": ms["fall_time_s"], "rows": rows},
        "notes": notes + [
            f"Gradients by jax.jacrev through the checkpointed rollout in smooth mode over "
            f"{horizon:g} s" + (f" (90 % of the smooth nominal's fall at "
                                f"{ms['fall_time_s']:.2f} s: after a fall the state is "
                                f"frozen and carries no gradient)" if ms["fell"] else "")
            + "; all rows in result.json."],
    })


if __name__ == "__main__":
    main()
