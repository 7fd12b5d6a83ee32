"""Batched parameter sweeps: speed, push, sensitivity and lesion grids in one vmapped call.

A sweep is the Cartesian product of `Axis` objects. Each axis has `n` entries; entry `i` sets
(or scales) `k` targets, leaves of a `Member` (a `ModelParams` plus a push size and phase), to
the `k` numbers of row `i` of `Axis.values`. `grid_members` builds the whole batch with
`jax.vmap` and `eqx.tree_at`, so every member differs from the base parameters only in the
swept leaves. `run_sweep` rolls every member out and reduces its trajectory to a `Summary` of
scalars inside JAX (no trajectory is stored, no host loop runs over members), in chunks of the
batch that show progress on stderr, optionally sharded over a device mesh (`jax.sharding.Mesh`
over the batch axis): each device runs its part of each chunk, and the results are identical to
the unsharded run. With a `checkpoint_dir`, the finished chunks' summaries are saved after each
chunk (`sbbw_jax.checkpoint`: atomic, checksummed), and `resume=True` continues an interrupted
sweep from the newest valid checkpoint with a result bit-identical to an uninterrupted run.
A member whose swept values break a parameter rule (`validate.params_valid`, e.g. a negative
mass) is not run: its status is "invalid" and its summary values NaN (None in the rows).

Target paths: `push_newtons` [N] and `push_phase` [cycle fraction] of the member's push, or a
dotted `ModelParams` path with an optional index, such as `pattern.frequency`,
`cerebellum.gk[1]` or `reflex.weights` (a whole array: every element is set or scaled).

Presets (the paper's Figs. 15-19): `speed_axes` (f_PG x eta_PG), `push_axes` (push size x
phase; a 0.2 s push at the trunk COM from t = (3 + phase) / f_PG, as `sbbw walk`), `LESIONS`
and `lesion_axis` (Fig. 19), `SENSITIVITY` and `sensitivity_axis` (Fig. 18, +-30 %).

This module does not import matplotlib (`plotting.sweep_map` draws a `SweepResult`).
"""

import collections
import csv
import dataclasses
import hashlib
import itertools
import json
import math
import operator
import os
import re
import sys
import time
from collections.abc import Sequence

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
import numpy as np
from jaxtyping import Array, Bool, Float, Int

from .checkpoint import dumps_json, hash_arrays, open_manager
from .constants import STATUS_INVALID, STATUS_NAMES, STATUS_OK
from .contact import ground_height
from .params import ModelParams
from .provenance import provenance
from .state import initial_state
from .step import Drive, step
from .validate import check_params, mark_invalid

PUSH_DURATION_S = 0.2  # paper Sect. 4.4 (Fig. 16): 200 ms pushes
PUSH_CYCLE = 3  # a push starts in the 4th pattern-generator cycle (as `sbbw walk`)
BOUNCE_S = 0.02  # s, off-ground gaps shorter than this are contact bounce (as `metrics`)

# Fig. 19's lesions as scale factors on (gk_COM, gk_trunk, I2, W_SR).
LESION_TARGETS = ("cerebellum.gk[0]", "cerebellum.gk[1]", "cerebellum.i2", "reflex.weights")
LESIONS = {
    "none": (1.0, 1.0, 1.0, 1.0),
    "no_com_loop": (0.0, 1.0, 1.0, 1.0),  # Fig. 19a: no trans-cerebellar COM loop
    "weak_trunk_loop": (1.0, 0.3, 1.0, 1.0),  # Fig. 19b: weakened trunk-pitch loop
    "weak_i2": (1.0, 1.0, 0.3, 1.0),  # Fig. 19c: weakened recurrent integrator (both channels)
    "no_reflex": (1.0, 1.0, 1.0, 0.0),  # Fig. 19d: no segmental reflex (presynaptic inhibition)
}
# Fig. 18's parameters (F2 and I2 are diagonal: both channels are scaled).
SENSITIVITY = {"gk1": "cerebellum.gk[0]", "gk2": "cerebellum.gk[1]", "F2": "cerebellum.f2",
               "I2": "cerebellum.i2"}

SUMMARY_FIELDS = ("distance_m", "speed_mps", "fell", "fall_time_s", "landings",
                  "max_abs_trunk_pitch_deg", "min_hip_height_m", "status")


class Member(eqx.Module):
    """One sweep member: parameters plus a push (`push_newtons` 0 for none)."""

    params: ModelParams
    push_newtons: Float[Array, ""]  # N, forward +, at the trunk COM for PUSH_DURATION_S
    push_phase: Float[Array, ""]  # onset in cycles after PUSH_CYCLE cycles, in [0, 1)


