"""Whole-model rollouts: smooth -> hard convergence, vmap == loop, no recompilation, falls."""

import logging

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import sbbw_jax
from sbbw_jax import contact
from sbbw_jax.constants import STATUS_FELL, STATUS_OK
from sbbw_jax.contact import ContactState

SECONDS = 0.5


@pytest.fixture(scope="module")
def hard_walk(params):
    return sbbw_jax.simulate(params, sbbw_jax.initial_state(params), SECONDS)


def test_smooth_contact_converges_to_hard(params):
    c = params.contact
    depth = jnp.linspace(-2e-3, 5e-3, 71)
    position = jnp.stack([jnp.zeros_like(depth), -depth], axis=1)
    velocity = jnp.tile(jnp.asarray([0.05, -0.1]), (71, 1))
    def fy(p, hard):
        pos4 = lambda x: jnp.tile(x, (4, 1))  # noqa: E731
        anchors = ContactState(jnp.full(4, 1e-3), jnp.zeros(4))
        return jax.vmap(lambda x, v: contact.ground_forces(c, p.smoothing, hard, anchors,
                                                          pos4(x), pos4(v))[0])(position,
                                                                                 velocity)
    hard = fy(params, True)
    # Mean error over depths: the hard law jumps by B_gy |ydot| at touch-down, so the maximum
    # error sits at the jump; its width, and with it the mean error, shrinks with eps.
    errors = [float(jnp.abs(fy(eqx.tree_at(lambda p: p.smoothing.eps, params,
                                           jnp.asarray(e)), False) - hard).mean())
              for e in (1.0, 0.1, 0.01)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.05 * errors[0]


def test_smooth_rollout_converges_to_hard(smooth_params, params, hard_walk):
    state = sbbw_jax.initial_state(smooth_params)
    errors = []
    for eps in (1.0, 0.1, 0.01):
        p = eqx.tree_at(lambda p: p.smoothing.eps, smooth_params, jnp.asarray(eps))
        traj = sbbw_jax.simulate(p, state, SECONDS)
        errors.append(float(jnp.abs(traj.q - hard_walk.q).max()))
    assert errors[0] > errors[1] > errors[2], errors
    assert errors[2] < 0.01, errors  # rad or m over the whole 0.5 s


def test_vmap_over_parameter_sets_equals_loop(params):
    etas = jnp.linspace(0.8, 1.5, 8)
    freqs = jnp.linspace(1.0, 1.4, 8)
    batch = eqx.tree_at(lambda p: (p.pattern.intensity, p.pattern.frequency),
                        jax.vmap(lambda _: params)(etas), (etas, freqs))
    state = sbbw_jax.initial_state(params)
    batched = jax.vmap(lambda p: sbbw_jax.simulate(p, state, 0.2))(batch)
    for i in range(8):
        p = eqx.tree_at(lambda p: (p.pattern.intensity, p.pattern.frequency), params,
                        (etas[i], freqs[i]))
        single = sbbw_jax.simulate(p, state, 0.2)
        np.testing.assert_allclose(batched.q[i], single.q, rtol=1e-9, atol=1e-9)


def test_second_call_does_not_recompile(params, hard_walk, caplog):
    state = sbbw_jax.initial_state(params)
    other = eqx.tree_at(lambda p: p.pattern.intensity, params, jnp.asarray(1.0))
    with jax.log_compiles(True), caplog.at_level(logging.WARNING):
        caplog.clear()
        sbbw_jax.simulate(other, state, SECONDS).q.block_until_ready()
    assert not [r for r in caplog.records if "ompil" in r.getMessage()]


def test_fall_is_detected_and_state_frozen(params):
    """The paper's printed model falls within about 1 s: reported, never NaN."""
    traj = sbbw_jax.simulate(params, sbbw_jax.initial_state(params), 2.0)
    status = np.asarray(traj.status)
    assert status[0] == STATUS_OK and status[-1] == STATUS_FELL
    fall = np.argmax(status == STATUS_FELL)
    np.testing.assert_array_equal(traj.q[fall + 1], traj.q[-1])  # frozen after the fall
    assert all(np.all(np.isfinite(np.asarray(x))) for x in jax.tree_util.tree_leaves(traj))
