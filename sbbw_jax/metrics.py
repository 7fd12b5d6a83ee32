"""Gait metrics of one rollout (SPEC section 5), computed on host NumPy copies of its outputs.

Events. A foot is on the ground while its tactile signal R_t > 0.5; a contact point (heel or
toe) touches while its vertical ground force is > 0. Off-ground gaps shorter than `BOUNCE_S`
are contact bounce (a stiff contact chatters for a few steps at impact) and are bridged in both
signals. A landing (heel strike) is a rising edge of a foot's ground signal; a gait cycle runs
from a right heel strike to the next right heel strike.

Windows. Only outputs before the fall (status 0) count. The steady-gait metrics (speed,
stance, double support, cadence, steps, `c_mt`, `heel_first_fraction` and the pathological
features) use the analysis window: the last `N_CYCLES` complete cycles. Distance and peaks use
the whole trajectory before the fall.
"""

import dataclasses
from collections.abc import Mapping

import jax
import numpy as np

from . import body as body_
from .constants import JOINTS, STATUS_NAMES
from .params import ModelParams

BOUNCE_S = 0.02  # s, longest off-ground gap treated as contact bounce
N_CYCLES = 5  # complete cycles in the analysis window (at most)
FOOT_SEGMENTS = (3, 6)  # feet in `body.segment_angles`, right and left
HEEL, TOE = (0, 2), (1, 3)  # contact point index of each foot's heel and toe, right and left

SLAP_SPEED = 6.0  # rad/s
FLAT_GAP_S = 0.010
HYPEREXTENSION_DEG = -2.0
SWING_KNEE_DEG = 40.0
FORWARD_LEAN_DEG = 10.0
BACKWARD_LEAN_DEG = -5.0
LOADING_FRACTION = 0.15
ASYMMETRY = 0.1

PATHOLOGICAL_CRITERIA = {
    "foot_slap": f"foot plantarflexion (toe-lowering) angular speed between heel contact and "
                 f"toe contact peaks above {SLAP_SPEED:g} rad/s on more than half of the "
                 f"landings",
    "flat_foot_contact": f"toe touches first, or less than {1e3 * FLAT_GAP_S:g} ms after the "
                         f"heel, on more than half of the landings",
    "knee_hyperextension": f"knee angle below {HYPEREXTENSION_DEG:g} deg at any time in stance "
                           f"(either leg)",
    "inadequate_swing_knee_flexion": f"median over swing phases of the peak knee flexion below "
                                     f"{SWING_KNEE_DEG:g} deg",
    "excessive_forward_trunk_lean": f"trunk pitch above {FORWARD_LEAN_DEG:g} deg at any time a "
                                    f"foot is on the ground",
    "backward_trunk_lean_at_loading": f"trunk pitch below {BACKWARD_LEAN_DEG:g} deg within "
                                      f"{100 * LOADING_FRACTION:g} % of the mean cycle "
                                      f"duration after any heel strike",
    "asymmetric_step_length": f"step_length_asymmetry above {ASYMMETRY:g}",
}


def trajectory_to_numpy(trajectory) -> dict[str, np.ndarray]:
    """Host copies of a trajectory: field name -> array with a leading time axis.

    **Arguments:**
    - `trajectory`: a `StepOutput` from `simulate`, or a mapping of its field names to arrays
      (such as a loaded `trajectory.npz`).
    """
    if not isinstance(trajectory, Mapping):
        trajectory = {f.name: getattr(trajectory, f.name)
                      for f in dataclasses.fields(trajectory)}
    return {name: np.asarray(value) for name, value in jax.device_get(dict(trajectory)).items()}


def _runs(mask: np.ndarray) -> np.ndarray:
    """(begin, end) index pairs, end exclusive, of the True runs of a 1-D bool array."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    return edges.reshape(-1, 2)


def _bridge(on: np.ndarray, max_gap: int) -> np.ndarray:
    """`on` (time x channels) with False runs shorter than `max_gap` samples between Trues set."""
    out = on.copy()
    for channel in range(on.shape[1]):
        for begin, end in _runs(~on[:, channel]):
            if begin > 0 and end < len(on) and end - begin < max_gap:
                out[begin:end, channel] = True
    return out


def _rising(on: np.ndarray) -> np.ndarray:
    """Indices where a 1-D bool signal switches on."""
    return np.flatnonzero(on[1:] & ~on[:-1]) + 1


def _number(x):
    """A finite value as a Python float, anything else (None, NaN, inf) as None."""
    return float(x) if x is not None and np.isfinite(x) else None


def _above(value, threshold):
    return None if value is None else bool(value > threshold)


def _below(value, threshold):
    return None if value is None else bool(value < threshold)


def _landing(touch: np.ndarray, lowering_speed: np.ndarray, index: int, leg: int, dt: float):
    """(heel first, flat-foot contact, foot slap) of the landing of `leg` at sample `index`."""
    heel, toe = touch[:, HEEL[leg]], touch[:, TOE[leg]]
    runs = _runs(heel | toe)
    begin, end = runs[np.searchsorted(runs[:, 1], index, side="right")]
    first = [begin + np.flatnonzero(point[begin:end])[:1] for point in (heel, toe)]
    heel_at, toe_at = (int(f[0]) if f.size else np.inf for f in first)
    heel_first = heel_at < toe_at
    flat = (toe_at - heel_at) * dt < FLAT_GAP_S
    slap = heel_first and np.isfinite(toe_at) and (
        lowering_speed[heel_at:int(toe_at) + 1].max() > SLAP_SPEED)
    return heel_first, flat, slap


