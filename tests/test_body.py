"""Rigid-body plant: kinematics conventions, energy, free fall, reference solve."""

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import sbbw_jax
from helpers import SWING_SPEEDS, airborne, total_energy
from sbbw_jax import body
from sbbw_jax.contact import ContactState
from sbbw_jax.dynamics import HeldInputs, dynamics, vector_field
from sbbw_jax.tree_matrix import TreeMatrix


def test_angle_jacobian_matches_autodiff():
    q = jnp.asarray(np.random.default_rng(0).normal(size=9))
    np.testing.assert_allclose(jax.jacfwd(body.segment_angles)(q), body.ANGLE_JACOBIAN)


@pytest.mark.parametrize("dtype", ["float32", "float64"])
def test_sincos_is_within_two_ulp_of_libm_and_differentiates_to_itself(dtype):
    """`_numerics.sincos`, the step's trig, against float64 libm over +-60 rad (30 s of a
    pattern generator's phase), at quadrant edges and near 0; its derivative is (-sin, cos)."""
    from sbbw_jax._numerics import sincos

    x = np.concatenate([np.linspace(-60, 60, 200_001), np.pi / 4 * np.arange(-8, 9),
                        [1e-30, -1e-7, 1e4]]).astype(dtype)
    cos, sin = (np.asarray(v, np.float64) for v in sincos(jnp.asarray(x)))
    exact = x.astype(np.float64)
    ulp = np.finfo(dtype).eps
    assert np.abs(cos - np.cos(exact)).max() <= 2 * ulp
    assert np.abs(sin - np.sin(exact)).max() <= 2 * ulp
    assert sin[-3] == np.float64(x[-3])  # sin x = x for tiny x, no underflow to 0
    dcos, dsin = jax.vmap(jax.jacfwd(sincos))(jnp.asarray(x[:1000]))
    np.testing.assert_array_equal(np.asarray(dcos), -np.asarray(sin[:1000], dtype))
    np.testing.assert_array_equal(np.asarray(dsin), np.asarray(cos[:1000], dtype))


SEGMENT_JACOBIAN = np.vstack([np.eye(2, 9), body.ANGLE_JACOBIAN])  # d u / d q


def _random_configuration(seed):
    rng = np.random.default_rng(seed)
    return jnp.asarray(rng.normal(scale=0.5, size=9)), jnp.asarray(rng.normal(size=9))


