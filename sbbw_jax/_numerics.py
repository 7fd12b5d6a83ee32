"""Threshold functions with an exact (hard) and a smooth version, and gradient-safe helpers.

Every non-smooth element of the model (contact onset, stick/slip, joint stops, the pulse
generator's `1[.]_+`, presynaptic inhibition, tactile gating, `[.]_+` of muscle tension) goes
through `step` or `relu` here. In smooth mode the transition has width `width` (in the units of
the argument); as `width -> 0` both converge to the hard versions, which are used when
`hard=True`.
"""

import functools
import string

import jax
import jax.numpy as jnp
from jax.custom_batching import custom_vmap
from jax.custom_derivatives import SymbolicZero

from . import _xla_cpu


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


# Cephes' minimax polynomials for sin and cos on [-pi/4, pi/4] (S. L. Moshier, Cephes Math
# Library, sinf.c and sin.c), highest power first, and pi/2 split in three parts whose products
# with the quadrant number are exact (Cody-Waite reduction).
_SINCOS_COEFFICIENTS = {
    "float32": dict(
        sin=(-1.9515295891e-4, 8.3321608736e-3, -1.6666654611e-1),
        cos=(2.443315711809948e-5, -1.388731625493765e-3, 4.166664568298827e-2),
        half_pi=(1.5703125, 4.837512969970703125e-4, 7.54978995489188216e-8)),
    "float64": dict(
        sin=(1.58962301576546568060e-10, -2.50507477628578072866e-8,
             2.75573136213857245213e-6, -1.98412698295895385996e-4,
             8.33333333332211858878e-3, -1.66666666666666307295e-1),
        cos=(-1.13585365213876817300e-11, 2.08757008419747316778e-9,
             -2.75573141792967388112e-7, 2.48015872888517045348e-5,
             -1.38888888888730564116e-3, 4.16666666666665929218e-2),
        half_pi=(1.57079625129699707031e0, 7.54978941586159635335e-8,
                 5.39030285815811905290e-15)),
}


@jax.custom_jvp
def sincos(x):
    """`(cos(x), sin(x))` elementwise, float32 or float64, for |x| < 1e5 rad.

    XLA's CPU backend calls libm's scalar sin and cos once per element, and once more in every
    fused kernel that reads them; these polynomials are arithmetic that vectorizes and fuses
    (the step's rollouts run 1.1x faster in float32 and 1.4x in float64,
    docs/notes/performance.md, session 22). Error at most 2 ulp of 1 (tests/test_body.py).
    Other dtypes fall back to `jnp.cos` and `jnp.sin`.
    """
    coefficients = _SINCOS_COEFFICIENTS.get(jnp.result_type(x).name)
    if coefficients is None:
        return jnp.cos(x), jnp.sin(x)
    quadrant = jnp.round(x * (2 / jnp.pi))
    r = x
    for part in coefficients["half_pi"]:
        r = r - quadrant * part
    z = r * r

    def horner(c):
        value = c[0]
        for a in c[1:]:
            value = value * z + a
        return value

    sin_r = r + r * z * horner(coefficients["sin"])
    cos_r = 1 - 0.5 * z + z * z * horner(coefficients["cos"])
    q = quadrant.astype(jnp.int32) & 3  # x = r + q pi/2 (mod 2 pi)
    swap = (q & 1) == 1
    sin = jnp.where(swap, cos_r, sin_r)
    cos = jnp.where(swap, sin_r, cos_r)
    return jnp.where((q == 1) | (q == 2), -cos, cos), jnp.where(q >= 2, -sin, sin)


@sincos.defjvp
def _sincos_jvp(primals, tangents):
    (x,), (dx,) = primals, tangents
    cos, sin = sincos(x)
    return (cos, sin), (-sin * dx, cos * dx)


