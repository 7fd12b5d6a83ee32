"""Gait metrics of one rollout (SPEC section 5), computed on host NumPy copies of its outputs.

Events. A foot is on the ground while its tactile signal R_t > 0.5; a contact point (heel or
toe) touches while its vertical ground force is > 0. Off-ground gaps shorter than `BOUNCE_S`
are contact bounce (a stiff contact chatters for a few steps at impact) and are bridged in both
signals. A landing (heel strike) is a rising edge of a foot's ground signal, unless it comes
within `RELANDING_FRACTION` of a PG period after that foot's previous landing (a foot that
lifts and re-lands, or scuffs the ground in swing); a gait cycle runs from a right heel strike
to the next right heel strike.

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
from .constants import JOINTS, STATUS_INVALID, STATUS_NAMES
from .params import ModelParams

BOUNCE_S = 0.02  # s, longest off-ground gap treated as contact bounce
RELANDING_FRACTION = 0.5  # of the PG period 1 / f_PG: a foot landing again sooner re-lands
N_CYCLES = 5  # complete cycles in the analysis window (at most)
FOOT_SEGMENTS = [3, 6]  # feet in `body.segment_angles`, right and left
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


def _landings(on: np.ndarray, min_gap: int) -> np.ndarray:
    """Rising edges of one foot's ground signal, less those within `min_gap` samples of the
    previous kept landing (a foot that lifts and re-lands mid-stride, a toe scuff); a foot on
    the ground at the start counts as landed at sample 0."""
    down_at_start = bool(on.size and on[0])
    kept = [0] if down_at_start else []
    for i in _rising(on):
        if not kept or i - kept[-1] >= min_gap:
            kept.append(i)
    return np.asarray(kept[1:] if down_at_start else kept, dtype=int)


def ground_contact(tactile: np.ndarray, dt: float) -> np.ndarray:
    """Each foot on the ground (time x 2 bool) from `tactile` (time x 2), off-ground gaps up to
    `BOUNCE_S` bridged (contact bounce)."""
    return _bridge(tactile > 0.5, int(round(BOUNCE_S / dt)))


def foot_landings(contact: np.ndarray, params: ModelParams) -> list[np.ndarray]:
    """Sample indices of the right and the left foot's landings in `contact` (time x 2, from
    `ground_contact`): its rising edges less re-landings within `RELANDING_FRACTION` of the
    pattern generator's period (a foot that lifts and re-lands mid-stride, a toe scuff)."""
    relanding = int(RELANDING_FRACTION / float(params.pattern.frequency) / params.config.dt)
    return [_landings(contact[:, leg], relanding) for leg in (0, 1)]


def _number(x):
    """A finite value as a Python float, anything else (None, NaN, inf) as None."""
    return float(x) if x is not None and np.isfinite(x) else None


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


def _step_lengths(heel_x: np.ndarray, landings):
    """Mean step length [m] and asymmetry |right - left| / mean of the window's landings.

    A step's length is the landing heel's x minus the other heel's x at the landing.
    """
    steps = [[heel_x[i, leg] - heel_x[i, 1 - leg] for i, lg in landings if lg == leg]
             for leg in (0, 1)]
    mean = np.mean(steps[0] + steps[1])
    if not (steps[0] and steps[1] and mean > 0):
        return mean, None
    return mean, abs(np.mean(steps[0]) - np.mean(steps[1])) / mean


def _pathology_measures(tr, n, contact, touch, landings, w0, w1, cycle_s, dt):
    """The quantity each pathological criterion compares with its threshold."""
    knee_deg = np.rad2deg(tr["q"][:n, [4, 7]])
    pitch_deg = np.rad2deg(tr["q"][:n, 2])
    foot_rates = tr["qd"][:n] @ body_.ANGLE_JACOBIAN[FOOT_SEGMENTS, :].T  # d segment_angles/dt
    events = np.array([_landing(touch, -foot_rates[:, leg], i, leg, dt) for i, leg in landings])
    swing_peaks = [knee_deg[b:e, leg].max() for leg in (0, 1)
                   for b, e in _runs(~contact[:, leg]) if w0 < b and e <= w1]
    on = contact[w0:w1]
    loading = np.zeros(n, bool)
    for i, _ in landings:
        loading[i:i + int(np.ceil(LOADING_FRACTION * cycle_s / dt))] = True
    return events[:, 0].mean(), {
        "foot_slap": events[:, 2].mean(),
        "flat_foot_contact": events[:, 1].mean(),
        "knee_hyperextension": knee_deg[w0:w1][on].min(initial=np.inf),
        "inadequate_swing_knee_flexion": np.median(swing_peaks) if swing_peaks else None,
        "excessive_forward_trunk_lean": pitch_deg[w0:w1][on.any(axis=1)].max(initial=-np.inf),
        "backward_trunk_lean_at_loading": pitch_deg[loading].min(),
    }


