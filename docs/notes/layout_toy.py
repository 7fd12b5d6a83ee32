"""Toy for performance.md (session 6): one per-environment step (9 joints: trig, a mass matrix
from cos(q_i - q_j), unrolled Gaussian elimination), rolled out 2000 steps single, vmapped
(batch the leading axis) and batch-minor ((9, B) arrays, the batch the minor axis).

Usage: python docs/notes/layout_toy.py [B]   (SBBW_JAX_XLA_CPU=0: without sbbw_jax's XLA flags)
"""
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax  # noqa: F401  (its XLA flags: loops compiled as one function)

N = 9
rng = np.random.default_rng(0)
W = jnp.asarray(rng.normal(size=(N, N)) * 0.1, jnp.float32)


def step(q, v):
    """q, v: (N, *batch). Chain-like: trig per joint, a mass matrix from cos(q_i - q_j),
    forward elimination (unrolled Gauss), a few nonlinear forces."""
    s, c = jnp.sin(q), jnp.cos(q)
    M = [[(1.0 + (i == j)) * jnp.cos(q[i] - q[j]) + 0.1 * (i == j) for j in range(N)]
         for i in range(N)]
    f = [-s[i] * 9.81 - 0.5 * v[i] + sum(W[i, k] * c[k] * v[k] for k in range(N)) for i in range(N)]
    # Gaussian elimination without pivoting (M is diagonally dominant), unrolled
    for k in range(N):
        for i in range(k + 1, N):
            r = M[i][k] / M[k][k]
            M[i] = [M[i][j] - r * M[k][j] for j in range(N)]
            f[i] = f[i] - r * f[k]
    a = [None] * N
    for i in reversed(range(N)):
        a[i] = (f[i] - sum(M[i][j] * a[j] for j in range(i + 1, N))) / M[i][i]
    a = jnp.stack(a)
    v = v + 5e-4 * a
    return q + 5e-4 * v, v


def rollout(q, v, steps):
    return jax.lax.fori_loop(0, steps, lambda _, c: step(*c), (q, v))


B, STEPS = int(sys.argv[1]) if len(sys.argv) > 1 else 1024, 2000
q0 = jnp.asarray(rng.normal(size=(B, N)) * 0.1, jnp.float32)
v0 = jnp.zeros((B, N), jnp.float32)
leading = jax.jit(jax.vmap(lambda q, v: rollout(q, v, STEPS)))
minor = jax.jit(lambda q, v: rollout(q, v, STEPS))
single = jax.jit(lambda q, v: rollout(q, v, STEPS))
out_l = leading(q0, v0)
out_m = minor(q0.T, v0.T)
single(q0[0], v0[0])
print("max |leading - minor|", float(jnp.max(jnp.abs(out_l[0] - out_m[0].T))))
for name, fn, args in (("single", single, (q0[0], v0[0])),
                       ("batch-leading (vmap)", leading, (q0, v0)),
                       ("batch-minor", minor, (q0.T, v0.T))):
    ts = []
    for _ in range(3):
        t = time.perf_counter()
        jax.block_until_ready(fn(*args))
        ts.append(time.perf_counter() - t)
    envs = 1 if name == "single" else B
    print(f"{name:22s} {envs * STEPS / min(ts):12,.0f} env-steps/s")
