"""P13: simulated lesions (paper Fig. 19): no COM loop, weak trunk loop, weak I2 -> forward
trip; no segmental reflex -> toe scuff, then forward trip.

One vmapped rollout of `sweep.lesion_axis()` (nominal + 4 lesions) with full trajectories; the
failure mode of each is classified by `analysis.failure_mode` (fall direction, trip = COM ahead
of both feet, toe scuff = a swing-foot toe strike in the last 0.3 s).

Usage: python experiments/p13_lesions.py [--seconds 10] [--params FILE_OR_NAME] [--quick]
"""


import numpy as np

from sbbw_jax import analysis, plotting, report, sweep
from sbbw_jax.constants import MUSCLES

PAPER = {"no_com_loop": "forward trip", "weak_trunk_loop": "forward trip",
         "weak_i2": "forward trip", "no_reflex": "toe scuff, forward trip"}


def main(argv=None):
    run = report.experiment_args(__doc__, "P13", seconds=10.0, argv=argv)  # issue 3 point 9: 10 s
    p = run.params
    axis = sweep.lesion_axis()
    members = sweep.grid_members(p, [axis])
    trs = analysis.simulate_members(members, run.seconds)
    rows = []
    fig = report.new_figure(figsize=(8, 4))
    ax = fig.add_subplot()
    for name, tr in zip(axis.labels, trs, strict=True):
        n = analysis.valid_length(tr)
        mode = analysis.failure_mode(tr, p)
        rows.append({"lesion": name, "fell": n < len(tr["t"]),
                     "fall_time_s": float(tr["t"][n]) if n < len(tr["t"]) else None,
                     "distance_m": float(tr["com"][n - 1, 0] - tr["com"][0, 0]),
                     "failure_mode": mode, "paper": PAPER.get(name, "walks")})
        ax.plot(tr["t"][:n], tr["com"][:n, 0], label=f"{name}: {mode}")
        if name != "none":
            sub = {k: v for k, v in tr.items()}
            plotting.stick_figure(sub, p, run.figure_path(f"stick_{name}.png"), every_s=0.1)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("COM x [m] (until the fall)")
    ax.legend(fontsize="x-small")
    ax.set_title("P13 lesions", fontsize="small")
    fig.savefig(run.out / "lesions_com.png", dpi=100)
    run.figures.insert(0, "lesions_com.png")
    nominal = rows[0]
    notes = [collapse_note(trs, axis.labels), loop_drive_note(trs[0], p)]
    matches = [r for r in rows[1:] if r["fell"] and "forward" in r["failure_mode"]
               and ("toe scuff" in r["failure_mode"]) == ("toe scuff" in r["paper"])]
    if nominal["fell"]:
        verdict = (f"not reproduced: the nominal (no lesion) also falls at "
                   f"{nominal['fall_time_s']:.2f} s ({nominal['failure_mode']})")
    else:
        verdict = ("reproduced" if len(matches) == 4 else
                   f"partly: {len(matches)}/4 modes match" if matches else
                   "differs: no lesion fails as in the paper")
    return report.finish(run, {
        "id": "P13", "result": "lesions (Fig. 19): no COM loop, weak trunk loop, weak I2, no "
                               "segmental reflex",
        "paper": "forward trip; toe scuff",
        "ours": "; ".join(f"{r['lesion']}: {r['failure_mode']}"
                          + (f" at {r['fall_time_s']:.2f} s" if r["fell"] else "")
                          for r in rows),
        "verdict": verdict,
        "criterion": "nominal walks; each lesion falls forward, with a toe scuff exactly for "
                     "no_reflex (analysis.failure_mode)",
        "lesions": rows, "scales": {k: v for k, v in sweep.LESIONS.items()},
        "notes": [n for n in notes if n],
    })


SETTLE_S = 1.0  # s: the nominal's trunk-pitch range is taken after its start transient


def _at_fall(tr: dict):
    """(largest knee flexion [deg], COM x minus the rearmost and the foremost contact point's x
    [m]) at the last sample before the fall."""
    n = analysis.valid_length(tr) - 1
    x = tr["contact_position"][n, :, 0]
    com = tr["com"][n, 0]
    return np.rad2deg(tr["q"][n, [4, 7]]).max(), com - x.min(), com - x.max()


def collapse_note(trs, labels) -> str | None:
    """How the fallen lesions end, against the nominal (first) rollout: when and which way the
    trunk pitch first leaves the nominal's range (both after their first `SETTLE_S`), and the
    knees and the COM against the feet at the fall (the paper's forward trip has the COM ahead of
    both feet). Rollouts no longer than twice `SETTLE_S` (quick runs) are taken whole."""
    nominal, n0 = trs[0], analysis.valid_length(trs[0])
    settle = SETTLE_S if nominal["t"][n0 - 1] > 2 * SETTLE_S else 0.0
    pitch = nominal["q"][:n0, 2][nominal["t"][:n0] >= settle]
    lo, hi = pitch.min(), pitch.max()
    parts = []
    for name, tr in zip(labels[1:], trs[1:], strict=True):
        n = analysis.valid_length(tr)
        if n == len(tr["t"]):
            continue
        out = np.flatnonzero(((tr["q"][:n, 2] < lo) | (tr["q"][:n, 2] > hi))
                             & (tr["t"][:n] >= settle))
        knee, behind_rear, past_front = _at_fall(tr)
        where = ("ahead of both feet" if past_front > 0 else
                 "behind both feet" if behind_rear < 0 else
                 f"between the feet, {-past_front:.2f} m behind the front one")
        left = (f"falls within the first {settle:g} s" if tr["t"][n] < settle else
                "the trunk pitch stays in the nominal range" if out.size == 0 else
                f"the trunk pitch leaves the nominal range "
                f"{'backward' if tr['q'][out[0], 2] < lo else 'forward'} "
                f"{tr['t'][n] - tr['t'][out[0]]:.2f} s before the fall")
        parts.append(f"{name}: {left}; at the fall knees up to {knee:.0f} deg flexed, COM "
                     f"{where}")
    if not parts:
        return None
    return (f"How the lesions fall (the nominal's trunk pitch after {settle:g} s: "
            f"{np.rad2deg(lo):.1f} to {np.rad2deg(hi):.1f} deg): " + "; ".join(parts)
            + ". Where the COM is not ahead of the front foot the fall is not the paper's "
            "forward trip.")


def loop_drive_note(tr: dict, p) -> str:
    """What each long loop adds to the motor command in the nominal gait: the mean and RMS of
    W_C u_cb [m] per muscle over both legs and the rollout (the undelayed u_cb; the cortical
    delay only shifts it), the three largest by RMS per channel."""
    u_cb = tr["cerebellar_command"][: analysis.valid_length(tr)]  # (t, leg, channel)
    w = np.asarray(p.cerebellum.distribution)  # (muscle, channel)
    parts = []
    for c, channel in enumerate(("COM", "trunk")):
        drive = u_cb[:, :, c, None] * w[None, None, :, c]
        mean, rms = drive.mean(axis=(0, 1)), np.sqrt((drive ** 2).mean(axis=(0, 1)))
        parts.append(f"{channel} loop: " + ", ".join(
            f"{MUSCLES[m]} {mean[m]:+.3f} (RMS {rms[m]:.3f})" for m in np.argsort(-rms)[:3]))
    return ("What the lesions take away, in the nominal gait (descending drive W_C u_cb per "
            "muscle and leg, mean and RMS [m]): " + "; ".join(parts) + ".")


if __name__ == "__main__":
    main()
