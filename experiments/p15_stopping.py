"""P15: stopping from walking to a stable stand (the paper's model could not: a target).

From the walking state at t_stop (3 cycles in, or half-way to the fall if the walk falls
sooner), a stopping command schedule over 1 s, then 2 s of hold: the walking values blend linearly
over T_r into the set's standing schedule (`sbbw_jax.standing`: pattern generator off, the
standing tonic drive, long-loop gains and references), while fitted offsets of the tonic drive
of (TA, SO, VA, GM) (up to +-0.2 m) and of x_com_ref (+-0.1 m) ramp in over the same time. The
6 numbers (T_r, 4 tonic levels, dx) are fitted by a short CMA-ES
(`cmaes.CMA`, ask/tell; each generation's population one vmapped rollout; `fit.fit_cmaes`
cannot take a time-varying command from a mid-walk state). Cost: 10 + the time lost to the fall if
it falls, else 10 x final COM speed^2 + mean qd^2 + 10 x trunk pitch^2 at the end.

Usage: python experiments/p15_stopping.py [--generations 10] [--params FILE] [--quick]
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from sbbw_jax import analysis, report, standing
from sbbw_jax import body as body_
from sbbw_jax.constants import GM, SO, TA, VA
from sbbw_jax.floquet import advance
from sbbw_jax.simulate import rollout
from sbbw_jax.step import Drive

SEG_S = 0.1
RAMP_SEGS = 10
MUSCLES4 = (TA, SO, VA, GM)


def _extra(parser):
    parser.add_argument("--generations", type=int, default=None)
    parser.add_argument("--hold", type=float, default=None)


def schedule(params, z, k):
    """Params of segment k for search point z (traced): the walking values blended into the
    set's standing schedule (`standing.scheduled`, pattern generator off) over T_r, plus
    fitted offsets of tonic drive and x_com_ref (0 at z = 0)."""
    ramp = 0.2 + 1.0 * jax.nn.sigmoid(z[0])
    t = (k + 1) * SEG_S
    frac = jnp.clip(t / ramp, 0.0, 1.0)
    blended = standing.scheduled(params, frac)
    tonic = blended.motor.tonic
    for j, m in enumerate(MUSCLES4):
        tonic = tonic.at[m].add(frac * 0.2 * jnp.tanh(z[1 + j]))
    ref = blended.cerebellum.reference.at[0].add(frac * 0.1 * jnp.tanh(z[5]))
    return eqx.tree_at(lambda p: (p.motor.tonic, p.cerebellum.reference), blended,
                       (jnp.maximum(tonic, 0.0), ref))


def stop_rollout(params, state, z, hold_steps, outputs=False):
    seg = int(round(SEG_S / params.config.dt))

    def body(s, k):
        pk = schedule(params, z, k)
        if outputs:
            n = seg
            s, out = rollout(pk, s, Drive(push_force=jnp.zeros(n),
                                          muscle_command=jnp.zeros((n, 2, 9))), n)
            return s, out
        return advance(pk, s, seg), None
    state, outs = jax.lax.scan(body, state, jnp.arange(RAMP_SEGS))
    final = schedule(params, z, RAMP_SEGS)
    if outputs:
        state, tail = rollout(final, state, Drive(push_force=jnp.zeros(hold_steps),
                                                  muscle_command=jnp.zeros((hold_steps, 2, 9))),
                              hold_steps)
        outs = jax.tree.map(lambda a, b: jnp.concatenate([a.reshape(-1, *a.shape[2:]), b]),
                            outs, tail)
        return state, outs
    return advance(final, state, hold_steps), None


@eqx.filter_jit
def population_cost(params, state, zs, hold_steps):
    def cost(z):
        end, _ = stop_rollout(params, state, z, hold_steps)
        kin = body_.kinematics(params.body, end.plant.q, end.plant.qd)
        w = body_.segment_masses(params.body) / body_.total_mass(params.body)
        v = w @ kin.velocity[:7]
        fell = (end.status != 0).astype(float)
        still = 10 * v[0] ** 2 + jnp.mean(end.plant.qd ** 2) + 10 * end.plant.q[2] ** 2
        return jnp.where(fell > 0, 10 + (end.t - end.fall_time), still), fell
    return jax.vmap(cost)(zs)


def fall_note(params, tr: dict, t_stop: float) -> str:
    """How the best stop fails: the momentum and foot placement it starts from, the COM speed
    when the command schedule ends (or at the fall, if sooner), and the fall's mode
    (`analysis.failure_mode`)."""
    n = analysis.valid_length(tr)
    heels = tr["contact_position"][0, [0, 2], 0]  # right, left heel x at t_stop
    ramp_end = t_stop + RAMP_SEGS * SEG_S
    i = min(int(np.searchsorted(tr["t"], ramp_end)), n - 1)
    return (f"Why it does not stop: the stop starts at a COM speed of "
            f"{tr['com_velocity'][0, 0]:.2f} m/s with the heels {abs(heels[0] - heels[1]):.2f} "
            f"m apart (the standing schedule was found for the feet side by side at rest); at "
            f"{tr['t'][i]:.2f} s" + (" (the schedule's end)" if tr["t"][i] >= ramp_end else
                                    " (the fall, before the schedule ends)")
            + f" the COM moves at {tr['com_velocity'][i, 0]:.2f} m/s; "
            + ("it ends in a " + analysis.failure_mode(tr, params) if n < len(tr["t"]) else
               f"it stays up but still moves at {tr['com_velocity'][n - 1, 0]:.2f} m/s")
            + ".")


def main(argv=None):
    from cmaes import CMA
    run = report.experiment_args(__doc__, "P15", seconds=0.0, quick_seconds=0.0, argv=argv,
                                 extra=_extra)
    p = run.params
    gens = run.args.generations or (1 if run.quick else 10)
    hold = run.args.hold or (0.3 if run.quick else 2.0)
    hold_steps = int(round(hold / p.config.dt))
    _, m = analysis.walk(p, 4.0 / float(p.pattern.frequency))
    t_stop = 3.0 / float(p.pattern.frequency)
    if m["fell"] and m["fall_time_s"] < t_stop + 0.3:
        t_stop = round(0.5 * m["fall_time_s"], 3)
    state = analysis.state_at(p, t_stop)
    cma = CMA(mean=np.zeros(6), sigma=1.0, seed=0, population_size=4 if run.quick else 8)
    history, best = [], (np.inf, np.zeros(6), 1.0)
    for g in range(gens):
        zs = np.stack([cma.ask() for _ in range(cma.population_size)])
        costs, fell = population_cost(p, state, jnp.asarray(zs), hold_steps)
        costs = np.nan_to_num(np.asarray(costs, float), nan=1e6)
        cma.tell(list(zip(zs, costs, strict=True)))
        i = int(np.argmin(costs))
        if costs[i] < best[0]:
            best = (float(costs[i]), zs[i].copy(), float(np.asarray(fell)[i]))
        history.append({"generation": g + 1, "best_cost": float(costs[i]),
                        "fallen": int(np.asarray(fell).sum())})
        print(f"P15 CMA-ES generation {g + 1}/{gens}: best {costs[i]:.3f}, "
              f"{int(np.asarray(fell).sum())}/{len(zs)} fell")
    z = jnp.asarray(best[1])
    _, outs = stop_rollout(p, state, z, hold_steps, outputs=True)
    tr = {k: np.asarray(getattr(outs, k)) for k in ("t", "q", "qd", "com", "com_velocity",
                                                    "status", "ground_force",
                                                    "contact_position")}
    n = analysis.valid_length(tr)
    stood = n == len(tr["t"])
    final_speed = float(tr["com_velocity"][n - 1, 0])
    fig = report.new_figure(figsize=(10, 4))
    a1, a2 = fig.subplots(1, 2)
    a1.plot(tr["t"][:n], tr["com_velocity"][:n, 0])
    a1.axvline(t_stop + RAMP_SEGS * SEG_S, color="0.5", ls=":", label="ramp ends")
    a1.set_xlabel("time [s]")
    a1.set_ylabel("COM x velocity [m/s]")
    a1.legend(fontsize="small")
    a2.plot([h["generation"] for h in history], [h["best_cost"] for h in history], "o-")
    a2.set_xlabel("CMA-ES generation")
    a2.set_ylabel("best cost")
    fig.suptitle(f"P15 stopping from t = {t_stop:.2f} s" + ("" if stood else " (fell)"),
                 fontsize="small")
    fig.savefig(run.figure_path("stopping.png"), dpi=100)
    still = stood and abs(final_speed) < 0.05
    ramp = 0.2 + 1.0 / (1 + np.exp(-best[1][0]))
    walked = not (m["fell"] and m["fall_time_s"] < 3.0 / float(p.pattern.frequency) + 0.3)
    verdict = ("beats the paper: stops to a stand" if still and walked else
               "stands still but from a non-walking state" if still else
               f"not reproduced: {'fell' if not stood else 'still moving'} after the best "
               f"fitted schedule")
    notes = [] if still else [fall_note(p, tr, t_stop)]
    return report.finish(run, {
        "id": "P15", "result": "stopping to a stand",
        "paper": "the paper's model could NOT: a target to beat",
        "ours": (f"from t = {t_stop:.2f} s{'' if walked else ' (of a walk that falls)'}, best "
                 f"schedule (walking to the standing schedule over {ramp:.2f} s): "
                 + ("stands still" if still else
                    f"fell at {tr['t'][n]:.2f} s" if not stood else
                    f"stays up, COM speed {final_speed:.2f} m/s at the end")),
        "verdict": verdict,
        "criterion": f"no fall and |COM speed| < 0.05 m/s at the end of {hold:g} s of hold, "
                     f"starting from steady walking",
        "best_cost": best[0], "best_z": best[1], "ramp_s": float(ramp), "t_stop_s": t_stop,
        "history": history, "settings": {"generations": gens, "hold_s": hold},
        "notes": notes,
    })


if __name__ == "__main__":
    main()
