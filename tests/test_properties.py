"""Property-based tests (hypothesis): random valid perturbations never crash or mislead.

Each example scales a handful of parameter groups elementwise by factors in [0.7, 1.3] (+-30 %),
perturbs the initial joint angles (+-0.05 rad, kept inside the joint range) and speeds
(+-30 %), checks the perturbed parameters are valid (`check_params`), then runs a 0.1 s
smooth-threshold rollout and its gradient with respect to every scale factor. Properties: no
exception; every output finite or the trajectory's status is not ok; the gradient finite
unless the status is non-finite. One jitted function serves every example (one compile).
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

import sbbw_jax as sj
from sbbw_jax import validate
from sbbw_jax.constants import STATUS_NONFINITE, STATUS_OK
from sbbw_jax.simulate import drive_sequence, n_steps_for, rollout

GROUPS = ("body.mass", "muscles.k_pass", "contact.k_y", "contact.b_y", "cerebellum.gk",
          "pattern.intensity", "pattern.frequency", "reflex.weights", "motor.tonic")
SECONDS = 0.1


@pytest.fixture(scope="module")
def base():
    params = sj.with_config(sj.paper_params(), hard=False)
    return eqx.tree_at(lambda p: p.motor.tonic, params, jnp.full(9, 0.002))  # non-zero tonic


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


@pytest.fixture(scope="module")
def run(base):
    n = n_steps_for(base, SECONDS)

    @jax.jit
    def value_outputs_and_grad(scales, dtheta, speed_scale):
        def loss(scales):
            p = perturbed(base, scales, dtheta, speed_scale)
            state = sj.initial_state(p)
            _, out = rollout(p, state, drive_sequence(None, n, state.t.dtype), n)
            value = out.com[-1, 0] + jnp.mean(out.q[:, 3:] ** 2) + 1e-4 * jnp.mean(out.tension)
            return value, out

        (value, out), grad = jax.value_and_grad(loss, has_aux=True)(scales)
        return value, out, grad

    return value_outputs_and_grad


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
def test_random_valid_perturbations_give_finite_outputs_or_an_honest_status(base, run, data):
    scales = data.draw(_scales(base), label="scales")
    dtheta = data.draw(hnp.arrays(np.float64, (2, 3), elements=st.floats(-0.05, 0.05)),
                       label="dtheta")
    speed_scale = data.draw(hnp.arrays(np.float64, (2, 3), elements=st.floats(0.7, 1.3)),
                            label="speed_scale")
    validate.check_params(perturbed(base, [jnp.asarray(s) for s in scales],
                                    jnp.asarray(dtheta), jnp.asarray(speed_scale)))
    value, out, grad = run(tuple(jnp.asarray(s) for s in scales), jnp.asarray(dtheta),
                           jnp.asarray(speed_scale))
    status = int(out.status[-1])
    finite = all(bool(jnp.all(jnp.isfinite(x))) for x in jax.tree_util.tree_leaves(out))
    assert finite or status != STATUS_OK, "non-finite outputs reported as ok"
    if status == STATUS_OK:
        assert np.isfinite(float(value))
    if status != STATUS_NONFINITE:
        for path, g in zip(GROUPS, grad, strict=True):
            assert bool(jnp.all(jnp.isfinite(g))), f"non-finite gradient for {path}"


def test_the_unperturbed_model_walks_the_first_tenth_of_a_second(base, run):
    ones = tuple(jnp.ones(np.shape(g(base))) for g in _getters())
    value, out, grad = run(ones, jnp.zeros((2, 3)), jnp.ones((2, 3)))
    assert int(out.status[-1]) == STATUS_OK
    assert any(bool(jnp.any(g != 0)) for g in grad)  # the gradient reaches the parameters


# ---------------------------------------------------------------------------------------
# Gradients at the kinks: exactly at the thresholds, through the stick-slip decision and
# through the freeze after a fall.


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
