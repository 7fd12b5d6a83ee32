"""Probes of the notebook 2026-12-12-floquet.md (float64, shipped `walk` set).

  python docs/notes/floquet_probes.py differences   # hypotheses 1 and 2: central differences
  python docs/notes/floquet_probes.py residual      # hypothesis 3: section residuals
  python docs/notes/floquet_probes.py secant        # hypothesis 3: period-interpolated map
"""

import sys

import jax

jax.config.update("jax_enable_x64", True)
import equinox as eqx  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import jax.tree_util as jtu  # noqa: E402
import numpy as np  # noqa: E402

import sbbw_jax  # noqa: E402
from sbbw_jax import body as body_  # noqa: E402
from sbbw_jax import floquet  # noqa: E402

PARAMS = sbbw_jax.load_params("walk")
N = floquet.stride_steps(PARAMS)


def section(strides):
    states = floquet._sections(jax.tree.map(lambda x: x[None], PARAMS), N, strides)
    return jtu.tree_map(lambda a: a[0], states)


def radii(jac, k=6):
    lam = np.linalg.eigvals(np.asarray(jac))
    return np.round(np.sort(np.abs(lam))[::-1][:k], 3)


def contact_x(plant):
    return body_.kinematics(PARAMS.body, plant.q, plant.qd).position[7:, 0]


def moved_anchor_map(state):
    """The stride map with each contact anchor moved with its contact point."""
    def fn(x):
        plant = floquet.plant_from_vector(state.plant, x)
        anchor = state.contact.anchor + contact_x(plant) - contact_x(state.plant)
        s = eqx.tree_at(lambda s: (s.plant, s.contact.anchor), state, (plant, anchor))
        return floquet.plant_vector(floquet.advance(PARAMS, s, N).plant)
    return fn


def differences():
    for strides in (4, 12, 24):
        s = jtu.tree_map(lambda a: a[strides - 1], section(strides))
        x0 = floquet.plant_vector(s.plant)
        for label, fn in (("anchors held", lambda x, s=s: floquet.stride_map(PARAMS, s, N)(x)[0]),
                          ("anchors moved", moved_anchor_map(s))):
            batched = jax.jit(jax.vmap(fn))
            for h in (1e-3, 1e-4, 1e-5, 1e-6):
                e = jnp.eye(57) * h
                out = batched(jnp.concatenate([x0 + e, x0 - e]))
                print(f"{strides} strides, {label}, h {h:g}: |multipliers| "
                      f"{radii((out[:57] - out[57:]).T / (2 * h))}")
            print(f"{strides} strides, {label}, autodiff: |multipliers| "
                  f"{radii(jax.jacfwd(fn)(x0))}")


def residual():
    x = np.asarray(jax.vmap(floquet.plant_vector)(section(30).plant))
    step = np.linalg.norm(x[1:] - x[:-1], axis=1)
    print("|x_k+1 - x_k| for k = 5..28:", np.round(step[5:29], 3), " |x| about",
          np.round(np.linalg.norm(x[-1]), 2))
    names = ([f"q{i}" for i in range(1, 9)] + [f"qd{i}" for i in range(9)]
             + [f"a{i}" for i in range(36)] + [f"cb{i}" for i in range(4)])
    d = x[26] - x[25]
    print("largest components of x_26 - x_25:",
          [(names[i], round(float(d[i]), 3)) for i in np.argsort(-np.abs(d))[:6]])


def secant():
    period = 1.0 / float(PARAMS.pattern.frequency) / PARAMS.config.dt  # steps, fractional
    whole, frac = int(np.floor(period)), period - np.floor(period)
    s = jtu.tree_map(lambda a: a[19], section(20))

    def stride(x):  # the end interpolated at the exact period
        a = floquet.advance(PARAMS, eqx.tree_at(
            lambda t: t.plant, s, floquet.plant_from_vector(s.plant, x)), whole)
        b, _ = sbbw_jax.step(PARAMS, a)
        return (1 - frac) * floquet.plant_vector(a.plant) + frac * floquet.plant_vector(b.plant)

    batched = jax.jit(jax.vmap(stride))
    x = floquet.plant_vector(s.plant)
    for k in range(6):
        x1 = batched(x[None])[0]
        print(f"iteration {k}: residual {float(jnp.linalg.norm(x1 - x) / jnp.linalg.norm(x)):.4f}")
        x = x1
    scale = jnp.maximum(jnp.abs(x), 0.05)
    base = batched(x[None])[0]
    for sigma in (1e-6, 1e-4, 1e-3, 3e-3, 1e-2):
        dx = np.asarray(jax.random.normal(jax.random.PRNGKey(0), (400, 57)) * sigma * scale)
        dy = np.asarray(batched(x + dx) - base)
        jac, *_ = np.linalg.lstsq(dx, dy, rcond=None)
        misfit = np.linalg.norm(dx @ jac - dy) / np.linalg.norm(dy)
        print(f"sigma {sigma:g}: |multipliers| {radii(jac.T, 5)}, misfit {misfit:.3f}")


if __name__ == "__main__":
    {"differences": differences, "residual": residual, "secant": secant}[sys.argv[1]]()
