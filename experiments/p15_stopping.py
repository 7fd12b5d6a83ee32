"""P15: stopping from walking to a stable stand (the paper's model could not: a target).

From the walking state at t_stop (3 cycles in, or half-way to the fall if the walk falls
sooner), a stopping schedule of 12 fitted numbers (`knobs`; not in the paper):
1. slow down: f_PG and eta_PG move linearly from the set's values a fraction `level` of the
   way to the paper's slow setting (0.8, 0.9) over `decel` seconds;
2. stop, from `onset` = `decel` + `delay` seconds on: the pattern generator fades out over
   `ramp_pg` (its intensity and frequency to 0, phase held), the tonic drive moves to
   `tonic_scale` x the set's standing tonic drive over `ramp_tonic`, and over `ramp_cb` the
   long loop moves to a holding posture: x_com_ref to the two legs' mean COM estimate at
   `onset` plus `dx` (hold the feet where they landed, one ahead of the other), the
   trunk-pitch reference to `dpitch`, the gains gk to (`gk_com`, `gk_trunk`) and F2's COM
   entry to `f2_com`.
A scan of the stop's delay (one batch) picks the start of a short CMA-ES (`cmaes.CMA`,
ask/tell, seeded; each generation one vmapped rollout of `--horizon` seconds) over the 12
numbers. Cost: if it falls, 10 + the horizon less the time
it stood after the onset (+ how long before the onset it fell); else 10 x mean COM speed^2
over the last 2 s + mean qd^2 + 10 x trunk pitch^2 at the end. The best schedule is then
rolled out `--hold` seconds longer than the search saw and judged there.

The schedule acts through `ModelParams` only (segment by segment, `SEGMENT_S`), so it is the
same step function the rest of the package runs.

Usage: python experiments/p15_stopping.py [--generations 200] [--population 24] [--seed 4]
                                          [--horizon 14] [--hold 5] [--params FILE] [--quick]
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from sbbw_jax import analysis, plotting, report
from sbbw_jax import body as body_
from sbbw_jax.constants import FIRST_JOINT
from sbbw_jax.floquet import advance
from sbbw_jax.simulate import rollout
from sbbw_jax.step import Drive

SEGMENT_S = 0.05  # s, the schedule is constant over each segment
SLOW = (0.8, 0.9)  # the paper's slow f_PG, eta_PG
LAST_S = 2.0  # s, the cost's window of COM speed
STILL_MPS = 0.05  # m/s, |COM speed| below which the body counts as still
KNOBS = ("decel", "level", "delay", "ramp_pg", "ramp_tonic", "ramp_cb", "gk_com", "f2_com",
         "gk_trunk", "dx", "dpitch", "tonic_scale")


def knobs(z) -> dict:
    """The schedule's numbers from an unbounded search point `z` (12,): `KNOBS` in the ranges
    [1.5, 4] s, [0, 1], [0, 2] s, [0.05, 0.65], [0.05, 1.05], [0.05, 1.05] s, [2, 200],
    [0, 1.2] s, [1, 55], +-0.25 m, +-0.3 rad, [0.30, 3.3]; plus `onset` = decel + delay [s
    after t_stop], the stop's start."""
    s, t = jax.nn.sigmoid, jnp.tanh
    decel, delay = 1.5 + 2.5 * s(z[0]), 2.0 * s(z[2])
    return dict(decel=decel, level=s(z[1]), delay=delay, onset=decel + delay,
                ramp_pg=0.05 + 0.6 * s(z[3]), ramp_tonic=0.05 + 1.0 * s(z[4]),
                ramp_cb=0.05 + 1.0 * s(z[5]), gk_com=2.0 * jnp.exp(4.6 * s(z[6])),
                f2_com=1.2 * s(z[7]), gk_trunk=jnp.exp(4.0 * s(z[8])), dx=0.25 * t(z[9]),
                dpitch=0.3 * t(z[10]), tonic_scale=jnp.exp(1.2 * t(z[11])))


def mean_com_estimate(params, state):
    """The legs' mean COM estimate [m] (the COM column of `cerebellum.estimate` on each leg's
    current joint angles)."""
    theta = state.plant.q[FIRST_JOINT:].reshape(2, 3)
    return jnp.mean(theta @ params.cerebellum.estimate[:, 0])