class Summary(eqx.Module):
    """Per-member outcome of a rollout, computed in JAX (leading batch axis in a sweep).

    Before the fall (outputs with status ok): `distance_m` COM x travelled [m];
    `landings` foot landings of both feet (rising edges of R_t > 0.5, bounces shorter than
    `BOUNCE_S` bridged, as `gait_metrics`); `max_abs_trunk_pitch_deg`; `min_hip_height_m` above
    the ground. `fell`; `fall_time_s` (NaN if it did not fall); `speed_mps` mean COM speed over
    the last `window_s` of the rollout (NaN if it fell); `status` at the end (0 ok, 1 fell, 2
    non-finite, 3 invalid: the member's parameters break a rule of `validate.params_valid`, it
    was never run, and its values are NaN, `fell` False and `landings` 0).
    """

    distance_m: Float[Array, ""]
    speed_mps: Float[Array, ""]
    fell: Bool[Array, ""]
    fall_time_s: Float[Array, ""]
    landings: Int[Array, ""]
    max_abs_trunk_pitch_deg: Float[Array, ""]
    min_hip_height_m: Float[Array, ""]
    status: Int[Array, ""]


# ---------------------------------------------------------------------------------------
# Axes

@dataclasses.dataclass(frozen=True)
class Axis:
    """One sweep axis: entry `i` sets (`mode="set"`) or scales (`"scale"`) each target.

    - `name`: column name in the table. `labels`: one text per entry.
    - `targets`: `k` target paths (see the module docstring).
    - `values`: float array `(n, k)`; row `i` holds entry `i`'s number for each target.
    """

    name: str
    labels: tuple[str, ...]
    targets: tuple[str, ...]
    values: np.ndarray
    mode: str = "set"

    def __post_init__(self):
        values = np.asarray(self.values, dtype=float)
        if values.ndim == 1:
            values = values[:, None]
        object.__setattr__(self, "values", values)
        if values.shape != (len(self.labels), len(self.targets)) or not len(self.labels):
            raise ValueError(f"axis {self.name}: values must be (entries, targets) = "
                             f"({len(self.labels)}, {len(self.targets)}) with at least one "
                             f"entry, got {values.shape}")
        if not np.all(np.isfinite(values)):
            raise ValueError(f"axis {self.name}: values must be finite")
        if self.mode not in ("set", "scale"):
            raise ValueError(f"axis {self.name}: mode must be 'set' or 'scale', got {self.mode!r}")
        for target in self.targets:
            _parse_target(target)

    def __len__(self) -> int:
        return len(self.labels)


def param_axis(path: str, values: Sequence[float], scale: bool = False,
               name: str | None = None) -> Axis:
    """An axis over one target: `values` set it, or multiply it with `scale=True`."""
    values = [float(v) for v in values]
    return Axis(name=name or (f"{path}_scale" if scale else path),
                labels=tuple(f"{v:g}" for v in values), targets=(path,),
                values=np.asarray(values), mode="scale" if scale else "set")


def speed_axes(f_pg: Sequence[float] = (1.1, 1.3),
               eta_pg: Sequence[float] = (1.0, 1.2)) -> list[Axis]:
    """Fig. 15's grid: pattern-generator frequency f_PG [Hz] x intensity eta_PG."""
    return [param_axis("pattern.frequency", f_pg, name="f_pg"),
            param_axis("pattern.intensity", eta_pg, name="eta_pg")]


def push_axes(newtons: Sequence[float] = (-75.0, 0.0, 70.0),
              phases: Sequence[float] = (0.0, 0.25, 0.5, 0.75)) -> list[Axis]:
    """Fig. 16's grid: push size [N] (forward +) x onset phase [cycle fraction]."""
    for phase in phases:
        if not 0 <= phase < 1:
            raise ValueError(f"push phases must be in [0, 1), got {phase}")
    return [param_axis("push_newtons", newtons, name="push_newtons"),
            param_axis("push_phase", phases, name="push_phase")]


def lesion_axis(names: Sequence[str] = tuple(LESIONS)) -> Axis:
    """Fig. 19's lesions (`LESIONS` names), as scale factors on `LESION_TARGETS`."""
    unknown = [n for n in names if n not in LESIONS]
    if unknown:
        raise ValueError(f"unknown lesion {unknown[0]!r}; known: {', '.join(LESIONS)}")
    return Axis(name="lesion", labels=tuple(names), targets=LESION_TARGETS,
                values=np.asarray([LESIONS[n] for n in names]), mode="scale")


