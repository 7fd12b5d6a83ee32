"""P3: steady walking at f_PG 1.3, eta_PG 1.2 (paper Figs. 8-9: 1.21 m/s, a limit cycle).

One walk from the walking start. Figures: stick figure (Fig. 8), right-leg joint angles
averaged over the cycle against Winter (1991) (Fig. 9 top), joint phase planes (Fig. 9a-c),
coordination plots (Fig. 9d-f), and thigh/shank/foot elevation angles with the variance
explained by their best plane (planar covariation; Borghese et al. 1996).

Usage: python experiments/p03_steady_walking.py [--seconds 10] [--params FILE_OR_NAME] [--quick]
"""

import numpy as np

from sbbw_jax import analysis, plotting, report
from sbbw_jax.constants import JOINTS

PAPER_SPEED = 1.21  # m/s


def main(argv=None):
    run = report.experiment_args(__doc__, "P3", seconds=10.0, argv=argv)
    p = run.params
    tr, m = analysis.walk(p, run.seconds)
    plotting.stick_figure(tr, p, run.figure_path("stick_figure.png"), every_s=0.05)
    plotting.joint_angles(tr, m, run.figure_path("joint_angles.png"))
    n = analysis.valid_length(tr)
    window = analysis.analysis_window(tr, m) or slice(0, n)
    cycles = bool(m["cycles_analyzed"])
    where = "the analysed cycles" if cycles else f"the {tr['t'][n - 1]:.2f} s before the fall"
    angles = np.rad2deg(tr["q"][window, 3:6])
    rates = np.rad2deg(tr["qd"][window, 3:6])
    fig = report.new_figure(figsize=(12, 7))
    axes = fig.subplots(2, 3)
    for j, joint in enumerate(JOINTS):
        axes[0, j].plot(angles[:, j], rates[:, j], lw=0.8)
        axes[0, j].set_xlabel(f"right {joint} [deg]")
        axes[0, j].set_ylabel(f"right {joint} rate [deg/s]")
    for k, (a, b) in enumerate(((0, 1), (1, 2), (0, 2))):
        axes[1, k].plot(angles[:, a], angles[:, b], lw=0.8)
        axes[1, k].set_xlabel(f"{JOINTS[a]} [deg]")
        axes[1, k].set_ylabel(f"{JOINTS[b]} [deg]")
    fig.suptitle(f"P3 phase planes (top) and coordination (bottom), right leg, {where}",
                 fontsize="small")
    fig.savefig(run.figure_path("phase_planes_coordination.png"), dpi=100)
    elev = np.rad2deg(analysis.elevation_angles(tr["q"][window]))
    plane = analysis.planarity(elev) if len(elev) >= 3 else None
    fig = report.new_figure(figsize=(5, 5))
    ax = fig.add_subplot(projection="3d")
    ax.plot(*elev.T, lw=0.8)
    ax.set_xlabel("thigh [deg]")
    ax.set_ylabel("shank [deg]")
    ax.set_zlabel("foot [deg]")
    ax.set_title(f"elevation angles, {where}\nbest plane explains "
                 f"{100 * plane['variance_explained']:.1f} % of the variance" if plane else
                 "no samples", fontsize="small")
    fig.savefig(run.figure_path("elevation_planarity.png"), dpi=100)
    # limit-cycle check: cycle-to-cycle spread of the joint angles
    avg = analysis.cycle_average(tr["t"], tr["q"][:, 3:6], m["cycle_times_s"] or [])
    spread = None
    if avg is not None:
        rng = np.ptp(avg["mean"], axis=0)
        spread = float(np.max(avg["sd"].mean(axis=0) / np.maximum(rng, 1e-9)))
    speed = m["speed_mps"]
    if not cycles:
        verdict = analysis.no_cycles_verdict(m)
    elif abs(speed - PAPER_SPEED) <= 0.1 * PAPER_SPEED and spread is not None and spread < 0.05:
        verdict = "reproduced"
    else:
        verdict = f"differs: {analysis.fmt(speed)} m/s, cycle spread {analysis.fmt(spread)}"
    notes = [f"f_PG {float(p.pattern.frequency):g} Hz, eta_PG {float(p.pattern.intensity):g} "
             f"(of the parameter set)."]
    if plane:
        notes.append(f"Elevation-angle planarity over {where}: best plane explains "
                     f"{100 * plane['variance_explained']:.1f} % (human walking: > 99 %, "
                     f"Borghese et al. 1996); "
                     + ("a gait property." if cycles else "not a gait property here: no cycle."))
    if not cycles:
        notes.append("No complete gait cycle: the cycle-averaged joint angles against Winter's "
                     "curves are empty; the phase planes show the falling transient.")
    return report.finish(run, {
        "id": "P3", "result": "steady walking (Figs. 8-9)", "paper": "1.21 m/s, limit cycle",
        "ours": (f"{analysis.fmt(speed)} m/s over {m['cycles_analyzed']} cycle(s), cycle "
                 f"spread {analysis.fmt(spread)}" if cycles else
                 f"{analysis.fell_text(m) or 'no cycle'}, {m['cycles']} complete cycles, "
                 f"distance {analysis.fmt(m['distance_m'])} m"),
        "verdict": verdict,
        "criterion": "speed within 10 % of 1.21 m/s and a limit cycle: the cycle-to-cycle SD "
                     "of each right-leg joint angle, averaged over the cycle, < 5 % of its range",
        "planarity": None if plane is None else {
            "variance_explained": plane["variance_explained"], "normal": plane["normal"],
            "over": where},
        "cycle_spread": spread, "metrics": m, "notes": notes,
    })


if __name__ == "__main__":
    main()
