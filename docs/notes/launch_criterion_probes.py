"""Probes for the calibration notebook, session 26: P2 (initiation) graded by its own criterion.

`gap SET D,...`: one vmapped batch of 30 s standing starts of SET whose left leg's pattern
generator starts half a cycle plus D [cycles] behind the right; prints the per-cycle speeds
(between right landings, as `experiments/p02_initiation.py` counts them). The paper runs the legs
180 degrees apart (IA-3), which validation now asks, so D != 0 is built past it on purpose.

`search SET OUT GENERATIONS W PW SEED [START.npy]`: `fitting/search_initiation.py`'s stages C
and D (pulse, phase and launch knobs; sigma 0.1 then 0.08, seeds SEED and SEED + 1) on the cost
`fit_walk.gait` + W x sum over P2's three terms x of (relu(x - 1) + 0.1 x) + 100 x the time
down + PW x relu(max |trunk pitch| - 10 deg) [deg], where the terms are P2's duration spread
from the third cycle over 5 % of its mean, its speed spread over 10 %, and the last three
cycles' speed off 1.21 m/s over 0.06 m/s (P3's band); a rollout with fewer than four
plausible cycles costs 10 in place of the terms' sum. Prints the start's and each stage's
best: max trunk pitch, the three terms (P2 holds where the first two are < 1), durations and
speeds.

Usage: python docs/notes/launch_criterion_probes.py gap walk -0.02,0,0.02
       python docs/notes/launch_criterion_probes.py search walk OUT 100 10 0 11
"""

import pathlib
import sys

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax.simulate import drive_sequence, n_steps_for, rollout

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "fitting"))
sys.path.insert(0, str(ROOT / "experiments"))
import cma_stage  # noqa: E402
import fit_walk  # noqa: E402
import p02_initiation as p02  # noqa: E402
import search_initiation as si  # noqa: E402

SPEED = (1.21, 0.06)  # P3's steady speed and band [m/s]


def p2_terms(durations, speeds, params):
    """(duration spread / its bound, speed spread / its bound, last three cycles' speed off
    P3 / its band) from `experiments/p02_initiation.py`'s criterion, or None where P2 sees
    fewer than 4 cycles or one of implausible length."""
    late = p02.spreads(durations, speeds)
    if late is None or p02.implausible_durations(durations, params):
        return None
    return (late[0] / p02.BOUNDS[0], late[1] / p02.BOUNDS[1],
            abs(speeds[-3:].mean() - SPEED[0]) / SPEED[1])


def gap(name: str, deltas):
    base = sbbw_jax.load_params(name)
    phase = base.standing.phase
    members = [eqx.tree_at(lambda p: p.standing.phase, base,
                           jnp.stack([phase[0], phase[0] - 0.5 + d])) for d in deltas]
    stacked = jax.tree.map(lambda *x: jnp.stack(x), *members)

    start, n = sbbw_jax.initial_state(base, "standing"), n_steps_for(base, 30.0)
    drive = drive_sequence(None, n, start.t.dtype)

    def one(p):  # `rollout`, not `simulate`, which flags the broken gap invalid
        state = eqx.tree_at(lambda s: s.plant.phase, start, p.standing.phase)
        tr = rollout(p, state, drive, n)[1]
        return tr.tactile, tr.com[:, 0], tr.t, tr.status
    tactile, com_x, t, status = jax.device_get(jax.jit(jax.vmap(one))(stacked))
    for i, d in enumerate(deltas):
        _, v = p02.cycles(tactile[i], com_x[i], t[i], base)
        print(f"gap 0.5 {d:+.4f}: {'fell' if np.any(status[i]) else 'up'}, speeds "
              + " ".join(f"{x:.2f}" for x in v[:6]) + " ... last 3 "
              + " ".join(f"{x:.3f}" for x in v[-3:]), flush=True)


def search(name: str, out: pathlib.Path, generations: int, w: float, pw: float, seed: int,
           start=None):
    base = sbbw_jax.load_params(name)
    out.mkdir(parents=True, exist_ok=True)

    def one(u):
        p = si.with_pulse(base, u)
        tr = sbbw_jax.simulate(p, sbbw_jax.initial_state(p, "standing"), si.SECONDS)
        return (fit_walk.gait(tr, p, None), tr.tactile, tr.com[:, 0], tr.t, tr.status,
                fit_walk.max_trunk_pitch(tr))
    batched = jax.jit(jax.vmap(one))

    def graded(us):
        gait, tactile, com_x, t, status, pitch = jax.device_get(batched(jnp.asarray(us)))
        rows = []
        for i in range(len(us)):
            durations, speeds = p02.cycles(tactile[i], com_x[i], t[i], base)
            terms = p2_terms(durations, speeds, base)
            penalty = 10.0 if terms is None else sum(max(x - 1, 0) + 0.1 * x for x in terms)
            cost = (float(gait[i]) + w * penalty + 100 * np.mean(status[i] != 0)
                    + pw * max(np.degrees(pitch[i]) - 10, 0))
            rows.append((cost, np.mean(status[i] == 0), np.degrees(pitch[i]), terms,
                         durations, speeds))
        return rows

    def show(label, u):
        _, _, pitch, terms, durations, speeds = graded(np.repeat(u[None], 2, 0))[0]
        print(f"{label}: max trunk pitch {pitch:.2f} deg; terms "
              + ("-" if terms is None else ", ".join(f"{x:.2f}" for x in terms))
              + "; durations " + ", ".join(f"{x:.2f}" for x in durations)
              + "; speeds " + ", ".join(f"{x:.2f}" for x in speeds), flush=True)

    def evaluate(us):
        rows = graded(us)
        return np.asarray([r[0] for r in rows]), np.asarray([r[1] for r in rows])

    u = si.launch_start(base) if start is None else si.padded(base, np.load(start))
    show("the set's own launch", si.start_point(base))
    show("start", u)
    c = cma_stage.run(evaluate, u, 0.1, seed, generations, out / "stageC.npy",
                      diagnostic="up_fraction")
    show("stage C best", c)
    d = cma_stage.run(evaluate, c, 0.08, seed + 1, generations, out / "stageD.npy",
                      diagnostic="up_fraction")
    show("stage D best", d)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if argv[0] == "gap":
        gap(argv[1], [float(x) for x in argv[2].split(",")])
    else:
        name, out, generations, w, pw, seed = argv[1:7]
        search(name, pathlib.Path(out), int(generations), float(w), float(pw), int(seed),
               argv[7] if len(argv) > 7 else None)


if __name__ == "__main__":
    main()
