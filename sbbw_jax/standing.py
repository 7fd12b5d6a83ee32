"""The standing schedule: what a standing start uses until its trigger (Sect. 4.2).

The abstract's "scheduled cerebrocerebellar interaction" (and Jo & Massaquoi 2004: "feedback
gainsets can be modified according to sensed changes in body state"): standing and walking
need different long-loop gains. A standing start (`initial_state(params, "standing")`) holds
still until `pattern.initiation_onset`: until then the pattern generator is off (its phase
held) and the tonic drive and the cerebellar `gk`, `f2` and `reference` are
`params.standing`'s; from the trigger on they are the walking values (the paper: "applying
pulses to IP and then starting the NPG"). The switch is `1[onset - t]_+`, hard or logistic of
width `smoothing.time`. A walking start never uses the schedule.
"""

import equinox as eqx

from . import _numerics as nx
from .params import ModelParams


def weight(params: ModelParams, t, initiation):
    """1 while a standing start (`initiation` 1) waits for its trigger, else 0 (scalar)."""
    return initiation * nx.step(params.pattern.initiation_onset - t, params.smoothing.time,
                                params.config.hard)


def scheduled(params: ModelParams, w) -> ModelParams:
    """`params` with the standing schedule blended in at weight `w` (0: unchanged values).

    The pattern generator's intensity and frequency are scaled by 1 - w (off, phase held).
    """
    s, cb, keep = params.standing, params.cerebellum, 1.0 - w
    return eqx.tree_at(
        lambda p: (p.motor.tonic, p.cerebellum.gk, p.cerebellum.f2, p.cerebellum.reference,
                   p.pattern.intensity, p.pattern.frequency),
        params,
        (w * s.tonic + keep * params.motor.tonic, w * s.gk + keep * cb.gk,
         w * s.f2 + keep * cb.f2, w * s.reference + keep * cb.reference,
         keep * params.pattern.intensity, keep * params.pattern.frequency))
