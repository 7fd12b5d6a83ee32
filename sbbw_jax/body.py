"""Seven-segment sagittal body: kinematics, mass matrix, bias forces and energy.

Coordinates `q` (9,) = (hip x, hip y, trunk pitch, ankle/knee/hip of the right leg, then of the
left leg); see `constants`. Absolute segment angles are counter-clockwise (x forward, y up):
trunk -pitch (measured from up), thigh `hip - pitch`, shank `thigh - knee`, foot `shank + ankle`
(thigh and shank measured from down, foot from the forward horizontal).

Every point is the hip plus a sum of segment-fixed vectors rotated by their segment's absolute
angle, p = hip + sum_s R(phi_s) w_s, and the angles are linear in q (phi = A q, `ANGLE_JACOBIAN`).
In segment coordinates u = (hip x, hip y, phi) (`segment_coordinates`) a point's Jacobian is
the hip's identity and perp(R(phi_s) w_s) for the segments on its chain, its velocity-product
acceleration -sum_s R(phi_s) w_s omega_s^2, and no point of one leg depends on the other leg or
on the trunk: so the equation of motion is written there, as `tree_matrix.TreeMatrix` blocks
(`inertia`, `contact_force`, `joint_force` and their rates), in closed form with one sin/cos
per segment. `skeleton` spells out the same geometry joint by joint (for drawing and tests).
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from . import _numerics as nx
from .params import BodyParams
from .tree_matrix import TreeMatrix

N_POINTS = 11  # 7 segment COMs, then the 4 contact points


def joint_angles(q: Float[Array, "9"]) -> Float[Array, "2 3"]:
    """Joint angles (legs x (ankle, knee, hip)) [rad]."""
    return q[3:].reshape(2, 3)


def segment_angles(q: Float[Array, "9"]) -> Float[Array, "7"]:
    """Absolute CCW angles of (trunk, thigh, shank, foot of right, then left leg) [rad]."""
    pitch = q[2]
    theta = joint_angles(q)
    thigh = theta[:, 2] - pitch
    shank = thigh - theta[:, 1]
    foot = shank + theta[:, 0]
    legs = jnp.stack([thigh, shank, foot], axis=1).reshape(-1)
    return jnp.concatenate([-pitch[None], legs])


def _down(angle):
    c, s = nx.sincos(angle)
    return jnp.stack([s, -c], axis=-1)


def _rotate(angle, v):
    c, s = nx.sincos(angle)
    return jnp.stack([c * v[0] - s * v[1], s * v[0] + c * v[1]], axis=-1)


class Skeleton(eqx.Module):
    """World positions [m] of joints and points for one configuration (shapes in fields)."""

    hip: Float[Array, "2"]
    head: Float[Array, "2"]
    knee: Float[Array, "2 2"]  # legs x (x, y)
    ankle: Float[Array, "2 2"]
    heel: Float[Array, "2 2"]
    toe: Float[Array, "2 2"]
    segment_com: Float[Array, "7 2"]


def skeleton(body: BodyParams, q: Float[Array, "9"]) -> Skeleton:
    """Forward kinematics of every joint, foot point and segment COM."""
    angles = segment_angles(q)
    hip = q[:2]
    c, s = nx.sincos(q[2])
    up = jnp.stack([s, c])
    trunk_com = hip + body.trunk_com_height * up
    thigh, shank, foot = angles[1::3], angles[2::3], angles[3::3]
    knee = hip + body.thigh_length * _down(thigh)
    ankle = knee + body.shank_length * _down(shank)
    thigh_com = hip + body.thigh_com_ratio * body.thigh_length * _down(thigh)
    shank_com = knee + body.shank_com_ratio * body.shank_length * _down(shank)
    heel = ankle + _rotate(foot, body.heel)
    toe = ankle + _rotate(foot, body.toe)
    foot_com = ankle + _rotate(foot, body.foot_com)
    legs = jnp.stack([thigh_com, shank_com, foot_com], axis=1).reshape(6, 2)
    return Skeleton(
        hip=hip,
        head=hip + body.trunk_length * up,
        knee=knee,
        ankle=ankle,
        heel=heel,
        toe=toe,
        segment_com=jnp.concatenate([trunk_com[None], legs]),
    )


def segment_masses(body: BodyParams) -> Float[Array, "7"]:
    return jnp.concatenate([body.mass[:1], jnp.tile(body.mass[1:], 2)])


def segment_inertias(body: BodyParams) -> Float[Array, "7"]:
    return jnp.concatenate([body.inertia[:1], jnp.tile(body.inertia[1:], 2)])


def leg_vectors(body: BodyParams) -> Float[Array, "5 3 2"]:
    """w[p, s]: the vector [m] in the frame of leg segment s (thigh, shank, foot; unrotated)
    that s adds on the way from the hip to leg point p (thigh COM, shank COM, foot COM, heel,
    toe); zero where s is not on that chain."""
    zero = jnp.zeros((2,), body.heel.dtype)
    down = lambda length: jnp.stack([jnp.zeros_like(length), -length])  # noqa: E731
    thigh, shank = down(body.thigh_length), down(body.shank_length)
    rows = [[down(body.thigh_com_ratio * body.thigh_length), zero, zero],
            [thigh, down(body.shank_com_ratio * body.shank_length), zero],
            [thigh, shank, body.foot_com],
            [thigh, shank, body.heel],
            [thigh, shank, body.toe]]
    return jnp.stack([jnp.stack(r) for r in rows])


def _perp(v):
    """v rotated by +90 deg (last axis (x, y)): d (R(phi) w) / d phi = perp(R(phi) w)."""
    return jnp.stack([-v[..., 1], v[..., 0]], axis=-1)


def segment_coordinates(q: Float[Array, "9"]) -> Float[Array, "9"]:
    """u = (hip x, hip y, absolute segment angles (7,)), linear in q (so also for rates)."""
    return jnp.concatenate([q[:2], segment_angles(q)])


def joint_coordinates(u: Float[Array, "9"]) -> Float[Array, "9"]:
    """q from segment coordinates u: the inverse of `segment_coordinates` (also linear)."""
    trunk, legs = u[2], u[3:].reshape(2, 3)
    thigh, shank, foot = legs[:, 0], legs[:, 1], legs[:, 2]
    joints = jnp.stack([foot - shank, thigh - shank, thigh - trunk], axis=1)  # ankle, knee, hip
    return jnp.concatenate([u[:2], -trunk[None], joints.reshape(-1)])


class Kinematics(eqx.Module):
    """Point positions and velocities, and the rotated segment vectors behind them.

    Point order as in `points`: 7 segment COMs, then heel R, toe R, heel L, toe L. A leg point
    is the hip plus `leg_arms` summed over the leg's segments; the trunk COM the hip plus
    `trunk_arm`.
    """

    position: Float[Array, "11 2"]  # m
    velocity: Float[Array, "11 2"]  # m/s
    omega: Float[Array, "7"]  # segment angular velocities [rad/s]
    trunk_arm: Float[Array, "2"]  # trunk COM relative to the hip [m]
    leg_arms: Float[Array, "2 5 3 2"]  # [leg, point, segment]: R(phi_s) w[p, s] [m]


def kinematics(body: BodyParams, q: Float[Array, "9"], qd: Float[Array, "9"]) -> Kinematics:
    """All point kinematics at (q, qd), in closed form (see the module docstring)."""
    angles, omega = segment_angles(q), segment_angles(qd)
    c, s = nx.sincos(angles)
    # Every arm is a rotation matrix times a fixed vector, as sums (`nx.einsum`): XLA then
    # evaluates the sines and cosines once, not again in each kernel that reads an arm
    # (docs/notes/performance.md, session 22).
    rotation = jnp.stack([jnp.stack([c, -s], -1), jnp.stack([s, c], -1)], -2)  # (7, 2, 2)
    up = jnp.stack([jnp.zeros_like(body.trunk_com_height), body.trunk_com_height])
    trunk_arm = nx.einsum("ij,j->i", rotation[0], up.astype(q.dtype))
    w = leg_vectors(body).astype(q.dtype)
    leg_arms = nx.einsum("lsij,psj->lpsi", rotation[1:].reshape(2, 3, 2, 2), w)
    leg_position = q[:2] + jnp.sum(leg_arms, axis=2)
    leg_velocity = qd[:2] + jnp.sum(_perp(leg_arms) * omega[1:].reshape(2, 1, 3, 1), axis=2)

    def ordered(trunk, legs):  # COMs (trunk, then each leg's), then the contact points
        return jnp.concatenate([trunk[None], legs[:, :3].reshape(6, 2),
                                legs[:, 3:].reshape(4, 2)])

    return Kinematics(ordered(q[:2] + trunk_arm, leg_position),
                      ordered(qd[:2] + _perp(trunk_arm) * omega[0], leg_velocity),
                      omega, trunk_arm, leg_arms)


def points(body: BodyParams, q: Float[Array, "9"]) -> Float[Array, "11 2"]:
    """Segment COMs (7) then contact points heel R, toe R, heel L, toe L [m]."""
    return kinematics(body, q, jnp.zeros_like(q)).position


def total_mass(body: BodyParams):
    return jnp.sum(segment_masses(body))


def center_of_mass(body: BodyParams, q: Float[Array, "9"]) -> Float[Array, "2"]:
    """Whole-body COM [m]."""
    m = segment_masses(body)
    return m @ skeleton(body, q).segment_com / jnp.sum(m)


def center_of_mass_motion(body: BodyParams, kin: Kinematics):
    """Whole-body COM position [m] and velocity [m/s], each (2,), from `kinematics`."""
    weights = segment_masses(body) / total_mass(body)
    return (nx.einsum("s,sk->k", weights, kin.position[:7]),
            nx.einsum("s,sk->k", weights, kin.velocity[:7]))


def point_jacobian(body: BodyParams, q: Float[Array, "9"]) -> Float[Array, "11 2 9"]:
    """d points / d q (by forward-mode autodiff: for set-up, not for the step)."""
    return jax.jacfwd(lambda x: points(body, x))(q)


def _angle_jacobian() -> np.ndarray:
    """d segment_angles / d q (7, 9): constant, since the angles are linear in q."""
    jac = np.zeros((7, 9))
    jac[0, 2] = -1.0
    for leg in range(2):
        ankle, knee, hip = 3 + 3 * leg, 4 + 3 * leg, 5 + 3 * leg
        thigh = 1 + 3 * leg
        jac[thigh, [hip, 2]] = (1.0, -1.0)
        jac[thigh + 1] = jac[thigh]
        jac[thigh + 1, knee] = -1.0
        jac[thigh + 2] = jac[thigh + 1]
        jac[thigh + 2, ankle] = 1.0
    return jac


ANGLE_JACOBIAN = _angle_jacobian()


class Inertia(eqx.Module):
    """The rigid body's equation M du/dt + c = Q in segment coordinates u (`tree_matrix`)."""

    mass: TreeMatrix  # M [kg, kg m, kg m^2]
    bias: Float[Array, "9"]  # velocity-product forces c [N, N m]
    bias_rate: TreeMatrix  # d c / d u
    gravity: Float[Array, "9"]  # generalized gravity force Q_g [N, N m]


