"""Gradients of rollouts (float64, smooth mode) against central finite differences."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import sbbw_jax

# (description, getter) of the parameters checked: W_PG entries, phases, widths, thresholds,
# cerebellar gains and filter constants, the COM reference and a tonic drive.
SELECTED = [  # (name, leaf, index into the leaf)
    ("W_PG[GM, LOA]", lambda p: p.pattern.synergy, (1, 1)),
    ("W_PG[VA, REG]", lambda p: p.pattern.synergy, (2, 0)),
    ("W_PG[SO, THR]", lambda p: p.pattern.synergy, (5, 3)),
    ("phi_LOA", lambda p: p.pattern.phase, 1),
    ("w_THR", lambda p: p.pattern.width, 3),
    ("theta_th knee", lambda p: p.reflex.threshold, 1),
    ("gk1", lambda p: p.cerebellum.gk, 0),
    ("gk2", lambda p: p.cerebellum.gk, 1),
    ("I2 trunk", lambda p: p.cerebellum.i2, 1),
    ("F2 trunk", lambda p: p.cerebellum.f2, 1),
    ("x_com_ref", lambda p: p.cerebellum.reference, 0),
    ("eta_PG", lambda p: p.pattern.intensity, ()),
]


def _get(params):
    return jnp.stack([leaf(params)[index] for _, leaf, index in SELECTED])


def _with_values(params, values):
    for i, (_, leaf, index) in enumerate(SELECTED):
        params = eqx.tree_at(leaf, params, leaf(params).at[index].set(values[i]))
    return params


def _loss(params, state, seconds):
    def loss(values):
        traj = sbbw_jax.simulate(_with_values(params, values), state, seconds)
        return (traj.q[-1, 0] + traj.q[-1, 2] + 1e-3 * jnp.mean(traj.tension)
                + 0.1 * jnp.mean(traj.q[:, 3:]))
    return loss


@pytest.fixture(scope="module")
def gradient_case(smooth_params):
    # Standing start with the initiation pulse: every selected parameter acts within 0.2 s
    # (the cerebellar loop's 60-80 ms delay included). eps = 10 (contact gate 1 cm, force
    # width 10 N): at eps = 1 the smoothed model is still so sharp that central differences
    # only approach the exact gradient below h = 1e-7, where round-off takes over.
    params = eqx.tree_at(lambda p: (p.motor.tonic, p.smoothing.eps), smooth_params,
                         (jnp.zeros(9).at[4:6].set(0.05), jnp.asarray(10.0)))
    state = sbbw_jax.initial_state(params, "standing")
    values = _get(params)
    return _loss(params, state, 0.2), values


def test_gradient_matches_central_differences(gradient_case):
    loss, values = gradient_case
    grad = np.asarray(jax.grad(loss)(values))
    f = jax.jit(loss)
    for i, (name, _, _) in enumerate(SELECTED):
        h = 1e-6 * max(1.0, abs(float(values[i])))
        fd = (f(values.at[i].add(h)) - f(values.at[i].add(-h))) / (2 * h)
        assert abs(grad[i]) > 1e-9, name  # the parameter acts on the loss
        np.testing.assert_allclose(grad[i], fd, rtol=1e-4, err_msg=name)


@pytest.mark.slow
def test_gradient_of_a_5_second_rollout_is_finite(smooth_params):
    state = sbbw_jax.initial_state(smooth_params)
    values = _get(smooth_params)
    grad = jax.grad(_loss(smooth_params, state, 5.0))(values)
    assert np.all(np.isfinite(np.asarray(grad)))