def sensitivity_axis(names: Sequence[str] = tuple(SENSITIVITY),
                     scales: Sequence[float] = (0.7, 1.3), nominal: bool = True) -> Axis:
    """Fig. 18's one-at-a-time sensitivity: each `SENSITIVITY` parameter times each scale.

    Entries are labelled like `gk2 x1.3`; `nominal` adds the unchanged model first. `names`
    may also be target paths (e.g. `pattern.intensity`).
    """
    paths = tuple(SENSITIVITY.get(n, n) for n in names)
    labels, rows = (["nominal"], [np.ones(len(paths))]) if nominal else ([], [])
    for j, name in enumerate(names):
        for s in scales:
            labels.append(f"{name} x{float(s):g}")
            rows.append(np.ones(len(paths)))
            rows[-1][j] = float(s)
    return Axis(name="sensitivity", labels=tuple(labels), targets=paths,
                values=np.asarray(rows), mode="scale")


PRESETS = {
    "speed": lambda: speed_axes(),
    "push": lambda: push_axes(),
    "sensitivity": lambda: [sensitivity_axis()],
    "lesion": lambda: [lesion_axis()],
}


# ---------------------------------------------------------------------------------------
# Building the batch

_TARGET = re.compile(r"^([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*)(?:\[(\s*\d+\s*(?:,\s*\d+\s*)*)\])?$")


def _parse_target(target: str):
    """(attribute names, index tuple or None) of a target path; ValueError if malformed."""
    match = _TARGET.match(target.strip())
    if not match:
        raise ValueError(f"target {target!r}: expected push_newtons, push_phase or a dotted "
                         f"ModelParams path with an optional index, e.g. cerebellum.gk[1]")
    names = match.group(1).split(".")
    index = None if match.group(2) is None else tuple(int(i) for i in match.group(2).split(","))
    if names[0] in ("push_newtons", "push_phase"):
        if len(names) > 1 or index is not None:
            raise ValueError(f"target {target!r}: {names[0]} is a scalar with no fields")
        return names, index
    return ["params", *names], index


def _getter(names):
    """The function reading attribute path `names` of a `Member`."""
    return operator.attrgetter(".".join(names))


def check_targets(params: ModelParams, axes: Sequence[Axis]) -> None:
    """Raise `ValueError` naming the first axis target that does not exist in `params`."""
    member = Member(params, jnp.zeros(()), jnp.zeros(()))
    for axis in axes:
        for target in axis.targets:
            names, index = _parse_target(target)
            try:
                leaf = _getter(names)(member)
            except AttributeError:
                raise ValueError(f"axis {axis.name}: {target!r} is not a parameter") from None
            if not isinstance(leaf, jax.Array):
                raise ValueError(f"axis {axis.name}: {target!r} is a group, not an array; "
                                 f"name one of its fields")
            if index is not None:
                if len(index) != leaf.ndim or any(not 0 <= i < n
                                                  for i, n in zip(index, leaf.shape)):
                    raise ValueError(f"axis {axis.name}: index {list(index)} of {target!r} "
                                     f"out of range for shape {leaf.shape}")


def _apply(member: Member, axis: Axis, row) -> Member:
    """`member` with each of the axis's targets set or scaled by `row[j]` (traceable)."""
    for j, target in enumerate(axis.targets):
        names, index = _parse_target(target)
        value = row[j]

        def replace(leaf, value=value, index=index):
            value = value.astype(leaf.dtype)
            if index is None:
                return leaf * value if axis.mode == "scale" else jnp.full_like(leaf, value)
            new = leaf[index] * value if axis.mode == "scale" else value
            return leaf.at[index].set(new)

        member = eqx.tree_at(_getter(names), member, replace_fn=replace)
    return member


def grid_size(axes: Sequence[Axis]) -> int:
    return math.prod(len(a) for a in axes)


def grid_rows(axes: Sequence[Axis]) -> list[dict]:
    """One dict per member (the grid in C order, last axis fastest): axis name -> label."""
    return [{a.name: a.labels[i] for a, i in zip(axes, idx, strict=True)}
            for idx in itertools.product(*(range(len(a)) for a in axes))]


def grid_members(params: ModelParams, axes: Sequence[Axis]) -> Member:
    """The batch of `Member`s (leading axis `grid_size(axes)`, C order) built with vmap."""
    check_targets(params, axes)
    dtype = params.pattern.frequency.dtype
    base = Member(params, jnp.zeros((), dtype), jnp.zeros((), dtype))
    if not axes:
        return jtu.tree_map(lambda x: x[None], base)
    idx = np.indices([len(a) for a in axes]).reshape(len(axes), -1)
    rows = [jnp.asarray(a.values[i], dtype) for a, i in zip(axes, idx, strict=True)]

    def build(*axis_rows):
        member = base
        for axis, row in zip(axes, axis_rows, strict=True):
            member = _apply(member, axis, row)
        return member

    return jax.vmap(build)(*rows)


# ---------------------------------------------------------------------------------------
# One member's rollout and summary

