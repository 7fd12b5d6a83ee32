"""Shared test helpers."""

import equinox as eqx
import jax
import jax.numpy as jnp

import sbbw_jax


def airborne(params, state, height=1.5, qd=None):
    """`state` lifted so the feet are far above the ground, with optional speeds `qd`."""
    plant = state.plant
    q = plant.q.at[1].add(height)
    plant = eqx.tree_at(lambda p: (p.q, p.qd), plant, (q, plant.qd if qd is None else qd))
    return eqx.tree_at(lambda s: s.plant, state, plant)


SWING_SPEEDS = jnp.asarray([0.3, -0.2, 0.5, 2.0, -3.0, 1.5, -1.0, 2.5, -2.0])


def total_energy(params, trajectory):
    """Mechanical energy [J] along a trajectory (time axis first)."""
    return jax.vmap(lambda q, qd: sbbw_jax.body.mechanical_energy(params.body, q, qd))(
        trajectory.q, trajectory.qd)
