"""Bad parameters give errors that name the field and the allowed range."""

import equinox as eqx
import jax.numpy as jnp
import pytest

import sbbw_jax

CASES = [
    (lambda p: eqx.tree_at(lambda p: p.body.mass, p, p.body.mass.at[2].set(-1.0)),
     r"body.mass must be > 0"),
    (lambda p: eqx.tree_at(lambda p: p.body.inertia, p, p.body.inertia.at[0].set(0.0)),
     r"body.inertia must be > 0"),
    (lambda p: eqx.tree_at(lambda p: p.contact.k_y, p, jnp.asarray(-5.0)),
     r"contact.k_y must be > 0"),
    (lambda p: eqx.tree_at(lambda p: p.muscles.b_pass, p, p.muscles.b_pass.at[0].set(-1.0)),
     r"muscles.b_pass must be >= 0"),
    (lambda p: sbbw_jax.with_config(p, dt=0.02),
     r"config.dt = 0.02 s is too large for contact.k_y"),
    (lambda p: eqx.tree_at(lambda p: p.contact.mu_k, p, jnp.asarray(2.0)),
     r"contact.mu_k must be <= contact.mu_s"),
    (lambda p: eqx.tree_at(lambda p: p.delays.cortical, p, jnp.asarray(0.5)),
     r"delays.cortical must be <= config.max_delay"),
    (lambda p: eqx.tree_at(lambda p: p.contact.ground_x, p, jnp.asarray([1.0, 0.0])),
     r"contact.ground_x must be strictly increasing"),
    (lambda p: eqx.tree_at(lambda p: p.muscles.k_pass, p, p.muscles.k_pass.at[3].set(jnp.nan)),
     r"muscles.k_pass must be finite"),
]


@pytest.mark.parametrize("corrupt, message", CASES)
def test_bad_parameters_are_refused_with_the_field_named(params, corrupt, message):
    bad = corrupt(params)
    with pytest.raises(ValueError, match=message):
        sbbw_jax.simulate(bad, sbbw_jax.initial_state(params), 0.01)


def test_bad_initial_state_kind(params):
    with pytest.raises(ValueError, match="kind must be 'walking' or 'standing'"):
        sbbw_jax.initial_state(params, "running")


def test_bad_drive_shape(params):
    drive = sbbw_jax.Drive(push_force=jnp.zeros(7), muscle_command=jnp.zeros((7, 2, 9)))
    with pytest.raises(ValueError, match=r"push_force \(20,\)"):
        sbbw_jax.simulate(params, sbbw_jax.initial_state(params), 0.01, drive)
