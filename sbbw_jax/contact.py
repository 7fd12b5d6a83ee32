"""Heel/toe ground contact (Eqs. 12-15), stick-slip anchors, and the tactile receptor.

Contact points are heel R, toe R, heel L, toe L (4,). Vertical force (Eq. 12): while a point is
below the ground profile, F_y = [K_gy (y_g(x) - y) - B_gy ydot]_+ (the heels' K_gy, B_gy scaled
by `heel_pad`, 1 as printed). Horizontal force: a spring-
damper to the touch-down anchor x_o (Eq. 13) while |F_x| <= mu_s F_y, else kinetic friction
-mu_k F_y sgn(xdot) (Eq. 14). Whether a point sticks or slips, and where its anchor is, are
decided once per step (`update_anchors`) and held over the step. Where a slipping anchor goes
is `Config.slip_anchor`:
- "follow_point" (default): with the point (x_o = x), so a point sticks where it touched down
  or stopped slipping: Eq. 13's x_o, "a location where either heel or toe touches the ground
  initially".
- "force_matched" (the sets shipped before session 28 and the records before session 27 were
  fitted with it): to where the spring-damper law gives the kinetic force, so sticking resumes
  without a jump in force. But a point touching down at horizontal speed v (F_y still about 0, so it
  slips for a step) gets its anchor B_gx v / K_gx = 0.1 s x v from where it touched, and is
  pulled that far back once it sticks (5 cm on average, up to 7.9 cm, at the heel strikes of
  the `walk` shipped until session 27).
docs/notes/2026-12-12-calibration.md, session 27.

Those two decisions (touching, slipping) are the contact's mode. By default
(`Config.contact_mode_gradient="held"`) derivatives do not flow through them: reverse and
forward mode see the step with the mode held, as in hard mode, while the values are the
smoothed ones. Differentiated through, a decision held over a step is an explicit feedback
loop: as a point starts to slip its force drops from the static to the kinetic bound, which
lets it slip more, and the next step's force moves with the decision by about
(mu_s - mu_k) F_y / (4 width) per newton of spring force (hundreds at eps 0.3), so a point in
transition multiplies the tangent by up to 10 a step. On the shipped gait at eps 0.3 that grew
a state tangent by 1e45 in 2 s; with the mode held, by about 1 (hard mode: 3).
docs/notes/2026-12-12-calibration.md, session 18.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from . import _numerics as nx
from .joint_limits import unilateral
from .params import ContactParams, Smoothing


def ground_height(contact: ContactParams, x):
    """Ground profile y_g(x) [m]: piecewise linear through the knots, flat beyond them.

    `jnp.interp`'s arithmetic, with the knot interval found by counting the interior knots at
    or below x and the knots picked by one-hot sums: for a few knots that fuses into a kernel
    or two, where `jnp.interp`'s binary search is a while loop and each pick a gather. With two
    knots (flat ground, one slope) there is nothing to search.
    """
    xp, fp = contact.ground_x, contact.ground_y
    if xp.shape[0] == 2:
        x0, x1, f0, f1 = xp[0], xp[1], fp[0], fp[1]
    else:
        i = 1 + jnp.sum(x[..., None] >= xp[1:-1], axis=-1)[..., None]  # in [1, K - 1]
        knots = jnp.arange(xp.shape[0])

        def pick(values, index):  # values[index], exactly
            return jnp.sum(jnp.where(index == knots, values, 0), axis=-1)

        x0, x1, f0, f1 = pick(xp, i - 1), pick(xp, i), pick(fp, i - 1), pick(fp, i)
    dx = x1 - x0
    flat = jnp.abs(dx) <= np.spacing(np.finfo(xp.dtype).eps)  # no NaN gradient (as jnp.interp)
    f = jnp.where(flat, f0, f0 + ((x - x0) / jnp.where(flat, 1, dx)) * (f1 - f0))
    return jnp.where(x < xp[0], fp[0], jnp.where(x > xp[-1], fp[-1], f))


def penetration(contact: ContactParams, position: Float[Array, "4 2"]) -> Float[Array, "4"]:
    """Depth below the ground [m] (positive in contact)."""
    return ground_height(contact, position[:, 0]) - position[:, 1]


def vertical_force(contact: ContactParams, smoothing: Smoothing, hard: bool, position,
                   velocity) -> Float[Array, "4"]:
    """Normal force F_y >= 0 [N] per point (Eq. 12)."""
    pad = jnp.stack([contact.heel_pad, jnp.ones_like(contact.heel_pad)])  # (heel/toe, K/B)
    stiffness, damping = jnp.tile(pad, (2, 1)).T  # (4,): heel R, toe R, heel L, toe L
    return unilateral(penetration(contact, position), -velocity[:, 1], contact.k_y * stiffness,
                      contact.b_y * damping, smoothing, hard, smoothing.length, smoothing.force)


class ContactState(eqx.Module):
    """Per-point stick-slip state held over one step."""

    anchor: Float[Array, "4"]  # m, x_o of Eq. 13
    slipping: Float[Array, "4"]  # 1 slipping (Eq. 14), 0 sticking (Eq. 13)


def _kinetic(contact, smoothing, hard, fy, vx):
    return -contact.mu_k * fy * nx.sign(vx, smoothing.velocity, hard)


def _stick(contact, anchor, x, vx):
    return contact.k_x * (anchor - x) - contact.b_x * vx


def update_anchors(contact: ContactParams, smoothing: Smoothing, hard: bool,
                   anchor: Float[Array, "4"], position, velocity,
                   mode_gradient: str = "held", slip_anchor: str = "follow_point"
                   ) -> ContactState:
    """Stick-slip decision and anchors for the coming step, from the current point motion;
    `mode_gradient` as `Config.contact_mode_gradient`, `slip_anchor` as `Config.slip_anchor`."""
    if mode_gradient not in ("held", "exact"):
        raise ValueError(f"contact_mode_gradient must be 'held' or 'exact', got {mode_gradient!r}")
    if slip_anchor not in ("follow_point", "force_matched"):
        raise ValueError(f"slip_anchor must be 'follow_point' or 'force_matched', got "
                         f"{slip_anchor!r}")
    mode = jax.lax.stop_gradient if mode_gradient == "held" else (lambda weight: weight)
    x, vx = position[:, 0], velocity[:, 0]
    fy = vertical_force(contact, smoothing, hard, position, velocity)
    touching = mode(nx.step(penetration(contact, position), smoothing.length, hard))
    stick = _stick(contact, anchor, x, vx)
    slipping = mode(nx.step(jnp.abs(stick) - contact.mu_s * fy, smoothing.force, hard))
    if slip_anchor == "follow_point":
        dragged = x
    else:
        dragged = x + (_kinetic(contact, smoothing, hard, fy, vx) + contact.b_x * vx) / contact.k_x
    held = slipping * dragged + (1 - slipping) * anchor
    return ContactState(anchor=touching * held + (1 - touching) * x, slipping=slipping)


def ground_forces(contact: ContactParams, smoothing: Smoothing, hard: bool,
                  state: ContactState, position, velocity) -> Float[Array, "4 2"]:
    """Ground reaction forces (F_x, F_y) [N] on the 4 contact points (Eqs. 12-15)."""
    x, vx = position[:, 0], velocity[:, 0]
    fy = vertical_force(contact, smoothing, hard, position, velocity)
    touching = nx.step(penetration(contact, position), smoothing.length, hard)
    fx = touching * ((1 - state.slipping) * _stick(contact, state.anchor, x, vx)
                     + state.slipping * _kinetic(contact, smoothing, hard, fy, vx))
    return jnp.stack([fx, fy], axis=-1)


def tactile(contact: ContactParams, smoothing: Smoothing, hard: bool,
            force: Float[Array, "4 2"]) -> Float[Array, "2"]:
    """Tactile receptor R_t per foot (Appendix A): 1[F_y,heel + F_y,toe - delta_F]_+."""
    per_foot = force[:, 1].reshape(2, 2).sum(axis=1)
    return nx.step(per_foot - contact.tactile_threshold, smoothing.force, hard)
