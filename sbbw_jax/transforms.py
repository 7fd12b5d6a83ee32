"""Bijective maps from unconstrained values to bounded parameters (after `jaxley.optimize`).

A fitted parameter `x` with bounds is optimized as an unconstrained `theta`:

- `Identity`: x = theta (no bounds).
- `Sigmoid(lower, upper)`: x = lower + (upper - lower) sigmoid(theta), lower < x < upper.
- `Softplus(lower)`: x = lower + softplus(theta), x > lower.
- `NegSoftplus(upper)`: x = upper - softplus(theta), x < upper.

Each has `forward(theta) -> x` and its exact inverse `inverse(x) -> theta` (written in the
numerically stable forms, so the round trip holds to a few ulp). Bounds are arrays that
broadcast against the parameter, so one transform can bound each element differently.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike


def _a(x) -> Array:
    return jnp.asarray(x, dtype=jnp.result_type(float))


class Transform(eqx.Module):
    """A bijection from R to a parameter's allowed interval."""

    def forward(self, theta: ArrayLike) -> Array:
        raise NotImplementedError

    def inverse(self, x: ArrayLike) -> Array:
        raise NotImplementedError

    def clip(self, x: ArrayLike) -> Array:
        """`x` clipped into the closed interval (removes rounding overshoot at the bounds)."""
        return _a(x)


class Identity(Transform):
    """x = theta."""

    def forward(self, theta):
        return _a(theta)

    def inverse(self, x):
        return _a(x)


class Sigmoid(Transform):
    """x = lower + (upper - lower) sigmoid(theta), for lower < x < upper."""

    lower: Array
    upper: Array

    def __init__(self, lower, upper):
        self.lower, self.upper = _a(lower), _a(upper)

    def forward(self, theta):
        return self.lower + (self.upper - self.lower) * jax.nn.sigmoid(_a(theta))

    def inverse(self, x):
        p = (_a(x) - self.lower) / (self.upper - self.lower)
        return jnp.log(p) - jnp.log1p(-p)

    def clip(self, x):
        return jnp.clip(_a(x), self.lower, self.upper)


def _inverse_softplus(y):
    """log(exp(y) - 1) for y > 0, written as y + log(1 - exp(-y)) (no overflow)."""
    return y + jnp.log(-jnp.expm1(-y))


class Softplus(Transform):
    """x = lower + softplus(theta), for x > lower."""

    lower: Array

    def __init__(self, lower):
        self.lower = _a(lower)

    def forward(self, theta):
        return self.lower + jax.nn.softplus(_a(theta))

    def inverse(self, x):
        return _inverse_softplus(_a(x) - self.lower)

    def clip(self, x):
        return jnp.maximum(_a(x), self.lower)


class NegSoftplus(Transform):
    """x = upper - softplus(theta), for x < upper."""

    upper: Array

    def __init__(self, upper):
        self.upper = _a(upper)

    def forward(self, theta):
        return self.upper - jax.nn.softplus(_a(theta))

    def inverse(self, x):
        return _inverse_softplus(self.upper - _a(x))

    def clip(self, x):
        return jnp.minimum(_a(x), self.upper)


def make_transform(lower=None, upper=None) -> Transform:
    """The transform for optional bounds: none -> `Identity`, both -> `Sigmoid`, lower only ->
    `Softplus`, upper only -> `NegSoftplus`.

    **Raises:** `ValueError` if any `lower >= upper`.
    """
    if lower is None and upper is None:
        return Identity()
    if lower is None:
        return NegSoftplus(upper)
    if upper is None:
        return Softplus(lower)
    if not bool(jnp.all(_a(lower) < _a(upper))):
        raise ValueError(f"bounds need lower < upper, got lower={lower}, upper={upper}")
    return Sigmoid(lower, upper)


def inside(transform: Transform, x) -> Array:
    """Elementwise: is `x` strictly inside the transform's interval (where `inverse` is finite)?"""
    x = _a(x)
    ok = jnp.isfinite(x)
    if isinstance(transform, (Sigmoid, Softplus)):
        ok = ok & (x > transform.lower)
    if isinstance(transform, (Sigmoid, NegSoftplus)):
        ok = ok & (x < transform.upper)
    return ok
