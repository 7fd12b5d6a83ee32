"""Knee lock (Eq. 1) and range-of-motion stops of the same form at ankle and hip.

tau = max(K (theta_min - theta) - B thetadot, 0) below the range and
tau = min(K (theta_max - theta) - B thetadot, 0) above it.
"""

from jaxtyping import Array, Float

from . import _numerics as nx
from .params import JointLimitParams, Smoothing


def unilateral(penetration, rate, stiffness, damping, smoothing: Smoothing, hard: bool,
               length_width, force_width):
    """Compliant one-sided stop: gate(pen > 0) * [K pen + B pen_rate]_+ (Eqs. 1 and 12)."""
    gate = nx.step(penetration, length_width, hard)
    return gate * nx.relu(stiffness * penetration + damping * rate, force_width, hard)


def limit_torques(limits: JointLimitParams, smoothing: Smoothing, hard: bool,
                  theta: Float[Array, "2 3"], theta_dot: Float[Array, "2 3"]):
    """Stop torques [N m] (2, 3) pushing each joint back into [lower, upper]."""
    def stop(pen, rate):
        return unilateral(pen, rate, limits.stiffness, limits.damping, smoothing, hard,
                          smoothing.angle, smoothing.force)

    return stop(limits.lower - theta, -theta_dot) - stop(theta - limits.upper, theta_dot)
