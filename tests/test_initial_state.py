"""The walking start's speeds follow Appendix B's rule, +-(f_PG + 1) / 2 rad/s."""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

import sbbw_jax
from sbbw_jax import validate


def _at_frequency(params, f_pg):
    return eqx.tree_at(lambda p: p.pattern.frequency, params, jnp.asarray(f_pg))


@pytest.mark.parametrize("f_pg", [1.3, 0.8, 1.5])
def test_printed_joint_speeds_are_half_of_f_pg_plus_one(params, f_pg):
    qd = sbbw_jax.initial_state(_at_frequency(params, f_pg)).plant.qd
    s = (f_pg + 1) / 2
    np.testing.assert_allclose(qd[3:], [s, s, s, -s, -s, -s], rtol=1e-12)


def test_nominal_start_is_the_stored_speeds_exactly(params):
    """At f_PG = `initial.speeds_frequency` the scale is exactly 1: the stored speeds as they
    are (so the shipped sets' walking starts did not move)."""
    assert float(params.pattern.frequency) == float(params.initial.speeds_frequency)
    qd = sbbw_jax.initial_state(params).plant.qd
    np.testing.assert_array_equal(qd[3:], params.initial.walking_speeds.reshape(-1))


def test_planted_start_scales_every_speed_by_the_same_factor(params):
    """The planted solve is linear in the hip speed and the swing leg's speeds, which both
    scale: so does the whole start, the stance leg's solved speeds included."""
    planted = sbbw_jax.with_config(params, speed_mode="planted")
    f0 = float(params.initial.speeds_frequency)
    nominal = sbbw_jax.initial_state(planted).plant.qd
    assert abs(float(nominal[0])) > 0.5  # the body moves forward
    slow = sbbw_jax.initial_state(_at_frequency(planted, 0.8)).plant.qd
    np.testing.assert_allclose(slow, (0.8 + 1) / (f0 + 1) * nominal, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(slow[6:], -np.full(3, (0.8 + 1) / 2), rtol=1e-12)


def test_speeds_frequency_must_be_positive(params):
    bad = eqx.tree_at(lambda p: p.initial.speeds_frequency, params, jnp.asarray(0.0))
    with pytest.raises(ValueError, match=r"initial\.speeds_frequency"):
        validate.check_params(bad)
