"""P11: sudden trunk mass increase without new commands (paper Fig. 17: +10 kg, 18.5 % of the
trunk, tolerated; walking slower).

Emulation of the sudden increase: walk from the walking start to the start of the 4th
pattern-generator cycle (t_add = 3 / f_PG), then start second rollouts from that state with the
trunk mass body.mass[0] increased by dm (and its moment of inertia scaled by the same factor,
as the paper changes both); the neural parameters (incl. the COM-estimate gains) are unchanged.
The largest dm survived for `--after` seconds (15 s, as P10's pushes: in 5 s `walk_fow` seemed
to take +25.6 kg, in 15 s it takes +18.8 kg, the rest falling later; session 41) is found by
batched k-section (`analysis.bisect_batched`, `--points` candidates per round in one vmapped
call).

Usage: python experiments/p11_mass.py [--after 15] [--rounds 2] [--params FILE] [--quick]
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from sbbw_jax import analysis, metrics, report
from sbbw_jax import body as body_
from sbbw_jax.simulate import simulate

MAX_KG = 40.0
PAPER_KG = 10.0


def _extra(parser):
    parser.add_argument("--after", type=float, default=None, help="seconds after the increase")
    parser.add_argument("--rounds", type=int, default=None)
    parser.add_argument("--points", type=int, default=7)


def heavier(params, dm):
    """`params` with `dm` kg (traced) added to the trunk, inertia scaled alike."""
    m0 = params.body.mass[0]
    scale = (m0 + dm) / m0
    return eqx.tree_at(lambda p: (p.body.mass, p.body.inertia), params,
                       (params.body.mass.at[0].add(dm),
                        params.body.inertia.at[0].multiply(scale)))


def speed_note(params, state, after: float) -> str:
    """How the walk takes the +10 kg: speed, cadence and stride length (2 x speed / cadence),
    heel-first landings, step asymmetry and mean trunk pitch of the rollouts after t_add, with
    and without the load (`metrics.gait_metrics`, its last complete cycles)."""
    rows = []
    for dm in (0.0, PAPER_KG):
        p = heavier(params, jnp.asarray(dm, params.body.mass.dtype))
        tr = metrics.trajectory_to_numpy(simulate(p, state, after))
        m = metrics.gait_metrics(tr, p)
        n = analysis.valid_length(tr)
        stride = (None if None in (m["speed_mps"], m["cadence_steps_per_min"])
                  else 2 * m["speed_mps"] / (m["cadence_steps_per_min"] / 60))
        rows.append({"speed": m["speed_mps"], "cadence": m["cadence_steps_per_min"],
                     "stride": stride, "heel": m["heel_first_fraction"],
                     "asym": m["step_length_asymmetry"],
                     "pitch": float(np.rad2deg(tr["q"][:n, 2].mean()))})
    a, b = rows

    def pair(key, spec=".3g"):
        return f"{analysis.fmt(a[key], spec)} -> {analysis.fmt(b[key], spec)}"
    same = all(None not in (a[k], b[k]) and abs(b[k] - a[k]) < tol * abs(a[k])
               for k, tol in (("cadence", 0.01), ("stride", 0.03)))
    return (f"With +{PAPER_KG:g} kg against without (the last complete cycles of the "
            f"{after:g} s after t_add): speed {pair('speed')} m/s, cadence "
            f"{pair('cadence', '.1f')} steps/min (the pattern generator's clock f_PG), stride "
            f"length {pair('stride')} m (2 x speed / cadence), heel-first landings "
            f"{pair('heel', '.2f')}, step-length asymmetry {pair('asym', '.2f')}, mean trunk "
            f"pitch {pair('pitch', '.1f')} deg."
            + (" Cadence and stride stay within 1 % and 3 %, so the speed does too: the load "
               "shows in the landings, not in a shorter stride, which is what the paper's "
               "slower walk at the same f_PG would need." if same else ""))


def main(argv=None):
    run = report.experiment_args(__doc__, "P11", seconds=0.0, quick_seconds=0.0, argv=argv,
                                 extra=_extra)
    p = run.params
    after = run.args.after or (0.5 if run.quick else 15.0)
    rounds = run.args.rounds if run.args.rounds is not None else (1 if run.quick else 2)
    t_add = 3.0 / float(p.pattern.frequency)
    state = analysis.state_at(p, t_add)
    com0 = float(body_.center_of_mass(p.body, state.plant.q)[0])
    fell_before = int(state.status) != 0

    def batch(dms):
        return jax.vmap(lambda d: heavier(p, d))(jnp.asarray(dms, p.body.mass.dtype))

    def survives(values):
        res = analysis.continue_members(batch(values.ravel()), state, after)
        return (~res["fell"]).reshape(values.shape)

    found = analysis.bisect_batched(survives, np.zeros(1), np.full(1, MAX_KG), rounds,
                                    points=run.args.points)
    best = found["best"][0]
    shown = [0.0, PAPER_KG] + ([float(best)] if np.isfinite(best) and best not in (0, 10) else [])
    res = analysis.continue_members(batch(np.asarray(shown)), state, after)
    speeds = [None if f else (c - com0) / after
              for f, c in zip(res["fell"], res["com_x_end"], strict=True)]
    fig = report.new_figure(figsize=(6, 3.5))
    ax = fig.add_subplot()
    ax.bar([f"+{d:g} kg" for d in shown], [0 if s is None else s for s in speeds],
           color=["tab:red" if f else "tab:green" for f in res["fell"]])
    ax.set_ylabel(f"mean COM speed over {after:g} s after t_add [m/s]")
    ax.set_title(f"P11 trunk mass added at t = {t_add:.2f} s (red: fell)"
                 + (" - the walk had already fallen" if fell_before else ""), fontsize="small")
    fig.savefig(run.figure_path("mass_increase.png"), dpi=100)
    notes = ["The sudden increase is emulated by a second rollout from the walking state "
             "at t_add with body.mass[0] (and inertia[0]) increased; speed is the COM "
             "travel over the rollout after t_add divided by its length."]
    if not fell_before and not any(res["fell"][:2]):
        notes.append(speed_note(p, state, after))
    if fell_before:
        verdict = (f"not reproduced: the walk fell at {float(state.fall_time):.2f} s, before "
                   f"the mass is added at {t_add:.2f} s")
        ours = verdict.split(": ", 1)[1]
    else:
        ok = np.isfinite(best) and best >= 0.7 * PAPER_KG
        slower = speeds[1] is not None and speeds[0] is not None and speeds[1] < speeds[0]
        verdict = "reproduced" if ok and slower else "differs"
        ours = (f"up to +{analysis.fmt(best, '.1f')} kg survived; speed "
                f"{analysis.fmt(speeds[0])} -> {analysis.fmt(speeds[1])} m/s at +10 kg")
    return report.finish(run, {
        "id": "P11", "result": "trunk mass increase without new commands (Fig. 17)",
        "paper": "+10 kg (18.5 %) tolerated, slower", "ours": ours, "verdict": verdict,
        "criterion": f"largest dm surviving {after:g} s after t_add >= 7 kg and walking slower "
                     f"at +10 kg; bracket 0-{MAX_KG:g} kg, {rounds} round(s) of "
                     f"{run.args.points} points",
        "max_added_kg": best, "bisection": found, "shown_kg": shown,
        "speed_after_mps": speeds, "t_add_s": t_add, "settings": {"after_s": after},
        "notes": notes,
    })


if __name__ == "__main__":
    main()
