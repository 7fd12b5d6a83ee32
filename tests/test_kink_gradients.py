"""Gradients at the kinks: exactly at the thresholds, through the stick-slip decision and
through the freeze after a fall (smooth and hard thresholds, float64)."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import sbbw_jax as sj


@pytest.fixture(scope="module")
def base(smooth_params):
    return eqx.tree_at(lambda p: p.motor.tonic, smooth_params, jnp.full(9, 0.002))  # non-zero


@pytest.mark.parametrize("hard", [True, False])
def test_thresholds_have_finite_gradients_exactly_at_zero(hard):
    from sbbw_jax import _numerics as nx

    zero, width = jnp.asarray(0.0), jnp.asarray(1e-3)
    for f in (nx.step, nx.relu, nx.sign, lambda x, w, h: nx.minimum(x, 0.0, w, h)):
        dx, dw = jax.grad(lambda x, w: f(x, w, hard), argnums=(0, 1))(zero, width)
        assert np.isfinite(dx) and np.isfinite(dw)


def test_safe_helpers_have_finite_gradients_at_zero():
    from sbbw_jax import _numerics as nx

    assert np.isnan(jax.grad(lambda x: jnp.sqrt(x) * 0 + jnp.linalg.norm(x * jnp.ones(2)))(0.0))
    assert jax.grad(nx.safe_sqrt)(0.0) == 0.0 and jax.grad(nx.safe_sqrt)(4.0) == 0.25
    np.testing.assert_array_equal(jax.grad(nx.safe_norm)(jnp.zeros(3)), 0.0)
    np.testing.assert_allclose(jax.grad(nx.safe_norm)(jnp.asarray([3.0, 4.0])), [0.6, 0.8])
    g = jax.grad(lambda a, b: nx.safe_divide(a, b), argnums=(0, 1))(1.0, 0.0)
    assert g == (0.0, 0.0) and nx.safe_divide(1.0, 0.0, fallback=7.0) == 7.0


@pytest.mark.parametrize("hard", [True, False])
def test_stick_slip_gradient_is_finite_where_the_spring_force_is_zero(base, hard):
    """|stick| in `update_anchors` at stick = 0 (anchor at the point, at rest)."""
    from sbbw_jax import contact

    position = jnp.asarray([[0.0, -0.001], [0.1, -0.001], [0.3, 0.0], [0.5, 0.01]])
    velocity = jnp.zeros((4, 2))

    def total(anchor, position, velocity, k_x):
        c = eqx.tree_at(lambda c: c.k_x, base.contact, k_x)
        new = contact.update_anchors(c, base.smoothing, hard, anchor, position, velocity)
        return jnp.sum(new.anchor) + jnp.sum(new.slipping)

    grads = jax.grad(total, argnums=(0, 1, 2, 3))(position[:, 0], position, velocity,
                                                   base.contact.k_x)
    assert all(bool(jnp.all(jnp.isfinite(g))) for g in grads)


def test_gradient_through_the_freeze_after_a_fall_is_finite(base):
    """One step from a state past the fall limit (it falls and freezes) and from an already
    fallen one: outputs finite, status fell, gradients with respect to parameters finite."""
    from sbbw_jax.constants import STATUS_FELL
    from sbbw_jax.step import step

    state = sj.initial_state(base)
    falling = eqx.tree_at(lambda s: s.plant.q, state, state.plant.q.at[2].set(1.2))
    fallen = eqx.tree_at(lambda s: s.status, falling, jnp.asarray(STATUS_FELL, jnp.int32))
    states = jax.tree_util.tree_map(lambda a, b: jnp.stack([a, b]), falling, fallen)

    def loss(k_pass, s):
        p = eqx.tree_at(lambda p: p.muscles.k_pass, base, k_pass)
        new, out = step(p, s)
        return jnp.sum(new.plant.q) + jnp.sum(out.tension), new.status

    grad, status = jax.jit(jax.vmap(jax.grad(loss, has_aux=True), in_axes=(None, 0)))(
        base.muscles.k_pass, states)
    np.testing.assert_array_equal(status, [STATUS_FELL, STATUS_FELL])
    assert bool(jnp.all(jnp.isfinite(grad)))
