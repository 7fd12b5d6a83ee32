"""Reverse-mode gradients of rollouts (float64, smooth mode): against central finite
differences, finite through a walk, and finite under random valid perturbations (hypothesis).

Every check differentiates one compiled function, `loss_and_gradient`: a `SECONDS` rollout's
loss, a weighted sum over samples, with the parameters, the start state and the sample weights
as arguments. The reverse-mode compile (40-60 s on a 2-core machine, the suite's largest single
cost) then happens once per `Config`: the central differences check the exact derivative
(`contact_mode_gradient="exact"`), the other checks the default, with the contact mode held;
the finite differences reuse `simulate`'s compiled rollout.
"""

import operator

import equinox as eqx
import hypothesis.extra.numpy as hnp
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sbbw_jax
from sbbw_jax import analysis, validate
from sbbw_jax.constants import STATUS_FELL, STATUS_NONFINITE, STATUS_OK
from sbbw_jax.simulate import _strongly_typed, n_steps_for

SECONDS = 1.0  # every rollout here; each test chooses its samples with the loss weights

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


def weighted_loss(trajectory, weights):
    """sum_t weights_t (x_hip + trunk pitch + 1e-3 mean tension [N] + 0.1 mean of the joint
    angles) over the samples t of `trajectory`; `weights` shape (n_steps,)."""
    q = trajectory.q
    per_sample = (q[:, 0] + q[:, 2] + 1e-3 * jnp.mean(trajectory.tension, axis=(1, 2))
                  + 0.1 * jnp.mean(q[:, 3:], axis=1))
    return jnp.sum(weights * per_sample)


@eqx.filter_jit
def _loss_and_gradient(params, state, weights):
    def loss(p):
        trajectory = sbbw_jax.simulate(p, state, SECONDS)
        return weighted_loss(trajectory, weights), trajectory

    return eqx.filter_value_and_grad(loss, has_aux=True)(params)


def loss_and_gradient(params, state, weights):
    """((loss, trajectory), gradient with respect to every inexact leaf of `params`) of the
    `SECONDS` rollout from `state`; one compile for every call in this module."""
    return _loss_and_gradient(*_strongly_typed((params, state, weights)))


def window(params, seconds):
    """Loss weights: the mean over the first `seconds`, plus its last sample once more."""
    n_total = n_steps_for(params, SECONDS)
    n = n_steps_for(params, seconds)
    weights = jnp.zeros(n_total).at[:n].set(1.0 / n)
    return weights.at[n - 1].add(1.0)


@pytest.fixture(scope="module")
def gradient_case(smooth_params):
    # Standing start with the initiation pulse: every selected parameter acts within 0.2 s
    # (the cerebellar loop's 60-80 ms delay included). eps = 10 (contact gate 1 cm, force
    # width 10 N): at eps = 1 the smoothed model is still so sharp that central differences
    # only approach the exact gradient below h = 1e-7, where round-off takes over.
    # The exact derivative: with the contact mode held (the default) W_PG[SO, THR]'s
    # gradient differs from the central differences by 8e-4 (relative), a point's slipping
    # weight being in transition at this width.
    params = eqx.tree_at(lambda p: (p.motor.tonic, p.smoothing.eps),
                         sbbw_jax.with_config(smooth_params, contact_mode_gradient="exact"),
                         (jnp.zeros(9).at[4:6].set(0.05), jnp.asarray(10.0)))
    return params, sbbw_jax.initial_state(params, "standing"), window(params, 0.2)


def test_gradient_matches_central_differences(gradient_case):
    """The loss reads the first 0.2 s of the rollout (where central differences still see a
    smooth function), so every later sample's cotangent is zero."""
    params, state, weights = gradient_case
    _, grad = loss_and_gradient(params, state, weights)
    grad, values = _get(grad), _get(params)

    def f(v):
        return weighted_loss(sbbw_jax.simulate(_with_values(params, v), state, SECONDS), weights)

    for i, (name, _, _) in enumerate(SELECTED):
        h = 1e-6 * max(1.0, abs(float(values[i])))
        fd = (f(values.at[i].add(h)) - f(values.at[i].add(-h))) / (2 * h)
        assert abs(grad[i]) > 1e-9, name  # the parameter acts on the loss
        np.testing.assert_allclose(grad[i], fd, rtol=1e-4, err_msg=name)


