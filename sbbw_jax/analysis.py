"""Analysis shared by the paper's experiments (`experiments/p*.py`): parameter-set choice,
batched trajectories of sweep members, cycle averaging, PCA, elevation-angle planarity,
batched bisection, and honest verdicts for rollouts that fall.

Everything here works on host NumPy copies (`metrics.trajectory_to_numpy`) except
`simulate_members` and `bisect_batched`'s calls, which run one vmapped, jitted batch.
"""

import json
import math
import pathlib
from collections.abc import Callable, Sequence

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from . import body as body_
from .constants import STATUS_OK
from .metrics import gait_metrics, trajectory_to_numpy
from .param_io import load_params, shipped_sets
from .params import ModelParams, with_config
from .simulate import rollout
from .state import initial_state
from .step import Drive
from .sweep import Member, push_schedule
from .validate import mark_invalid

DEFAULT_SET = "walk"


# ---------------------------------------------------------------------------------------
# Parameter sets and results


def resolve_params(spec: str | None = None) -> tuple[ModelParams, str]:
    """`(params, label)` for `--params FILE_OR_NAME`.

    None: the shipped "walk" set. A name in `shipped_sets()` loads that set; anything else is
    a parameter file path.
    """
    if spec is None:
        return load_params(DEFAULT_SET), f"shipped set {DEFAULT_SET!r}"
    if str(spec) in shipped_sets():
        return load_params(spec), f"shipped set {spec!r}"
    return load_params(spec), f"file {spec}"


def smooth(params: ModelParams, eps: float = 10.0) -> ModelParams:
    """`params` in smooth mode (`hard=False`) with smoothing width `eps`."""
    p = with_config(params, hard=False)
    return eqx.tree_at(lambda q: q.smoothing.eps, p, jnp.asarray(eps, p.smoothing.eps.dtype))