def schedule(params, kn: dict, t, held_com):
    """`params` at `t` seconds after t_stop under schedule `kn`; `held_com` [m] is the mean
    COM estimate at the onset."""
    walking, standing, cb = params, params.standing, params.cerebellum
    slow = jnp.clip(t / kn["decel"], 0.0, 1.0) * kn["level"]
    frequency = walking.pattern.frequency + slow * (SLOW[0] - walking.pattern.frequency)
    intensity = walking.pattern.intensity + slow * (SLOW[1] - walking.pattern.intensity)

    def after_onset(ramp):
        return jnp.clip((t - kn["onset"]) / ramp, 0.0, 1.0)

    w_pg, w_tonic, w_cb = (after_onset(kn[k]) for k in ("ramp_pg", "ramp_tonic", "ramp_cb"))
    tonic = w_tonic * kn["tonic_scale"] * standing.tonic + (1 - w_tonic) * walking.motor.tonic
    hold = jnp.stack([held_com + kn["dx"], kn["dpitch"]])
    gk = jnp.stack([kn["gk_com"], kn["gk_trunk"]])
    f2 = jnp.stack([kn["f2_com"], standing.f2[1]])
    return eqx.tree_at(
        lambda p: (p.motor.tonic, p.cerebellum.gk, p.cerebellum.f2, p.cerebellum.reference,
                   p.pattern.intensity, p.pattern.frequency), params,
        (tonic, w_cb * gk + (1 - w_cb) * cb.gk, w_cb * f2 + (1 - w_cb) * cb.f2,
         w_cb * hold + (1 - w_cb) * cb.reference, (1 - w_pg) * intensity,
         (1 - w_pg) * frequency))


def com_speed(params, state):
    """Forward speed of the whole-body COM [m/s]."""
    kin = body_.kinematics(params.body, state.plant.q, state.plant.qd)
    return body_.center_of_mass_motion(params.body, kin)[1][0]


def stop_rollout(params, state, kn: dict, n_segments: int, outputs: bool = False):
    """Run the schedule for `n_segments` segments from `state` (t_stop): returns (final
    state, per-segment COM speed, the step outputs if `outputs`, else None)."""
    seg = int(round(SEGMENT_S / params.config.dt))

    def body(carry, k):
        s, held = carry
        t = (k + 1) * SEGMENT_S  # the segment's values are those at its end
        held = jnp.where(t <= kn["onset"], mean_com_estimate(params, s), held)
        pk = schedule(params, kn, t, held)
        if outputs:
            s, out = rollout(pk, s, Drive(push_force=jnp.zeros(seg),
                                          muscle_command=jnp.zeros((seg, 2, 9))), seg)
        else:
            s, out = advance(pk, s, seg), None
        return (s, held), (com_speed(params, s), out)

    (end, _), (speed, out) = jax.lax.scan(body, (state, mean_com_estimate(params, state)),
                                          jnp.arange(n_segments))
    if outputs:
        out = jax.tree.map(lambda a: a.reshape(-1, *a.shape[2:]), out)
    return end, speed, out


@eqx.filter_jit
def population_cost(params, state, zs, n_segments: int):
    """The cost of each search point (rows of `zs`) and whether it fell."""
    last = int(round(LAST_S / SEGMENT_S))
    horizon = n_segments * SEGMENT_S

    def cost(z):
        kn = knobs(z)
        end, speed, _ = stop_rollout(params, state, kn, n_segments)
        fell = end.status != 0
        still = (10 * jnp.mean(speed[-last:] ** 2) + jnp.mean(end.plant.qd ** 2)
                 + 10 * end.plant.q[2] ** 2)
        # A fall is ranked by the time stood after the onset (not by the time walked before
        # it, which would reward stopping later), then by how long before the onset it fell.
        up = end.fall_time - state.t
        fallen = (10 + horizon - jnp.clip(up - kn["onset"], 0.0, horizon)
                  + jnp.maximum(kn["onset"] - up, 0.0))
        return jnp.where(fell, fallen, still), fell
    return jax.vmap(cost)(zs)


