"""Linearly-implicit Euler: the fixed-step integrator of the plant, as a diffrax solver.

Explicit contact and muscle damping chatter at dt = 0.5 ms (the foot's small inertia against
B_gy and the muscles' damping sits at the explicit stability limit; SPEC section 3a). This step
treats the velocity equation linearly-implicitly and the rest explicitly:

    (I - h d qdd/d qd) (qd1 - qd0) = h qdd(y0),   q1 = q0 + h qd1,   other1 = other0 + h f(y0),

i.e. (M - h dQ/dqd) qdd = Q for M qdd = Q: exact for linear damping, first order overall.
For a generic vector field `d qdd / d qd` comes from forward-mode autodiff; the model's
`dynamics.mass_form` supplies M, Q and dQ/du itself in segment coordinates u (a constant linear
map of qd; by the chain rule through the closed-form kinematics, with each force law
differentiated on its own), which is the same step without nine tangents through the whole
plant, solved block by block (`tree_matrix`).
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

    If `dynamics` has a `mass_form` attribute, `(t, y, args) -> (form, dy, aux)` with
    `form.velocity_increment(h)` the solution dqd of (M - h d rhs/d qd) dqd = h rhs for M qdd =
    rhs (as `dynamics.dynamics` has, in its own velocity coordinates): the same update, with one
    factorization instead of two and no M^-1 d rhs/d qd.

    Returns `(y1, aux)` where aux is `dynamics`' second output at (t0, y0).
    """
    h = t1 - t0
    mass_form = getattr(dynamics, "mass_form", None)
    if mass_form is not None:
        form, dy, aux = mass_form(t0, y0, args)
        qd1 = y0.qd + form.velocity_increment(h)
    else:
        basis = jnp.eye(y0.qd.shape[0], dtype=y0.qd.dtype)

        def acceleration(qd):
            dy, aux = dynamics(t0, eqx.tree_at(lambda y: y.qd, y0, qd), args)
            return dy.qd, (dy, aux)

        jacobian, (dy, aux) = jax.jacfwd(acceleration, has_aux=True)(y0.qd)
        qd1 = y0.qd + jnp.linalg.solve(basis - h * jacobian, h * dy.qd)
    y1 = jtu.tree_map(lambda a, b: a + h * b, y0, dy)
    y1 = eqx.tree_at(lambda y: (y.q, y.qd), y1, (y0.q + h * qd1, qd1))
    return y1, aux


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
