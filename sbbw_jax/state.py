"""Model state and the paper's initial conditions.

`ModelState` holds the ODE state, the contact anchors, the neural delay lines and the outcome
of the trajectory so far. Delay-line channels: `sensory` = joint angles (legs x (ankle, knee,
hip), 6), trunk pitch (1), tactile R_t per foot (2); `cortical` = u_cb (legs x channels, 4);
`motor` = the spinal-cord command u_SP + u_desc + u_reflex (legs x muscles, 18).
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float, Int

from . import body as body_
from . import cerebellum, contact, standing
from .constants import STATUS_OK
from .contact import ContactState
from .delays import DelayLine, delay_line
from .dynamics import ContinuousState
from .params import ModelParams


class ModelState(eqx.Module):
    """Everything that evolves during a rollout."""

    t: Float[Array, ""]  # s
    plant: ContinuousState
    contact: ContactState
    sensory: DelayLine  # 9 channels
    cortical: DelayLine  # 4 channels
    motor: DelayLine  # 18 channels
    previous_estimate: Float[Array, "2 2"]  # cerebellar input y one step ago
    initiation: Float[Array, ""]  # 1 enables the standing-start IP pulse
    status: Int[Array, ""]  # STATUS_OK, STATUS_FELL, STATUS_NONFINITE or STATUS_INVALID
    fall_time: Float[Array, ""]  # s, -1 while standing or walking


def sensory_sample(q, tactile) -> Float[Array, "9"]:
    """The sensory delay line's sample: joint angles (6), trunk pitch, tactile (2)."""
    return jnp.concatenate([q[3:], q[2:3], tactile])


def _place_on_ground(params: ModelParams, theta: np.ndarray, pitch: float, stance: int):
    """q with the given angles, hip at x = 0 and the stance foot's lowest point on the ground."""
    q = jnp.concatenate([jnp.zeros(2), jnp.asarray([pitch]), jnp.asarray(theta).reshape(-1)])
    sk = body_.skeleton(params.body, q)
    lowest = jnp.minimum(sk.heel[stance, 1], sk.toe[stance, 1])
    ground = contact.ground_height(params.contact, sk.ankle[stance, 0])
    return q.at[1].set(ground - lowest)


def _base_velocity(params: ModelParams, q, joint_speeds, stance: int, solve_stance: bool,
                   hip_speed):
    """qd with the stance foot (least-squares) at rest and the trunk not rotating.

    With `solve_stance`, the stance leg's joint speeds are solved too, for hip velocity
    (hip_speed, 0) and a stance foot exactly at rest.
    """
    jac = body_.point_jacobian(params.body, q)
    foot = jac[7 + 2 * stance: 9 + 2 * stance].reshape(4, 9)  # heel and toe (x, y)
    qd = jnp.zeros(9).at[3:].set(jnp.asarray(joint_speeds).reshape(-1))
    if solve_stance:
        cols = jnp.asarray([0, 1, 3 + 3 * stance, 4 + 3 * stance, 5 + 3 * stance])
        rows = jnp.concatenate([foot, jnp.eye(9)[:2]])  # foot at rest, then hip (vx, vy)
        target = jnp.concatenate([jnp.zeros(4), jnp.stack([hip_speed, 0.0])])
        qd = qd.at[cols].set(0.0)
        unknown = jnp.linalg.lstsq(rows[:, cols], target - rows @ qd)[0]
        return qd.at[cols].set(unknown)
    base = jnp.linalg.lstsq(foot[:, :2], -foot @ qd)[0]
    return qd.at[:2].set(base)


def initial_state(params: ModelParams, kind: str = "walking") -> ModelState:
    """The initial state of a rollout.

    **Arguments:**
    - `kind`: "walking", the paper's Appendix B start (right foot flat on the ground, left leg
      swinging forward, trunk vertical; joint speeds per `Config.speed_mode`, the hip velocity
      chosen so the stance foot is at rest; every speed scaled by (f_PG + 1) / 2 as printed,
      see `InitialParams`), or "standing", Sect. 4.2's stance (ankles
      `standing_ankle`, knees and hips 0, both feet flat, at rest; enables the initiation pulse
      and the standing schedule, `sbbw_jax.standing`: the activation filters and cerebellar
      filters start at the schedule's values, the pattern generator at `standing.phase`).
    """
    if kind not in ("walking", "standing"):
        raise ValueError(f"kind must be 'walking' or 'standing', got {kind!r}")
    return _initial_state(params, kind)


@eqx.filter_jit
def _initial_state(params: ModelParams, kind: str) -> ModelState:
    """`initial_state`, compiled as one function: run op by op, its few hundred small
    operations each compile on first use (about 10 s on a 2-core machine)."""
    ini, cfg = params.initial, params.config
    if kind == "walking":
        theta = ini.walking_angles
        pitch = theta[0, 0] - theta[0, 1] + theta[0, 2]  # right foot flat: 0 for Appendix B
        q = _place_on_ground(params, theta, pitch, stance=0)
        # Appendix B: the speeds are +-(f_PG + 1) / 2 (exactly 1 at f_PG = speeds_frequency)
        scale = (params.pattern.frequency + 1) / (ini.speeds_frequency + 1)
        qd = _base_velocity(params, q, ini.walking_speeds * scale, 0,
                            cfg.speed_mode == "planted", ini.planted_hip_speed * scale)
        initiation = 0.0
    else:  # "standing"
        theta = jnp.zeros((2, 3)).at[:, 0].set(ini.standing_ankle)
        q = _place_on_ground(params, theta, ini.standing_ankle, stance=0)
        qd = jnp.zeros(9)
        initiation = 1.0
    dtype = jnp.result_type(float)
    params = standing.at(params, jnp.zeros(()), initiation)
    kin = body_.kinematics(params.body, q, qd)
    anchors = ContactState(anchor=kin.position[7:, 0], slipping=jnp.zeros(4))
    tactile = contact.tactile(params.contact, params.smoothing, cfg.hard,
                              contact.ground_forces(params.contact, params.smoothing, cfg.hard,
                                                    anchors, kin.position[7:], kin.velocity[7:]))
    estimate = cerebellum.estimates(params.cerebellum, body_.joint_angles(q), q[2],
                                    cfg.trunk_source)
    tonic = jnp.broadcast_to(params.motor.tonic, (2, 2, 9))
    plant = ContinuousState(
        q=q, qd=qd,
        activation=tonic.astype(dtype),  # filters at the tonic drive's steady state
        cerebellum=params.cerebellum.f2 * estimate,  # x_cb = 0: no start-up kick
        phase=params.standing.phase if kind == "standing" else params.pattern.phase0,
    )
    n = cfg.n_taps
    return ModelState(
        t=jnp.zeros((), dtype),
        plant=plant,
        contact=anchors,
        sensory=delay_line(n, sensory_sample(q, tactile)),
        cortical=delay_line(n, jnp.zeros(4, dtype)),
        motor=delay_line(n, jnp.zeros(18, dtype)),
        previous_estimate=estimate,
        initiation=jnp.asarray(initiation, dtype),
        status=jnp.asarray(STATUS_OK, jnp.int32),
        fall_time=jnp.asarray(-1.0, dtype),
    )
