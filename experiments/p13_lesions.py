"""P13: simulated lesions (paper Fig. 19): no COM loop, weak trunk loop, weak I2 -> forward
trip; no segmental reflex -> toe scuff, then forward trip.

One vmapped rollout of `sweep.lesion_axis()` (nominal + 4 lesions) with full trajectories; the
failure mode of each is classified by `analysis.failure_mode` (fall direction, trip = COM ahead
of both feet, toe scuff = a swing-foot toe strike in the last 0.3 s). The paper's trip is "the
swing leg encounters the ground" (Discussion: "In all simulated system lesions, the body tripped
forward"), so a forward fall with the COM ahead of both feet or with a toe scuff is a trip; the
paper tells the lesions apart by why they trip: (a-c) "the body fails to maintain a sufficient
step size", (d) "swing leg retraction is not fully achieved due to inappropriate large knee
excursion so that toe eventually scratches the ground". `mechanism` measures both against the
nominal: the last steps' length and the last swing's knee flexion before the fall.

Beyond the paper, which does not say how strong its lesions are: a second vmapped batch scales
each lesion's target from 0 to 0.85 of its value (`SEVERITY`; the report's lesions use x0 and
x0.3) and maps how and when each falls (`severity.png`).

Usage: python experiments/p13_lesions.py [--seconds 10] [--params FILE_OR_NAME] [--quick]
"""


import numpy as np

from sbbw_jax import analysis, metrics, plotting, report, sweep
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
        n, fall = analysis.valid_length(tr), fall_time(tr)
        mode = analysis.failure_mode(tr, p)
        rows.append({"lesion": name, "fell": fall is not None, "fall_time_s": fall,
                     "distance_m": float(tr["com"][n - 1, 0] - tr["com"][0, 0]),
                     "failure_mode": mode, "paper": PAPER.get(name, "walks")})
        ax.plot(tr["t"][:n], tr["com"][:n, 0], label=f"{name}: {mode}")
        if name != "none":
            plotting.stick_figure(tr, p, run.figure_path(f"stick_{name}.png"), every_s=0.1)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("COM x [m] (until the fall)")
    ax.legend(fontsize="x-small")
    ax.set_title("P13 lesions", fontsize="small")
    fig.savefig(run.out / "lesions_com.png", dpi=100)
    run.figures.insert(0, "lesions_com.png")
    nominal = rows[0]
    reference = gait_reference(trs[0], p)
    for row, tr in zip(rows[1:], trs[1:], strict=True):
        row["mechanism"] = mechanism(tr, p, reference) if row["fell"] and reference else None
    severity = severity_scan(p, run.seconds, SEVERITY_QUICK if run.quick else SEVERITY)
    plot_severity(severity, run.out / "severity.png")
    run.figures.append("severity.png")
    notes = [collapse_note(trs, axis.labels), mechanism_note(rows[1:], reference),
             severity_note(severity), loop_drive_note(trs[0], p)]
    matches = [r for r in rows[1:] if trips_as_in_paper(r)]
    as_paper = [r for r in matches if mechanism_as_in_paper(r)]
    if nominal["fell"]:
        verdict = (f"not reproduced: the nominal (no lesion) also falls at "
                   f"{nominal['fall_time_s']:.2f} s ({nominal['failure_mode']})")
    else:
        verdict = ("reproduced" if len(matches) == 4 else
                   f"partly: {len(matches)}/4 modes match" if matches else
                   "differs: no lesion fails as in the paper")
        if matches:
            verdict += f" ({len(as_paper)} of them for the paper's reason)"
    return report.finish(run, {
        "id": "P13", "result": "lesions (Fig. 19): no COM loop, weak trunk loop, weak I2, no "
                               "segmental reflex",
        "paper": "forward trip; toe scuff",
        "ours": "; ".join(f"{r['lesion']}: {r['failure_mode']}"
                          + (f" at {r['fall_time_s']:.2f} s" if r["fell"] else "")
                          for r in rows),
        "verdict": verdict,
        "criterion": "nominal walks; each lesion trips forward: a forward fall with the COM "
                     "ahead of both feet or a swing-foot toe strike, and no_reflex with the "
                     "toe strike (analysis.failure_mode); the paper's reason, counted apart: "
                     f"over the last {LAST_STEPS} landings before the fall, steps "
                     f"{MARGIN:.0%} shorter than the nominal's (no_com_loop, weak_trunk_loop, "
                     f"weak_i2), swing knee flexion {MARGIN:.0%} above the nominal's "
                     "(no_reflex)",
        "lesions": rows, "scales": {k: v for k, v in sweep.LESIONS.items()},
        "severity": severity,
        "notes": [n for n in notes if n],
    })