def _clean(x):
    """JSON-ready copy: NumPy scalars/arrays to Python, non-finite floats to None."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray | jax.Array):
        return _clean(np.asarray(x).tolist())
    if isinstance(x, np.generic):
        return _clean(x.item())
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def versions() -> dict:
    """Package versions and numerics settings (`provenance()`) for result files."""
    from .provenance import provenance
    return provenance()


def write_result(out_dir, result: dict) -> dict:
    """Write `out_dir/result.json` (keys id, result, paper, ours, verdict, ... plus versions);
    NaN and inf become null. Returns the cleaned dict."""
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    data = _clean({**result, "versions": versions()})
    (out / "result.json").write_text(json.dumps(data, indent=2, allow_nan=False) + "\n")
    return data


def fell_text(metrics: dict) -> str:
    """'fell at X s' or '' from `gait_metrics` output."""
    return f"fell at {metrics['fall_time_s']:.2f} s" if metrics.get("fell") else ""


def no_cycles_verdict(metrics: dict) -> str | None:
    """The verdict for a gait-averaged result with no complete cycle, or None if there are."""
    if metrics.get("cycles_analyzed"):
        return None
    why = fell_text(metrics) or "no complete gait cycle"
    return f"not reproduced: {why}, no complete gait cycle to average"


def fmt(x, spec: str = ".3g", none: str = "n/a") -> str:
    return none if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


# ---------------------------------------------------------------------------------------
# Trajectories


def walk(params: ModelParams, seconds: float, kind: str = "walking", drive: Drive | None = None,
         state=None):
    """`(numpy trajectory, gait_metrics)` of one rollout (jitted once per shape)."""
    from .simulate import simulate
    state = initial_state(params, kind) if state is None else state
    tr = trajectory_to_numpy(simulate(params, state, seconds, drive))
    return tr, plausible_cycles(gait_metrics(tr, params), params)


CYCLE_RANGE = (0.75, 1.33)  # a gait cycle lasts between these multiples of 1 / f_PG
WINDOW_KEYS = ("speed_mps", "stance_fraction", "double_support_fraction",
               "double_support_total_fraction", "cadence_steps_per_min", "step_length_m",
               "step_length_asymmetry", "c_mt", "heel_first_fraction")


def plausible_cycles(metrics: dict, params: ModelParams) -> dict:
    """`gait_metrics` output with its cycle boundaries checked against the pattern generator.

    `gait_metrics` starts a cycle at every right-foot landing; a foot that lifts off and
    re-lands within a fraction of a stride (longer than its 20 ms bounce bridge), or bounces
    while the body falls, starts spurious cycles. The pattern generator fixes the stride period
    T = 1 / f_PG, so: boundaries closer than `CYCLE_RANGE[0]` T to the previous kept one are
    merged into it (`merged_strike_times_s`); if every remaining cycle lasts between
    `CYCLE_RANGE` T, they are the cycles (`cycle_times_s`, `cycles_analyzed`; the window
    metrics of `gait_metrics` are kept: its window is bounded by right landings, so it still
    spans whole strides). Otherwise there is no gait cycle: `cycles_analyzed` 0, the window
    metrics and features None, the boundaries in `implausible_cycle_times_s`.
    """
    times = np.asarray(metrics.get("cycle_times_s") or [])
    if times.size < 2:
        return metrics
    period = 1.0 / float(params.pattern.frequency)
    d = np.diff(times) / period
    if np.all((d >= CYCLE_RANGE[0]) & (d <= CYCLE_RANGE[1])):
        return metrics
    kept = [times[0]]
    for t in times[1:]:
        if t - kept[-1] >= CYCLE_RANGE[0] * period:
            kept.append(t)
    kept = np.asarray(kept)
    dk = np.diff(kept) / period
    out = dict(metrics)
    if kept.size >= 2 and np.all((dk >= CYCLE_RANGE[0]) & (dk <= CYCLE_RANGE[1])):
        out["merged_strike_times_s"] = sorted(set(times.tolist()) - set(kept.tolist()))
        out["cycle_times_s"] = kept.tolist()
        out["cycles_analyzed"] = int(kept.size - 1)
        out["cycles"] = int(round(metrics["cycles"] * (kept.size - 1) / (times.size - 1)))
        return out
    out["implausible_cycle_times_s"] = times.tolist()
    out.update(dict.fromkeys(WINDOW_KEYS))
    out["cycles_analyzed"], out["cycle_times_s"] = 0, []
    out["cycles"] = 0
    out["pathological_features"] = dict.fromkeys(metrics["pathological_features"])
    out["pathological_measures"] = dict.fromkeys(metrics["pathological_measures"])
    return out


@eqx.filter_jit
def _members_rollout(members: Member, n: int, kind: str):
    def one(m):
        drive = Drive(push_force=push_schedule(m.params, n, m.push_newtons, m.push_phase),
                      muscle_command=jnp.zeros((n, 2, 9)))
        return rollout(m.params, mark_invalid(m.params, initial_state(m.params, kind)), drive,
                       n)[1]
    return jax.vmap(one)(members)


def simulate_members(members: Member, seconds: float, kind: str = "walking") -> list[dict]:
    """Full trajectories of a batch of sweep `Member`s (push schedules included), in one
    vmapped rollout; a list of numpy trajectories."""
    n = int(round(seconds / float(members.params.config.dt)))
    out = trajectory_to_numpy(_members_rollout(members, n, kind))
    size = len(out["t"])
    return [{k: v[i] for k, v in out.items()} for i in range(size)]


def valid_length(tr: dict) -> int:
    """Samples before the fall."""
    stopped = np.flatnonzero(tr["status"] != STATUS_OK)
    return int(stopped[0]) if stopped.size else len(tr["t"])


# ---------------------------------------------------------------------------------------
# Cycles


def cycle_average(t: np.ndarray, signal: np.ndarray, cycle_times: Sequence[float],
                  n_points: int = 101) -> dict | None:
    """Mean and SD over cycles of `signal` (time x ...) resampled on `n_points` of each cycle.

    `cycle_times`: the cycle boundaries (k + 1 times for k cycles). Returns None without a
    complete cycle, else `{"percent", "mean", "sd", "cycles", "samples"}` (samples: cycles x
    n_points x ...).
    """
    cycle_times = np.asarray(cycle_times, float)
    if cycle_times.size < 2:
        return None
    percent = np.linspace(0.0, 100.0, n_points)
    signal = np.asarray(signal, float)
    flat = signal.reshape(len(t), -1)
    cycles = []
    for start, end in zip(cycle_times[:-1], cycle_times[1:], strict=True):
        inside = (t >= start) & (t <= end)
        phase = 100 * (t[inside] - start) / (end - start)
        cycles.append(np.stack([np.interp(percent, phase, c) for c in flat[inside].T], axis=-1))
    samples = np.stack(cycles).reshape(len(cycles), n_points, *signal.shape[1:])
    return {"percent": percent, "mean": samples.mean(axis=0), "sd": samples.std(axis=0),
            "cycles": len(cycles), "samples": samples}


def analysis_window(tr: dict, metrics: dict) -> slice | None:
    """Sample slice of the analysed cycles of `gait_metrics`, or None without one."""
    times = metrics.get("cycle_times_s") or []
    if len(times) < 2:
        return None
    t = tr["t"]
    return slice(int(np.searchsorted(t, times[0])), int(np.searchsorted(t, times[-1])))


def elevation_angles(q: np.ndarray, leg: int = 0) -> np.ndarray:
    """Thigh, shank and foot elevation angles [rad] of `leg` (time x 3): each segment's
    absolute angle from the downward vertical (`body.segment_angles`, CCW +)."""
    seg = np.asarray(jax.vmap(body_.segment_angles)(jnp.asarray(q)))
    return seg[:, 1 + 3 * leg: 4 + 3 * leg]


# ---------------------------------------------------------------------------------------
# PCA and planarity


def pca(x: np.ndarray) -> dict:
    """PCA of `x` (samples x channels), centred, by SVD.

    Returns `explained` (fraction of variance per component, descending), `components`
    (components x channels, unit rows), `scores` (samples x components) and `mean`.
    """
    x = np.asarray(x, float)
    mean = x.mean(axis=0)
    u, s, vt = np.linalg.svd(x - mean, full_matrices=False)
    var = s**2
    total = var.sum()
    explained = var / total if total > 0 else np.zeros_like(var)
    return {"explained": explained, "components": vt, "scores": u * s, "mean": mean}


def planarity(angles: np.ndarray) -> dict:
    """Planarity of a 3-D loop (e.g. thigh, shank, foot elevation angles, samples x 3).

    `variance_explained`: fraction of the total variance lying in the best-fitting plane (the
    first two principal components; 1 for a planar set), `normal` the plane's unit normal,
    `explained` per component.
    """
    p = pca(angles)
    return {"variance_explained": float(p["explained"][:2].sum()),
            "normal": p["components"][2], "explained": p["explained"]}


# ---------------------------------------------------------------------------------------
# Batched bisection


def bisect_batched(survives: Callable[[np.ndarray], np.ndarray], lo: np.ndarray, hi: np.ndarray,
                   rounds: int, points: int = 1, callback: Callable | None = None) -> dict:
    """Largest value that survives, for every member at once, by batched k-section.

    **Arguments:**
    - `survives(values)`: values `(members, points)` -> bool `(members, points)`; called once
      per round with every member's candidates (one vmapped batch).
    - `lo`, `hi` `(members,)`: starting bracket. Round 0 evaluates both ends in one call; a
      member whose `lo` fails gets `best` NaN (`status` "lo fails"), one whose `hi` survives
      gets `best = hi` (`status` "hi survives").
    - `rounds`: refinement rounds; each places `points` equally spaced interior candidates in
      every open bracket and keeps the sub-bracket between the last survivor and the first
      failure (survival assumed monotone), shrinking it by `points + 1`.

    **Returns:** `best` (largest surviving value), `first_fail` (bracket top), `status`,
    `calls`.
    """
    lo, hi = np.asarray(lo, float).copy(), np.asarray(hi, float).copy()
    ends = np.asarray(survives(np.stack([lo, hi], axis=1)), bool)
    calls = 1
    status = np.where(~ends[:, 0], "lo fails", np.where(ends[:, 1], "hi survives", "bracketed"))
    open_ = status == "bracketed"
    for r in range(rounds):
        if not open_.any():
            break
        frac = np.arange(1, points + 1) / (points + 1)
        values = lo[:, None] + (hi - lo)[:, None] * frac[None, :]
        ok = np.asarray(survives(values), bool)
        calls += 1
        for i in np.flatnonzero(open_):
            fails = np.flatnonzero(~ok[i])
            first = fails[0] if fails.size else points
            new_lo = values[i, first - 1] if first > 0 else lo[i]
            new_hi = values[i, first] if first < points else hi[i]
            lo[i], hi[i] = new_lo, new_hi
        if callback is not None:
            callback(r + 1, lo, hi)
    best = np.where(status == "lo fails", np.nan, np.where(status == "hi survives", hi, lo))
    return {"best": best, "first_fail": np.where(status == "bracketed", hi, np.nan),
            "status": status.tolist(), "calls": calls}


# ---------------------------------------------------------------------------------------
# Failure modes


def failure_mode(tr: dict, params: ModelParams, lookback_s: float = 0.3) -> str:
    """A short description of how a rollout ended: 'no fall', or the fall's direction
    ('forward'/'backward' from the trunk pitch or the hip dropping) plus 'toe scuff' when, in
    the last `lookback_s` before the fall, a toe touched the ground (vertical force > 0) while
    its own heel was off and the toe moved forward faster than 0.3 m/s (a swing-foot strike),
    and 'trip' when the fall is forward with the COM ahead of both feet."""
    n = valid_length(tr)
    if n == len(tr["t"]):
        return "no fall"
    dt = params.config.dt
    q = tr["q"][n - 1]
    pitch = q[2]
    lo = max(0, n - int(round(lookback_s / dt)))
    fy = tr["ground_force"][lo:n, :, 1]
    toe_x = tr["contact_position"][lo:n, [1, 3], 0]
    toe_v = np.gradient(toe_x, dt, axis=0) if n - lo > 1 else np.zeros_like(toe_x)
    scuff = any(np.any((fy[:, 2 * leg + 1] > 0) & (fy[:, 2 * leg] <= 0) & (toe_v[:, leg] > 0.3))
                for leg in (0, 1))
    com_x = tr["com"][n - 1, 0]
    ahead = com_x > tr["contact_position"][n - 1, :, 0].max()
    direction = "forward" if pitch > 0 else "backward"
    hip_low = q[1] < float(params.fall.min_hip_height) + 0.02
    parts = [f"{direction} fall ({'hip dropped' if hip_low else 'trunk pitch limit'}, "
             f"pitch {np.rad2deg(pitch):.0f} deg)"]
    if direction == "forward" and ahead:
        parts.append("trip (COM ahead of both feet)")
    if scuff:
        parts.append("toe scuff")
    return ", ".join(parts)


@eqx.filter_jit
def _continue(params: ModelParams, state, n: int):
    from .floquet import advance

    def one(p):
        end = advance(p, mark_invalid(p, state), n)
        return end.status, end.fall_time, body_.center_of_mass(p.body, end.plant.q)[0]
    return jax.vmap(one)(params)


def continue_members(params: ModelParams, state, seconds: float) -> dict:
    """Roll a batch of parameter sets (leading axis) on from one shared `state` for
    `seconds`, one vmapped call; returns host `fell`, `fall_time_s` (absolute, NaN if
    standing) and `com_x_end`."""
    n = int(round(seconds / params.config.dt))
    status, fall, com = _continue(params, state, n)
    fell = np.asarray(status) != STATUS_OK
    return {"fell": fell, "fall_time_s": np.where(fell, np.asarray(fall), np.nan),
            "com_x_end": np.asarray(com)}


def state_at(params: ModelParams, seconds: float, kind: str = "walking"):
    """The model state after `seconds` of a rollout from `initial_state(params, kind)`."""
    from .floquet import advance
    n = int(round(seconds / params.config.dt))
    return eqx.filter_jit(advance)(params, mark_invalid(params, initial_state(params, kind)), n)