def phase_scan(params, state, n_segments, n_delays):
    """The start of the search: the full slow-down over about 4 s, every other knob at the
    middle of its range, and the stop's delay scanned over `n_delays` values of its range in
    one batch (the phase of the gait at which the stop starts matters most). Returns (z,
    its cost)."""
    zs = np.zeros((n_delays, len(KNOBS)))
    zs[:, 0] = zs[:, 1] = 3.0  # decel 3.9 s, level 0.95
    zs[:, 2] = np.linspace(-3.0, 3.0, n_delays)  # delay 0.09-1.9 s
    costs, _ = population_cost(params, state, jnp.asarray(zs), n_segments)
    i = int(np.nanargmin(np.asarray(costs)))
    return zs[i], float(costs[i])


def search(params, state, n_segments, generations, population, seed, target, start, sigma):
    """CMA-ES over the 12 knobs from `start` with step `sigma`; stops early below `target`.
    Returns (best cost, best z, history)."""
    from cmaes import CMA
    cma = CMA(mean=np.asarray(start, float), sigma=sigma, seed=seed,
              population_size=population)
    history, best = [], (np.inf, np.asarray(start, float))
    for g in range(generations):
        zs = np.stack([cma.ask() for _ in range(cma.population_size)])
        costs, fell = population_cost(params, state, jnp.asarray(zs), n_segments)
        costs = np.nan_to_num(np.asarray(costs, float), nan=1e6)
        cma.tell(list(zip(zs, costs, strict=True)))
        i = int(np.argmin(costs))
        if costs[i] < best[0]:
            best = (float(costs[i]), zs[i].copy())
        history.append({"generation": g + 1, "best_cost": float(costs[i]),
                        "fallen": int(np.asarray(fell).sum())})
        print(f"P15 CMA-ES generation {g + 1}/{generations}: best {costs[i]:.4f} (overall "
              f"{best[0]:.4f}), {int(np.asarray(fell).sum())}/{len(zs)} fell", flush=True)
        if best[0] < target:
            break
    return best[0], best[1], history


def _figure(path, tr, n, t_stop, kn, history):
    fig = report.new_figure(figsize=(10, 4))
    a1, a2 = fig.subplots(1, 2)
    a1.plot(tr["t"][:n], tr["com_velocity"][:n, 0])
    for key, label in (("decel", "slowed down"), ("onset", "stop onset")):
        a1.axvline(t_stop + float(kn[key]), color="0.5", ls=":", lw=1)
        a1.annotate(label, (t_stop + float(kn[key]), 0.02), fontsize="x-small", rotation=90)
    a1.axhspan(-STILL_MPS, STILL_MPS, color="0.9")
    a1.set_xlabel("time [s]")
    a1.set_ylabel("COM x velocity [m/s]")
    a2.plot([h["generation"] for h in history], [h["best_cost"] for h in history], "o-", ms=3)
    a2.set_yscale("symlog", linthresh=1e-3)
    a2.set_xlabel("CMA-ES generation")
    a2.set_ylabel("best cost of the generation")
    fig.suptitle(f"P15 stopping from t = {t_stop:.2f} s", fontsize="small")
    fig.savefig(path, dpi=100)


def _extra(parser):
    parser.add_argument("--generations", type=int, default=None, help="(200; quick 1)")
    parser.add_argument("--population", type=int, default=None, help="(24; quick 4)")
    parser.add_argument("--seed", type=int, default=4)
    parser.add_argument("--horizon", type=float, default=None,
                        help="seconds of schedule each search point is scored over (14)")
    parser.add_argument("--hold", type=float, default=None,
                        help="seconds the best is run beyond the horizon (5; quick 0.5)")
    parser.add_argument("--target", type=float, default=1e-3,
                        help="stop the search once the best cost is below this")