SETTLE_S = 1.0  # s: the nominal's trunk-pitch range is taken after its start transient
LAST_STEPS = 3  # landings before the fall that `mechanism` measures
MARGIN = 0.1  # a step or a swing knee differs from the nominal's beyond this fraction


def fall_time(tr: dict) -> float | None:
    """The time [s] of a rollout's fall, None if it did not fall."""
    n = analysis.valid_length(tr)
    return float(tr["t"][n]) if n < len(tr["t"]) else None


def is_forward_trip(mode: str) -> bool:
    """An `analysis.failure_mode` that is the paper's forward trip: a forward fall with the COM
    ahead of both feet or a swing-foot toe strike."""
    return mode.startswith("forward") and ("trip" in mode or "toe scuff" in mode)


def trips_as_in_paper(row: dict) -> bool:
    """A lesion's fall is the paper's forward trip (`no_reflex`'s by a toe scuff)."""
    mode = row["failure_mode"]
    return (row["fell"] and is_forward_trip(mode)
            and ("toe scuff" in mode or "toe scuff" not in row["paper"]))


def mechanism_as_in_paper(row: dict) -> bool:
    """The fall's reason is the paper's: swing knee flexion above the nominal's for
    `no_reflex`, steps shorter than the nominal's for the others, each beyond `MARGIN`
    (`mechanism`'s ratios)."""
    m = row["mechanism"] or {}
    if row["lesion"] == "no_reflex":
        return (m.get("swing_knee_ratio") or 0.0) > 1 + MARGIN
    return m.get("step_ratio") is not None and m["step_ratio"] < 1 - MARGIN


def steps_and_swings(tr: dict, p) -> np.ndarray:
    """Each landing before the fall, both legs in time order, as rows (time [s], step length
    [m]: the landing heel's x minus the other heel's, as `gait_metrics`; the swing's peak knee
    flexion [deg]: the landing leg's largest while off the ground since its previous landing);
    array (k, 3). The start's first touch (within `metrics.BOUNCE_S`) is not a landing."""
    n = analysis.valid_length(tr)
    contact = metrics.ground_contact(tr["tactile"][:n], p.config.dt)
    heel_x = tr["contact_position"][:n, [0, 2], 0]
    knee = np.where(contact, -np.inf, np.rad2deg(tr["q"][:n, [4, 7]]))
    rows = []
    for leg, landings in enumerate(metrics.foot_landings(contact, p)):
        for before, i in zip(np.concatenate([[0], landings[:-1]]), landings, strict=True):
            if tr["t"][i] >= metrics.BOUNCE_S:
                rows.append((tr["t"][i], heel_x[i, leg] - heel_x[i, 1 - leg],
                             knee[before:i, leg].max(initial=-np.inf)))
    return np.asarray(sorted(rows)).reshape(-1, 3)


def gait_reference(tr: dict, p) -> dict | None:
    """The nominal gait's median step length [m] and swing knee peak [deg] over its landings
    after `SETTLE_S` (all of them in a run no longer than twice that); None without one."""
    rows = steps_and_swings(tr, p)
    late = rows[rows[:, 0] >= SETTLE_S] if tr["t"][-1] > 2 * SETTLE_S else rows
    if not len(late):
        return None
    return {"step_m": float(np.median(late[:, 1])),
            "swing_knee_deg": float(np.median(late[:, 2]))}


def mechanism(tr: dict, p, reference: dict) -> dict:
    """A fallen lesion's mean step length and largest swing knee peak over its last
    `LAST_STEPS` landings before the fall, and each as a ratio to `gait_reference` (None
    without a landing)."""
    rows = steps_and_swings(tr, p)[-LAST_STEPS:]
    if not len(rows):
        return {"last_step_m": None, "last_swing_knee_deg": None, "step_ratio": None,
                "swing_knee_ratio": None}
    step, knee = float(rows[:, 1].mean()), float(rows[:, 2].max())
    return {"last_step_m": step, "last_swing_knee_deg": knee,
            "step_ratio": step / reference["step_m"],
            "swing_knee_ratio": knee / reference["swing_knee_deg"]}