def inertia(body: BodyParams, kin: Kinematics) -> Inertia:
    """Mass matrix, bias forces and their velocity Jacobian, and gravity, in segment
    coordinates. A COM i at hip + sum_s r_is (r_is = R(phi_s) w_is) has velocity
    hip_dot + sum_s perp(r_is) omega_s and velocity-product acceleration -sum_s r_is omega_s^2,
    so every term is a mass-weighted sum of r_is and of the Gram products of r and perp(r)
    over each leg's three COMs."""
    m_trunk, m_leg = body.mass[0], body.mass[1:]
    total = total_mass(body)
    arm, arm_perp = kin.trunk_arm, _perp(kin.trunk_arm)
    omega_trunk, omega_leg = kin.omega[0], kin.omega[1:].reshape(2, 3)
    com = kin.leg_arms[:, :3]  # (leg, COM i, segment s, xy): the COM of leg segment i is i
    moment = nx.einsum("i,lisk->lsk", m_leg, com)  # sum_i m_i r_is (2, 3, 2)
    gram = nx.einsum("i,lisk,litk->lst", m_leg, com, com)  # sum_i m_i r_is . r_it
    cross = nx.einsum("i,litk,lisk->lts", m_leg, _perp(com), com)  # sum_i m_i perp(r_it) . r_is
    dtype = arm.dtype

    hub = jnp.stack([jnp.stack([total, 0.0 * total, m_trunk * arm_perp[0]]),
                     jnp.stack([0.0 * total, total, m_trunk * arm_perp[1]]),
                     jnp.stack([m_trunk * arm_perp[0], m_trunk * arm_perp[1],
                                m_trunk * jnp.sum(arm**2) + body.inertia[0]])])
    hub_leg = _hub_rows(jnp.swapaxes(_perp(moment), 1, 2))
    mass = TreeMatrix(hub, hub_leg, jnp.swapaxes(hub_leg, 1, 2),
                      gram + jnp.diag(body.inertia[1:]).astype(dtype))

    bias_xy = -m_trunk * arm * omega_trunk**2 - nx.einsum("lsk,ls->k", moment, omega_leg**2)
    bias = jnp.concatenate([bias_xy, jnp.zeros((1,), dtype),
                            -nx.einsum("lts,ls->lt", cross, omega_leg**2).reshape(-1)])
    bias_hub = jnp.pad((-2 * m_trunk * omega_trunk * arm)[:, None], ((0, 1), (2, 0)))
    bias_rate = TreeMatrix(
        bias_hub, _hub_rows(-2 * jnp.swapaxes(moment, 1, 2) * omega_leg[:, None, :]),
        jnp.zeros((2, 3, 3), dtype), -2 * cross * omega_leg[:, None, :])

    g = body.gravity
    gravity = jnp.concatenate([jnp.stack([0.0 * g, -g * total, -g * m_trunk * arm_perp[1]]),
                               (-g * moment[..., 0]).reshape(-1)])
    return Inertia(mass, bias, bias_rate, gravity)