def main(argv=None):
    run = report.experiment_args(__doc__, "P15", seconds=0.0, quick_seconds=0.0, argv=argv,
                                 extra=_extra)
    p, args = run.params, run.args
    gens = args.generations or (1 if run.quick else 200)
    population = args.population or (4 if run.quick else 24)
    horizon = args.horizon or (2.5 if run.quick else 14.0)
    hold = args.hold or (0.5 if run.quick else 5.0)
    _, m = analysis.walk(p, 4.0 / float(p.pattern.frequency))
    t_stop = 3.0 / float(p.pattern.frequency)
    if m["fell"] and m["fall_time_s"] < t_stop + 0.3:
        t_stop = round(0.5 * m["fall_time_s"], 3)
    walked = not (m["fell"] and m["fall_time_s"] < 3.0 / float(p.pattern.frequency) + 0.3)
    state = analysis.state_at(p, t_stop)
    n_segments = int(round(horizon / SEGMENT_S))
    start, start_cost = phase_scan(p, state, n_segments, 4 if run.quick else 48)
    print(f"P15 phase scan: best start cost {start_cost:.4f}", flush=True)
    best_cost, z, history = search(p, state, n_segments, gens, population, args.seed,
                                   args.target, start, sigma=0.7)
    kn = knobs(jnp.asarray(z))
    _, _, outs = stop_rollout(p, state, kn, int(round((horizon + hold) / SEGMENT_S)),
                              outputs=True)
    tr = {k: np.asarray(getattr(outs, k)) for k in ("t", "q", "qd", "com", "com_velocity",
                                                    "status", "ground_force",
                                                    "contact_position")}
    n = analysis.valid_length(tr)
    stood = n == len(tr["t"])
    final_speed = float(tr["com_velocity"][n - 1, 0])
    still = stood and abs(final_speed) < STILL_MPS
    kn = {k: float(v) for k, v in kn.items()}
    _figure(run.figure_path("stopping.png"), tr, n, t_stop, kn, history)
    onset_i = min(int(np.searchsorted(tr["t"], t_stop + kn["onset"])), len(tr["t"]) - 1)
    if still:
        moving = np.flatnonzero(np.abs(tr["com_velocity"][:, 0]) >= STILL_MPS)
        still_from = float(tr["t"][moving[-1] + 1]) if moving.size else float(tr["t"][0])
        plotting.stick_figure({k: v[onset_i:] for k, v in tr.items()}, p,
                              run.figure_path("stopping_stick.png"), every_s=0.25)
    verdict = ("beats the paper: stops to a stand" if still and walked else
               "stands still but from a non-walking state" if still else
               f"not reproduced: {'fell' if not stood else 'still moving'} after the best "
               f"fitted schedule")
    heels = tr["contact_position"][n - 1, [0, 2], 0]
    at_onset = tr["com_velocity"][onset_i, 0]
    notes = [f"Best schedule (CMA-ES, {len(history)} generations of {population}, seed "
             f"{args.seed}, cost {best_cost:.2e}): " + ", ".join(
                 f"{k} {v:.3g}" for k, v in kn.items())
             + f". At the onset the COM moves at {at_onset:.2f} m/s."]
    if still:
        notes.append(f"Still (|COM speed| < {STILL_MPS} m/s from then on) from "
                     f"{still_from:.2f} s, {still_from - t_stop - kn['onset']:.2f} s after the "
                     f"onset; it stands with the heels {abs(heels[0] - heels[1]):.2f} m apart, "
                     f"trunk pitch {np.degrees(tr['q'][n - 1, 2]):.1f} deg, to the end "
                     f"({tr['t'][-1]:.1f} s; {hold:g} s beyond the search's horizon).")
    else:
        ends = f"falls at {tr['t'][n]:.2f} s" if not stood else "stays up"
        notes.append(f"It {ends}; COM speed {final_speed:.2f} m/s at {tr['t'][n - 1]:.2f} s.")
    return report.finish(run, {
        "id": "P15", "result": "stopping to a stand",
        "paper": "the paper's model could NOT: a target to beat",
        "ours": (f"from t = {t_stop:.2f} s{'' if walked else ' (of a walk that falls)'}, a "
                 f"fitted schedule (slow down over {kn['decel']:.1f} s, stop at "
                 f"{t_stop + kn['onset']:.2f} s, hold the landed stance): "
                 + (f"still from {still_from:.2f} s to {tr['t'][-1]:.1f} s" if still else
                    f"fell at {tr['t'][n]:.2f} s" if not stood else
                    f"stays up, COM speed {final_speed:.2f} m/s at the end")),
        "verdict": verdict,
        "criterion": f"no fall and |COM speed| < {STILL_MPS} m/s at the end of {hold:g} s "
                     f"beyond the search's {horizon:g} s, starting from steady walking",
        "best_cost": best_cost, "best_z": z, "knobs": kn, "t_stop_s": t_stop,
        "history": history,
        "settings": {"generations": gens, "population": population, "seed": args.seed,
                     "horizon_s": horizon, "hold_s": hold, "target": args.target},
        "notes": notes,
    })


if __name__ == "__main__":
    main()
