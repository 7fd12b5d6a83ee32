"""Ground contact: no force in the air, body weight at rest, smooth at rest, stick-slip."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import sbbw_jax
from helpers import airborne
from sbbw_jax import body, contact
from sbbw_jax.contact import ContactState


@pytest.fixture(scope="module")
def statue_params(params):
    """Muscles and control off; every joint held by its stops at the standing posture (ankles
    0.05 rad, the COM over mid-foot): one rigid body on two flat feet."""
    p = sbbw_jax.with_config(params, muscles=False, neural=False)
    posture = jnp.asarray([float(params.initial.standing_ankle), 0.0, 0.0])
    return eqx.tree_at(lambda p: (p.joint_limits.lower, p.joint_limits.upper), p,
                       (posture, posture))


@pytest.fixture(scope="module")
def statue(statue_params):
    return sbbw_jax.simulate(statue_params, sbbw_jax.initial_state(statue_params, "standing"),
                             1.5)


def test_no_force_above_ground(params):
    state = airborne(params, sbbw_jax.initial_state(params), height=0.01)
    kin = body.kinematics(params.body, state.plant.q, state.plant.qd)
    down = jnp.tile(jnp.asarray([0.0, -2.0]), (4, 1))  # falling fast toward the ground
    anchors = ContactState(kin.position[7:, 0], jnp.zeros(4))
    force = contact.ground_forces(params.contact, params.smoothing, True, anchors,
                                  kin.position[7:], down)
    np.testing.assert_array_equal(force, 0.0)


def test_resting_ground_force_equals_body_weight(params, statue):
    weight = float(body.total_mass(params.body) * params.body.gravity)
    total = np.asarray(statue.ground_force[:, :, 1].sum(axis=1))
    rest = total[-1000:]  # last 0.5 s
    np.testing.assert_allclose(rest.mean(), weight, rtol=0.01)
    # Smooth, no chatter: the step-to-step change at rest is tiny.
    assert np.max(np.abs(np.diff(rest))) < 0.5
    assert np.max(np.abs(statue.qd[-1])) < 1e-2  # settled to within 1 cm/s, 0.01 rad/s


def test_newton_law_of_the_whole_body(params, statue):
    """Sum of ground forces plus weight equals total mass times COM acceleration (settling)."""
    dt, mass = params.config.dt, float(body.total_mass(params.body))
    acc = np.diff(np.asarray(statue.com_velocity), axis=0) / dt
    net = np.asarray(statue.ground_force.sum(axis=1))[:-1] - [0.0, mass * 9.81]
    assert np.abs(acc[:400]).max() > 1.0  # the feet sink in and the body rocks at first
    # After the first 10 ms of touch-down (where the implicit damping step and the start-of-step
    # force differ most), within 1 % of body weight.
    np.testing.assert_allclose(net[20:], mass * acc[20:], atol=0.01 * mass * 9.81)


def _one_point(fy_target, displacement, velocity, params):
    """A single contact point penetrating so that F_y = fy_target, anchor `displacement` behind."""
    c = params.contact
    depth = fy_target / c.k_y
    position = jnp.tile(jnp.asarray([0.0, -depth]), (4, 1))
    vel = jnp.tile(jnp.asarray([velocity, 0.0]), (4, 1))
    anchor = jnp.full(4, displacement)
    return position, vel, anchor


@pytest.mark.parametrize("margin, slipping", [(0.99, 0.0), (1.01, 1.0)])
def test_stick_slip_switch_at_mu_s_fy(params, margin, slipping):
    c = params.contact
    fy = 400.0
    # Spring force k_x * d at rest equals margin * mu_s * F_y.
    d = margin * float(c.mu_s) * fy / float(c.k_x)
    position, velocity, anchor = _one_point(fy, d, 0.0, params)
    state = contact.update_anchors(c, params.smoothing, True, anchor, position, velocity)
    np.testing.assert_array_equal(state.slipping, slipping)
    # Moving forward at 0.2 m/s, anchor placed so the spring-damper force is
    # -margin * mu_s * F_y (backward, opposing the motion).
    v = 0.2
    d_moving = (-margin * float(c.mu_s) * fy + float(c.b_x) * v) / float(c.k_x)
    moving = _one_point(fy, d_moving, v, params)
    state = contact.update_anchors(c, params.smoothing, True, moving[2], moving[0], moving[1])
    np.testing.assert_array_equal(state.slipping, slipping)
    force = contact.ground_forces(c, params.smoothing, True, state, moving[0], moving[1])
    np.testing.assert_allclose(force[:, 1], fy, rtol=1e-12)
    if slipping:  # kinetic friction opposes the motion with mu_k F_y (Eq. 14)
        np.testing.assert_allclose(force[:, 0], -float(c.mu_k) * fy, rtol=1e-12)
    else:
        np.testing.assert_allclose(force[:, 0], -margin * float(c.mu_s) * fy, rtol=1e-9)


@pytest.mark.parametrize("slip_anchor, offset_per_speed", [("force_matched", 0.1),
                                                            ("follow_point", 0.0)])
def test_anchor_of_a_point_touching_down(params, slip_anchor, offset_per_speed):
    """A point touching down at -0.78 m/s (the shipped walk's heel strikes) with F_y still
    about 0 slips for a step; "force_matched" then holds its anchor B_gx / K_gx = 0.1 s x v
    from where it touched (the spring then pulls it 7.8 cm back), "follow_point" where it
    touched (Eq. 13's x_o). Sticking on the next step keeps that anchor."""
    c, sm = params.contact, params.smoothing
    v, x = -0.78, 2.5
    position, velocity, _ = _one_point(1.0, 0.0, v, params)
    position = position.at[:, 0].set(x)
    touched = contact.update_anchors(c, sm, True, jnp.full(4, x), position, velocity,
                                     slip_anchor=slip_anchor)  # in the air it was at x
    np.testing.assert_array_equal(touched.slipping, 1.0)
    # (F_y 1 N: its kinetic friction moves a force-matched anchor by 0.06 mm)
    np.testing.assert_allclose(touched.anchor, x + offset_per_speed * v, atol=1e-4)
    loaded, _, _ = _one_point(800.0, 0.0, 0.0, params)  # body weight on it, stopped
    held = contact.update_anchors(c, sm, True, touched.anchor, loaded.at[:, 0].set(x),
                                  jnp.zeros((4, 2)), slip_anchor=slip_anchor)
    np.testing.assert_array_equal(held.slipping, 0.0)
    np.testing.assert_array_equal(held.anchor, touched.anchor)
    with pytest.raises(ValueError, match="slip_anchor must be 'follow_point' or"):
        contact.update_anchors(c, sm, True, touched.anchor, position, velocity,
                               slip_anchor="bogus")


def test_contact_mode_is_smoothed_in_value_and_held_in_derivatives(smooth_params):
    """At the stick-slip boundary (spring force = mu_s F_y) the smoothed slip decision is half
    on, and derivatives see it held: zero with respect to the points' positions and
    velocities (the touching weight too), so the anchor of a point 1.3 cm deep moves with x by
    the slipping weight (a dragged anchor follows x, a held one does not). With "exact" the
    decision's derivative is k_x / (4 width): 2500 per metre at eps 1."""
    c, sm = smooth_params.contact, smooth_params.smoothing
    fy = 400.0
    position, velocity, anchor = _one_point(fy, float(c.mu_s) * fy / float(c.k_x), 0.0,
                                            smooth_params)

    def mode(pos, vel):
        state = contact.update_anchors(c, sm, False, anchor, pos, vel)
        return state.slipping, state.anchor

    slipping, _ = mode(position, velocity)
    np.testing.assert_allclose(slipping, 0.5, atol=1e-3)
    (d_slip_dpos, d_slip_dvel), (d_anchor_dpos, _) = jax.jacfwd(mode, argnums=(0, 1))(
        position, velocity)
    np.testing.assert_array_equal(d_slip_dpos, 0.0)
    np.testing.assert_array_equal(d_slip_dvel, 0.0)
    # The touching gate is 1 - 2e-6 at that depth.
    np.testing.assert_allclose(np.diagonal(d_anchor_dpos[:, :, 0]), slipping, rtol=1e-5)
    exact = jax.jacfwd(lambda pos: contact.update_anchors(c, sm, False, anchor, pos, velocity,
                                                          "exact").slipping)(position)
    np.testing.assert_allclose(np.abs(np.diagonal(exact[:, :, 0])), 2500.0, rtol=1e-3)


def test_ground_profile_step_and_slope(params):
    """y_g(x) is piecewise linear: a 10 cm step at x = 1 m and a 5 % slope beyond x = 2 m."""
    c = eqx.tree_at(lambda c: (c.ground_x, c.ground_y), params.contact,
                    (jnp.asarray([-10.0, 1.0, 1.001, 2.0, 12.0]),
                     jnp.asarray([0.0, 0.0, 0.1, 0.1, 0.6])))
    np.testing.assert_allclose(contact.ground_height(c, jnp.asarray([0.5, 1.5, 3.0])),
                               [0.0, 0.1, 0.15], atol=1e-12)
    # A point 5 mm above flat ground but past the step is 95 mm deep in it.
    position = jnp.asarray([[0.5, 0.005], [1.5, 0.005], [3.0, 0.155], [3.0, 0.145]])
    force = contact.vertical_force(c, params.smoothing, True, position, jnp.zeros((4, 2)))
    np.testing.assert_allclose(force, [0.0, float(c.k_y) * 0.095, 0.0, float(c.k_y) * 0.005],
                               rtol=1e-9)