def test_segment_coordinates_invert_and_are_linear():
    q, qd = _random_configuration(1)
    np.testing.assert_allclose(body.joint_coordinates(body.segment_coordinates(q)), q,
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(body.segment_coordinates(q), SEGMENT_JACOBIAN @ q, atol=1e-15)


def test_kinematics_match_skeleton_and_autodiff(params):
    """Positions equal the joint-by-joint skeleton; velocities d points / d q qd."""
    q, qd = _random_configuration(2)
    kin = body.kinematics(params.body, q, qd)
    sk = body.skeleton(params.body, q)
    np.testing.assert_allclose(kin.position[:7], sk.segment_com, atol=1e-14)
    np.testing.assert_allclose(kin.position[7:].reshape(2, 2, 2),
                               jnp.stack([sk.heel, sk.toe], axis=1), atol=1e-14)
    np.testing.assert_allclose(kin.velocity, body.point_jacobian(params.body, q) @ qd, atol=1e-13)


def test_mass_matrix_is_the_kinetic_energy_of_the_segments(params):
    """S^T M_u S equals sum_i m_i J_i^T J_i + I_i A_i^T A_i from autodiff Jacobians, and
    1/2 qd^T M qd the kinetic energy from the segments' velocities."""
    q, qd = _random_configuration(3)
    kin = body.kinematics(params.body, q, qd)
    mass = np.asarray(body.inertia(params.body, kin).mass.dense())
    jac = np.asarray(body.point_jacobian(params.body, q))[:7]
    m, inertia, angles = (np.asarray(body.segment_masses(params.body)),
                          np.asarray(body.segment_inertias(params.body)), body.ANGLE_JACOBIAN)
    want = (np.einsum("i,ikq,ikr->qr", m, jac, jac)
            + np.einsum("i,iq,ir->qr", inertia, angles, angles))
    np.testing.assert_allclose(SEGMENT_JACOBIAN.T @ mass @ SEGMENT_JACOBIAN, want,
                               rtol=1e-13, atol=1e-13 * np.abs(want).max())
    kinetic = body.mechanical_energy(params.body, q, qd) - params.body.gravity * (
        m @ kin.position[:7, 1])
    np.testing.assert_allclose(0.5 * qd @ want @ qd, kinetic, rtol=1e-13)


def test_generalized_forces_do_the_virtual_work(params):
    """Q . u_dot equals the power of the forces: contact forces on the contact points' velocities,
    joint torques on the joint rates, a force at the trunk COM on its velocity."""
    q, qd = _random_configuration(4)
    kin = body.kinematics(params.body, q, qd)
    u_dot = body.segment_coordinates(qd)
    rng = np.random.default_rng(5)
    force, torque, push = (jnp.asarray(rng.normal(size=s)) for s in [(4, 2), (2, 3), (2,)])
    np.testing.assert_allclose(body.contact_force(kin, force) @ u_dot,
                               jnp.sum(force * kin.velocity[7:]), rtol=1e-13)
    np.testing.assert_allclose(body.joint_force(torque) @ u_dot,
                               jnp.sum(torque * body.joint_angles(qd)), rtol=1e-13)
    np.testing.assert_allclose(body.trunk_force(kin, push) @ u_dot, push @ kin.velocity[0],
                               rtol=1e-13)


def test_tree_matrix_solve_matches_dense_solve():
    rng = np.random.default_rng(6)
    blocks = [rng.normal(size=s) for s in [(3, 3), (2, 3, 3), (2, 3, 3), (2, 3, 3)]]
    blocks[0] += 6 * np.eye(3)
    blocks[3] += 6 * np.eye(3)
    matrix = TreeMatrix(*(jnp.asarray(b) for b in blocks))
    dense = np.asarray(matrix.dense())
    assert np.all(dense[3:6, 6:] == 0) and np.all(dense[6:, 3:6] == 0)
    b = rng.normal(size=9)
    np.testing.assert_allclose(matrix.solve(jnp.asarray(b)), np.linalg.solve(dense, b),
                               rtol=1e-12)


def test_joint_sign_conventions(params):
    q0 = jnp.zeros(9)
    sk0 = body.skeleton(params.body, q0)
    flex = lambda i, a: body.skeleton(params.body, q0.at[i].set(a))  # noqa: E731
    assert flex(5, 0.3).knee[0, 0] > sk0.knee[0, 0]  # hip flexion swings the thigh forward
    assert flex(4, 0.3).ankle[0, 0] < sk0.ankle[0, 0]  # knee flexion swings the shank back
    assert flex(3, 0.3).toe[0, 1] > sk0.toe[0, 1]  # dorsiflexion lifts the toe
    assert flex(2, 0.3).head[0] > sk0.head[0]  # positive trunk pitch leans forward
    # Upright: the standing height is thigh + shank + ankle height.
    height = sk0.hip[1] - sk0.heel[0, 1]
    np.testing.assert_allclose(height, (0.245 + 0.246 + 0.039) * 1.8, rtol=1e-12)


def test_total_mass_table1(params):
    np.testing.assert_allclose(body.total_mass(params.body), 80.16, rtol=1e-12)


def test_free_fall_accelerates_at_g(passive_params):
    state = airborne(passive_params, sbbw_jax.initial_state(passive_params), qd=SWING_SPEEDS)
    held = HeldInputs(jnp.zeros((2, 9)), jnp.zeros((2, 2)),
                      ContactState(jnp.zeros(4), jnp.zeros(4)), jnp.zeros(()))
    dy, _ = dynamics(0.0, state.plant, (passive_params, held))
    com_acc = jax.jvp(lambda x: jax.jvp(lambda z: body.center_of_mass(passive_params.body, z),
                                        (x,), (state.plant.qd,))[1],
                      (state.plant.q,), (state.plant.qd,))[1]
    com_acc = com_acc + jax.jacfwd(lambda z: body.center_of_mass(passive_params.body, z))(
        state.plant.q) @ dy.qd
    np.testing.assert_allclose(com_acc, [0.0, -9.81], atol=1e-9)


@pytest.fixture(scope="module")
def passive_swing(passive_params):
    state = airborne(passive_params, sbbw_jax.initial_state(passive_params), qd=SWING_SPEEDS)
    return state, sbbw_jax.simulate(passive_params, state, 1.0)


def test_passive_energy_drift_below_0p1_percent(passive_params, passive_swing):
    _, traj = passive_swing
    energy = np.asarray(total_energy(passive_params, traj))
    kinetic0 = energy[0] - float(passive_params.body.gravity * body.total_mass(passive_params.body)
                                 * body.center_of_mass(passive_params.body, traj.q[0])[1])
    drift = np.max(np.abs(energy - energy[0])) / energy[0]
    assert kinetic0 > 10.0  # a real swing: joints move by radians within the second
    assert drift < 1e-3, drift


def test_fixed_step_matches_adaptive_reference(passive_params, passive_swing):
    """Tsit5 at rtol 1e-10 bounds the 0.5 ms step's error: < 5e-3 rad or m after 0.5 s of a
    swing at up to 3 rad/s; the error is first order in dt."""
    state, traj = passive_swing
    held = HeldInputs(jnp.zeros((2, 9)), jnp.zeros((2, 2)),
                      ContactState(jnp.zeros(4), jnp.zeros(4)), jnp.zeros(()))
    solution = diffrax.diffeqsolve(
        diffrax.ODETerm(vector_field), diffrax.Tsit5(), t0=0.0, t1=0.5, dt0=1e-3,
        y0=state.plant, args=(passive_params, held),
        stepsize_controller=diffrax.PIDController(rtol=1e-10, atol=1e-10),
        saveat=diffrax.SaveAt(t1=True), max_steps=100_000)
    n = int(round(0.5 / passive_params.config.dt))
    error = np.abs(np.asarray(traj.q[n]) - np.asarray(solution.ys.q[0]))
    assert error.max() < 5e-3, error
    # First order: the same solver through diffrax at half the step halves the error.
    half = diffrax.diffeqsolve(
        diffrax.ODETerm(vector_field), sbbw_jax.LinearlyImplicitEuler(), t0=0.0, t1=0.5,
        dt0=2.5e-4, y0=state.plant, args=(passive_params, held),
        saveat=diffrax.SaveAt(t1=True), max_steps=10_000)
    error_half = np.abs(np.asarray(half.ys.q[0]) - np.asarray(solution.ys.q[0]))
    assert 0.3 < error_half.max() / error.max() < 0.7
