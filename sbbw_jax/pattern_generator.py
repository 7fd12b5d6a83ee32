"""Spinal pulse pattern generator, synergies and initiation pulse (Eqs. 16-17, Sect. 4.2).

Each leg's generator runs a phase [cycles] advancing at f_PG; the legs start half a cycle apart
(`phase0`). Pulse i is on while cos(2 pi (phase - phi_i)) > cos(pi w_i), i.e. for a fraction w_i
of the cycle centred on phi_i: LOA (u2) 0.10-0.30, REG (u1) 0.30-0.46, THR (u4) 0.465-0.59,
RET (u3) 0.59-0.82, then FOW with no output.
"""

import jax.numpy as jnp
from jaxtyping import Array, Float

from . import _numerics as nx
from .constants import IP
from .params import PatternGeneratorParams, Smoothing


def pulse(intensity, smoothing: Smoothing, hard: bool, phase: Float[Array, "2"], centre,
          width) -> Float[Array, "2 *pulses"]:
    """Eq. 16: eta 1[cos(2 pi (phase - centre)) - cos(pi width)]_+ per leg (and pulse)."""
    phase = phase if jnp.ndim(centre) == 0 else phase[:, None]
    drive = nx.sincos(2 * jnp.pi * (phase - centre))[0]
    return intensity * nx.step(drive - jnp.cos(jnp.pi * width), smoothing.pulse, hard)


def pulses(pattern: PatternGeneratorParams, smoothing: Smoothing, hard: bool,
           phase: Float[Array, "2"]) -> Float[Array, "2 4"]:
    """u_PG (legs x pulses), Eq. 16."""
    return pulse(pattern.intensity, smoothing, hard, phase, pattern.phase, pattern.width)


def spinal_command(pattern: PatternGeneratorParams, u_pg: Float[Array, "2 4"]):
    """u_SP = gain * W_PG u_PG (Eq. 17), (2, 9)."""
    return (pattern.command_gain * pattern.muscle_gain
            * nx.einsum("li,mi->lm", u_pg, pattern.synergy))


def initiation_pulse(pattern: PatternGeneratorParams, smoothing: Smoothing, hard: bool, t,
                     enabled) -> Float[Array, "2 9"]:
    """The extra IP pulse of a standing start (Sect. 4.2), on while enabled and in its window."""
    start = nx.step(t - pattern.initiation_onset, smoothing.time, hard)
    stop = nx.step(pattern.initiation_onset + pattern.initiation_duration - t, smoothing.time,
                   hard)
    size = enabled * pattern.initiation_amplitude * start * stop
    return jnp.zeros((2, 9)).at[:, IP].set(size * pattern.initiation_leg)
