"""Search the initiation pulse (Sect. 4.2) that launches a set's gait from its standing schedule.

From `initial_state(p, "standing")` the set stands on its schedule (`sbbw_jax.standing`)
until the trigger at `ONSET_S`; then the walking values apply, the pattern generator starts
and the extra IP pulse fires (`pattern.initiation_amplitude`, `initiation_duration`,
`initiation_leg` and `standing.phase`, where the pattern generator starts: the searched knobs;
the walking values stay as they are). Cost:
`fit_walk.gait` (survival, step-backed distance and the P3-P6 gait targets over the second
half) of a `SECONDS` rollout, hard mode, plus `STEADY_WEIGHT` x the spread of the per-cycle
speed from the third cycle after the trigger on. CMA-ES, 60 generations each: stage A, the
pulse alone (sigma 0.3, seed 0, phases held at the set's), from the set's current pulse; stage
B, pulse and phases (sigma 0.15, seed 1) from A's best.

Usage:
  python fitting/search_initiation.py --params walk --out fitting/out/initiation
  python fitting/search_initiation.py --params walk --export KNOBS.npy --out DIR [--ship]
"""

import pathlib
import sys

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax

sys.path.insert(0, str(pathlib.Path(__file__).parent))
import cma_stage  # noqa: E402
import fit_walk  # noqa: E402
import shipping  # noqa: E402

ONSET_S = 0.5  # s of standing before the trigger
SECONDS = 10.0
STEADY_WEIGHT = 100.0
GENERATIONS = 60
KNOBS = (("initiation_amplitude", 0.0, 3.0), ("initiation_duration", 0.05, 0.6),
         ("initiation_leg_right", 0.0, 1.0), ("initiation_leg_left", 0.0, 1.0),
         ("standing_phase_right", 0.0, 1.0), ("standing_phase_left", 0.0, 1.0))
N_PULSE = 4  # the first knobs: the pulse itself
LOWER = np.array([k[1] for k in KNOBS])
UPPER = np.array([k[2] for k in KNOBS])


def with_pulse(base, u):
    """`base` with its trigger at `ONSET_S` and the initiation pulse at unit-cube point u."""
    v = jnp.asarray(LOWER) + jnp.clip(u, 0, 1) * jnp.asarray(UPPER - LOWER)
    return eqx.tree_at(
        lambda p: (p.pattern.initiation_onset, p.pattern.initiation_amplitude,
                   p.pattern.initiation_duration, p.pattern.initiation_leg, p.standing.phase),
        base, (jnp.asarray(ONSET_S), v[0], v[1], v[2:4], v[4:6]))


def start_point(base) -> np.ndarray:
    pattern = base.pattern
    values = [float(pattern.initiation_amplitude), float(pattern.initiation_duration),
              *np.asarray(pattern.initiation_leg), *np.asarray(base.standing.phase) % 1.0]
    return (np.asarray(values) - LOWER) / (UPPER - LOWER)


def unsteadiness(trajectory, dt: float, period: float):
    """Relative variance of the per-cycle mean forward speed from the 3rd cycle after the
    trigger on (P2: steady by the third cycle); `period` [s] is one PG cycle."""
    start, n = int(round((ONSET_S + 2 * period) / dt)), int(round(period / dt))
    cycles = (trajectory.t.shape[0] - start) // n
    v = trajectory.com_velocity[start:start + cycles * n, 0].reshape(cycles, n).mean(axis=1)
    return jnp.mean((v - v.mean()) ** 2) / jnp.maximum(v.mean() ** 2, 0.01)


def evaluator(base):
    """Batched (cost, fraction of time up) of unit-cube points: `fit_walk.gait` plus
    `STEADY_WEIGHT` x `unsteadiness`."""
    dt, period = float(base.config.dt), 1.0 / float(base.pattern.frequency)

    def one(u):
        p = with_pulse(base, u)
        tr = sbbw_jax.simulate(p, sbbw_jax.initial_state(p, "standing"), SECONDS)
        cost = fit_walk.gait(tr, p, None) + STEADY_WEIGHT * unsteadiness(tr, dt, period)
        return cost, jnp.mean(tr.status == 0)
    return jax.jit(jax.vmap(one))


def export(base, u, out: pathlib.Path, ship: bool):
    """Write `OUT/walk.json` (base with the pulse at u) and `OUT/initiation.changes.txt`."""
    params = with_pulse(base, jnp.asarray(u))
    sbbw_jax.save_params(params, out / "walk.json")
    p = params.pattern
    text = ("Initiation pulse (Sect. 4.2) found by fitting/search_initiation.py "
            "(paper_params: amplitude 1, onset 0 s, duration 0.15 s, left leg):\n"
            f"initiation_onset: {float(p.initiation_onset):.6g} s\n"
            f"initiation_amplitude: {float(p.initiation_amplitude):.6g}\n"
            f"initiation_duration: {float(p.initiation_duration):.6g} s\n"
            f"initiation_leg: {np.asarray(p.initiation_leg).round(6).tolist()}\n"
            f"standing.phase (the pattern generator's start) [cycles]: "
            f"{np.asarray(params.standing.phase).round(6).tolist()}\n")
    (out / "initiation.changes.txt").write_text(text)
    if ship:
        shipping.ship_set(out / "walk.json", text)


def search(base, out: pathlib.Path, scale: float = 1.0):
    """Stage A: the pulse knobs, the phases held at the set's; stage B: all knobs from A
    (`scale` x `GENERATIONS` each)."""
    evaluate, n = evaluator(base), max(1, round(scale * GENERATIONS))
    pulse = cma_stage.run(evaluate, start_point(base), 0.3, 0, n, out / "stageA.npy",
                          n_free=N_PULSE, diagnostic="up_fraction")
    return cma_stage.run(evaluate, pulse, 0.15, 1, n, out / "stageB.npy",
                         diagnostic="up_fraction")

if __name__ == "__main__":
    cma_stage.main(__doc__, "fitting/out/initiation", search, export)
