"""P2: walking initiation from standing with an IP trigger pulse (paper: steady by the 3rd
cycle).

From `initial_state(params, "standing")` (initiation pulse enabled, pattern generator on).

Usage: python experiments/p02_initiation.py [--seconds 8] [--params FILE_OR_NAME] [--quick]
"""

import numpy as np

from sbbw_jax import analysis, plotting, report
from sbbw_jax.metrics import foot_landings, ground_contact


def main(argv=None):
    run = report.experiment_args(__doc__, "P2", seconds=8.0, argv=argv)
    tr, m = analysis.walk(run.params, run.seconds, kind="standing")
    plotting.stick_figure(tr, run.params, run.figure_path("initiation_stick.png"), every_s=0.1)
    plotting.joint_angles(tr, m, run.figure_path("initiation_joint_angles.png"))
    n = analysis.valid_length(tr)
    durations, speeds = (x.tolist() for x in cycles(tr["tactile"][:n], tr["com"][:, 0],
                                                     tr["t"], run.params))
    implausible = implausible_durations(durations, run.params)
    if implausible:  # foot bounces while falling are not gait cycles
        durations, speeds = [], []
    late = spreads(durations, speeds)
    steady = None if late is None else bool(late[0] < BOUNDS[0] and late[1] < BOUNDS[1])
    notes = [f"The set stands on its standing schedule until the trigger at "
             f"{float(run.params.pattern.initiation_onset):g} s (`sbbw_jax.standing`), then "
             f"walks on its walking values with the IP pulse."]
    ratio = speed_gap_ratio(speeds)
    if steady is False and ratio is not None:
        notes.append(
            f"Why not steady: from the 2nd cycle on the per-cycle speed approaches its limit "
            f"geometrically, each cycle's speed increment {ratio:.2f} times the last (median "
            f"ratio), so the gap to the steady speed closes to 10 % only after about "
            f"{np.log(0.1) / np.log(ratio):.1f} cycles. That rate is the walking controller's "
            f"approach from far below the steady speed, not the pulse's: searches of the pulse "
            f"and of a launch that pre-loads momentum changed the third cycle's speed but not "
            f"the rate (docs/notes/2026-12-12-calibration.md, sessions 3-4), and graded by this "
            f"criterion itself the nearest launch still spreads 11.6 % from the third cycle, "
            f"and only by leaning the trunk 19 deg (26 % held to about 10 deg; session 26); nor "
            f"is it the orbit's local contraction, as the stride map has no real multiplier "
            f"near it (docs/notes/2026-12-12-floquet.md, session 8).")
    if m["fell"] and len(durations) < 4:
        verdict = f"not reproduced: {analysis.fell_text(m)} after {len(durations)} cycle(s)"
    elif steady:
        verdict = "reproduced"
    else:
        verdict = "differs: cycles from the 3rd on are not steady" if steady is False else \
            f"not reproduced: only {len(durations)} cycle(s)"
    return report.finish(run, {
        "id": "P2", "result": "initiation from standing with an IP trigger pulse",
        "paper": "steady by the 3rd cycle",
        "ours": (f"{len(durations)} complete cycle(s)"
                 + (f", {analysis.fell_text(m)}" if m["fell"] else "")
                 + (f"; cycle durations {', '.join(f'{d:.2f}' for d in durations[:6])} s"
                    f"; speeds {', '.join(f'{v:.2f}' for v in speeds[:6])} m/s"
                    if durations else "")),
        "verdict": verdict,
        "criterion": "at least 4 complete cycles; from the 3rd cycle on, cycle durations vary "
                     "by < 5 % and per-cycle speeds by < 10 % of their mean",
        "implausible_cycle_durations_s": implausible,
        "cycle_durations_s": durations, "cycle_speeds_mps": speeds,
        "metrics": {k: m[k] for k in ("speed_mps", "cycles", "fell", "fall_time_s",
                                      "distance_m")},
        "speed_increment_ratio": ratio,
        "notes": notes,
    })


BOUNDS = (0.05, 0.1)  # P2's "steady": cycle durations and speeds within these of their mean


def cycles(tactile, com_x, t, params):
    """Durations [s] and mean forward speeds [m/s] of every complete cycle between right
    landings (`metrics.foot_landings`, as the steady-walk metrics count them), from a
    trajectory's `tactile`, COM x and `t` (time first)."""
    strikes = foot_landings(ground_contact(tactile, params.config.dt), params)[0]
    durations = np.diff(t[strikes])
    return durations, np.diff(com_x[strikes]) / durations


def implausible_durations(durations, params) -> list:
    """The cycle durations outside `analysis.CYCLE_RANGE` pattern-generator periods."""
    period = 1.0 / float(params.pattern.frequency)
    lo, hi = analysis.CYCLE_RANGE
    return [float(d) for d in durations if not lo * period <= d <= hi * period]


def spreads(durations, speeds) -> tuple[float, float] | None:
    """(range / mean of the cycle durations, range / |mean| of the speeds) from the third
    cycle on, or None with fewer than 4 cycles: steady where they are below `BOUNDS`."""
    if len(durations) < 4:
        return None
    d, v = np.asarray(durations[2:]), np.asarray(speeds[2:])
    return float(np.ptp(d) / d.mean()), float(np.ptp(v) / max(abs(v.mean()), 1e-6))


def speed_gap_ratio(speeds) -> float | None:
    """Median ratio of successive per-cycle speed increments from the 2nd cycle on (the
    factor by which the gap to a geometrically approached limit shrinks a cycle); None with
    fewer than 4 cycles or a ratio outside (0, 1)."""
    increments = np.diff(np.asarray(speeds[1:], float))
    if increments.size < 2 or np.any(increments == 0):
        return None
    ratio = float(np.median(increments[1:] / increments[:-1]))
    return ratio if 0 < ratio < 1 else None


if __name__ == "__main__":
    main()
