"""Determinism and per-member outcomes under vmap."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax.constants import STATUS_NONFINITE, STATUS_OK


def test_reruns_are_bit_identical(params):
    state = sbbw_jax.initial_state(params)
    first = sbbw_jax.simulate(params, state, 0.2)
    second = sbbw_jax.simulate(params, state, 0.2)
    for a, b in zip(jax.tree_util.tree_leaves(first), jax.tree_util.tree_leaves(second)):
        np.testing.assert_array_equal(a, b)


def test_one_bad_member_does_not_poison_the_batch(params):
    """A member whose muscle stiffness is NaN is reported non-finite; the others are exact."""
    k_pass = jnp.stack([params.muscles.k_pass] * 8).at[3, 0].set(jnp.nan)
    batch = eqx.tree_at(lambda p: p.muscles.k_pass, jax.vmap(lambda _: params)(jnp.arange(8)),
                        k_pass)
    state = sbbw_jax.initial_state(params)
    traj = jax.vmap(lambda p: sbbw_jax.simulate(p, state, 0.2))(batch)
    status = np.asarray(traj.status[:, -1])
    assert status[3] == STATUS_NONFINITE
    assert np.all(np.delete(status, 3) == STATUS_OK)
    assert np.all(np.isfinite(np.asarray(traj.q)))  # the bad member froze at its last good state
    single = sbbw_jax.simulate(params, state, 0.2)
    np.testing.assert_allclose(traj.q[0], single.q, rtol=1e-9, atol=1e-9)
