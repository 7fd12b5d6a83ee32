"""Search the initiation pulse (Sect. 4.2) that launches a set's gait from its standing schedule.

From `initial_state(p, "standing")` the set stands on its schedule (`sbbw_jax.standing`)
until the trigger at `ONSET_S`; then the walking values apply, the pattern generator starts
and the extra IP pulse fires (`pattern.initiation_amplitude`, `initiation_duration`,
`initiation_leg` and `standing.phase[0]`, where the right leg's pattern generator starts, the
left's half a cycle behind as the paper enforces (IA-3): the searched knobs; the walking values
stay as they are), and the launch (`sbbw_jax.standing.launch`: a forward
lean of the standing COM reference before the trigger, a decaying trunk lean and eta_PG boost
after it; fields of `params.standing`). Cost:
`fit_walk.gait` (survival, step-backed distance and the P3-P6 gait targets over the second
half) of a `SECONDS` rollout, hard mode, plus `STEADY_WEIGHT` x the spread of the per-cycle
speed from the third cycle after the trigger on. CMA-ES, 60 generations each: stage A, the
pulse alone (sigma 0.3, seed 0, phases held at the set's), from the set's current pulse; stage
B, pulse and phases (sigma 0.15, seed 1) from A's best (the launch held at the set's). With
`--launch` instead: stages C (sigma 0.1, seed 3) and D (sigma 0.08, seed 4, from C's best),
all knobs with the launch's, from the set's own, the launch seeded at `LAUNCH_SEED` if the set
has none (the shipped set has none: session 4 of the notebook did not ship one).

Usage:
  python fitting/search_initiation.py --params walk --out fitting/out/initiation
  python fitting/search_initiation.py --params walk --launch --out fitting/out/launch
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
         ("standing_phase", 0.0, 1.0))
N_PULSE = 4  # the first knobs: the pulse itself
N_PHASED = len(KNOBS)  # stage B: the pulse and the phase
# The launch (`sbbw_jax.standing.launch`, fields of `params.standing`): stages C and D. The
# sizes are forward only, from 0 (no launch, exactly, at the cube's lower face).
LAUNCH_KNOBS = (("lean", 0.0, 0.2), ("lean_time", 0.05, 1.0), ("launch_pitch", 0.0, 0.2),
                ("launch_intensity", 0.0, 0.3), ("launch_time", 0.1, 2.0))
# Where stage C starts a set without a launch (all sizes 0): a small forward lean and trunk
# lean (from the probes of the notebook's session 4; CMA-ES from no launch found nothing).
LAUNCH_SEED = {"lean": 0.03, "lean_time": 0.3, "launch_pitch": 0.1, "launch_intensity": 0.0,
               "launch_time": 2.0}
KNOBS = KNOBS + LAUNCH_KNOBS
SIZES = ("lean", "launch_pitch", "launch_intensity")  # all 0: no launch
LAUNCH_UNITS = (("lean", "m"), ("lean_time", "s"), ("launch_pitch", "rad"),
                ("launch_intensity", "(relative eta_PG boost)"), ("launch_time", "s"))
LOWER = np.array([k[1] for k in KNOBS])
UPPER = np.array([k[2] for k in KNOBS])


def with_pulse(base, u):
    """`base` with its trigger at `ONSET_S` and the initiation pulse at unit-cube point u."""
    v = jnp.asarray(LOWER) + jnp.clip(u, 0, 1) * jnp.asarray(UPPER - LOWER)
    launch = [name for name, _, _ in LAUNCH_KNOBS]
    return eqx.tree_at(
        lambda p: (p.pattern.initiation_onset, p.pattern.initiation_amplitude,
                   p.pattern.initiation_duration, p.pattern.initiation_leg, p.standing.phase,
                   *(getattr(p.standing, name) for name in launch)),
        base, (jnp.asarray(ONSET_S), v[0], v[1], v[2:4], jnp.stack([v[4], v[4] - 0.5]),
               *v[N_PHASED:]))


def start_point(base) -> np.ndarray:
    pattern = base.pattern
    values = [float(pattern.initiation_amplitude), float(pattern.initiation_duration),
              *np.asarray(pattern.initiation_leg), float(base.standing.phase[0]) % 1.0,
              *(float(getattr(base.standing, name)) for name, _, _ in LAUNCH_KNOBS)]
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


def padded(base, u) -> np.ndarray:
    """Knobs `u`, a record of the first len(u) `KNOBS` (older records hold fewer), completed
    with the set's own values (`start_point`). Records from before session 26 (6 or 11 knobs)
    also held the left leg's phase, which now follows the right's (IA-3): it is dropped."""
    u = np.asarray(u, dtype=float)
    if u.size in (N_PHASED + 1, len(KNOBS) + 1):
        u = np.delete(u, N_PHASED)
    return np.concatenate([u, start_point(base)[u.size:]])


def export(base, u, out: pathlib.Path, ship: bool):
    """Write `OUT/walk.json` (base with the pulse and launch at u, `padded`) and
    `OUT/initiation.changes.txt`."""
    params = with_pulse(base, jnp.asarray(padded(base, u)))
    sbbw_jax.save_params(params, out / "walk.json")
    p = params.pattern
    text = ("Initiation pulse (Sect. 4.2) found by fitting/search_initiation.py "
            "(paper_params: amplitude 1, onset 0 s, duration 0.15 s, left leg):\n"
            f"initiation_onset: {float(p.initiation_onset):.6g} s\n"
            f"initiation_amplitude: {float(p.initiation_amplitude):.6g}\n"
            f"initiation_duration: {float(p.initiation_duration):.6g} s\n"
            f"initiation_leg: {np.asarray(p.initiation_leg).round(6).tolist()}\n"
            f"standing.phase (the pattern generator's start) [cycles]: "
            f"{np.asarray(params.standing.phase).round(6).tolist()}\n"
            "launch (sbbw_jax.standing.launch; paper_params: none, sizes 0):\n"
            + "".join(f"standing.{name}: {float(getattr(params.standing, name)):.6g} {unit}\n"
                      for name, unit in LAUNCH_UNITS))
    (out / "initiation.changes.txt").write_text(text)
    if ship:
        shipping.ship_set(out / "walk.json", text)


def search(base, out: pathlib.Path, scale: float = 1.0):
    """Stage A: the pulse knobs, the phases held at the set's; stage B: pulse and phases from
    A (`scale` x `GENERATIONS` each); the launch stays the set's."""
    evaluate, n = evaluator(base), max(1, round(scale * GENERATIONS))
    pulse = cma_stage.run(evaluate, start_point(base), 0.3, 0, n, out / "stageA.npy",
                          free=range(N_PULSE), diagnostic="up_fraction")
    return cma_stage.run(evaluate, pulse, 0.15, 1, n, out / "stageB.npy", free=range(N_PHASED),
                         diagnostic="up_fraction")