# Feature -> (+1 if present above the threshold, -1 if below it, threshold of its measure).
_THRESHOLDS = {
    "foot_slap": (1, 0.5),
    "flat_foot_contact": (1, 0.5),
    "knee_hyperextension": (-1, HYPEREXTENSION_DEG),
    "inadequate_swing_knee_flexion": (-1, SWING_KNEE_DEG),
    "excessive_forward_trunk_lean": (1, FORWARD_LEAN_DEG),
    "backward_trunk_lean_at_loading": (-1, BACKWARD_LEAN_DEG),
    "asymmetric_step_length": (1, ASYMMETRY),
}


def _features(measures: dict) -> dict:
    """Each pathological feature present (bool), or None where its measure is missing."""
    return {name: None if measures[name] is None else bool(sense * (measures[name] - limit) > 0)
            for name, (sense, limit) in _THRESHOLDS.items()}


_WINDOW_KEYS = ("speed_mps", "stance_fraction", "double_support_fraction",
                "double_support_total_fraction", "cadence_steps_per_min", "step_length_m",
                "step_length_asymmetry", "c_mt", "heel_first_fraction")


def _window_metrics(tr, n, contact, touch, strikes, dt: float, weight: float) -> dict:
    """Steady-gait metrics over the last `N_CYCLES` complete cycles (None without one)."""
    right = strikes[0]
    k = min(N_CYCLES, len(right) - 1)
    if k < 1:
        missing = dict.fromkeys(PATHOLOGICAL_CRITERIA)
        return {**dict.fromkeys(_WINDOW_KEYS), "cycles_analyzed": 0, "cycle_times_s": [],
                "pathological_features": missing, "pathological_measures": dict(missing)}
    w0, w1 = int(right[-k - 1]), int(right[-1])
    t, com = tr["t"], tr["com"]
    duration = t[w1] - t[w0]
    travelled = com[w1, 0] - com[w0, 0]
    landings = [(int(i), leg) for leg in (0, 1) for i in strikes[leg] if w0 <= i < w1]
    step_length, asymmetry = _step_lengths(tr["contact_position"][:, HEEL, 0], landings)
    rates = tr["qd"][w0:w1, 3:].reshape(-1, 2, 3)
    work = np.maximum(tr["muscle_torque"][w0:w1] * rates, 0.0).sum() * dt
    heel_first, measures = _pathology_measures(tr, n, contact, touch, landings, w0, w1,
                                               duration / k, dt)
    measures = {name: _number(value) for name, value in
                {**measures, "asymmetric_step_length": asymmetry}.items()}
    on = contact[w0:w1]
    double_support = on.all(axis=1).mean()
    return {
        "speed_mps": _number(travelled / duration),
        "stance_fraction": _number(on.mean()),
        "double_support_fraction": _number(double_support / 2),
        "double_support_total_fraction": _number(double_support),
        "cadence_steps_per_min": _number(60 * len(landings) / duration),
        "step_length_m": _number(step_length),
        "step_length_asymmetry": _number(asymmetry),
        "c_mt": _number(work / (weight * travelled)) if travelled > 0 else None,
        "heel_first_fraction": _number(heel_first),
        "cycles_analyzed": k,
        "cycle_times_s": [float(x) for x in t[right[-k - 1:]]],
        "pathological_features": _features(measures),
        "pathological_measures": measures,
    }


def _peak(x: np.ndarray):
    return _number(x.max()) if x.size else None