def push_schedule(params: ModelParams, n_steps: int, newtons, phase):
    """Push force [N] at each of `n_steps` steps: `newtons` for 0.2 s from (3 + phase) / f_PG.

    Traceable in `params`, `newtons` and `phase` (the same schedule as `cli.push_drive`).
    """
    t = jnp.arange(n_steps) * params.config.dt
    start = (PUSH_CYCLE + phase) / params.pattern.frequency
    return jnp.where((t >= start) & (t < start + PUSH_DURATION_S), newtons, 0.0)


class _Tally(eqx.Module):
    """Running reductions of the outputs before the fall (scan carry)."""

    com0: Array
    com_last_ok: Array
    com_window: Array
    com_end: Array
    max_pitch: Array
    min_hip: Array
    landings: Array
    off_run: Array  # steps since each foot was last on the ground
    from_start: Array  # each foot has been off since t = 0
    prev_on: Array
    fall_time: Array
    status: Array


def summarize(member: Member, seconds: float, kind: str = "walking",
              window_s: float = 1.0) -> Summary:
    """Roll `member` out for `seconds` from `initial_state(params, kind)` and summarise it.

    Pure and traceable (vmap it over a batch of members); `seconds`, `kind` and `window_s`
    are static. Only running reductions are carried, so memory does not grow with `seconds`.
    A member with invalid parameters (`validate.mark_invalid`) stays frozen at its start and
    is summarised as status invalid with NaN values.
    """
    params = member.params
    dt = params.config.dt
    n = int(round(seconds / dt))
    window_start = max(0, n - int(round(window_s / dt)))
    gap = int(round(BOUNCE_S / dt))
    dtype = params.pattern.frequency.dtype
    drive = Drive(push_force=push_schedule(params, n, member.push_newtons, member.push_phase))
    state0 = mark_invalid(params, initial_state(params, kind))
    inf = jnp.asarray(jnp.inf, dtype)
    tally0 = _Tally(
        com0=jnp.zeros((), dtype), com_last_ok=jnp.zeros((), dtype),
        com_window=jnp.zeros((), dtype), com_end=jnp.zeros((), dtype), max_pitch=-inf,
        min_hip=inf, landings=jnp.zeros((), jnp.int32), off_run=jnp.zeros(2, jnp.int32),
        from_start=jnp.ones(2, bool), prev_on=jnp.zeros(2, bool),
        fall_time=jnp.asarray(jnp.nan, dtype), status=jnp.zeros((), jnp.int32))

    def body(carry, xs):
        state, tally = carry
        i, push = xs
        state, out = step(params, state, Drive(push_force=push))
        ok = out.status == STATUS_OK
        x = out.com[0]
        on = out.tactile > 0.5
        edge = (i > 0) & on & ~tally.prev_on & (tally.from_start | (tally.off_run >= gap))
        hip = out.q[1] - ground_height(params.contact, out.q[0])
        tally = _Tally(
            com0=jnp.where(i == 0, x, tally.com0),
            com_last_ok=jnp.where(ok, x, tally.com_last_ok),
            com_window=jnp.where(i == window_start, x, tally.com_window),
            com_end=x,
            max_pitch=jnp.where(ok, jnp.maximum(tally.max_pitch, jnp.abs(out.q[2])),
                                tally.max_pitch),
            min_hip=jnp.where(ok, jnp.minimum(tally.min_hip, hip), tally.min_hip),
            landings=tally.landings + jnp.where(ok, jnp.sum(edge), 0).astype(jnp.int32),
            off_run=jnp.where(on, 0, tally.off_run + 1),
            from_start=tally.from_start & ~on,
            prev_on=on,
            fall_time=jnp.where(~ok & jnp.isnan(tally.fall_time), out.t, tally.fall_time),
            status=out.status,
        )
        return (state, tally), None

    (_, tally), _ = jax.lax.scan(body, (state0, tally0),
                                 (jnp.arange(n), drive.push_force))
    invalid = tally.status == STATUS_INVALID  # never ran: nothing was measured

    def measured(x):
        return jnp.where(invalid, jnp.nan, x)

    fell = ~jnp.isnan(tally.fall_time) & ~invalid
    window = (n - window_start) * dt
    return Summary(
        distance_m=measured(tally.com_last_ok - tally.com0),
        speed_mps=jnp.where(fell | invalid, jnp.nan,
                            (tally.com_end - tally.com_window) / window),
        fell=fell, fall_time_s=measured(tally.fall_time),
        landings=jnp.where(invalid, 0, tally.landings),
        max_abs_trunk_pitch_deg=measured(jnp.rad2deg(tally.max_pitch)),
        min_hip_height_m=measured(tally.min_hip), status=tally.status,
    )