def launch_start(base) -> np.ndarray:
    """The set's own knobs (`start_point`), the launch seeded at `LAUNCH_SEED` if the set has
    none (all its sizes 0)."""
    start, launch = start_point(base), slice(N_PHASED, None)
    if not np.any([float(getattr(base.standing, name)) for name in SIZES]):
        seed = np.asarray([LAUNCH_SEED[name] for name, _, _ in LAUNCH_KNOBS])
        start[launch] = (seed - LOWER[launch]) / (UPPER[launch] - LOWER[launch])
    return start


def search_launch(base, out: pathlib.Path, scale: float = 1.0, start=None, evaluate=None):
    """Stage C: all knobs, the launch's included (sigma 0.1, seed 3), from unit-cube point
    `start` (default: the set's own knobs, with `LAUNCH_SEED` for a set without a launch);
    stage D: the same from C's best (sigma 0.08, seed 4). `scale` x `GENERATIONS` each."""
    evaluate = evaluator(base) if evaluate is None else evaluate
    start = launch_start(base) if start is None else start
    n = max(1, round(scale * GENERATIONS))
    launched = cma_stage.run(evaluate, start, 0.1, 3, n, out / "stageC.npy",
                             diagnostic="up_fraction")
    return cma_stage.run(evaluate, launched, 0.08, 4, n, out / "stageD.npy",
                         diagnostic="up_fraction")


if __name__ == "__main__":
    cma_stage.main(__doc__, "fitting/out/initiation", search, export,
                   alternatives={"--launch": ("only stages C and D, from the set's pulse",
                                              search_launch)})