def test_checkpointed_chunks_give_the_plain_scans_loss_and_gradient(gradient_case):
    """With `checkpoint_every` 600 the 2000-step rollout runs as three `jax.checkpoint` chunks
    and a 200-step remainder; the default (20000) runs it as one plain scan. The loss reads
    every sample, so cotangents cross each chunk boundary. The reverse passes recompute each
    step's contact and plant update (`step._recomputed`) in code compiled apart from the
    forward's and again inside each chunk's recomputation, so the two gradients agree to
    roundoff amplified over the 2000 steps (2.7e-8 of the largest entry measured, 1.2e-9
    before those recomputations), not bit for bit; a cotangent lost at a chunk boundary
    would move the entries by a good fraction of the largest."""
    params, state, _ = gradient_case
    n = n_steps_for(params, SECONDS)
    assert params.config.checkpoint_every >= n > 600
    weights = jnp.full(n, 1.0 / n)
    (loss, trajectory), grad = loss_and_gradient(params, state, weights)
    chunked = sbbw_jax.with_config(params, checkpoint_every=600)
    (loss_c, trajectory_c), grad_c = loss_and_gradient(chunked, state, weights)
    np.testing.assert_allclose(trajectory_c.q, trajectory.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(loss_c, loss, rtol=1e-12)
    leaves, leaves_c = jax.tree_util.tree_leaves(grad), jax.tree_util.tree_leaves(grad_c)
    scale = max(float(jnp.max(jnp.abs(g))) for g in leaves)
    assert scale > 0
    for g, g_c in zip(leaves, leaves_c, strict=True):
        np.testing.assert_allclose(g_c, g, rtol=0, atol=1e-7 * scale)


def test_gradient_through_a_fall_is_finite_and_reaches_every_selected_parameter(smooth_params):
    """The paper's smooth model from its walking start falls within the horizon: the loss
    reads every sample, before and after the freeze."""
    state = sbbw_jax.initial_state(smooth_params)
    n = n_steps_for(smooth_params, SECONDS)
    (_, trajectory), grad = loss_and_gradient(smooth_params, state, jnp.full(n, 1.0 / n))
    assert int(trajectory.status[-1]) == STATUS_FELL
    assert all(bool(jnp.all(jnp.isfinite(g))) for g in jax.tree_util.tree_leaves(grad))
    assert np.all(np.abs(np.asarray(_get(grad))) > 1e-9)


def test_gradient_through_the_calibrated_walk_stays_bounded(smooth_params):
    """1 s of the shipped walk in smooth mode at its own eps (0.3) from its walking start, the
    loss reading every sample: the largest gradient entry is about 6. Differentiated through
    the smoothed stick-slip decision (before the contact mode was held in derivatives,
    `sbbw_jax.contact`) it was 6e19: a foot point in transition multiplied the tangent by up to
    10 a step. The walk runs with the module's config, so the compiled gradient is reused:
    `speed_mode` only sets the start, and `slip_anchor` is the default's (Eq. 13's touch-down
    anchor; the set was fitted with "force_matched", and under this one it walks 7 s)."""
    walk = analysis.smooth(sbbw_jax.load_params("walk"), 0.3)
    state = sbbw_jax.initial_state(walk)  # its planted start
    walk = sbbw_jax.with_config(walk, speed_mode=smooth_params.config.speed_mode,
                                slip_anchor=smooth_params.config.slip_anchor)
    assert walk.config == smooth_params.config
    n = n_steps_for(walk, SECONDS)
    (_, trajectory), grad = loss_and_gradient(walk, state, jnp.full(n, 1.0 / n))
    assert int(trajectory.status[-1]) == STATUS_OK
    largest = max(float(jnp.max(jnp.abs(g))) for g in jax.tree_util.tree_leaves(grad))
    assert 0.1 < largest < 1e3


# ---------------------------------------------------------------------------------------
# Random valid perturbations: each example scales a handful of parameter groups elementwise by
# factors in [0.7, 1.3] (+-30 %), perturbs the initial joint angles (+-0.05 rad, kept inside
# the joint range) and speeds (+-30 %), checks the perturbed parameters are valid
# (`check_params`), then runs the rollout and its gradient. Properties: no exception; every
# output finite or the trajectory's status is not ok; the gradient finite unless the status is
# non-finite.

GROUPS = ("body.mass", "muscles.k_pass", "contact.k_y", "contact.b_y", "cerebellum.gk",
          "pattern.intensity", "pattern.frequency", "reflex.weights", "motor.tonic")


@pytest.fixture(scope="module")
def base(smooth_params):
    return eqx.tree_at(lambda p: p.motor.tonic, smooth_params, jnp.full(9, 0.002))  # non-zero


def _getters():
    return [operator.attrgetter(path) for path in GROUPS]


def perturbed(base, scales, dtheta, speed_scale):
    """`base` with each group times its scales, initial angles + dtheta, speeds scaled."""
    getters = _getters()
    p = eqx.tree_at(lambda p: [g(p) for g in getters], base,
                    [g(base) * s for g, s in zip(getters, scales, strict=True)])
    limits = p.joint_limits
    angles = jnp.clip(p.initial.walking_angles + dtheta, limits.lower, limits.upper)
    return eqx.tree_at(lambda p: (p.initial.walking_angles, p.initial.walking_speeds), p,
                       (angles, p.initial.walking_speeds * speed_scale))


def _scales(base):
    shapes = [np.shape(g(base)) for g in _getters()]
    factor = st.floats(0.7, 1.3, allow_nan=False)
    return st.tuples(*[hnp.arrays(np.float64, s, elements=factor) for s in shapes])


EXAMPLES = settings(max_examples=12, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])


@pytest.mark.slow
@EXAMPLES
@given(data=st.data())
def test_random_valid_perturbations_give_finite_outputs_or_an_honest_status(base, data):
    scales = data.draw(_scales(base), label="scales")
    dtheta = data.draw(hnp.arrays(np.float64, (2, 3), elements=st.floats(-0.05, 0.05)),
                       label="dtheta")
    speed_scale = data.draw(hnp.arrays(np.float64, (2, 3), elements=st.floats(0.7, 1.3)),
                            label="speed_scale")
    p = perturbed(base, [jnp.asarray(s) for s in scales], jnp.asarray(dtheta),
                  jnp.asarray(speed_scale))
    validate.check_params(p)
    n = n_steps_for(p, SECONDS)
    (value, out), grad = loss_and_gradient(p, sbbw_jax.initial_state(p), jnp.full(n, 1.0 / n))
    status = int(out.status[-1])
    finite = all(bool(jnp.all(jnp.isfinite(x))) for x in jax.tree_util.tree_leaves(out))
    assert finite or status != STATUS_OK, "non-finite outputs reported as ok"
    if status == STATUS_OK:
        assert np.isfinite(float(value))
    if status != STATUS_NONFINITE:
        for path, g in zip(GROUPS, _getters(), strict=True):
            assert bool(jnp.all(jnp.isfinite(g(grad)))), f"non-finite gradient for {path}"