def gait_metrics(trajectory, params: ModelParams) -> dict:
    """Gait metrics of one trajectory (SPEC section 5), as JSON-ready Python values.

    **Arguments:**
    - `trajectory`: a `StepOutput` with a leading time axis (from `simulate`), or a mapping of
      its field names to arrays (`trajectory_to_numpy`, a loaded `trajectory.npz`).
    - `params`: the `ModelParams` it was run with (dt, body weight).

    **Returns:** a dict; values that cannot be computed (no complete cycle, no left step, ...)
    are None, never NaN. Over the analysis window (the last `N_CYCLES` complete cycles before
    any fall; see the module docstring):
    - `speed_mps`: COM x travelled / time; `cadence_steps_per_min`: landings of both feet per
      minute; `stance_fraction`: mean fraction of time a foot is on the ground.
    - `double_support_fraction`: time with both feet on the ground / (2 x window time), i.e.
      the mean length of one of the cycle's two double-support periods, the paper's and Perry's
      measure (59 % stance gives 9 %); `double_support_total_fraction` is both periods.
    - `step_length_m`: mean over landings of the landing heel's x minus the other heel's x;
      `step_length_asymmetry`: |mean right step - mean left step| / step_length_m.
    - `c_mt`: mechanical cost of transport (Collins and Ruina 2005; paper Eq. 25), positive work
      of the muscle joint torques, integral of sum over joints of max(tau * joint rate, 0),
      divided by body weight x COM distance.
    - `heel_first_fraction`: landings whose heel touches (vertical force > 0) before the toe.
    - `cycles_analyzed` (<= `N_CYCLES`), `cycle_times_s`: the right heel strikes bounding them.
    - `pathological_features`: the paper's 7 sagittal features (Sect. 4.1, after Perry 1992)
      -> bool, each true when its criterion holds:
      foot_slap: toe-lowering foot angular speed between heel and toe contact peaks above 6
      rad/s on more than half of the landings; flat_foot_contact: toe first, or less than 10 ms
      after the heel, on more than half of the landings; knee_hyperextension: knee angle below
      -2 deg at any time in stance; inadequate_swing_knee_flexion: median over swing phases of
      peak knee flexion below 40 deg; excessive_forward_trunk_lean: trunk pitch above 10 deg
      while a foot is on the ground; backward_trunk_lean_at_loading: trunk pitch below -5 deg
      within 15 % of the mean cycle after a heel strike; asymmetric_step_length:
      step_length_asymmetry above 0.1. `pathological_criteria` holds these texts and
      `pathological_measures` the measured quantity of each (fractions, deg).

    Over the whole trajectory: `cycles` (complete cycles before any fall), `fell`,
    `fall_time_s` (t of the first output whose status is not ok), `status` (final, a name from
    `STATUS_NAMES`), `distance_m` (COM x travelled before the fall or the end), and before the
    fall `peak_vertical_grf_bw` (per foot, body weights), `peak_joint_torque_nm` (per joint,
    max |muscle torque| of both legs), `max_abs_trunk_pitch_deg`.

    A trajectory with status "invalid" (its parameters break a rule of
    `validate.params_valid`, so it never ran) has every value None (`fell` included, lists
    empty); only `status` and `pathological_criteria` are kept.
    """
    tr = trajectory_to_numpy(trajectory)
    dt = params.config.dt
    t, status = tr["t"], tr["status"]
    stopped = np.flatnonzero(status != 0)
    n = int(stopped[0]) if stopped.size else len(t)
    weight = float(body_.total_mass(params.body) * params.body.gravity)
    contact = ground_contact(tr["tactile"][:n], dt)
    touch = _bridge(tr["ground_force"][:n, :, 1] > 0, int(round(BOUNCE_S / dt)))
    strikes = foot_landings(contact, params)
    window = _window_metrics(tr, n, contact, touch, strikes, dt, weight)
    foot_force = tr["ground_force"][:n, :, 1].reshape(n, 2, 2).sum(axis=2)
    torque = np.abs(tr["muscle_torque"][:n])
    steady = {key: window.pop(key) for key in _WINDOW_KEYS}  # the SPEC's keys lead
    metrics = {
        **steady,
        "cycles": max(len(strikes[0]) - 1, 0),
        "fell": bool(stopped.size),
        "fall_time_s": float(t[n]) if stopped.size else None,
        "status": STATUS_NAMES[int(status[-1])],
        "distance_m": _number(tr["com"][n - 1, 0] - tr["com"][0, 0]) if n else None,
        "peak_vertical_grf_bw": _peak(foot_force / weight),
        "peak_joint_torque_nm": {joint: _peak(torque[:, :, j]) for j, joint in enumerate(JOINTS)},
        "max_abs_trunk_pitch_deg": _peak(np.rad2deg(np.abs(tr["q"][:n, 2]))),
        **window,
        "pathological_criteria": dict(PATHOLOGICAL_CRITERIA),
    }
    return _unmeasured(metrics) if int(status[-1]) == STATUS_INVALID else metrics


def _unmeasured(metrics: dict) -> dict:
    """`metrics` of a run that never started: every value None (a dict's values None, lists
    empty), `status` and `pathological_criteria` kept."""
    def none(value):
        return dict.fromkeys(value) if isinstance(value, dict) else [] if isinstance(
            value, list) else None

    return {key: value if key in ("status", "pathological_criteria") else none(value)
            for key, value in metrics.items()}