def _hub_rows(xy_rows: Float[Array, "2 2 3"]) -> Float[Array, "2 3 3"]:
    """A hub-leg block from its (hip x, hip y) rows per leg (the trunk row is zero)."""
    return jnp.concatenate([xy_rows, jnp.zeros_like(xy_rows[:, :1])], axis=1)


def contact_force(kin: Kinematics, force: Float[Array, "4 2"]) -> Float[Array, "9"]:
    """Generalized force (segment coordinates) of forces [N] at the 4 contact points."""
    per_leg = force.reshape(2, 2, 2)
    arms = _perp(kin.leg_arms[:, 3:])  # (leg, heel/toe, segment, xy)
    return jnp.concatenate([jnp.sum(force, axis=0), jnp.zeros((1,), force.dtype),
                            nx.einsum("lpsk,lpk->ls", arms, per_leg).reshape(-1)])


def contact_rate(kin: Kinematics, damping: Float[Array, "2 4 2"]) -> TreeMatrix:
    """d (contact_force) / d u for d F_b / d v_a of point p = damping[a, p, b]: J^T D J, where
    a contact point's Jacobian is the hip's identity and its leg's perp(r_ps)."""
    d = jnp.transpose(damping, (1, 2, 0)).reshape(2, 2, 2, 2)  # (leg, point, b, a)
    arms = _perp(kin.leg_arms[:, 3:])
    d_arms = nx.einsum("lpba,lpta->lpbt", d, arms)
    hub = jnp.pad(jnp.sum(d, axis=(0, 1)), ((0, 1), (0, 1)))
    return TreeMatrix(hub, _hub_rows(jnp.sum(d_arms, axis=1)),
                      jnp.pad(nx.einsum("lpsb,lpba->lsa", arms, d), ((0, 0), (0, 0), (0, 1))),
                      nx.einsum("lpsb,lpbt->lst", arms, d_arms))


