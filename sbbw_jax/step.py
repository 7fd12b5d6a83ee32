"""One control tick of the whole model: `step(params, state, drive) -> (state, out)`.

The step reads as the paper's loop: sense (contact, tactile) -> delay lines -> pattern
generator, presynaptic inhibition and cerebellar long loop -> alpha-motoneuron command ->
integrate the plant over dt (linearly-implicit Euler) -> fall and finiteness checks. It is pure
and unjitted: the caller jits, vmaps or differentiates it.
"""

import functools

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
from jaxtyping import Array, Float, Int

from . import _numerics as nx
from . import body as body_
from . import cerebellum, contact, extensions, pattern_generator, reflex, standing
from .constants import STATUS_FELL, STATUS_NONFINITE, STATUS_OK
from .delays import push_if, read_pushed
from .dynamics import HeldInputs, dynamics
from .params import ModelParams
from .solver import linearly_implicit_update
from .state import ModelState, sensory_sample


class Drive(eqx.Module):
    """External inputs for one step (or, with a leading time axis, for a whole rollout)."""

    push_force: Float[Array, "*t"] = 0.0  # N, horizontal, applied at the trunk COM
    muscle_command: Float[Array, "*t 2 9"] = 0.0  # m, added to u_alpha


class StepOutput(eqx.Module):
    """What one step reports, at the start of the step (time `t`)."""

    t: Float[Array, ""]  # s
    q: Float[Array, "9"]
    qd: Float[Array, "9"]
    com: Float[Array, "2"]  # m, whole-body COM
    com_velocity: Float[Array, "2"]  # m/s
    contact_position: Float[Array, "4 2"]  # m, heel R, toe R, heel L, toe L
    ground_force: Float[Array, "4 2"]  # N
    tactile: Float[Array, "2"]  # R_t per foot
    pulses: Float[Array, "2 4"]  # u_PG
    cerebellar_command: Float[Array, "2 2"]  # u_cb before the cortical delay
    command: Float[Array, "2 9"]  # u_alpha [m]
    activation: Float[Array, "2 9"]  # act [m]
    tension: Float[Array, "2 9"]  # N
    muscle_torque: Float[Array, "2 3"]  # N m
    limit_torque: Float[Array, "2 3"]  # N m
    status: Int[Array, ""]


def _delay_steps(params: ModelParams):
    """Per-channel delays in steps for the sensory (afferent, efferent) and motor lines."""
    d, dt = params.delays, params.config.dt
    afferent = jnp.concatenate([jnp.tile(d.afferent, 2), d.vestibular[None],
                                jnp.broadcast_to(d.tactile, (2,))]) / dt
    efferent = jnp.concatenate([jnp.tile(d.efferent, 2), jnp.zeros(3)]) / dt
    motor = jnp.tile(nx.einsum("mj,j->m", d.muscle_joint, d.efferent), 2) / dt
    return afferent, efferent, motor, d.cortical / dt


def _neural(params: ModelParams, state: ModelState, q, tactile):
    """The three controllers on the delay lines; returns (the samples to push onto the
    sensory, cortical and motor lines, u_alpha, y, diagnostics). Reads see each line as if
    this step's sample were already pushed; the pushes happen once, in `step`."""
    cfg, sm = params.config, params.smoothing
    afferent_steps, efferent_steps, motor_steps, cortical_steps = _delay_steps(params)
    sensory = sensory_sample(q, tactile)
    afferent = read_pushed(state.sensory, sensory, afferent_steps)
    efferent = read_pushed(state.sensory, sensory, efferent_steps)

    with jax.named_scope("pattern_generator"):
        u_pg = pattern_generator.pulses(params.pattern, sm, cfg.hard, state.plant.phase)
        u_sp = pattern_generator.spinal_command(params.pattern, u_pg)
        u_sp = u_sp + pattern_generator.initiation_pulse(params.pattern, sm, cfg.hard, state.t,
                                                          state.initiation)
    with jax.named_scope("presynaptic_inhibition"):
        u_reflex = reflex.presynaptic_inhibition(params.reflex, sm, cfg.hard,
                                                 efferent[:6].reshape(2, 3))
    with jax.named_scope("cerebellum"):
        y = cerebellum.estimates(params.cerebellum, afferent[:6].reshape(2, 3), afferent[6],
                                 cfg.trunk_source)
        y_rate = (y - state.previous_estimate) / cfg.dt
        u_cb = cerebellum.command(params.cerebellum, state.plant.cerebellum, y, y_rate,
                                  afferent[7:])
        cortical = u_cb.ravel()
        u_desc = cerebellum.descending(
            params.cerebellum,
            read_pushed(state.cortical, cortical, jnp.broadcast_to(cortical_steps, (4,)))
            .reshape(2, 2))
    with jax.named_scope("extensions"):
        u_ext = _extensions(params, state, sensory)
    motor = (u_sp + u_desc + u_reflex + u_ext).ravel()
    u_alpha = read_pushed(state.motor, motor, motor_steps).reshape(2, 9)
    return (sensory, cortical, motor), u_alpha, y, (u_pg, u_cb)


