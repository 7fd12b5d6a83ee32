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
    """`x` where finite else `fallback`, elementwise.

    This repairs values, not gradients: if `x` came from a computation that overflowed, its
    backward pass still multiplies a zero cotangent by an infinite partial (0 * inf = NaN).
    Guard the *input* of such a computation instead (the double-where of `safe_sqrt`,
    `safe_norm`, `safe_divide`).
    """
    ok = jnp.isfinite(x)
    return jnp.where(ok, x, fallback)


# Double-where helpers: the inner `where` feeds the risky operation a harmless input where it
# would be singular, so its derivative there is finite and the outer `where`'s zero cotangent
# stays zero (optax `safe_norm`, brax `math.safe_norm`).


def safe_sqrt(x):
    """`sqrt(x)` for x >= 0, with gradient 0 (not inf or NaN) at x = 0; 0 for x <= 0."""
    positive = x > 0
    return jnp.where(positive, jnp.sqrt(jnp.where(positive, x, 1.0)), 0.0)


def safe_norm(x, axis=-1):
    """Euclidean norm along `axis`, with gradient 0 (not NaN) at x = 0."""
    return safe_sqrt(jnp.sum(x * x, axis=axis))


def safe_divide(numerator, denominator, fallback=0.0):
    """`numerator / denominator`, `fallback` where the denominator is 0 (finite gradients)."""
    nonzero = denominator != 0
    return jnp.where(nonzero, numerator / jnp.where(nonzero, denominator, 1.0), fallback)
