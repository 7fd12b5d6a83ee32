"""Muscles: direction of action of each of the 18, virtual work, activation filter."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from sbbw_jax import muscles
from sbbw_jax.constants import MUSCLES

# Anatomical action of each muscle, written independently of the moment-arm matrix:
# +1 flexion/dorsiflexion, -1 extension/plantarflexion, 0 none; joints (ankle, knee, hip).
ANATOMY = {
    "IP": (0, 0, +1), "GM": (0, 0, -1), "VA": (0, -1, 0), "BFS": (0, +1, 0),
    "TA": (+1, 0, 0), "SO": (-1, 0, 0), "RF": (0, -1, +1), "BFL": (0, +1, -1),
    "GC": (-1, +1, 0),
}


@pytest.mark.parametrize("leg", [0, 1])
@pytest.mark.parametrize("name", MUSCLES)
def test_each_muscle_pulls_in_its_anatomical_direction(params, name, leg):
    m, i = params.muscles, MUSCLES.index(name)
    theta = jnp.zeros((2, 3))
    act = jnp.zeros((2, 9)).at[leg, i].set(0.05)
    force = muscles.tension(m, params.smoothing, True, act, muscles.lengths(m, theta),
                            jnp.zeros((2, 9)))
    assert force[leg, i] > 0 and jnp.sum(force) == force[leg, i]
    torque = muscles.joint_torques(m, force)
    np.testing.assert_array_equal(np.sign(torque[leg]), ANATOMY[name])
    np.testing.assert_array_equal(torque[1 - leg], 0.0)
    # Rotating each joint in the muscle's direction of action shortens it.
    for joint, sign in enumerate(ANATOMY[name]):
        if sign:
            moved = muscles.lengths(m, theta.at[leg, joint].set(0.1 * sign))
            assert moved[leg, i] < m.l_eq[i]


def test_virtual_work_tension_power_equals_torque_power(params):
    m = params.muscles
    rng = np.random.default_rng(1)
    theta = jnp.asarray(rng.normal(0, 0.3, (2, 3)))
    theta_dot = jnp.asarray(rng.normal(0, 2, (2, 3)))
    force = jnp.asarray(rng.uniform(10, 500, (2, 9)))
    rate = jax.jvp(lambda x: muscles.lengths(m, x), (theta,), (theta_dot,))[1]
    np.testing.assert_allclose(rate, muscles.lengthening_rates(m, theta_dot), rtol=1e-12)
    tension_power = -jnp.sum(force * rate)
    torque_power = jnp.sum(muscles.joint_torques(m, force) * theta_dot)
    np.testing.assert_allclose(tension_power, torque_power, rtol=1e-12)


def test_passive_ankle_stiffness_is_90_nm_per_rad(params):
    m = params.muscles
    def ankle_torque(angle):
        theta = jnp.zeros((2, 3)).at[0, 0].set(angle)
        force = muscles.tension(m, params.smoothing, True, jnp.zeros((2, 9)),
                                muscles.lengths(m, theta), jnp.zeros((2, 9)))
        return muscles.joint_torques(m, force)[0, 0]
    # One-sided springs: dorsiflexion stretches SO and GC, plantarflexion TA; the two sides
    # add up to sum a_i^2 K_i = 90 N m/rad (Sect. 3.1.2).
    stiffness = (ankle_torque(-1e-3) - ankle_torque(1e-3)) / 2e-3
    np.testing.assert_allclose(stiffness * 2, 90.0, rtol=1e-9)


def test_tension_never_negative(params):
    m = params.muscles
    rng = np.random.default_rng(2)
    act = jnp.asarray(rng.normal(0, 0.2, (2, 9)))
    force = muscles.tension(m, params.smoothing, True, act,
                            muscles.lengths(m, jnp.asarray(rng.normal(0, 0.5, (2, 3)))),
                            jnp.asarray(rng.normal(0, 1, (2, 9))))
    assert jnp.all(force >= 0)


def test_activation_filter_step_response(params):
    """rho^2/(s + rho)^2: unit-step response 1 - (1 + rho t) exp(-rho t)."""
    m, dt, rho = params.muscles, 1e-5, float(params.muscles.rho)
    state = jnp.zeros((2, 2, 9))
    for _ in range(int(0.05 / dt)):
        state = state + dt * muscles.activation_derivative(m, state, jnp.ones((2, 9)))
    t = 0.05
    np.testing.assert_allclose(state[1], 1 - (1 + rho * t) * np.exp(-rho * t), rtol=1e-3)