def solve3(a, b):
    """x with a x = b for a (..., 3, 3), b (..., 3, k): Cramer's rule, x = adj(a) b / det(a).

    The solution is a product and a sum, so XLA evaluates it once, in a kernel of its own. An
    unrolled Gauss-Jordan elimination (until session 23) is a chain of elementwise updates that
    XLA fuses into every kernel reading an element of its result, and evaluates again there: a
    vmapped batch spent 12 % of its step on the leg solves fused into the hub's coupling, and
    the step runs 1.1-1.2x faster with this solve (docs/notes/performance.md, session 23). No
    pivoting: for the diagonally dominant blocks of `tree_matrix`.
    """
    e = [[a[..., i, j] for j in range(3)] for i in range(3)]

    def minor(i, j):  # the cofactor of a[i, j]
        r, c = ((i + 1) % 3, (i + 2) % 3), ((j + 1) % 3, (j + 2) % 3)
        return e[r[0]][c[0]] * e[r[1]][c[1]] - e[r[0]][c[1]] * e[r[1]][c[0]]

    cof = [[minor(i, j) for j in range(3)] for i in range(3)]
    det = e[0][0] * cof[0][0] + e[0][1] * cof[0][1] + e[0][2] * cof[0][2]
    adjugate = jnp.stack([jnp.stack([cof[j][i] for j in range(3)], -1) for i in range(3)], -2)
    inverse = adjugate / det[..., None, None]
    return jnp.sum(inverse[..., :, :, None] * b[..., None, :, :], axis=-2)


def einsum(subscripts: str, *operands):
    """`jnp.einsum` for the model's tiny contractions (explicit `->` output, each index once
    per operand), as one broadcast product and one sum; under `vmap` too where XLA compiles
    loops as one function (`_xla_cpu.hoisting_enabled()`), else `jnp.einsum` there.

    For one environment each dot would be a library call and a kernel of its own per step,
    where the product and sum fuse with their neighbours, and a dot keeps XLA from compiling a
    rollout's loop as one function. In XLA's default runtime a vmapped batch runs the dot
    faster than the batched reduction (docs/notes/performance.md, v4, v11). The tangents (and
    so reverse mode's transposes) are products and sums too where loops are compiled as one
    function, so a tangent rollout's loop is as well (performance.md, sessions 9 and 14), and
    `jnp.einsum`s elsewhere. Equal to `jnp.einsum` up to roundoff (the order of summation).
    """
    return _einsum(subscripts.replace(" ", ""))(*operands)


def _product_and_sum(subscripts, *operands):
    inputs, output = subscripts.split("->")
    inputs = inputs.split(",")
    letters = list(dict.fromkeys(output + "".join(inputs)))  # output axes, then summed ones
    product = 1
    for spec, x in zip(inputs, operands, strict=True):
        order = sorted(spec, key=letters.index)
        x = jnp.transpose(jnp.asarray(x), [spec.index(c) for c in order])
        product = product * jnp.expand_dims(x, [i for i, c in enumerate(letters) if c not in spec])
    return jnp.sum(product, axis=tuple(range(len(output), len(letters))))


@functools.cache
def _einsum(subscripts):
    fused = custom_vmap(functools.partial(_product_and_sum, subscripts))
    inputs, output = subscripts.split("->")
    inputs = inputs.split(",")

    @fused.def_vmap
    def _batched(axis_size, in_batched, *operands):  # batched operands lead with the batch axis
        del axis_size
        if not any(in_batched):
            return _product_and_sum(subscripts, *operands), False
        batch = next(c for c in string.ascii_letters if c not in subscripts)
        specs = [batch + spec if b else spec for spec, b in zip(inputs, in_batched)]
        batched = ",".join(specs) + "->" + batch + output
        if _xla_cpu.hoisting_enabled():  # a dot would keep XLA from hoisting the loop
            return _product_and_sum(batched, *operands), True
        return jnp.einsum(batched, *operands), True

    @jax.custom_jvp
    def contract(*operands):
        return fused(*operands)

    @functools.partial(contract.defjvp, symbolic_zeros=True)
    def _jvp(primals, tangents):  # linear in each operand
        out = fused(*primals)
        tangent = jnp.zeros_like(out)
        for i, t in enumerate(tangents):
            if not isinstance(t, SymbolicZero):
                # The tangent first, contracted left to right: every intermediate is linear in
                # it, so no product of primals alone is left for XLA to move into the forward
                # loop (a dot there keeps that loop from being compiled as one function).
                others = [j for j in range(len(primals)) if j != i]
                spec = ",".join([inputs[i]] + [inputs[j] for j in others]) + "->" + output
                operands = [t, *[primals[j] for j in others]]
                tangent = tangent + (_product_and_sum(spec, *operands)
                                     if _xla_cpu.hoisting_enabled()
                                     else jnp.einsum(spec, *operands, optimize=False))
        return out, tangent

    return contract
