"""The plant's mass form: the closed-form velocity Jacobian, and the fused contractions."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import sbbw_jax
from sbbw_jax import _numerics as nx
from sbbw_jax import body, contact
from sbbw_jax.dynamics import HeldInputs, mass_form
from sbbw_jax.step import step

SEGMENT_JACOBIAN = np.vstack([np.eye(2, 9), body.ANGLE_JACOBIAN])  # d u / d q


@pytest.mark.parametrize("hard", [True, False])
@pytest.mark.parametrize("kind", ["walking", "standing"])
def test_velocity_jacobian_matches_forward_mode(params, hard, kind):
    """d rhs / d u by the chain rule equals forward-mode autodiff of the whole rhs, at states
    along 0.4 s of a rollout (contact sticking and slipping, muscles, joint stops)."""
    params = sbbw_jax.with_config(params, hard=hard)
    state = sbbw_jax.initial_state(params, kind)
    advance = jax.jit(lambda s: jax.lax.fori_loop(0, 100, lambda _, s: step(params, s)[0], s))
    for _ in range(8):
        plant, sm, cfg = state.plant, params.smoothing, params.config
        kin = body.kinematics(params.body, plant.q, plant.qd)
        anchors = contact.update_anchors(params.contact, sm, cfg.hard, state.contact.anchor,
                                         kin.position[7:], kin.velocity[7:])
        held = HeldInputs(jnp.full((2, 9), 0.05), state.previous_estimate, anchors,
                          jnp.asarray(3.0))

        def form(qd):
            return mass_form(0.0, eqx.tree_at(lambda y: y.qd, plant, qd), (params, held))[0]

        # d rhs / d qd = (d rhs / d u) (d u / d qd), u the segment coordinates.
        closed_form = form(plant.qd).rhs_rate.dense() @ SEGMENT_JACOBIAN
        forward = jax.jacfwd(lambda qd: form(qd).rhs)(plant.qd)
        np.testing.assert_allclose(closed_form, forward, rtol=1e-12,
                                   atol=1e-12 * float(jnp.abs(forward).max()))
        state = advance(state)


def test_einsum_matches_jnp_einsum_with_vmap_and_gradients():
    rng = np.random.default_rng(0)
    a, b, c = (jnp.asarray(rng.normal(size=s)) for s in [(4, 2, 9), (2, 4, 2), (4, 2, 9)])
    spec = "pbq,apb,par->qr"
    np.testing.assert_allclose(nx.einsum(spec, a, b, c), jnp.einsum(spec, a, b, c), rtol=1e-13)
    batch = jnp.stack([b, 2 * b])
    np.testing.assert_allclose(jax.vmap(lambda x: nx.einsum(spec, a, x, c))(batch),
                               jnp.einsum("pbq,napb,par->nqr", a, batch, c), rtol=1e-13)

    def loss(f):
        return lambda x, y: jnp.sum(jnp.sin(f(spec, a, x, y)))

    for got, want in zip(jax.grad(loss(nx.einsum), (0, 1))(b, c),
                         jax.grad(loss(jnp.einsum), (0, 1))(b, c)):
        np.testing.assert_allclose(got, want, rtol=1e-12)
    np.testing.assert_allclose(jax.vmap(jax.grad(loss(nx.einsum)))(batch, jnp.stack([c, c])),
                               jax.vmap(jax.grad(loss(jnp.einsum)))(batch, jnp.stack([c, c])),
                               rtol=1e-12)


def test_einsum_tangents_match_jnp_einsum():
    rng = np.random.default_rng(1)
    a, b, c = (jnp.asarray(rng.normal(size=s)) for s in [(4, 2, 9), (2, 4, 2), (4, 2, 9)])
    tb, tc = jnp.asarray(rng.normal(size=(2, 4, 2))), jnp.asarray(rng.normal(size=(4, 2, 9)))
    spec = "pbq,apb,par->qr"
    want = jax.jvp(lambda x, y: jnp.einsum(spec, a, x, y), (b, c), (tb, tc))[1]
    got = jax.jvp(lambda x, y: nx.einsum(spec, a, x, y), (b, c), (tb, tc))[1]
    np.testing.assert_allclose(got, want, rtol=1e-12)
