"""Session 18's probes of smooth-mode derivatives on the shipped gait (calibration notebook).

From the state after 6 s of the shipped `walk` set (on its orbit), float64:

- `tangent`: the forward-mode tangent of the joint coordinates along one random unit direction
  of the neural parameters (W_PG, tonic drives, reflex thresholds, cerebellar gains), over 2 s,
  in hard mode and in smooth mode (eps 0.3) with the contact mode "exact" and "held"
  (`Config.contact_mode_gradient`); prints log10 |dq| at 0.25, 0.5, 1, 1.5 and 2 s.
- `directional SECONDS`: reverse-mode gradients of three costs over SECONDS (the knees' mean
  |stop torque| [N m], a soft peak of the feet's vertical force [BW], the COM speed [m/s]) in
  smooth mode with the mode held, and each one's derivative along its own gradient and two
  random directions against central differences in smooth mode (h 1e-4, 1e-3, 1e-2) and in
  hard mode (h 1e-3, 1e-2, 3e-2).

Usage: python docs/notes/contact_mode_probes.py tangent | directional 0.5
"""

import sys

import jax

jax.config.update("jax_enable_x64", True)

import equinox as eqx  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import sbbw_jax  # noqa: E402
from sbbw_jax import analysis  # noqa: E402
from sbbw_jax.simulate import drive_sequence, rollout  # noqa: E402
from sbbw_jax.validate import mark_invalid  # noqa: E402

LEAVES = [lambda p: p.pattern.synergy, lambda p: p.motor.tonic, lambda p: p.reflex.threshold,
          lambda p: p.cerebellum.gk]
HARD = sbbw_jax.load_params("walk")


def smooth(mode: str):
    return sbbw_jax.with_config(analysis.smooth(HARD, 0.3), contact_mode_gradient=mode)


def flat(p):
    return jnp.concatenate([jnp.ravel(get(p)) for get in LEAVES])


def with_flat(p, v):
    i = 0
    for get in LEAVES:
        x = get(p)
        p = eqx.tree_at(get, p, v[i:i + x.size].reshape(x.shape))
        i += x.size
    return p


def trajectory(p, state, v, n):
    q = with_flat(p, v)
    return rollout(q, mark_invalid(q, state), drive_sequence(None, n, jnp.float64), n)[1]


def tangent():
    n = int(round(2.0 / float(HARD.config.dt)))
    v0 = flat(HARD)
    d = np.random.default_rng(0).normal(size=v0.shape)
    d /= np.linalg.norm(d)
    jvp = jax.jit(lambda p, s, v, d: jax.jvp(lambda v: trajectory(p, s, v, n).q, (v,), (d,)))
    at = [int(round(t / float(HARD.config.dt))) - 1 for t in (0.25, 0.5, 1.0, 1.5, 2.0)]
    for label, p in (("hard", HARD), ("smooth exact", smooth("exact")),
                     ("smooth held", smooth("held"))):
        _, dq = jvp(p, analysis.state_at(p, 6.0), v0, jnp.asarray(d))
        growth = np.log10(np.maximum(np.linalg.norm(np.asarray(dq), axis=1), 1e-300))
        print(f"{label:13s} log10|dq| at 0.25/0.5/1/1.5/2 s: "
              + " ".join(f"{growth[i]:.1f}" for i in at), flush=True)


def directional(seconds: float):
    n = int(round(seconds / float(HARD.config.dt)))
    weight = float(sbbw_jax.body.total_mass(HARD.body) * HARD.body.gravity)

    def costs(p, state, v):
        traj = trajectory(p, state, v, n)
        fy = traj.ground_force[:, :, 1].reshape(-1, 2, 2).sum(-1) / weight
        return jnp.stack([jnp.mean(jnp.abs(traj.limit_torque[:, :, 1])),
                          jnp.mean(fy ** 8) ** (1 / 8),
                          (traj.com[-1, 0] - traj.com[0, 0]) / seconds])

    p = smooth("held")
    state, state_hard = analysis.state_at(p, 6.0), analysis.state_at(HARD, 6.0)
    v0 = flat(p)
    f = jax.jit(costs)
    jac = np.asarray(jax.jit(jax.jacrev(costs, argnums=2))(p, state, v0))
    names = ("knee stop torque", "GRF soft peak", "speed")
    print(f"{seconds} s: gradient norms " + ", ".join(
        f"{k} {g:.4g}" for k, g in zip(names, np.linalg.norm(jac, axis=1))))
    rng = np.random.default_rng(1)
    directions = [(row, "own gradient", jac[row] / np.linalg.norm(jac[row])) for row in range(3)]
    for k in range(2):
        u = rng.normal(size=v0.shape)
        directions += [(0, f"random {k}", u / np.linalg.norm(u)),
                       (2, f"random {k}", u / np.linalg.norm(u))]
    for row, label, d in directions:
        def fd(params, s, h):
            return float((f(params, s, v0 + h * d)[row] - f(params, s, v0 - h * d)[row]) / (2 * h))
        print(f"{names[row]} along {label}: AD {jac[row] @ d:.4g}; central differences smooth "
              + " ".join(f"{fd(p, state, h):.4g}" for h in (1e-4, 1e-3, 1e-2))
              + "; hard " + " ".join(f"{fd(HARD, state_hard, h):.4g}"
                                     for h in (1e-3, 1e-2, 3e-2)), flush=True)


if __name__ == "__main__":
    if sys.argv[1] == "tangent":
        tangent()
    else:
        directional(float(sys.argv[2]))
