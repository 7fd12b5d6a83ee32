"""Other JAX code using the public `step` and `simulate`, as `docs/howto/use-the-step.md` shows:
a custom drive (a push schedule), a user-defined cost differentiated through a user loop, and
a vmap over a user parameter grid. Only names exported by `sbbw_jax` are used."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import sbbw_jax as sj

N_STEPS = 60  # 30 ms at dt 0.5 ms: short, but past the 10-20 ms motor delays
PUSH_FROM = 20


def push_schedule(newtons):
    """A user's drive: `newtons` at the trunk COM from step PUSH_FROM on, no muscle input.

    Every leaf has the time axis, so `lax.scan` can slice one `Drive` per step.
    """
    return sj.Drive(push_force=jnp.where(jnp.arange(N_STEPS) >= PUSH_FROM, newtons, 0.0),
                    muscle_command=jnp.zeros((N_STEPS, 2, 9)))


def my_rollout(params, drive):
    """A user's own loop over `sj.step`: returns the COM path and the trunk pitch."""
    def tick(state, drive_t):
        state, out = sj.step(params, state, drive_t)
        return state, (out.com, out.q[2])

    _, (com, pitch) = jax.lax.scan(tick, sj.initial_state(params), drive)
    return com, pitch


def test_custom_drive_through_simulate(params):
    seconds = N_STEPS * params.config.dt
    quiet = sj.simulate(params, sj.initial_state(params), seconds, push_schedule(0.0))
    pushed = sj.simulate(params, sj.initial_state(params), seconds, push_schedule(200.0))
    # The push acts from step PUSH_FROM: identical before, the COM faster forward after.
    np.testing.assert_array_equal(quiet.q[:PUSH_FROM + 1], pushed.q[:PUSH_FROM + 1])
    assert pushed.com_velocity[-1, 0] > quiet.com_velocity[-1, 0] + 0.01


def test_vmap_a_user_loop_over_a_user_grid(params):
    etas = jnp.asarray([params.pattern.intensity, 0.8, 1.6])
    grid = jax.vmap(lambda eta: eqx.tree_at(lambda p: p.pattern.intensity, params, eta))(etas)
    com, pitch = jax.jit(jax.vmap(my_rollout, in_axes=(0, None)))(grid, push_schedule(50.0))
    assert com.shape == (3, N_STEPS, 2) and pitch.shape == (3, N_STEPS)
    # Member 0 is the base model: the user loop equals `simulate`.
    seconds = N_STEPS * params.config.dt
    reference = sj.simulate(params, sj.initial_state(params), seconds, push_schedule(50.0))
    np.testing.assert_allclose(com[0], reference.com, rtol=0, atol=1e-12)
    assert not np.allclose(com[1], com[2])  # the intensity changes the gait


def test_differentiate_a_user_cost(smooth_params):
    def cost(theta):
        newtons, k_y = theta
        p = eqx.tree_at(lambda p: p.contact.k_y, smooth_params, k_y)
        com, pitch = my_rollout(p, push_schedule(newtons))
        return -com[-1, 0] + jnp.mean(pitch**2)

    theta = jnp.asarray([50.0, float(smooth_params.contact.k_y)])
    value_and_grad = jax.jit(jax.value_and_grad(cost))
    _, grad = value_and_grad(theta)
    assert np.all(np.isfinite(grad)) and grad[0] < 0  # pushing forward lowers the cost
    # Central difference in the push (same compiled function): the gradient is the slope.
    h = 1.0
    slope = (value_and_grad(theta.at[0].add(h))[0]
             - value_and_grad(theta.at[0].add(-h))[0]) / (2 * h)
    assert float(grad[0]) == pytest.approx(float(slope), rel=1e-3)