def _extensions(params: ModelParams, state: ModelState, sensory):
    """The optional pathways (`extensions`): trunk pitch to the stance hip, swing synergy."""
    ext, cfg = params.extensions, params.config
    # Trunk pitch (channel 6) at the pathway's delay and one step earlier, tactile (7, 8).
    lag = ext.trunk_delay / cfg.dt + jnp.asarray([0.0, 1.0, 0.0, 0.0])
    pitch, before, *stance = read_pushed(state.sensory, sensory, lag, channels=(6, 6, 7, 8))
    trunk = extensions.trunk_to_stance_hip(ext, pitch, (pitch - before) / cfg.dt,
                                           jnp.stack(stance))
    swing = extensions.swing_synergy(ext, params.pattern, params.smoothing, cfg.hard,
                                     state.plant.phase)
    return trunk + swing


# Reverse mode recomputes the contact and the plant's update from their inputs (the state and
# the held commands: tens of numbers a step) instead of storing every intermediate of every
# step: a 10 s gradient stored 1781 numbers a step before (238 MiB in float64) and ran 1.2x
# (float32) to 1.4x (float64) slower (docs/notes/performance.md, session 24). A forward pass is
# unchanged.
_recomputed = functools.partial(jax.checkpoint, policy=jax.checkpoint_policies.nothing_saveable)


@_recomputed
def _sense(params: ModelParams, q, qd, anchor):
    """Kinematics, updated contact anchors and tactile signals at (q, qd). The dynamics
    evaluate the same kinematics at the same state: XLA computes them once."""
    cfg, sm = params.config, params.smoothing
    kin = body_.kinematics(params.body, q, qd)
    position, velocity = kin.position[7:], kin.velocity[7:]
    anchors = contact.update_anchors(params.contact, sm, cfg.hard, anchor, position, velocity,
                                     cfg.contact_mode_gradient, cfg.slip_anchor)
    grf = contact.ground_forces(params.contact, sm, cfg.hard, anchors, position, velocity)
    return kin, anchors, contact.tactile(params.contact, sm, cfg.hard, grf)


@_recomputed
def _integrate(params: ModelParams, t, plant, held: HeldInputs):
    """The plant over one step from t: (new plant, forces at its start)."""
    return linearly_implicit_update(dynamics, t, t + params.config.dt, plant, (params, held))


def _fallen(params: ModelParams, q):
    ground = contact.ground_height(params.contact, q[0])
    return (q[1] - ground < params.fall.min_hip_height) | (
        jnp.abs(q[2]) > params.fall.max_trunk_pitch)


def step(params: ModelParams, state: ModelState, drive: Drive | None = None):
    """Advance the model by `params.config.dt`.

    **Arguments:**
    - `params`: `ModelParams`; `state`: `ModelState`; `drive`: `Drive` for this step (None: no
      external input).

    **Returns:** `(new_state, StepOutput)`. Once a trajectory has fallen (or become
    non-finite) the state is frozen and `status` says why; time keeps advancing.
    """
    params = standing.at(params, state.t, state.initiation)
    cfg = params.config
    drive = Drive() if drive is None else drive
    plant = state.plant
    q, qd = plant.q, plant.qd

    with jax.named_scope("sense"):
        kin, anchors, tactile = _sense(params, q, qd, state.contact.anchor)

    if cfg.neural:
        samples, u_alpha, y, (u_pg, u_cb) = _neural(params, state, q, tactile)
    else:
        samples = None
        u_alpha = jnp.zeros((2, 9), q.dtype)
        y, u_pg, u_cb = state.previous_estimate, jnp.zeros((2, 4)), jnp.zeros((2, 2))
    u_alpha = u_alpha + params.motor.tonic + drive.muscle_command

    with jax.named_scope("integrate"):
        held = HeldInputs(command=u_alpha, estimate=y, contact=anchors,
                          push=jnp.asarray(drive.push_force, q.dtype))
        new_plant, forces = _integrate(params, state.t, plant, held)

    with jax.named_scope("outcome"):
        finite = jnp.all(jnp.isfinite(jnp.concatenate([x.ravel()
                                                       for x in jtu.tree_leaves(new_plant)])))
        alive = state.status == STATUS_OK
        fell = alive & finite & _fallen(params, new_plant.q)
        status = jnp.where(alive & ~finite, STATUS_NONFINITE,
                           jnp.where(fell, STATUS_FELL, state.status)).astype(jnp.int32)
        advance = alive & finite
        # The delay lines are pushed one row each, and only when the state advances (a frozen
        # state keeps them); everything else is selected whole.
        lines = (state.sensory, state.cortical, state.motor)
        if samples is not None:
            lines = tuple(push_if(line, sample, advance) for line, sample in zip(lines, samples))
        plant, contact_state, previous = jtu.tree_map(
            lambda new, old: jnp.where(advance, new, old), (new_plant, anchors, y),
            (plant, state.contact, state.previous_estimate))
        new_state = ModelState(
            t=state.t + cfg.dt, plant=plant, contact=contact_state, sensory=lines[0],
            cortical=lines[1], motor=lines[2], previous_estimate=previous,
            initiation=state.initiation, status=status,
            fall_time=jnp.where(fell, state.t + cfg.dt, state.fall_time),
        )

    com, com_velocity = body_.center_of_mass_motion(params.body, kin)
    out = StepOutput(
        t=state.t, q=q, qd=qd, com=com, com_velocity=com_velocity,
        contact_position=kin.position[7:], ground_force=forces.ground, tactile=tactile,
        pulses=u_pg, cerebellar_command=u_cb, command=u_alpha, activation=plant.activation[1],
        tension=forces.tension, muscle_torque=forces.muscle_torque,
        limit_torque=forces.limit_torque, status=state.status,
    )
    return new_state, out
