"""`validate`: the stability bound names its limiting term; structure is checked when traced.

The table of bad inputs (each naming field and range) is `test_bad_inputs.py`.
"""

import math
import operator

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import sbbw_jax
from sbbw_jax import validate


def test_stability_bounds_of_the_paper_model(params):
    limits = {k: v[0] for k, v in validate.stability_limits(params).items()}
    m_foot = float(params.body.mass[3])
    assert limits["contact.k_y"] == pytest.approx(2 / math.sqrt(2 * 30000.0 / m_foot))
    assert limits["muscles.rho"] == pytest.approx(2 / 30.0)
    assert limits["cerebellum.i2"] == pytest.approx(2 / 100.0)
    assert min(limits, key=limits.get) == "joint_limits.stiffness"  # the ankle stop, ~3.8 ms
    assert params.config.dt < min(limits.values())


@pytest.mark.parametrize("path, value, dt, term", [
    ("joint_limits.stiffness", None, 0.005, "joint_limits.stiffness"),
    ("contact.k_y", 3e6, 1e-3, "contact.k_y"),
    ("contact.k_x", 5e6, 1e-3, "contact.k_x"),
    ("muscles.rho", 5000.0, 5e-4, "muscles.rho"),
    ("cerebellum.i2", [100.0, 5000.0], 5e-4, "cerebellum.i2"),
])
def test_the_message_names_the_term_that_limits_dt(params, path, value, dt, term):
    p = params if value is None else eqx.tree_at(operator.attrgetter(path), params,
                                                  jnp.asarray(value, jnp.float64))
    p = sbbw_jax.with_config(p, dt=dt)
    bound = validate.stability_limits(p)[term][0]
    with pytest.raises(ValueError, match=rf"config\.dt = {dt} s is too large for {term}: the "
                                         rf"explicit stability bound is dt < {bound:.3g} s"):
        validate.check_params(p)


def test_switched_off_subsystems_do_not_limit_dt(params):
    passive = sbbw_jax.with_config(params, muscles=False, contact=False, joint_limits=False,
                                   neural=False, dt=0.01)
    assert validate.stability_limits(passive) == {}
    validate.check_params(passive)


def test_every_rule_names_an_existing_field(params):
    for rule in validate.RULES:
        value = rule.value(params)
        assert eqx.is_array(value), rule.name
        assert bool(np.all(rule.test(np.asarray(value), params))), rule.name


def test_structure_is_checked_on_traced_params(params):
    jax.vmap(lambda m: validate.check_params(eqx.tree_at(lambda p: p.body.mass, params, m))
             or 0)(jnp.ones((3, 4)))
    with pytest.raises(ValueError, match=r"body\.mass: expected shape \(4,\)"):
        jax.vmap(lambda m: validate.check_params(
            eqx.tree_at(lambda p: p.body.mass, params, m)) or 0)(jnp.ones((3, 5)))


def test_bad_initial_state_kind(params):
    with pytest.raises(ValueError, match="kind must be 'walking' or 'standing'"):
        sbbw_jax.initial_state(params, "running")


@pytest.mark.parametrize("kind", ["walking", "standing"])
def test_initial_state_compiled_equals_op_by_op(params, kind):
    """`initial_state` runs as one compiled function: the same state as its operations run
    one by one, up to roundoff (float64), for both kinds."""
    compiled = sbbw_jax.initial_state(params, kind)
    with jax.disable_jit():
        eager = sbbw_jax.initial_state(params, kind)
    for a, b in zip(jax.tree_util.tree_leaves(compiled), jax.tree_util.tree_leaves(eager)):
        assert a.dtype == b.dtype and a.shape == b.shape
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    assert float(compiled.initiation) == (1.0 if kind == "standing" else 0.0)
