"""Linearly-implicit Euler: the fixed-step integrator of the plant, as a diffrax solver.

Explicit contact and muscle damping chatter at dt = 0.5 ms (the foot's small inertia against
B_gy and the muscles' damping sits at the explicit stability limit; SPEC section 3a). This step
treats the velocity equation linearly-implicitly and the rest explicitly:

    (I - h d qdd/d qd) (qd1 - qd0) = h qdd(y0),   q1 = q0 + h qd1,   other1 = other0 + h f(y0),

i.e. (M - h dQ/dqd) qdd = Q for M qdd = Q: exact for linear damping, first order overall.
`d qdd / d qd` comes from forward-mode autodiff of the vector field, so every damping term
(contact, muscles, joint stops) is covered without being listed here.
"""

from collections.abc import Callable
from typing import ClassVar

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu


def linearly_implicit_update(dynamics: Callable, t0, t1, y0, args):
    """One step of size t1 - t0; `dynamics(t, y, args) -> (dy, aux)`, y with fields q, qd.

    If `dynamics` has a `mass_form` attribute, `(t, y, args) -> (M, rhs, dy, aux)` with
    M qdd = rhs (as `dynamics.dynamics` has), the step solves (M - h d rhs/d qd) dqd = h rhs:
    the same update, with one 9 x 9 factorization instead of two and no M^-1 d rhs/d qd.

    Returns `(y1, aux)` where aux is `dynamics`' second output at (t0, y0).
    """
    h = t1 - t0
    n = y0.qd.shape[0]
    basis = jnp.eye(n, dtype=y0.qd.dtype)
    mass_form = getattr(dynamics, "mass_form", None)
    if mass_form is not None:
        def rhs(qd):
            mass, r, dy, aux = mass_form(t0, eqx.tree_at(lambda y: y.qd, y0, qd), args)
            return r, (mass, dy, aux)

        # d rhs / d qd by forward mode: only the velocity-dependent forces carry tangents.
        (r, (mass, dy, aux)), tangents = jax.vmap(
            lambda v: _jvp_with_aux(rhs, y0.qd, v), out_axes=(None, 0))(basis)
        qd1 = y0.qd + _solve(mass - h * tangents.T, h * r)
    else:
        def acceleration(qd):
            dy, aux = dynamics(t0, eqx.tree_at(lambda y: y.qd, y0, qd), args)
            return dy.qd, (dy, aux)

        jacobian, (dy, aux) = jax.jacfwd(acceleration, has_aux=True)(y0.qd)
        qd1 = y0.qd + jnp.linalg.solve(basis - h * jacobian, h * dy.qd)
    y1 = jtu.tree_map(lambda a, b: a + h * b, y0, dy)
    y1 = eqx.tree_at(lambda y: (y.q, y.qd), y1, (y0.q + h * qd1, qd1))
    return y1, aux


def _jvp_with_aux(f, x, v):
    """((f(x), aux), d f(x) v) for `f(x) -> (out, aux)`."""
    out, tangent, aux = jax.jvp(f, (x,), (v,), has_aux=True)
    return (out, aux), tangent


def _solve(a, b):
    """x with a x = b, by Gauss-Jordan elimination without pivoting, unrolled.

    For a = M - h d rhs/d qd: M is symmetric positive definite and the damping terms only add
    to its diagonal dominance at h = dt, so no pivoting is needed. Written as n rank-one updates
    of the augmented matrix, it compiles to a few fused elementwise kernels (no LAPACK call per
    step) and vectorizes over a vmapped batch.
    """
    n = a.shape[-1]
    aug = jnp.concatenate([a, b[:, None]], axis=1)
    rows = jnp.arange(n)
    for k in range(n):
        pivot = aug[k] / aug[k, k]
        factor = jnp.where(rows == k, 0.0, aug[:, k]).astype(aug.dtype)
        aug = aug - factor[:, None] * pivot[None, :]
        aug = aug.at[k].set(pivot)
    return aug[:, n]


class LinearlyImplicitEuler(diffrax.AbstractSolver):
    """diffrax solver for states with `q`, `qd` fields (fixed step, no error estimate)."""

    term_structure: ClassVar = diffrax.AbstractTerm
    interpolation_cls: ClassVar[Callable[..., diffrax.LocalLinearInterpolation]] = (
        diffrax.LocalLinearInterpolation
    )

    def order(self, terms):
        return 1

    def init(self, terms, t0, t1, y0, args):
        return None

    def step(self, terms, t0, t1, y0, args, solver_state, made_jump):
        del solver_state, made_jump
        y1, _ = linearly_implicit_update(lambda t, y, a: (terms.vf(t, y, a), None), t0, t1, y0,
                                         args)
        return y1, None, dict(y0=y0, y1=y1), None, diffrax.RESULTS.successful

    def func(self, terms, t0, y0, args):
        return terms.vf(t0, y0, args)
