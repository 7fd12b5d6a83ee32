"""9 x 9 matrices of the body's tree in segment coordinates, and their block solve.

In segment coordinates u = (hip x, hip y, trunk angle | thigh, shank, foot of the right leg |
of the left leg) (`body.segment_coordinates`) every point of a leg moves with the hip and its
own leg's segments only, so the mass matrix, the force Jacobians and the joint damping (which
ties a thigh to the trunk) never couple one leg with the other: each matrix is a 3 x 3 hub
block (hip and trunk), a hub-leg and a leg-hub block per leg and a 3 x 3 block per leg.
`TreeMatrix.solve` eliminates the legs first (a Schur complement onto the hub), which costs a
few 3 x 3 solves instead of one 9 x 9.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
from jaxtyping import Array, Float

from . import _numerics as nx


class TreeMatrix(eqx.Module):
    """The nonzero blocks of a 9 x 9 matrix over segment coordinates (module docstring)."""

    hub: Float[Array, "3 3"]  # rows and columns (hip x, hip y, trunk)
    hub_leg: Float[Array, "2 3 3"]  # [leg]: hub rows, that leg's columns
    leg_hub: Float[Array, "2 3 3"]  # [leg]: that leg's rows, hub columns
    leg: Float[Array, "2 3 3"]  # [leg]: (thigh, shank, foot) rows and columns

    def __add__(self, other: "TreeMatrix") -> "TreeMatrix":
        return jtu.tree_map(jnp.add, self, other)

    def __sub__(self, other: "TreeMatrix") -> "TreeMatrix":
        return jtu.tree_map(jnp.subtract, self, other)

    def scale(self, factor) -> "TreeMatrix":
        return jtu.tree_map(lambda x: factor * x, self)

    def dense(self) -> Float[Array, "9 9"]:
        """The full matrix (zeros between the legs)."""
        zero = jnp.zeros((3, 3), self.hub.dtype)
        return jnp.block([[self.hub, self.hub_leg[0], self.hub_leg[1]],
                          [self.leg_hub[0], self.leg[0], zero],
                          [self.leg_hub[1], zero, self.leg[1]]])

    def transpose(self) -> "TreeMatrix":
        """The transposed matrix (a leg's hub-leg block becomes its leg-hub block)."""
        def t(x):
            return jnp.swapaxes(x, -1, -2)
        return TreeMatrix(t(self.hub), t(self.leg_hub), t(self.hub_leg), t(self.leg))

    def matvec(self, x: Float[Array, "9"]) -> Float[Array, "9"]:
        """(this matrix) x, block by block (products and sums: transposable, no dot)."""
        x_hub, x_leg = x[:3], x[3:].reshape(2, 3)
        y_hub = (self.hub * x_hub).sum(-1) + (self.hub_leg * x_leg[:, None, :]).sum((0, -1))
        y_leg = (self.leg_hub * x_hub).sum(-1) + (self.leg * x_leg[:, None, :]).sum(-1)
        return jnp.concatenate([y_hub, y_leg.reshape(-1)])

    def solve(self, b: Float[Array, "9"]) -> Float[Array, "9"]:
        """x with (this matrix) x = b (`_eliminate`), as a `lax.custom_linear_solve`: its
        derivatives are solves with this matrix and its transpose, not the elimination's
        own derivatives (the benchmark's 10 s gradient 1.10 -> 1.05 s from the walking start,
        docs/notes/performance.md, session 15)."""
        return jax.lax.custom_linear_solve(
            self.matvec, b, lambda _, r: self._eliminate(r),
            transpose_solve=lambda _, r: self.transpose()._eliminate(r))

    def _eliminate(self, b: Float[Array, "9"]) -> Float[Array, "9"]:
        """x with (this matrix) x = b, legs eliminated first, each 3 x 3 block by Cramer's rule
        (`nx.solve3`, no pivoting: the blocks of M - h d rhs/d u are diagonally dominant enough
        at h = dt, as the 9 x 9 was)."""
        b_hub, b_leg = b[:3], b[3:].reshape(2, 3)
        # Per leg: leg^-1 [leg_hub | b_leg] (3 x 4).
        reduced = nx.solve3(self.leg, jnp.concatenate([self.leg_hub, b_leg[..., None]], axis=-1))
        coupling = nx.einsum("lij,ljk->ik", self.hub_leg, reduced)  # (3, 4)
        x_hub = nx.solve3(self.hub - coupling[:, :3], (b_hub - coupling[:, 3])[:, None])
        x_hub = x_hub[:, 0]
        x_leg = reduced[..., 3] - nx.einsum("lij,j->li", reduced[..., :3], x_hub)
        return jnp.concatenate([x_hub, x_leg.reshape(-1)])

