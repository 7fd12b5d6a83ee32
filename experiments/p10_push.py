"""P10: 200 ms pushes at the trunk COM (paper Fig. 16: up to 70 N forward, 75 N backward).

For each push direction and onset phase (0/25/50/75 % of the 4th pattern-generator cycle), the
largest force survived is found by batched bisection (`analysis.bisect_batched`): every round
is one `sweep.run_sweep` call over all directions x phases together (one vmapped batch). A
member survives when it has not fallen by the end of the rollout and walks again: its speed over
the last `WINDOW_S` is within `RECOVERY` of the unpushed walk's. The rollout runs 15 s, about 16
cycles after the push: a push that the walk survives for 7 s can still end in a fall, the body
slowing over several strides after the push's speed-up (session 41: `walk_fow` falls at 7.3 s
and 9.9 s after 60 N and 55 N forward at 0 %, docs/notes/2026-12-12-calibration.md). Then the
COM trajectory after the largest push survived forward at 0 % and backward at 50 % is compared
with the unpushed walk (Fig. 16a, d). Verdict: reproduced when the gait survives at least the
forces the paper's model took where it took them (70 N forward at 0 %, 75 N backward at 50 %);
larger forces survived are reported as they are (the paper's are its model's limits).

Usage: python experiments/p10_push.py [--seconds 15] [--rounds 7] [--params FILE] [--quick]
"""

import numpy as np

from sbbw_jax import analysis, report, sweep

PHASES = (0.0, 0.25, 0.5, 0.75)
MAX_N = 300.0
PAPER = {"forward": 70.0, "backward": 75.0}
PAPER_AT = (("forward", 0.0), ("backward", 0.5))  # where the paper's model took those forces
WINDOW_S = 2.0  # s: the speed window at the end of the rollout
RECOVERY = 0.15  # a survivor's final speed is within this fraction of the unpushed walk's


def _extra(parser):
    parser.add_argument("--rounds", type=int, default=None, help="bisection rounds (7; quick 1)")


