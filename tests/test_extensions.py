"""The optional pathways (`sbbw_jax.extensions`, `contact.heel_pad`): off as printed, each acting
in its stated direction when switched on."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax import contact, extensions
from sbbw_jax.constants import GM, IP, TA
from test_neural import PHASES, _isometric_torque


def test_paper_params_have_every_extension_off(params):
    ext = params.extensions
    assert float(ext.trunk_gain) == float(ext.trunk_rate_gain) == 0.0
    assert not np.any(np.asarray(ext.swing_synergy))
    np.testing.assert_array_equal(params.contact.heel_pad, [1.0, 1.0])
    on = extensions.swing_synergy(ext, params.pattern, params.smoothing, True, jnp.zeros(2))
    trunk = extensions.trunk_to_stance_hip(ext, 0.3, 1.0, jnp.ones(2))
    assert not np.any(np.asarray(on)) and not np.any(np.asarray(trunk))


def test_trunk_pathway_extends_the_stance_hip_on_forward_lean(params):
    ext = eqx.tree_at(lambda e: (e.trunk_gain, e.trunk_rate_gain), params.extensions,
                      (jnp.asarray(0.2), jnp.asarray(0.02)))
    stance = jnp.asarray([1.0, 0.0])  # right leg on the ground, left in swing
    forward = extensions.trunk_to_stance_hip(ext, 0.1, 0.5, stance)
    np.testing.assert_allclose(forward[0, GM], 0.2 * 0.1 + 0.02 * 0.5)
    assert forward[0, IP] < 0 and not np.any(np.asarray(forward[1]))  # swing leg untouched
    assert _isometric_torque(params, jnp.maximum(forward, 0.0))[0, 2] < 0  # hip extension
    backward = extensions.trunk_to_stance_hip(ext, -0.1, -0.5, stance)
    np.testing.assert_allclose(backward, -forward)


def test_swing_pulse_fills_its_window_only(params):
    ext = eqx.tree_at(lambda e: e.swing_synergy, params.extensions, jnp.zeros(9).at[TA].set(1.0))
    u = jax.vmap(lambda x: extensions.swing_synergy(ext, params.pattern, params.smoothing, True,
                                                    jnp.stack([x, x + 0.5])))(PHASES)
    on = np.asarray(u[:, 0, TA]) / float(params.pattern.intensity)
    assert set(np.unique(on)) == {0.0, 1.0}
    np.testing.assert_allclose(on.mean(), float(ext.swing_width), atol=1e-4)
    centre = np.angle(np.exp(2j * np.pi * PHASES[on > 0]).mean()) / (2 * np.pi) % 1
    np.testing.assert_allclose(centre, float(ext.swing_phase), atol=1e-4)
    assert np.all(np.delete(np.asarray(u[:, 0]), TA, axis=1) == 0)


def test_softer_heel_pad_sinks_the_heel_in_proportion(params):
    """At the same depth the heel's spring force scales with heel_pad[0], its damper with [1];
    the toe's is unchanged."""
    position = jnp.asarray([[0.0, -0.002], [0.2, -0.002], [0.5, 0.01], [0.7, 0.01]])
    velocity = jnp.asarray([[0.0, -0.1], [0.0, -0.1], [0.0, 0.0], [0.0, 0.0]])
    soft = eqx.tree_at(lambda c: c.heel_pad, params.contact, jnp.asarray([0.25, 0.5]))
    f = contact.vertical_force(params.contact, params.smoothing, True, position, velocity)
    g = contact.vertical_force(soft, params.smoothing, True, position, velocity)
    k, b = float(params.contact.k_y), float(params.contact.b_y)
    np.testing.assert_allclose(f[:2], k * 0.002 + b * 0.1)
    np.testing.assert_allclose(g[0], 0.25 * k * 0.002 + 0.5 * b * 0.1)
    np.testing.assert_allclose(g[1], f[1])
    assert f[2] == g[2] == 0.0


def test_statue_on_a_soft_heel_still_carries_body_weight(params):
    """Both feet flat, a rigid statue (muscles and neural off, stops on): the summed vertical
    ground force settles at body weight with a 0.6 heel pad too."""
    p = sbbw_jax.with_config(eqx.tree_at(lambda p: p.contact.heel_pad, params,
                                         jnp.asarray([0.6, 0.6])), muscles=False, neural=False)
    p = eqx.tree_at(lambda p: p.joint_limits.lower, p, jnp.asarray([0.05, 0.0, 0.0]))
    p = eqx.tree_at(lambda p: p.joint_limits.upper, p, jnp.asarray([0.05, 0.0, 0.0]))
    traj = sbbw_jax.simulate(p, sbbw_jax.initial_state(p, "standing"), 1.5)
    weight = float(sbbw_jax.body.total_mass(p.body) * p.body.gravity)
    total = np.asarray(traj.ground_force[-200:, :, 1].sum(axis=1))
    np.testing.assert_allclose(total, weight, rtol=0.01)
