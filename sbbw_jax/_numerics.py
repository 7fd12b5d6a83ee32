"""Threshold functions with an exact (hard) and a smooth version, and gradient-safe helpers.

Every non-smooth element of the model (contact onset, stick/slip, joint stops, the pulse
generator's `1[.]_+`, presynaptic inhibition, tactile gating, `[.]_+` of muscle tension) goes
through `step` or `relu` here. In smooth mode the transition has width `width` (in the units of
the argument); as `width -> 0` both converge to the hard versions, which are used when
`hard=True`.
"""

import jax
import jax.numpy as jnp


def step(x, width, hard: bool):
    """Heaviside `1[x]_+` (1 where x > 0), or its logistic smoothing of width `width`."""
    if hard:
        return (x > 0).astype(x.dtype)
    return jax.nn.sigmoid(x / width)


def relu(x, width, hard: bool):
    """`[x]_+`, or `width * softplus(x / width)` (error at most `0.69 * width`)."""
    if hard:
        return jnp.maximum(x, 0.0)
    return width * jax.nn.softplus(x / width)


def sign(x, width, hard: bool):
    """`sgn(x)`, or `tanh(x / width)`."""
    if hard:
        return jnp.sign(x)
    return jnp.tanh(x / width)


def minimum(x, bound, width, hard: bool):
    """`min(x, bound)` built on `relu` so it smooths the same way."""
    return bound - relu(bound - x, width, hard)


def where_finite(x, fallback):
    """`x` where finite else `fallback`, elementwise (double-where safe for gradients)."""
    ok = jnp.isfinite(x)
    return jnp.where(ok, jnp.where(ok, x, 0.0), fallback)
