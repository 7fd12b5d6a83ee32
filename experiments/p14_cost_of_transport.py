"""P14: mechanical cost of transport C_mt (paper Eq. 25: about 0.09).

C_mt = (integral over the analysed cycles of sum over joints of max(tau_muscle * joint rate, 0))
       / (body weight x COM distance), the positive mechanical work of the muscle joint torques
per unit weight and distance (Collins and Ruina 2005), `gait_metrics.c_mt`.

Usage: python experiments/p14_cost_of_transport.py [--seconds 10] [--params FILE] [--quick]
"""

import numpy as np

from sbbw_jax import analysis, report
from sbbw_jax import body as body_
from sbbw_jax.constants import JOINTS

PAPER = 0.09
DEFINITION = ("C_mt = sum over the analysed cycles and joints of max(tau_muscle * joint rate, "
              "0) dt / (M_B g x COM distance) (Eq. 25; positive muscle work only)")


def main(argv=None):
    run = report.experiment_args(__doc__, "P14", seconds=10.0, argv=argv)
    tr, m = analysis.walk(run.params, run.seconds)
    n = analysis.valid_length(tr)
    power = np.maximum(joint_power(tr, 0, n), 0).sum(axis=(1, 2))
    fig = report.new_figure(figsize=(7, 3.5))
    ax = fig.add_subplot()
    ax.plot(tr["t"][:n], power, lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("positive muscle power [W]")
    ax.set_title(f"P14: C_mt = {analysis.fmt(m['c_mt'])} (paper {PAPER})", fontsize="small")
    fig.savefig(run.figure_path("muscle_power.png"), dpi=100)
    c = m["c_mt"]
    verdict = analysis.no_cycles_verdict(m)
    if verdict is None:
        verdict = "not reproduced: no forward travel" if c is None else (
            "reproduced" if abs(c - PAPER) <= 0.3 * PAPER else f"differs: {c:.3f}")
    pre_fall = None
    if n > 1 and tr["com"][n - 1, 0] - tr["com"][0, 0] > 0:
        weight = float(body_.total_mass(run.params.body) * run.params.body.gravity)
        pre_fall = float(power.sum() * run.params.config.dt / (weight * (tr["com"][n - 1, 0]
                                                                          - tr["com"][0, 0])))
    return report.finish(run, {
        "id": "P14", "result": "mechanical cost of transport C_mt (Eq. 25)",
        "paper": "about 0.09", "ours": analysis.fmt(c) if c is not None else
        f"{analysis.fell_text(m) or 'no cycle'} (before the fall: {analysis.fmt(pre_fall)}, "
        f"not a gait value)",
        "verdict": verdict, "criterion": f"within 30 % of 0.09. {DEFINITION}",
        "c_mt": c, "c_mt_before_fall": pre_fall, "definition": DEFINITION,
        "notes": [work_note(tr, m, run.params)] if c is not None and verdict != "reproduced"
        else [],
    })


def joint_power(tr: dict, start: int, stop: int) -> np.ndarray:
    """Muscle power tau_muscle * joint rate [W] per sample, leg and joint, (stop - start, 2, 3)."""
    return tr["muscle_torque"][start:stop] * tr["qd"][start:stop, 3:].reshape(-1, 2, 3)


def work_note(tr: dict, m: dict, params) -> str:
    """Positive and negative muscle work per joint (both legs) over the analysed cycles, per
    unit weight and distance: where C_mt comes from, and how much of it is undone."""
    t = tr["t"]
    i0, i1 = (int(np.searchsorted(t, x)) for x in (m["cycle_times_s"][0], m["cycle_times_s"][-1]))
    power = joint_power(tr, i0, i1)
    weight = float(body_.total_mass(params.body) * params.body.gravity)
    scale = params.config.dt / (weight * (tr["com"][i1, 0] - tr["com"][i0, 0]))
    positive = np.maximum(power, 0).sum(axis=(0, 1)) * scale
    negative = np.minimum(power, 0).sum(axis=(0, 1)) * scale
    return ("Where C_mt comes from (per unit weight and distance, both legs; positive / "
            "negative work): " + ", ".join(
                f"{j} {pos:.3f} / {neg:.3f}" for j, pos, neg in zip(JOINTS, positive, negative))
            + f". The {JOINTS[int(np.argmax(positive))]} does "
            f"{positive.max() / positive.sum():.0%} of the positive work and the "
            f"{JOINTS[int(np.argmin(negative))]} {negative.min() / negative.sum():.0%} of the "
            f"negative, which undoes {-negative.sum() / positive.sum():.0%} of the positive: "
            "work generated at one joint is absorbed at another within each cycle.")


if __name__ == "__main__":
    main()