def _split_fixed(members: Member) -> tuple[Member, Member]:
    """(varying, fixed): the leaves that differ between members (leading batch axis kept) and
    those equal in every member (one copy, no batch axis; NaN equals NaN). Where no leaf
    differs (a grid of one member, or of equal ones) the push size stays batched, so that
    the batch has a batched leaf."""
    def same(x):
        x = np.asarray(x)
        return bool(np.all((x == x[:1]) | (np.isnan(x) & np.isnan(x[:1]))
                           if np.issubdtype(x.dtype, np.inexact) else x == x[:1]))

    is_fixed = jtu.tree_map(same, members)
    if all(jtu.tree_leaves(is_fixed)):
        is_fixed = eqx.tree_at(lambda m: m.push_newtons, is_fixed, False)
    varying, fixed = eqx.partition(members, jtu.tree_map(operator.not_, is_fixed))
    return varying, jtu.tree_map(lambda x: x[0], fixed)


_CHUNK_FUNCTIONS: collections.OrderedDict = collections.OrderedDict()  # the newest last
_CHUNK_FUNCTIONS_KEPT = 8


def _chunk_function(fixed: Member, seconds: float, kind: str, window_s: float, mesh):
    """The compiled summary of one chunk of varying leaves, `fn(varying) -> Summary`. The
    leaves every member shares (`fixed`) are compile-time constants, not a batch of copies:
    XLA folds their values into the step (zero gains, one-hot routings), and a batch of 512
    runs 1.2x faster than with every leaf batched (docs/notes/performance.md, session 24).
    On a mesh each device runs its own slice of the chunk (`shard_map` over its "batch" axis),
    with no cross-device traffic in the loop (the partitioner would otherwise exchange the
    delay lines' rows every step). The last `_CHUNK_FUNCTIONS_KEPT` are kept, by the fixed
    leaves' values and the settings, so that repeated sweeps of one set (a bisection) compile
    once."""
    digest = hashlib.sha256()
    hash_arrays(digest, jtu.tree_leaves(fixed))
    key = (digest.hexdigest(), jtu.tree_structure(fixed), seconds, kind, window_s, mesh)
    if key in _CHUNK_FUNCTIONS:
        _CHUNK_FUNCTIONS.move_to_end(key)
        return _CHUNK_FUNCTIONS[key]

    def batch(varying):
        return jax.vmap(lambda v: summarize(eqx.combine(v, fixed), seconds, kind,
                                            window_s))(varying)

    if mesh is None:
        function = jax.jit(batch)
    else:
        spec = jax.sharding.PartitionSpec("batch")
        function = jax.jit(jax.shard_map(batch, mesh=mesh, in_specs=spec, out_specs=spec,
                                         check_vma=False))
    _CHUNK_FUNCTIONS[key] = function
    while len(_CHUNK_FUNCTIONS) > _CHUNK_FUNCTIONS_KEPT:
        _CHUNK_FUNCTIONS.popitem(last=False)
    return function


# ---------------------------------------------------------------------------------------
# Running a sweep

@dataclasses.dataclass
class SweepResult:
    """A finished sweep: `axes`, `rows` (one dict per member: axis labels, then the summary),
    `summary` (host NumPy `Summary` fields, each `(grid_size,)`), and the run `settings`."""

    axes: list[Axis]
    rows: list[dict]
    summary: dict[str, np.ndarray]
    settings: dict

    def grid(self, field: str) -> np.ndarray:
        """A summary field reshaped to the grid, `(len(axis_0), len(axis_1), ...)`."""
        return self.summary[field].reshape([len(a) for a in self.axes])


class _Progress:
    """A text progress bar on a stream (stderr): redrawn in place on a terminal."""

    def __init__(self, total: int, stream=None, width: int = 30):
        self.total, self.width, self.start = total, width, time.monotonic()
        self.stream = sys.stderr if stream is None else stream
        self.tty = getattr(self.stream, "isatty", lambda: False)()

    def update(self, done: int, members: int, of_members: int) -> None:
        filled = int(round(self.width * done / self.total))
        bar = "#" * filled + "." * (self.width - filled)
        text = (f"sweep [{bar}] chunk {done}/{self.total}, {members}/{of_members} runs, "
                f"{time.monotonic() - self.start:.1f} s")
        end = "\n" if not self.tty or done == self.total else ""
        self.stream.write(("\r" if self.tty else "") + text + end)
        self.stream.flush()

    def note(self, text: str) -> None:
        """A line of its own (before the bar is drawn: resuming, refused checkpoints)."""
        self.stream.write(f"sweep: {text}\n")
        self.stream.flush()