def mechanism_note(rows: list[dict], reference: dict) -> str:
    """Each fallen lesion's last steps and swings against the nominal's."""
    if reference is None:
        return ""
    parts = [f"{r['lesion']}: step {analysis.fmt(m['last_step_m'], '.2f')} m "
             f"(x{analysis.fmt(m['step_ratio'], '.2f')}), swing knee "
             f"{analysis.fmt(m['last_swing_knee_deg'], '.0f')} deg "
             f"(x{analysis.fmt(m['swing_knee_ratio'], '.2f')})"
             for r in rows if (m := r["mechanism"])]
    return ("Why they trip (the paper: short steps for the loop lesions, a large swing knee "
            f"excursion for no_reflex): over the last {LAST_STEPS} landings before the fall, the "
            f"mean step length and the largest swing knee flexion, against the nominal's "
            f"{reference['step_m']:.2f} m and {reference['swing_knee_deg']:.0f} deg: "
            + "; ".join(parts) + ".") if parts else ""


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
    knees and the COM against the feet at the fall (a forward trip has the COM ahead of both
    feet, or a swing-foot toe strike). Rollouts no longer than twice `SETTLE_S` (quick runs)
    are taken whole."""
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
            + ". Where the COM is not ahead of the front foot, a forward fall is a trip only "
            "with a toe scuff.")


SEVERITY = (0.0, 0.1, 0.2, 0.3, 0.5, 0.7, 0.85)  # scales of each lesion's target
SEVERITY_QUICK = (0.0, 0.5)


def severity_axis(scales) -> sweep.Axis:
    """Each Fig. 19 lesion's own target (`sweep.LESION_TARGETS`) scaled by each of `scales`,
    the others unchanged; labels like `weak_i2 x0.5`."""
    labels, rows = [], []
    for name in PAPER:
        target = int(np.argmin(sweep.LESIONS[name]))
        for scale in scales:
            row = np.ones(len(sweep.LESION_TARGETS))
            row[target] = scale
            labels.append(f"{name} x{scale:g}")
            rows.append(row)
    return sweep.Axis(name="severity", labels=tuple(labels), targets=sweep.LESION_TARGETS,
                      values=np.asarray(rows), mode="scale")


def severity_scan(p, seconds: float, scales) -> dict:
    """One vmapped batch over `severity_axis(scales)`: per lesion (`PAPER`'s), per scale, the
    fall time [s] (None: walked `seconds`) and `analysis.failure_mode`."""
    trs = analysis.simulate_members(sweep.grid_members(p, [severity_axis(scales)]), seconds)
    out = {"scales": list(scales), "seconds": seconds}
    for k, name in enumerate(PAPER):
        chunk = trs[k * len(scales):(k + 1) * len(scales)]
        out[name] = [{"fall_time_s": fall_time(tr), "failure_mode": analysis.failure_mode(tr, p)}
                     for tr in chunk]
    return out


def _severity_code(entry: dict) -> str:
    """'walks', or 'F'/'B' (forward/backward), '+trip' (a forward trip), and the fall time."""
    if entry["fall_time_s"] is None:
        return "walks"
    mode = entry["failure_mode"]
    trip = "+trip" if is_forward_trip(mode) else ""
    return f"{'F' if mode.startswith('forward') else 'B'}{trip} {entry['fall_time_s']:.1f} s"


def severity_note(severity: dict) -> str:
    """Each lesion's outcome at each scale of its target, in one line."""
    return ("How strong a lesion must be (its target scaled, F / B a forward / backward fall, "
            "+trip the paper's forward trip, at the fall time): " + "; ".join(
                f"{name}: " + ", ".join(f"x{s:g} {_severity_code(e)}" for s, e in
                                        zip(severity["scales"], severity[name], strict=True))
                for name in PAPER) + ".")


def plot_severity(severity: dict, path) -> None:
    """Fall time of each lesion (rows) at each scale of its target (columns), with the
    outcome's code (`_severity_code`) in each cell."""
    names, scales = list(PAPER), severity["scales"]
    times = np.array([[severity["seconds"] if e["fall_time_s"] is None else e["fall_time_s"]
                       for e in severity[name]] for name in names])
    fig = report.new_figure(figsize=(1.2 * len(scales) + 2.5, 0.6 * len(names) + 1.5))
    ax = fig.add_subplot()
    image = ax.imshow(times, aspect="auto", cmap="viridis", vmin=0, vmax=severity["seconds"])
    for i, name in enumerate(names):
        for j, entry in enumerate(severity[name]):
            ax.text(j, i, _severity_code(entry).replace(" ", "\n", 1), ha="center",
                    va="center", fontsize="x-small", color="w" if times[i, j] < 0.6 *
                    severity["seconds"] else "k")
    ax.set_xticks(range(len(scales)), [f"x{s:g}" for s in scales])
    ax.set_yticks(range(len(names)), names)
    ax.set_xlabel("scale of the lesioned gain (gk_COM, gk_trunk, I2, W_SR)")
    fig.colorbar(image, ax=ax, label=f"fall time [s] ({severity['seconds']:g}: walked)")
    ax.set_title("P13 lesion severity (beyond the paper)", fontsize="small")
    fig.savefig(path, dpi=100)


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
