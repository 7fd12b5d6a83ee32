"""The standing schedule: what a standing start uses until its trigger (Sect. 4.2), and the
launch that carries it into walking.

The abstract's "scheduled cerebrocerebellar interaction" (and Jo & Massaquoi 2004: "feedback
gainsets can be modified according to sensed changes in body state"): standing and walking
need different long-loop gains. A standing start (`initial_state(params, "standing")`) holds
still until `pattern.initiation_onset`: until then the pattern generator is off (its phase
held) and the tonic drive and the cerebellar `gk`, `f2` and `reference` are
`params.standing`'s; from the trigger on they are the walking values (the paper: "applying
pulses to IP and then starting the NPG"). The switch is `1[onset - t]_+`, hard or logistic of
width `smoothing.time`. A walking start never uses the schedule.

The launch (`launch`; not in the paper, which states only the IP pulse): people start walking
with an anticipatory forward lean. Over the last `standing.lean_time` before the trigger the
standing COM reference moves forward linearly to `standing.lean` ahead of its value; after the
trigger the walking trunk-pitch reference is raised by `standing.launch_pitch` (forward) and
eta_PG by the factor 1 + `standing.launch_intensity`, both decaying as exp(-(t - onset) /
`standing.launch_time`). All three sizes 0 (`paper_params()`): no launch, bit for bit.
"""

import equinox as eqx
import jax.numpy as jnp

from . import _numerics as nx
from .params import ModelParams


def weight(params: ModelParams, t, initiation):
    """1 while a standing start (`initiation` 1) waits for its trigger, else 0 (scalar)."""
    return initiation * nx.step(params.pattern.initiation_onset - t, params.smoothing.time,
                                params.config.hard)


def launch(params: ModelParams, t, initiation, w):
    """The launch of a standing start at time `t` [s] with schedule weight `w`: (x_com_ref
    offset [m], trunk-pitch reference offset [rad], relative eta_PG boost [1]); all 0 for a
    walking start (`initiation` 0)."""
    s, onset = params.standing, params.pattern.initiation_onset
    rise = jnp.clip((t - onset) / jnp.maximum(s.lean_time, 1e-6) + 1.0, 0.0, 1.0)
    decay = (initiation - w) * jnp.exp(-jnp.maximum(t - onset, 0.0)
                                       / jnp.maximum(s.launch_time, 1e-6))
    return w * s.lean * rise, decay * s.launch_pitch, decay * s.launch_intensity


def scheduled(params: ModelParams, w, launched=(0.0, 0.0, 0.0)) -> ModelParams:
    """`params` with the standing schedule blended in at weight `w` (0: unchanged values) and
    the `launched` offsets of `launch` (default none) added.

    The pattern generator's intensity and frequency are scaled by 1 - w (off, phase held).
    """
    s, cb, keep = params.standing, params.cerebellum, 1.0 - w
    com, pitch, boost = launched
    reference = w * s.reference + keep * cb.reference
    return eqx.tree_at(
        lambda p: (p.motor.tonic, p.cerebellum.gk, p.cerebellum.f2, p.cerebellum.reference,
                   p.pattern.intensity, p.pattern.frequency),
        params,
        (w * s.tonic + keep * params.motor.tonic, w * s.gk + keep * cb.gk,
         w * s.f2 + keep * cb.f2, reference + jnp.stack([com, pitch]),
         keep * params.pattern.intensity * (1.0 + boost), keep * params.pattern.frequency))


def at(params: ModelParams, t, initiation) -> ModelParams:
    """The values in force at time `t` [s]: `params` scheduled and launched for a standing
    start (`initiation` 1), unchanged for a walking start (0)."""
    w = weight(params, t, initiation)
    return scheduled(params, w, launch(params, t, initiation, w))
