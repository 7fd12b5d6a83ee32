"""Continuous dynamics of the plant as a diffrax vector field `vector_field(t, y, args)`.

The state `y` is a `ContinuousState`: body coordinates and speeds, the muscles' activation
filters, the cerebellar filter states and the pattern generators' phases. Neural commands,
cerebellar inputs, contact anchors and external pushes are held constant over a step
(`HeldInputs`), since the neural signals are delayed and sampled once per step.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from . import _numerics as nx
from . import body as body_
from . import cerebellum, contact, joint_limits, muscles
from .contact import ContactState
from .params import ModelParams
from .tree_matrix import TreeMatrix


class ContinuousState(eqx.Module):
    """The ODE state y."""

    q: Float[Array, "9"]  # generalized coordinates [m, rad]
    qd: Float[Array, "9"]  # their rates [m/s, rad/s]
    activation: Float[Array, "2 2 9"]  # activation filter (stage, leg, muscle) [m]
    cerebellum: Float[Array, "2 2"]  # cerebellar filter state z (leg, channel)
    phase: Float[Array, "2"]  # pattern-generator phase per leg [cycles]


class HeldInputs(eqx.Module):
    """Inputs held over a step."""

    command: Float[Array, "2 9"]  # u_alpha [m]
    estimate: Float[Array, "2 2"]  # cerebellar input y
    contact: ContactState
    push: Float[Array, ""]  # horizontal force on the trunk COM [N]


class PlantForces(eqx.Module):
    """Forces at the start of a step (diagnostics for the step's output)."""

    kinematics: body_.Kinematics
    ground: Float[Array, "4 2"]  # N, on heel R, toe R, heel L, toe L
    tension: Float[Array, "2 9"]  # N
    muscle_torque: Float[Array, "2 3"]  # N m
    limit_torque: Float[Array, "2 3"]  # N m


class Damping(eqx.Module):
    """The forces' derivatives with respect to velocity, from forward-mode autodiff of each
    force law on its own small input (every point, muscle and joint is independent of the
    others): what the linearly-implicit step needs, without differentiating the whole plant."""

    ground: Float[Array, "2 4 2"]  # [a, p, b] = d F_b / d v_a of contact point p [N s/m]
    tension: Float[Array, "2 9"]  # d F / d lengthening rate [N s/m]
    limit: Float[Array, "2 3"]  # d tau / d theta_dot [N m s/rad]


def _with_derivative(f, x, tangents):
    """(f(x), d f(x) t for each t in tangents), the tangents stacked on a leading axis."""
    return jax.vmap(lambda t: jax.jvp(f, (x,), (t,)), out_axes=(None, 0))(tangents)


def _forces_and_damping(params: ModelParams, y: ContinuousState, held: HeldInputs):
    cfg, sm = params.config, params.smoothing
    kin = body_.kinematics(params.body, y.q, y.qd)
    theta, theta_dot = body_.joint_angles(y.q), body_.joint_angles(y.qd)
    zeros = jnp.zeros_like(theta)
    if cfg.contact:
        position, velocity = kin.position[7:], kin.velocity[7:]
        ground, ground_rate = _with_derivative(
            lambda v: contact.ground_forces(params.contact, sm, cfg.hard, held.contact,
                                            position, v),
            velocity, jnp.broadcast_to(jnp.eye(2, dtype=velocity.dtype)[:, None], (2, 4, 2)))
    else:
        ground, ground_rate = jnp.zeros((4, 2), y.q.dtype), jnp.zeros((2, 4, 2), y.q.dtype)
    if cfg.muscles:
        m = params.muscles
        length, rate = muscles.lengths(m, theta), muscles.lengthening_rates(m, theta_dot)
        tension, tension_rate = _with_derivative(
            lambda r: muscles.tension(m, sm, cfg.hard, y.activation[1], length, r), rate,
            jnp.ones((1, 2, 9), rate.dtype))
        tension_rate = tension_rate[0]
        muscle_torque = muscles.joint_torques(m, tension)
    else:
        tension, tension_rate = jnp.zeros((2, 9), y.q.dtype), jnp.zeros((2, 9), y.q.dtype)
        muscle_torque = zeros
    if cfg.joint_limits:
        limit_torque, limit_rate = _with_derivative(
            lambda w: joint_limits.limit_torques(params.joint_limits, sm, cfg.hard, theta, w),
            theta_dot, jnp.ones((1, 2, 3), theta_dot.dtype))
        limit_rate = limit_rate[0]
    else:
        limit_torque, limit_rate = zeros, zeros
    return (PlantForces(kin, ground, tension, muscle_torque, limit_torque),
            Damping(ground_rate, tension_rate, limit_rate))


def plant_forces(params: ModelParams, y: ContinuousState, held: HeldInputs) -> PlantForces:
    """Kinematics, ground forces, muscle tensions and joint torques at state y."""
    return _forces_and_damping(params, y, held)[0]


class MassForm(eqx.Module):
    """The velocity equation M du/dt = rhs in segment coordinates u =
    `body.segment_coordinates(qd)` (a constant linear map of qd), with d rhs / d u."""

    mass: TreeMatrix
    rhs: Float[Array, "9"]
    rhs_rate: TreeMatrix

    def acceleration(self) -> Float[Array, "9"]:
        """qdd [m/s^2, rad/s^2]."""
        return body_.joint_coordinates(self.mass.solve(self.rhs))

    def velocity_increment(self, h) -> Float[Array, "9"]:
        """qd1 - qd0 of one linearly-implicit step of size h [s]: (M - h d rhs/d u) du = h rhs."""
        return body_.joint_coordinates((self.mass - self.rhs_rate.scale(h)).solve(h * self.rhs))


def mass_form(t, y: ContinuousState, args):
    """The plant as `M du/dt = rhs` in segment coordinates: returns `(MassForm, dy, forces)`;
    `dy` is dy/dt except its `qd` field, which is left as zeros (the solver does the solve; see
    `solver`).

    d rhs / d u by the chain rule through the kinematics: contact J_c^T (dF/dv) J_c, muscles
    E^T (-A diag(dF/d rate) A^T) E and joint stops E^T diag(d tau / d theta_dot) E per leg (E:
    joint angles from segment angles), minus the velocity-product forces' d c / d u.
    """
    del t
    params, held = args
    forces, damping = _forces_and_damping(params, y, held)
    kin = forces.kinematics
    inertia = body_.inertia(params.body, kin)
    joint_torque = forces.muscle_torque + forces.limit_torque
    push = body_.trunk_force(kin, jnp.stack([held.push, jnp.zeros_like(held.push)]))
    rhs = (inertia.gravity - inertia.bias + body_.contact_force(kin, forces.ground)
           + body_.joint_force(joint_torque) + push)
    arms = params.muscles.moment_arms
    joint_damping = (-nx.einsum("jm,lm,km->ljk", arms, damping.tension, arms)
                     + damping.limit[:, :, None] * jnp.eye(3, dtype=arms.dtype))
    rhs_rate = (body_.contact_rate(kin, damping.ground) + body_.joint_rate(joint_damping)
                - inertia.bias_rate)
    neural = params.config.neural
    derivative = ContinuousState(
        q=y.qd,
        qd=jnp.zeros_like(y.qd),
        activation=muscles.activation_derivative(params.muscles, y.activation, held.command),
        cerebellum=(cerebellum.filter_derivative(params.cerebellum, y.cerebellum, held.estimate)
                    if neural else jnp.zeros_like(y.cerebellum)),
        phase=jnp.broadcast_to(params.pattern.frequency, y.phase.shape).astype(y.phase.dtype),
    )
    return MassForm(inertia.mass, rhs, rhs_rate), derivative, forces


def dynamics(t, y: ContinuousState, args) -> tuple[ContinuousState, PlantForces]:
    """dy/dt and the forces behind it; `args = (params, held)`."""
    form, derivative, forces = mass_form(t, y, args)
    return eqx.tree_at(lambda d: d.qd, derivative, form.acceleration()), forces


# `solver.linearly_implicit_update` uses this to take the step in segment coordinates.
dynamics.mass_form = mass_form


def vector_field(t, y: ContinuousState, args) -> ContinuousState:
    """diffrax-form vector field: `diffrax.ODETerm(vector_field)` with `args=(params, held)`."""
    return dynamics(t, y, args)[0]
