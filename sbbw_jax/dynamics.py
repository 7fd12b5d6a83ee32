"""Continuous dynamics of the plant as a diffrax vector field `vector_field(t, y, args)`.

The state `y` is a `ContinuousState`: body coordinates and speeds, the muscles' activation
filters, the cerebellar filter states and the pattern generators' phases. Neural commands,
cerebellar inputs, contact anchors and external pushes are held constant over a step
(`HeldInputs`), since the neural signals are delayed and sampled once per step.
"""

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from . import body as body_
from . import cerebellum, contact, joint_limits, muscles
from .contact import ContactState
from .params import ModelParams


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


def plant_forces(params: ModelParams, y: ContinuousState, held: HeldInputs) -> PlantForces:
    """Kinematics, ground forces, muscle tensions and joint torques at state y."""
    cfg, sm = params.config, params.smoothing
    kin = body_.kinematics(params.body, y.q, y.qd)
    theta, theta_dot = body_.joint_angles(y.q), body_.joint_angles(y.qd)
    zeros = jnp.zeros_like(theta)
    if cfg.contact:
        ground = contact.ground_forces(params.contact, sm, cfg.hard, held.contact,
                                       kin.position[7:], kin.velocity[7:])
    else:
        ground = jnp.zeros((4, 2), y.q.dtype)
    if cfg.muscles:
        m = params.muscles
        tension = muscles.tension(m, sm, cfg.hard, y.activation[1], muscles.lengths(m, theta),
                                  muscles.lengthening_rates(m, theta_dot))
        muscle_torque = muscles.joint_torques(m, tension)
    else:
        tension, muscle_torque = jnp.zeros((2, 9), y.q.dtype), zeros
    if cfg.joint_limits:
        limit_torque = joint_limits.limit_torques(params.joint_limits, sm, cfg.hard, theta,
                                                  theta_dot)
    else:
        limit_torque = zeros
    return PlantForces(kin, ground, tension, muscle_torque, limit_torque)


def mass_form(t, y: ContinuousState, args):
    """The plant as `M qdd = rhs`: returns `(M, rhs, dy, forces)`; `dy` is dy/dt except its
    `qd` field, which is left as zeros (the solver does the solve; see `solver`)."""
    del t
    params, held = args
    forces = plant_forces(params, y, held)
    kin = forces.kinematics
    mass, bias = body_.mass_matrix_and_bias(params.body, kin)
    generalized = body_.gravity_force(params.body, kin)
    generalized = generalized + jnp.einsum("pk,pkq->q", forces.ground, kin.jacobian[7:])
    joint_torque = (forces.muscle_torque + forces.limit_torque).reshape(-1)
    generalized = generalized.at[3:].add(joint_torque)
    generalized = generalized + held.push * kin.jacobian[0, 0]  # trunk COM, horizontal
    neural = params.config.neural
    derivative = ContinuousState(
        q=y.qd,
        qd=jnp.zeros_like(y.qd),
        activation=muscles.activation_derivative(params.muscles, y.activation, held.command),
        cerebellum=(cerebellum.filter_derivative(params.cerebellum, y.cerebellum, held.estimate)
                    if neural else jnp.zeros_like(y.cerebellum)),
        phase=jnp.broadcast_to(params.pattern.frequency, y.phase.shape).astype(y.phase.dtype),
    )
    return mass, generalized - bias, derivative, forces


def dynamics(t, y: ContinuousState, args) -> tuple[ContinuousState, PlantForces]:
    """dy/dt and the forces behind it; `args = (params, held)`."""
    mass, rhs, derivative, forces = mass_form(t, y, args)
    return eqx.tree_at(lambda d: d.qd, derivative, jnp.linalg.solve(mass, rhs)), forces


# `solver.linearly_implicit_update` uses this to factor (M - h d rhs/d qd) once per step.
dynamics.mass_form = mass_form


def vector_field(t, y: ContinuousState, args) -> ContinuousState:
    """diffrax-form vector field: `diffrax.ODETerm(vector_field)` with `args=(params, held)`."""
    return dynamics(t, y, args)[0]
