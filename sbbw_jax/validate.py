"""Checks of parameter values at the boundary, with errors that name the field and its range.

`check_params` runs on concrete parameters (Python side, before jit); traced parameters (inside
`vmap` or `grad`) are skipped, since their values are not known there.
"""

import jax
import numpy as np

from .params import ModelParams

POSITIVE = [
    ("body.mass", lambda p: p.body.mass),
    ("body.inertia", lambda p: p.body.inertia),
    ("body.thigh_length", lambda p: p.body.thigh_length),
    ("body.shank_length", lambda p: p.body.shank_length),
    ("muscles.k_pass", lambda p: p.muscles.k_pass),
    ("muscles.l_eq", lambda p: p.muscles.l_eq),
    ("muscles.rho", lambda p: p.muscles.rho),
    ("contact.k_y", lambda p: p.contact.k_y),
    ("contact.k_x", lambda p: p.contact.k_x),
    ("joint_limits.stiffness", lambda p: p.joint_limits.stiffness),
    ("smoothing.eps", lambda p: p.smoothing.eps),
]
NON_NEGATIVE = [
    ("muscles.b_pass", lambda p: p.muscles.b_pass),
    ("contact.b_y", lambda p: p.contact.b_y),
    ("contact.b_x", lambda p: p.contact.b_x),
    ("contact.mu_k", lambda p: p.contact.mu_k),
    ("joint_limits.damping", lambda p: p.joint_limits.damping),
    ("delays.afferent", lambda p: p.delays.afferent),
    ("delays.efferent", lambda p: p.delays.efferent),
    ("delays.cortical", lambda p: p.delays.cortical),
    ("delays.vestibular", lambda p: p.delays.vestibular),
    ("delays.tactile", lambda p: p.delays.tactile),
]


def _is_concrete(params: ModelParams) -> bool:
    return not any(isinstance(x, jax.core.Tracer) for x in jax.tree_util.tree_leaves(params))


def stability_limits(params: ModelParams) -> dict[str, float]:
    """Explicit stability bounds on dt [s] of the stiff terms (the step must stay below each).

    Contact: a foot on its two vertical ground springs, omega = sqrt(2 k_y / m_foot), dt < 2 /
    omega. Activation filter: explicit Euler of rho, dt < 2 / rho.
    """
    foot = float(params.body.mass[3])
    omega = np.sqrt(2 * float(params.contact.k_y) / foot)
    return {"contact.k_y": 2.0 / omega, "muscles.rho": 2.0 / float(params.muscles.rho)}


def check_params(params: ModelParams) -> None:
    """Raise `ValueError` naming the first invalid field and its allowed range."""
    if not _is_concrete(params):
        return
    cfg = params.config
    if not 0 < cfg.dt:
        raise ValueError(f"config.dt must be > 0 s, got {cfg.dt}")
    for name, get in POSITIVE + NON_NEGATIVE:
        value = np.asarray(get(params))
        if not np.all(np.isfinite(value)):
            raise ValueError(f"{name} must be finite, got {value}")
    for name, get in POSITIVE:
        value = np.asarray(get(params))
        if np.any(value <= 0):
            raise ValueError(f"{name} must be > 0, got {value}")
    for name, get in NON_NEGATIVE:
        value = np.asarray(get(params))
        if np.any(value < 0):
            raise ValueError(f"{name} must be >= 0, got {value}")
    if float(params.contact.mu_k) > float(params.contact.mu_s):
        raise ValueError(f"contact.mu_k must be <= contact.mu_s = {float(params.contact.mu_s)}, "
                         f"got {float(params.contact.mu_k)}")
    for name, limit in stability_limits(params).items():
        if cfg.dt >= limit:
            raise ValueError(f"config.dt = {cfg.dt} s is too large for {name}: the explicit "
                             f"stability bound is dt < {limit:.3g} s")
    ground_x = np.asarray(params.contact.ground_x)
    if ground_x.shape != np.shape(params.contact.ground_y) or np.any(np.diff(ground_x) <= 0):
        raise ValueError("contact.ground_x must be strictly increasing and match "
                         "contact.ground_y in shape")
    for name, get in NON_NEGATIVE:
        if name.startswith("delays.") and np.max(np.asarray(get(params))) > cfg.max_delay:
            raise ValueError(f"{name} must be <= config.max_delay = {cfg.max_delay} s (the "
                             f"delay buffer's length); raise config.max_delay")