def _mesh(devices):
    """A 1-D `Mesh` with axis "batch" over `devices` (a count or a device list), or None."""
    if devices is None:
        return None
    if isinstance(devices, int):
        available = jax.devices()
        if not 1 <= devices <= len(available):
            raise ValueError(f"devices must be between 1 and {len(available)} (the devices "
                             f"JAX sees), got {devices}")
        devices = available[:devices]
    return jax.sharding.Mesh(np.asarray(devices), ("batch",))


def run_sweep(params: ModelParams, axes: Sequence[Axis], seconds: float = 2.0, *,
              kind: str = "walking", window_s: float = 1.0, chunk_size: int | None = None,
              devices=None, progress: bool | None = True, stream=None,
              checkpoint_dir: str | os.PathLike | None = None, resume: bool = False,
              keep: int = 3) -> SweepResult:
    """Roll out every member of the grid `axes` over `params` and summarise each.

    **Arguments:**
    - `seconds`: rollout length [s]; `kind`: "walking" or "standing" initial state;
      `window_s`: the last seconds over which `speed_mps` is averaged.
    - `chunk_size`: members per compiled call (default: the whole grid, at most 64), rounded
      up to a multiple of the device count; the last chunk is padded with copies of its last
      member (computed and dropped). Progress is reported per chunk.
    - `devices`: None (JAX's default device), a count (the first that many of
      `jax.devices()`) or a list of devices: each chunk is sharded over a 1-D mesh with axis
      "batch" (`NamedSharding(mesh, PartitionSpec("batch"))`), one slice per device.
    - `progress`: print a progress bar to `stream` (default stderr), and notes on resuming.
    - `checkpoint_dir`: after each chunk, save the summaries of the chunks finished so far as
      checkpoint `ckpt-<chunks done>.ckpt` there (atomic and checksummed, the newest `keep`
      kept; meta: the sweep's fingerprint, see `sweep_fingerprint`, and `provenance()`). A
      folder that already holds checkpoints is refused unless `resume` is set.
    - `resume`: continue from the newest valid checkpoint in `checkpoint_dir` (a damaged one is
      refused and the previous used; none: start afresh), skipping its finished chunks. The
      result is bit-identical to an uninterrupted sweep.

    **Returns:** a `SweepResult` (members in C order of `axes`, last axis fastest). Members
    whose parameters break a rule of `validate.params_valid` have status "invalid" and no
    values (see `Summary`).

    **Raises:** `ValueError` for bad arguments, and on resuming a checkpoint of another sweep
    (naming what differs: the grid, the base parameters or a setting).
    """
    if seconds <= 0 or window_s <= 0:
        raise ValueError(f"seconds and window_s must be > 0, got {seconds}, {window_s}")
    if kind not in ("walking", "standing"):
        raise ValueError(f"kind must be 'walking' or 'standing', got {kind!r}")
    check_params(params)
    axes = list(axes)
    members = grid_members(params, axes)
    total = grid_size(axes)
    mesh = _mesh(devices)
    n_dev = 1 if mesh is None else mesh.size
    size = min(total, 64) if chunk_size is None else int(chunk_size)
    if size < 1:
        raise ValueError(f"chunk_size must be >= 1, got {chunk_size}")
    size = -(-size // n_dev) * n_dev
    n_chunks = -(-total // size)
    settings = {"seconds": float(seconds), "kind": kind, "window_s": float(window_s),
                "chunk_size": size, "devices": n_dev, "members": total,
                "dt": params.config.dt}
    manager = open_manager(checkpoint_dir, keep, resume, "sweep")
    fingerprint = sweep_fingerprint(params, axes, settings)
    sharding = None if mesh is None else jax.sharding.NamedSharding(
        mesh, jax.sharding.PartitionSpec("batch"))
    bar = _Progress(n_chunks, stream) if progress else None
    done, parts = _restore(manager, fingerprint, bar) if resume else (0, [])
    varying, fixed = _split_fixed(members)
    summarize_chunk = _chunk_function(fixed, float(seconds), kind, float(window_s), mesh)
    for c in range(done, n_chunks):
        lo, hi = c * size, min((c + 1) * size, total)
        pad = np.minimum(np.arange(lo, lo + size), hi - 1)
        chunk = jtu.tree_map(lambda x, pad=pad: x[pad], varying)
        if sharding is not None:
            chunk = jax.device_put(chunk, sharding)
        out = summarize_chunk(chunk)
        parts.append({name: np.asarray(getattr(out, name))[:hi - lo]
                      for name in SUMMARY_FIELDS})
        if manager is not None:
            manager.save(c + 1, _joined(parts), {"sweep": fingerprint, "chunks_done": c + 1,
                                                 "n_chunks": n_chunks,
                                                 "provenance": provenance()})
        if bar:
            bar.update(c + 1, hi, total)
    summary = _joined(parts)
    return SweepResult(axes=axes, rows=_rows(axes, summary), summary=summary,
                       settings=settings)


def _joined(parts: list[dict]) -> dict[str, np.ndarray]:
    """Summary fields of consecutive chunks, concatenated."""
    return {name: np.concatenate([p[name] for p in parts]) for name in SUMMARY_FIELDS}


def _rows(axes: Sequence[Axis], summary: dict[str, np.ndarray]) -> list[dict]:
    """`SweepResult.rows`: axis labels, then JSON values (an invalid member's all None) and
    the status name."""
    rows = []
    for i, labels in enumerate(grid_rows(axes)):
        status = int(summary["status"][i])
        rows.append({**labels, **{name: None if status == STATUS_INVALID
                                  else _json_value(summary[name][i])
                                  for name in SUMMARY_FIELDS}})
        rows[-1]["status"] = STATUS_NAMES[status]
    return rows


def sweep_fingerprint(params: ModelParams, axes: Sequence[Axis], settings: dict) -> dict:
    """What a sweep checkpoint must match to be resumed: `grid`, the SHA-256 of the axes
    (names, labels, targets, values, modes: every member's row); `params`, the SHA-256 of
    the base parameters (their `Config` and every leaf's dtype, shape and bytes); and the run
    `settings` (seconds, kind, window_s, chunk_size, devices, members, dt)."""
    grid = hashlib.sha256(dumps_json(_axes_json(axes)).encode()).hexdigest()
    h = hashlib.sha256(repr(params.config).encode())
    hash_arrays(h, jtu.tree_leaves(params))
    return {"grid": grid, "params": h.hexdigest(), "settings": dict(settings)}


def _difference(saved, current: dict) -> str | None:
    """What differs between a checkpoint's fingerprint and this sweep's, or None."""
    if not isinstance(saved, dict):
        return "not a sweep checkpoint"
    if saved.get("grid") != current["grid"]:
        return "the grid differs (axes, labels, targets, values or modes)"
    if saved.get("params") != current["params"]:
        return "the base parameters differ (a value, dtype or the Config)"
    for name, value in current["settings"].items():
        old = saved.get("settings", {}).get(name)
        if old != value:
            return f"settings.{name} differs ({old!r} in the checkpoint, {value!r} now)"
    return None


def _restore(manager, fingerprint: dict, bar) -> tuple[int, list[dict]]:
    """(chunks done, [their summaries]) from the newest valid checkpoint, or (0, [])."""
    ckpt, refused = manager.latest()
    for reason in refused:
        if bar:
            bar.note(f"refused checkpoint: {reason}")
    if ckpt is None:
        if bar:
            bar.note(f"no checkpoint in {manager.directory}; starting afresh")
        return 0, []
    difference = _difference(ckpt.meta.get("sweep"), fingerprint)
    if difference:
        raise ValueError(f"{ckpt.path}: written by a different sweep: {difference}; resume "
                         f"with the same grid, parameters and settings, or use another "
                         f"checkpoint folder")
    done = int(ckpt.meta["chunks_done"])
    if bar:
        bar.note(f"resumed from {ckpt.path} ({done}/{ckpt.meta['n_chunks']} chunks done)")
    return done, [{name: ckpt.arrays[name] for name in SUMMARY_FIELDS}]


def _json_value(x):
    x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


# ---------------------------------------------------------------------------------------
# Config files and output

def _numbers(value, where: str) -> list[float]:
    if not isinstance(value, list) or not value or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        raise ValueError(f"{where}: expected a non-empty list of numbers, got {value!r}")
    return [float(v) for v in value]


def axis_from_config(entry: dict, where: str = "axes[0]") -> Axis:
    """One axis from a config object (see `docs/howto/lesion-grid.md` for the format).

    Forms: `{"param": PATH, "values": [...]}` or `{"param": PATH, "scale": [...]}`,
    `{"push_newtons": [...]}`, `{"push_phase": [...]}`, `{"lesion": [names]}`,
    `{"sensitivity": [names or paths], "scales": [...]}`; an optional `"name"` renames the
    column.
    """
    if not isinstance(entry, dict):
        raise ValueError(f"{where}: expected an object, got {entry!r}")
    kinds = [k for k in ("param", "push_newtons", "push_phase", "lesion", "sensitivity")
             if k in entry]
    if len(kinds) != 1:
        raise ValueError(f"{where}: needs exactly one of param, push_newtons, push_phase, "
                         f"lesion, sensitivity; got {sorted(entry)}")
    allowed = {"param": {"param", "values", "scale", "name"},
               "push_newtons": {"push_newtons", "name"}, "push_phase": {"push_phase", "name"},
               "lesion": {"lesion", "name"},
               "sensitivity": {"sensitivity", "scales", "nominal", "name"}}[kinds[0]]
    unknown = sorted(set(entry) - allowed)
    if unknown:
        raise ValueError(f"{where}.{unknown[0]}: unknown field; allowed: "
                         f"{', '.join(sorted(allowed))}")
    name = entry.get("name")
    kind = kinds[0]
    if kind == "param":
        if ("values" in entry) == ("scale" in entry):
            raise ValueError(f"{where}: give exactly one of values or scale")
        scaled = "scale" in entry
        values = _numbers(entry["scale" if scaled else "values"],
                          f"{where}.{'scale' if scaled else 'values'}")
        return param_axis(str(entry["param"]), values, scale=scaled, name=name)
    if kind == "push_phase":
        axis = push_axes([0.0], _numbers(entry[kind], f"{where}.push_phase"))[1]
    elif kind == "push_newtons":
        axis = param_axis("push_newtons", _numbers(entry[kind], f"{where}.push_newtons"))
    elif kind == "lesion":
        names = entry[kind]
        if not isinstance(names, list) or not names:
            raise ValueError(f"{where}.lesion: expected a list of {', '.join(LESIONS)}")
        axis = lesion_axis(names)
    else:
        names = entry[kind]
        if not isinstance(names, list) or not names:
            raise ValueError(f"{where}.sensitivity: expected a list of names "
                             f"({', '.join(SENSITIVITY)}) or parameter paths")
        axis = sensitivity_axis(names, _numbers(entry.get("scales", [0.7, 1.3]),
                                                f"{where}.scales"),
                                nominal=bool(entry.get("nominal", True)))
    return dataclasses.replace(axis, name=name) if name else axis


CONFIG_FIELDS = ("grid", "axes", "seconds", "kind", "window_s", "chunk_size", "params",
                 "metric")


def load_config(path: str | os.PathLike) -> dict:
    """Read a sweep config (JSON, or TOML with Python >= 3.11) into `{"axes": [Axis], ...}`.

    Fields: `grid` (a preset: speed, push, sensitivity, lesion) or `axes` (a list, see
    `axis_from_config`), and optionally `seconds`, `kind`, `window_s`, `chunk_size`, `params`
    (a parameter file, relative to the config file), `metric` (the map's summary field).
    """
    path = os.fspath(path)
    with open(path, "rb") as f:
        raw = f.read()
    try:
        if path.endswith(".toml"):
            import tomllib
            data = tomllib.loads(raw.decode())
        else:
            data = json.loads(raw)
    except (ValueError, ImportError) as e:
        raise ValueError(f"{path}: cannot read ({e})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected an object with fields {', '.join(CONFIG_FIELDS)}")
    unknown = sorted(set(data) - set(CONFIG_FIELDS))
    if unknown:
        raise ValueError(f"{unknown[0]}: unknown field; allowed: {', '.join(CONFIG_FIELDS)}")
    if ("grid" in data) == ("axes" in data):
        raise ValueError("give exactly one of grid (a preset) or axes (a list)")
    out = {k: data[k] for k in ("seconds", "kind", "window_s", "chunk_size", "metric")
           if k in data}
    if "grid" in data:
        if data["grid"] not in PRESETS:
            raise ValueError(f"grid: must be one of {', '.join(PRESETS)}, got {data['grid']!r}")
        out["grid"] = data["grid"]
        out["axes"] = PRESETS[data["grid"]]()
    else:
        if not isinstance(data["axes"], list) or not data["axes"]:
            raise ValueError("axes: expected a non-empty list of axis objects")
        out["axes"] = [axis_from_config(e, f"axes[{i}]") for i, e in enumerate(data["axes"])]
    if "params" in data:
        out["params"] = os.path.join(os.path.dirname(path), str(data["params"]))
    return out


def write_table(result: SweepResult, path: str | os.PathLike) -> None:
    """Write the tidy table: one CSV row per member, axis columns then summary columns."""
    names = [a.name for a in result.axes] + list(SUMMARY_FIELDS)
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=names)
        writer.writeheader()
        for row in result.rows:
            writer.writerow({k: "" if row[k] is None else row[k] for k in names})


def _axes_json(axes: Sequence[Axis]) -> list[dict]:
    return [{"name": a.name, "labels": list(a.labels), "targets": list(a.targets),
             "values": a.values.tolist(), "mode": a.mode} for a in axes]


def write_json(result: SweepResult, path: str | os.PathLike, **extra) -> None:
    """Write the axes, settings (plus `extra`), rows and `provenance()` (package versions,
    precision) as JSON (NaN written as null)."""
    data = {
        "axes": _axes_json(result.axes),
        "settings": {**result.settings, **extra},
        "rows": result.rows,
        "provenance": provenance(),
    }
    with open(path, "w") as f:
        json.dump(data, f, indent=1, allow_nan=False)
        f.write("\n")