def trunk_force(kin: Kinematics, force: Float[Array, "2"]) -> Float[Array, "9"]:
    """Generalized force (segment coordinates) of a force [N] at the trunk COM."""
    torque = jnp.sum(_perp(kin.trunk_arm) * force)
    return jnp.concatenate([force, torque[None], jnp.zeros((6,), force.dtype)])


# d (ankle, knee, hip) / d (trunk, thigh, shank, foot) of one leg (`joint_coordinates`).
_LEG_JOINTS = np.array([[0.0, 0.0, -1.0, 1.0], [0.0, 1.0, -1.0, 0.0], [-1.0, 1.0, 0.0, 0.0]])


def joint_force(torque: Float[Array, "2 3"]) -> Float[Array, "9"]:
    """Generalized force (segment coordinates) of joint torques [N m] (legs x (ankle, knee,
    hip)): E^T tau with E = d joint angles / d u."""
    local = nx.einsum("jc,lj->lc", jnp.asarray(_LEG_JOINTS, torque.dtype), torque)
    return jnp.concatenate([jnp.zeros((2,), torque.dtype), jnp.sum(local[:, :1], axis=0),
                            local[:, 1:].reshape(-1)])


def joint_rate(damping: Float[Array, "2 3 3"]) -> TreeMatrix:
    """d (joint_force) / d u for d tau_j / d theta_dot_k = damping[leg, j, k]: E^T D E, which
    ties each leg to the trunk (the hip angle is thigh minus trunk)."""
    e = jnp.asarray(_LEG_JOINTS, damping.dtype)
    local = nx.einsum("jc,ljd->lcd", e, nx.einsum("ljk,kd->ljd", damping, e))  # (2, 4, 4)
    hub = jnp.pad(jnp.sum(local[:, :1, :1], axis=0), ((2, 0), (2, 0)))
    return TreeMatrix(hub, jnp.pad(local[:, :1, 1:], ((0, 0), (2, 0), (0, 0))),
                      jnp.pad(local[:, 1:, :1], ((0, 0), (0, 0), (2, 0))), local[:, 1:, 1:])


def mechanical_energy(body: BodyParams, q: Float[Array, "9"], qd: Float[Array, "9"]):
    """Kinetic plus gravitational potential energy [J] (ground level y = 0), from the
    segments' COM and angular velocities."""
    kin = kinematics(body, q, qd)
    m = segment_masses(body)
    kinetic = 0.5 * (m @ jnp.sum(kin.velocity[:7] ** 2, axis=1)
                     + segment_inertias(body) @ kin.omega**2)
    return kinetic + body.gravity * m @ kin.position[:7, 1]
