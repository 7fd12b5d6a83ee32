"""Rigid-body plant: kinematics conventions, energy, free fall, reference solve."""

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import sbbw_jax
from sbbw_jax import body
from sbbw_jax.dynamics import HeldInputs, dynamics, vector_field
from sbbw_jax.contact import ContactState

from helpers import SWING_SPEEDS, airborne, total_energy


def test_angle_jacobian_matches_autodiff():
    q = jnp.asarray(np.random.default_rng(0).normal(size=9))
    np.testing.assert_allclose(jax.jacfwd(body.segment_angles)(q), body.ANGLE_JACOBIAN)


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