def main(argv=None):
    run = report.experiment_args(__doc__, "P10", seconds=15.0, quick_seconds=1.0, argv=argv,
                                 extra=_extra)
    rounds = run.args.rounds if run.args.rounds is not None else (1 if run.quick else 7)
    phases = PHASES[:2] if run.quick else PHASES
    members = [(sign, ph) for sign in (1.0, -1.0) for ph in phases]
    calls = []
    window = min(WINDOW_S, run.seconds / 2)
    unpushed = sweep.run_sweep(run.params, [sweep.param_axis("push_newtons", [0.0])],
                               run.seconds, window_s=window, progress=False)
    walking_speed = float(unpushed.summary["speed_mps"][0])  # NaN if the unpushed walk fell

    def survives(values):
        k = values.shape[1]
        rows = np.array([[sign * v, ph] for (sign, ph), vs in zip(members, values, strict=True)
                         for v in vs])
        axis = sweep.Axis("push", tuple(f"{a:g}@{b:g}" for a, b in rows),
                          ("push_newtons", "push_phase"), rows)
        res = sweep.run_sweep(run.params, [axis], run.seconds, window_s=window, progress=False)
        calls.append(len(rows))
        recovered = np.abs(res.summary["speed_mps"] - walking_speed) <= RECOVERY * walking_speed
        return (~res.summary["fell"] & recovered).reshape(len(members), k)

    found = analysis.bisect_batched(survives, np.zeros(len(members)),
                                    np.full(len(members), MAX_N), rounds)
    table = [{"direction": "forward" if sign > 0 else "backward", "phase": ph,
              "max_force_n": found["best"][i], "first_fail_n": found["first_fail"][i],
              "status": found["status"][i]} for i, (sign, ph) in enumerate(members)]
    # recovery: COM trajectories with the largest push survived where the paper's model took
    # its (or the paper's force where none survived) vs none
    best = {d: max((r["max_force_n"] for r in table if r["direction"] == d
                    and r["max_force_n"] is not None and np.isfinite(r["max_force_n"])),
                   default=None) for d in ("forward", "backward")}
    at = {(r["direction"], r["phase"]): r["max_force_n"] for r in table}

    def survived_at(d, ph):
        """The largest force survived at (direction, phase), else the paper's force."""
        v = at.get((d, ph))
        return v if v is not None and np.isfinite(v) and v > 0 else PAPER[d]

    shown = [(0.0, 0.0)] + [(sign * survived_at(d, ph), ph)
                            for (d, ph), sign in zip(PAPER_AT, (1.0, -1.0), strict=True)]
    rows = np.array(shown)
    axis = sweep.Axis("push", tuple(f"{a:g}" for a, _ in shown), ("push_newtons", "push_phase"),
                      rows)
    trs = analysis.simulate_members(sweep.grid_members(run.params, [axis]), run.seconds)
    fig = report.new_figure(figsize=(11, 4))
    a1, a2 = fig.subplots(1, 2)
    for (force, phase), tr in zip(shown, trs, strict=True):
        n = analysis.valid_length(tr)
        label = f"{force:+.0f} N at {100 * phase:.0f} %" if force else "no push"
        if n < len(tr["t"]):
            label += f" (fell {tr['t'][n]:.2f} s)"
        a1.plot(tr["t"][:n], tr["com"][:n, 0], label=label)
        a2.plot(tr["com"][:n, 0], tr["com_velocity"][:n, 0], lw=0.8, label=label)
    start = (sweep.PUSH_CYCLE) / float(run.params.pattern.frequency)
    a1.axvline(start, color="0.5", ls=":", label="4th cycle starts")
    a1.set_xlabel("time [s]")
    a1.set_ylabel("COM x [m]")
    a2.set_xlabel("COM x [m]")
    a2.set_ylabel("COM x velocity [m/s]")
    a1.legend(fontsize="x-small")
    fig.suptitle("P10 recovery of the COM after 200 ms pushes", fontsize="small")
    fig.savefig(run.figure_path("push_recovery.png"), dpi=100)
    fig = report.new_figure(figsize=(5, 3.5))
    ax = fig.add_subplot()
    for d, sign in (("forward", 1), ("backward", -1)):
        vals = [r["max_force_n"] for r in table if r["direction"] == d]
        ax.plot([100 * p for p in phases], [np.nan if v is None else v for v in vals], "o-",
                label=f"ours {d}")
        ax.axhline(PAPER[d], ls="--", color="tab:blue" if sign > 0 else "tab:orange",
                   label=f"paper max {d}")
    ax.set_xlabel("push onset [% of cycle]")
    ax.set_ylabel("largest force survived [N]")
    ax.legend(fontsize="x-small")
    fig.savefig(run.figure_path("push_tolerance.png"), dpi=100)
    baseline_fails = all(r["status"] == "lo fails" for r in table)
    if baseline_fails:
        fall = trs[0]["t"][analysis.valid_length(trs[0])] if analysis.valid_length(
            trs[0]) < len(trs[0]["t"]) else None
        verdict = ("not reproduced: the unpushed walk falls"
                   + (f" at {fall:.2f} s" if fall is not None else "")
                   + f", before the pushes (from {start:.2f} s)")
        ours = verdict.split(": ", 1)[1]
    else:
        ok = all(at.get(key) is not None and at[key] >= PAPER[key[0]] for key in PAPER_AT)
        verdict = "reproduced" if ok else "differs"
        ours = ", ".join(f"{d} up to {analysis.fmt(best[d], '.0f')} N" for d in PAPER)
        ours += "; " + ", ".join(f"{d} at {100 * ph:.0f} % {analysis.fmt(at.get((d, ph)), '.0f')} N"
                                 for d, ph in PAPER_AT)
    return report.finish(run, {
        "id": "P10", "result": "200 ms pushes at the trunk COM at 0/25/50/75 % (Fig. 16)",
        "paper": "up to 70 N forward, 75 N backward", "ours": ours, "verdict": verdict,
        "criterion": f"survives at least the paper's forces where it took them (forward "
                     f"{PAPER['forward']:g} N at 0 %, backward {PAPER['backward']:g} N at 50 % "
                     f"of the cycle); survive = no fall in {run.seconds:g} s and the speed "
                     f"over the last {window:g} s within {100 * RECOVERY:g} % of the unpushed "
                     f"walk's ({analysis.fmt(walking_speed, '.2f')} m/s); bracket "
                     f"0-{MAX_N:g} N, {rounds} rounds",
        "table": table, "bisection_calls": found["calls"], "members_per_call": calls,
        "notes": [f"Batched bisection: {found['calls']} run_sweep calls, each one vmapped batch "
                  f"of all {len(members)} direction x phase members."],
    })


if __name__ == "__main__":
    main()
