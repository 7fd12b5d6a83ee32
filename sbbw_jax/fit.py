"""Fitting API: trainable subsets, bounded transforms, gradient (optax) and CMA-ES fits.

A fit is described once, by a `FitProblem` (`make_problem`): starting `ModelParams`, the
trainable subset (`Trainable` specs: parameter paths, optional element masks and bounds), cost
weights and `Targets` (`sbbw_jax.costs`), the start ("walking" or "standing") and optional
truncated gradients. Both optimizers work on one flat vector `z` (z = 0 is the start):

    theta = theta0 + scale * z,   x = transform(theta)   (per trained element)

with `transform` the bijection for the element's bounds (`sbbw_jax.transforms`: sigmoid
between lower and upper, softplus above lower) and `theta0 = transform.inverse(x0)`, so bounds
hold by construction and `scale` makes one unit of z a comparable step for every element.
Untrained elements (masked out) keep their starting values exactly; anthropometry (`body.*`)
is never trainable.

- `fit_gradient`: Adam after `optax.clip_by_global_norm`, a horizon curriculum (list of
  (seconds, iterations)) and optional truncated gradients. A non-finite cost or gradient skips
  the update (parameters and optimizer state untouched) and is logged; parameters that break a
  rule of `validate.params_valid` start their rollout with status "invalid" and cost inf.
- `fit_cmaes`: CMA-ES (`cmaes.CMA`, ask/tell) on the same cost, the whole population evaluated in
  one jitted `jax.vmap` of the rollout.
- Both: checkpoints every N iterations (atomic, checksummed, `sbbw_jax.checkpoint`), `resume`
  from the newest valid checkpoint with results bit-identical to an uninterrupted run, a text
  progress bar on stderr, and a JSON-lines log. `compare_methods` runs both and returns their
  cost curves against evaluations and wall time.
- `FitResult`: final and best parameters, the cost history and `changes`, every trained value
  that moved from the start, and by how much (for shipping calibrated sets with `param_io`).

Why `cmaes`: it is a small numpy-only CMA-ES with an ask/tell interface, the sampler Optuna
uses; it is the field's well-kept choice and adds no heavy dependency (evosax pulls in flax).
"""

import dataclasses
import functools
import hashlib
import math
import os
import sys
import time
from collections.abc import Callable, Sequence

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
import numpy as np
import optax
from jaxtyping import Array, Float

from . import costs as costs_
from .checkpoint import (
    CheckpointError,
    cma_state,
    dumps_json,
    hash_arrays,
    open_manager,
    restore_cma,
)
from .constants import STATUS_INVALID
from .params import ModelParams
from .provenance import provenance
from .simulate import drive_sequence, n_steps_for, rollout
from .state import initial_state
from .transforms import NegSoftplus, Sigmoid, Softplus, inside, make_transform
from .validate import check_params, mark_invalid

# ---------------------------------------------------------------------------------------
# Trainable subsets


def _frozen(x):
    """An array-like as nested tuples (hashable), None as None."""
    if x is None:
        return None
    a = np.asarray(x)
    return a.tolist() if a.ndim == 0 else tuple(map(_frozen, a)) if a.ndim > 1 else tuple(
        a.tolist())


@dataclasses.dataclass(frozen=True)
class Trainable:
    """One trainable parameter (or some of its elements).

    **Arguments:**
    - `path`: dotted field of `ModelParams`, e.g. "pattern.synergy", "cerebellum.gk",
      "motor.tonic" (not `body.*`: anthropometry is fixed, nor `config`).
    - `lower`, `upper`: optional bounds, scalars or arrays broadcast to the field's shape. Both:
      sigmoid; lower only: softplus; upper only: negated softplus; none: identity. Starting
      values must lie strictly inside.
    - `mask`: optional bool array (broadcast to the field): only True elements are trained, the
      others keep their starting values exactly.
    - `scale`: size of one unit of z in the unconstrained value theta (scalar or array). Default:
      1 for sigmoid bounds (logit units); max(|x0 - bound|, 1) for softplus bounds (relative
      steps); max(|x0|, 1) without bounds. Set it for unbounded fields of small units (e.g.
      `motor.tonic` in metres of activation).
    """

    path: str
    lower: object = None
    upper: object = None
    mask: object = None
    scale: object = None

    def __post_init__(self):
        for name in ("lower", "upper", "mask", "scale"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))


def resolve(params, path: str):
    """The field of `params` at a dotted `path` ("cerebellum.gk").

    **Raises:** `ValueError` naming the unknown part and the fields allowed there.
    """
    node = params
    for i, part in enumerate(path.split(".")):
        names = [f.name for f in dataclasses.fields(node)] if dataclasses.is_dataclass(
            node) else []
        if part not in names:
            where = ".".join(path.split(".")[:i]) or "ModelParams"
            raise ValueError(f"unknown parameter path {path!r}: {where} has no field {part!r}"
                             f" (fields: {', '.join(names)})")
        node = getattr(node, part)
    return node


def _check_paths(params, trainables: Sequence[Trainable]):
    seen = set()
    for spec in trainables:
        if not isinstance(spec, Trainable):
            raise TypeError(f"expected Trainable, got {spec!r}")
        head = spec.path.split(".")[0]
        if head == "body":
            raise ValueError(f"{spec.path}: anthropometry (body.*) is fixed in fits")
        if head == "config":
            raise ValueError(f"{spec.path}: Config fields are static and cannot be fitted")
        leaf = resolve(params, spec.path)
        if not eqx.is_array(leaf):
            raise ValueError(f"{spec.path}: not an array field (a group? name one of its "
                             f"fields)")
        if spec.path in seen:
            raise ValueError(f"{spec.path}: listed twice")
        seen.add(spec.path)


def trainable_filter(params: ModelParams, trainables: Sequence[Trainable]):
    """The filter pytree (True at each trainable field) for `eqx.partition(params, filter)`.

    Element masks do not appear here (a filter selects whole leaves); `Parametrization` applies
    them.
    """
    _check_paths(params, trainables)
    spec = jtu.tree_map(lambda _: False, params)
    if not trainables:
        return spec
    return eqx.tree_at(lambda p: [resolve(p, t.path) for t in trainables], spec,
                       replace=[True] * len(trainables))


def _broadcast(value, shape, default, dtype=float) -> np.ndarray:
    return np.broadcast_to(np.asarray(default if value is None else value, dtype), shape).copy()


class Parametrization(eqx.Module):
    """Map between the flat search vector z and `ModelParams` (see the module docstring).

    Build with `make_parametrization`. `dim` is the length of z.
    """

    paths: tuple = eqx.field(static=True)
    shapes: tuple = eqx.field(static=True)
    indices: tuple = eqx.field(static=True)  # flat indices of the trained elements per path
    transforms: tuple
    x0: tuple  # starting values of the trained elements
    theta0: tuple
    scale: tuple

    @property
    def dim(self) -> int:
        return sum(len(i) for i in self.indices)

    def params(self, base: ModelParams, z: Float[Array, " D"],
               exact_start: bool = False) -> ModelParams:
        """`base` with the trained elements set from z: x0 + f(theta0 + scale z) - f(theta0),
        clipped to the bounds (f the element's transform, x0 its starting value).

        With `exact_start`, elements whose z is exactly 0 are exactly x0 (otherwise they can be
        an ulp off under jit); it zeroes the gradient at z = 0, so it is for reporting and
        shipping (`FitProblem.params_at`), not for the traced cost.
        """
        values, offset = [], 0
        for path, shape, idx, tf, x0, theta0, scale in zip(
                self.paths, self.shapes, self.indices, self.transforms, self.x0, self.theta0,
                self.scale, strict=True):
            k = len(idx)
            start = jnp.asarray(resolve(base, path))
            flat = start.ravel()
            # x0 + (f(theta) - f(theta0)): the same map up to rounding, exactly x0 at z = 0.
            zk = z[offset:offset + k]
            x = tf.clip(x0 + (tf.forward(theta0 + scale * zk) - tf.forward(theta0)))
            if exact_start:
                x = jnp.where(zk == 0, x0, x)
            offset += k
            values.append(flat.at[np.asarray(idx, int)].set(x.astype(start.dtype))
                          .reshape(shape))
        if not values:
            return base
        return eqx.tree_at(lambda p: [resolve(p, path) for path in self.paths], base, values)

    def z_of(self, params: ModelParams) -> np.ndarray:
        """The z that gives `params`' trained elements (inverse of `params`)."""
        parts = []
        for path, idx, tf, x0, theta0, scale in zip(self.paths, self.indices, self.transforms,
                                                    self.x0, self.theta0, self.scale,
                                                    strict=True):
            x = jnp.asarray(resolve(params, path)).ravel()[np.asarray(idx, int)]
            parts.append(np.asarray((tf.inverse(x - x0 + tf.forward(theta0)) - theta0) / scale))
        return np.concatenate(parts) if parts else np.zeros(0)


def _default_scale(tf, x0: np.ndarray) -> np.ndarray:
    if isinstance(tf, Sigmoid):
        return np.ones_like(x0)
    if isinstance(tf, Softplus):
        return np.maximum(np.abs(x0 - np.asarray(tf.lower)), 1.0)
    if isinstance(tf, NegSoftplus):
        return np.maximum(np.abs(np.asarray(tf.upper) - x0), 1.0)
    return np.maximum(np.abs(x0), 1.0)


def make_parametrization(params: ModelParams,
                         trainables: Sequence[Trainable]) -> Parametrization:
    """The `Parametrization` of `trainables` around the starting `params`.

    **Raises:** `ValueError` for an unknown or fixed path, bounds with lower >= upper, a
    starting value on or outside its bounds (naming the element), or a non-positive scale.
    """
    _check_paths(params, trainables)
    paths, shapes, indices, transforms, x0s, theta0s, scales = [], [], [], [], [], [], []
    for spec in trainables:
        x0 = np.asarray(resolve(params, spec.path), dtype=float)
        mask = _broadcast(spec.mask, x0.shape, True, bool)
        idx = np.flatnonzero(mask.ravel())
        flat = x0.ravel()[idx]
        lower = None if spec.lower is None else _broadcast(spec.lower, x0.shape, 0).ravel()[idx]
        upper = None if spec.upper is None else _broadcast(spec.upper, x0.shape, 0).ravel()[idx]
        try:
            tf = make_transform(lower, upper)
        except ValueError as e:
            raise ValueError(f"{spec.path}: {e}") from None
        ok = np.asarray(inside(tf, flat))
        if not ok.all():
            bad = int(np.flatnonzero(~ok)[0])
            element = np.unravel_index(idx[bad], x0.shape) if x0.shape else ()
            raise ValueError(f"{spec.path}{list(map(int, element))}: starting value "
                             f"{float(flat[bad])!r} is not strictly inside its bounds (lower "
                             f"{None if lower is None else float(lower[bad])}, upper "
                             f"{None if upper is None else float(upper[bad])})")
        scale = (_default_scale(tf, flat) if spec.scale is None
                 else _broadcast(spec.scale, x0.shape, 1.0).ravel()[idx])
        if not np.all(scale > 0):
            raise ValueError(f"{spec.path}: scale must be > 0, got {spec.scale}")
        paths.append(spec.path)
        shapes.append(x0.shape)
        indices.append(tuple(int(i) for i in idx))
        transforms.append(tf)
        x0s.append(jnp.asarray(flat, dtype=jnp.result_type(float)))
        theta0s.append(jnp.asarray(tf.inverse(flat)))
        scales.append(jnp.asarray(scale, dtype=jnp.result_type(float)))
    return Parametrization(tuple(paths), tuple(shapes), tuple(indices), tuple(transforms),
                           tuple(x0s), tuple(theta0s), tuple(scales))


def changes_between(start: ModelParams, end: ModelParams,
                    trainables: Sequence[Trainable] | Parametrization) -> list[dict]:
    """Every trainable element whose value differs between `start` and `end`.

    **Returns:** a list of dicts `path`, `index` (list of ints, [] for scalars), `start`,
    `final`, `change` (final - start) and `relative` (change / |start|, None where start is 0).
    """
    paths = trainables.paths if isinstance(trainables, Parametrization) else [
        t.path for t in trainables]
    out = []
    for path in paths:
        a = np.asarray(resolve(start, path), dtype=float)
        b = np.asarray(resolve(end, path), dtype=float)
        for index in zip(*np.nonzero(a != b), strict=True) if a.ndim else (
                [()] if a != b else []):
            x, y = float(a[index]), float(b[index])
            out.append({"path": path, "index": [int(i) for i in index], "start": x,
                        "final": y, "change": y - x,
                        "relative": (y - x) / abs(x) if x != 0 else None})
    return out


def format_changes(changes: list[dict]) -> str:
    """`changes` as an aligned text table (one line per moved value)."""
    lines = [f"{'parameter':<28} {'start':>12} {'final':>12} {'change':>12} {'rel':>8}"]
    for c in changes:
        name = c["path"] + (str(c["index"]) if c["index"] else "")
        rel = "" if c["relative"] is None else f"{100 * c['relative']:+.1f}%"
        lines.append(f"{name:<28} {c['start']:>12.6g} {c['final']:>12.6g} "
                     f"{c['change']:>+12.4g} {rel:>8}")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------
# The problem


def _stop_gradient(tree):
    return jtu.tree_map(lambda x: jax.lax.stop_gradient(x)
                        if jnp.issubdtype(x.dtype, jnp.inexact) else x, tree)


class FitProblem(eqx.Module):
    """Everything a fit optimizes; build with `make_problem`. Its arrays are traced (changing
    weights, targets or starting values does not recompile); its structure is static."""

    params: ModelParams
    parametrization: Parametrization
    weights: dict
    targets: costs_.Targets
    start: str = eqx.field(static=True)
    truncate_s: float | None = eqx.field(static=True)
    extra_terms: tuple = eqx.field(static=True)

    @property
    def dim(self) -> int:
        """Length of the search vector z."""
        return self.parametrization.dim

    def params_at(self, z, exact_start: bool = True) -> ModelParams:
        """The model parameters at search point z (elements with z = 0 exactly at their
        starting values unless `exact_start` is False; see `Parametrization.params`)."""
        return self.parametrization.params(self.params, jnp.asarray(z), exact_start)

    def trajectory(self, z, n_steps: int):
        """The rollout (time-major `StepOutput`) at z over `n_steps` (rounded up to whole
        truncation segments when `truncate_s` is set). Pure; jit it or use `simulate`."""
        params = self.params_at(z, exact_start=False)
        state = mark_invalid(params, initial_state(params, self.start))
        dtype = state.t.dtype
        if self.truncate_s is None:
            return rollout(params, state, drive_sequence(None, n_steps, dtype), n_steps)[1]
        seg = max(1, n_steps_for(params, self.truncate_s))
        n_seg = -(-n_steps // seg)
        drive = drive_sequence(None, seg, dtype)

        def segment(s, _):
            return rollout(params, _stop_gradient(s), drive, seg)

        outputs = jax.lax.scan(segment, state, None, length=n_seg)[1]
        return jtu.tree_map(lambda x: x.reshape(n_seg * seg, *x.shape[2:]), outputs)

    def evaluate(self, z, n_steps: int):
        """`(total cost, terms)` at z over `n_steps`; pure and differentiable in z.

        Parameters that break a rule of `validate.params_valid` (status "invalid": the rollout
        never ran) cost inf, with NaN terms, so the gradient fit skips the update and CMA-ES
        ranks the member below every finite one.
        """
        traj = self.trajectory(z, n_steps)
        cost, terms = costs_.total_cost(traj, self.params_at(z, exact_start=False),
                                        self.weights, self.targets, dict(self.extra_terms))
        invalid = traj.status[0] == STATUS_INVALID
        return (jnp.where(invalid, jnp.inf, cost),
                {name: jnp.where(invalid, jnp.nan, value) for name, value in terms.items()})


def make_problem(params: ModelParams, trainables: Sequence[Trainable], weights: dict, *,
                 targets: costs_.Targets | None = None, start: str = "walking",
                 truncate_s: float | None = None,
                 extra_terms: dict[str, Callable] | None = None) -> FitProblem:
    """Describe a fit.

    **Arguments:**
    - `params`: starting `ModelParams` (use `with_config(params, hard=False)` for gradients).
    - `trainables`: `Trainable` specs. `weights`: cost term name -> weight (`costs.TERMS` names
      and `extra_terms`).
    - `targets`: `costs.Targets()` by default. `start`: `initial_state` kind.
    - `truncate_s`: truncated gradients: the state's gradient is cut every `truncate_s` seconds
      (the forward rollout is unchanged; the horizon is rounded up to whole segments).
    - `extra_terms`: name -> `fn(trajectory, params, targets) -> scalar` custom terms.
    """
    check_params(params)
    extra = dict(extra_terms or {})
    known = set(costs_.TERMS) | set(extra)
    unknown = sorted(set(weights) - known)
    if unknown:
        raise KeyError(f"unknown cost term {unknown[0]!r}; known: {', '.join(sorted(known))}")
    if truncate_s is not None and not truncate_s > 0:
        raise ValueError(f"truncate_s must be > 0, got {truncate_s}")
    dtype = jnp.result_type(float)
    return FitProblem(
        params=params, parametrization=make_parametrization(params, trainables),
        weights={k: jnp.asarray(v, dtype) for k, v in weights.items()},
        targets=costs_.Targets() if targets is None else targets, start=start,
        truncate_s=None if truncate_s is None else float(truncate_s),
        extra_terms=tuple(sorted(extra.items())))


def _fingerprint(problem: FitProblem, settings: dict) -> str:
    """SHA-256 of the problem's values and structure and the optimizer settings (not the
    curriculum): a checkpoint is resumed only by the same fit."""
    h = hashlib.sha256()
    arrays, static = eqx.partition(problem, eqx.is_array)
    h.update(repr(static.parametrization.paths).encode())
    h.update(repr(static.parametrization.indices).encode())
    h.update(repr((problem.params.config, problem.start, problem.truncate_s,
                   [name for name, _ in problem.extra_terms], problem.targets.late_start,
                   sorted(settings.items()))).encode())
    hash_arrays(h, jtu.tree_leaves(arrays))
    return h.hexdigest()


# ---------------------------------------------------------------------------------------
# Jitted kernels (module level, so compiled code is reused across fits of the same structure)


@functools.lru_cache(maxsize=32)
def _optimizer(learning_rate: float, clip_norm: float) -> optax.GradientTransformation:
    return optax.chain(optax.clip_by_global_norm(clip_norm), optax.adam(learning_rate))


@eqx.filter_jit
def _gradient_step(z, opt_state, problem: FitProblem, n_steps: int, optimizer):
    (cost, terms), grad = jax.value_and_grad(lambda x: problem.evaluate(x, n_steps),
                                             has_aux=True)(z)
    updates, new_state = optimizer.update(grad, opt_state, z)
    ok = jnp.isfinite(cost) & jnp.all(jnp.isfinite(grad))
    new_z = jnp.where(ok, optax.apply_updates(z, updates), z)
    new_state = jtu.tree_map(lambda a, b: jnp.where(ok, a, b), new_state, opt_state)
    return new_z, new_state, cost, terms, ok, optax.global_norm(grad)


@eqx.filter_jit
def _population_cost(zs, problem: FitProblem, n_steps: int):
    return jax.vmap(lambda z: problem.evaluate(z, n_steps))(zs)


# ---------------------------------------------------------------------------------------
# Result


@dataclasses.dataclass
class FitResult:
    """The outcome of `fit_gradient` or `fit_cmaes`.

    - `params`: the final iterate (gradient: last z; CMA-ES: the distribution mean).
    - `best_params`, `best_cost`, `best_z`: the lowest finite cost seen at the final horizon
      (the current z if none was).
    - `z`: final search vector. `history`: one dict per iteration / generation (`iteration`,
      `stage`, `seconds`, `cost`, `terms`, `evaluations`, `wall_s`, method-specific keys).
    - `changes`: `changes_between(start, best_params)`, every trained value that moved.
    - `complete`: False if the call stopped early (`stop_after`, `time_limit_s`).
    - `provenance`: `sbbw_jax.provenance.provenance()` (versions, precision) of the process
      that returned it; also in the log's start/resume events and every checkpoint's meta.
    """

    method: str
    params: ModelParams
    best_params: ModelParams
    best_cost: float
    z: np.ndarray
    best_z: np.ndarray
    history: list
    changes: list
    complete: bool
    log_path: str | None = None
    checkpoint_dir: str | None = None
    provenance: dict | None = None  # `sbbw_jax.provenance()` of the process that finished it

    def cost_curve(self) -> dict[str, np.ndarray]:
        """`evaluations`, `wall_s`, `cost` (per iteration; CMA-ES: the generation's best) and
        `best_so_far` (running minimum within each horizon stage) as arrays."""
        h = self.history
        cost = np.array([np.nan if e["cost"] is None else e["cost"] for e in h], float)
        best, running, stage = np.empty_like(cost), np.inf, None
        for i, e in enumerate(h):
            if e["stage"] != stage:
                running, stage = np.inf, e["stage"]
            running = min(running, cost[i]) if np.isfinite(cost[i]) else running
            best[i] = running
        return {"evaluations": np.array([e["evaluations"] for e in h], float),
                "wall_s": np.array([e["wall_s"] for e in h], float),
                "cost": cost, "best_so_far": best}


# ---------------------------------------------------------------------------------------
# Shared loop machinery: curriculum, checkpoints, progress, log


def _check_curriculum(curriculum) -> list[tuple[float, int]]:
    stages = [(float(s), int(n)) for s, n in curriculum]
    if not stages or any(s <= 0 or n < 0 for s, n in stages):
        raise ValueError(f"curriculum must be a non-empty list of (seconds > 0, iterations >= "
                         f"0), got {curriculum!r}")
    return stages


def _schedule(stages) -> list[tuple[int, float]]:
    """(stage index, seconds) of every iteration, in order."""
    return [(k, s) for k, (s, n) in enumerate(stages) for _ in range(n)]


def _float(x):
    x = float(x)
    return x if math.isfinite(x) else None


class _Session:
    """Checkpoints, progress bar and log of one fit call."""

    def __init__(self, method, fingerprint, checkpoint_dir, checkpoint_every, keep, resume,
                 log_path, progress, total):
        if checkpoint_every < 1:
            raise ValueError(f"checkpoint_every must be >= 1, got {checkpoint_every}")
        self.method, self.fingerprint = method, fingerprint
        self.manager = open_manager(checkpoint_dir, keep, resume, "fit")
        self.every, self.resume = checkpoint_every, resume
        if log_path is None and checkpoint_dir is not None:
            log_path = os.path.join(checkpoint_dir, "log.jsonl")
        self.log_path, self.progress, self.total = log_path, progress, total
        self.t0 = time.perf_counter()
        self.wall_offset = 0.0
        self.tty = progress and sys.stderr.isatty()
        self.progress_every = 1 if self.tty or total <= 50 else max(1, total // 50)

    def wall(self) -> float:
        return self.wall_offset + time.perf_counter() - self.t0

    def log(self, record: dict):
        if self.log_path is not None:
            with open(self.log_path, "a") as f:
                f.write(dumps_json({"method": self.method, **record}) + "\n")

    def note(self, text: str):
        if self.progress:
            sys.stderr.write(("\n" if self.tty else "") + f"[{self.method}] {text}\n")
            sys.stderr.flush()

    def restore(self):
        """The checkpoint to resume from, or None (fresh start)."""
        if not self.resume:
            return None
        ckpt, refused = self.manager.latest()
        for reason in refused:
            self.note(f"refused checkpoint: {reason}")
            self.log({"event": "refused_checkpoint", "reason": reason})
        if ckpt is None:
            self.note(f"no checkpoint in {self.manager.directory}; starting fresh")
            self.log({"event": "start", "resumed": False})
            return None
        meta = ckpt.meta
        if meta.get("method") != self.method or meta.get("fingerprint") != self.fingerprint:
            raise CheckpointError(f"{ckpt.path}: written by a different fit (method "
                                  f"{meta.get('method')!r}, other problem or settings); "
                                  f"refusing to resume it")
        self.wall_offset = float(meta["wall_s"])
        self.note(f"resumed from {ckpt.path} (iteration {meta['iteration']})")
        self.log({"event": "resume", "path": ckpt.path, "iteration": meta["iteration"],
                  "provenance": provenance(), "checkpoint_provenance": meta.get("provenance")})
        return ckpt

    def save(self, iteration: int, arrays: dict, meta: dict):
        if self.manager is None:
            return
        path = self.manager.save(iteration, arrays, {
            "method": self.method, "fingerprint": self.fingerprint, "iteration": iteration,
            "wall_s": self.wall(), "provenance": provenance(), **meta})
        self.log({"event": "checkpoint", "iteration": iteration, "path": path})

    def show(self, done: int, entry: dict):
        if not self.progress or (done % self.progress_every and done != self.total):
            return
        width = 20
        filled = int(width * done / max(self.total, 1))
        cost = entry["cost"]
        terms = " ".join(f"{k}={v:.3g}" for k, v in entry["terms"].items() if v is not None)
        line = (f"[{'#' * filled}{'.' * (width - filled)}] {done}/{self.total} "
                f"T={entry['seconds']:g}s cost={'nan' if cost is None else f'{cost:.5g}'}"
                f"{'' if entry.get('finite', True) else ' SKIPPED'} | {terms}")
        if self.tty:
            sys.stderr.write("\r" + line[:200].ljust(200))
            if done == self.total:
                sys.stderr.write("\n")
        else:
            sys.stderr.write(line + "\n")
        sys.stderr.flush()


def _terms_json(terms) -> dict:
    return {k: _float(v) for k, v in terms.items()}


def _finish(method, problem, z, best_z, best_cost, history, complete, session):
    start = problem.params
    final = problem.params_at(z)
    best = problem.params_at(best_z)
    manager = session.manager
    return FitResult(method=method, params=final, best_params=best,
                     best_cost=math.inf if best_cost is None else best_cost,
                     z=np.asarray(z), best_z=np.asarray(best_z), history=history,
                     changes=changes_between(start, best, problem.parametrization),
                     complete=complete, log_path=session.log_path,
                     provenance=provenance(),
                     checkpoint_dir=None if manager is None else manager.directory)


def _should_stop(done_here, stop_after, session, time_limit_s):
    return ((stop_after is not None and done_here >= stop_after)
            or (time_limit_s is not None and time.perf_counter() - session.t0 >= time_limit_s))


# ---------------------------------------------------------------------------------------
# Gradient fit


def _finish_iteration(session, entry, done, done_here, total, save, callback, stop_after,
                      time_limit_s) -> bool:
    """Show progress, call back, checkpoint on schedule; True if the fit must stop now (after
    saving a checkpoint of this iteration)."""
    session.show(done, entry)
    if callback is not None:
        callback(entry)
    if done % session.every == 0 or done == total:
        save()
    if done < total and _should_stop(done_here, stop_after, session, time_limit_s):
        if done % session.every:
            save()
        return True
    return False


def fit_gradient(problem: FitProblem, curriculum: Sequence[tuple[float, int]], *,
                 learning_rate: float = 1e-2, clip_norm: float = 1.0, seed: int = 0,
                 init_noise: float = 0.0, checkpoint_dir: str | None = None,
                 checkpoint_every: int = 10, keep: int = 3, resume: bool = False,
                 log_path: str | None = None, progress: bool = True,
                 stop_after: int | None = None, time_limit_s: float | None = None,
                 callback: Callable[[dict], None] | None = None) -> FitResult:
    """Fit by gradient descent: Adam on z after `optax.clip_by_global_norm(clip_norm)`.

    **Arguments:**
    - `problem`: from `make_problem`, with smooth params (`Config(hard=False)`).
    - `curriculum`: [(seconds, iterations), ...], horizons in order (each horizon compiles once
      per problem structure; compiled code is reused by later fits).
    - `seed`, `init_noise`: z starts at `init_noise * N(0, 1)` (numpy, seeded); 0 starts at the
      given params.
    - `checkpoint_dir`, `checkpoint_every`, `keep`: a checkpoint every N iterations and at the
      end (the newest `keep` are kept). The log goes to `log_path` (default
      `checkpoint_dir/log.jsonl`) as JSON lines.
    - `resume`: continue from the newest valid checkpoint in `checkpoint_dir` (a corrupted one is
      refused and the previous used); the result is bit-identical to an uninterrupted run.
      Resuming continues at the checkpoint's global iteration count of `curriculum`.
    - `progress`: progress bar with the cost terms on stderr.
    - `stop_after`, `time_limit_s`: stop this call (with a checkpoint) after that many
      iterations or seconds; `resume` later continues.
    - `callback`: called with each history entry.

    Each history entry: `iteration` (1-based), `stage`, `seconds`, `cost` and `terms` at the
    iterate before its update, `finite` (False: update skipped), `grad_norm`, `evaluations`
    (gradient evaluations so far), `wall_s`.
    """
    if problem.params.config.hard:
        raise ValueError("fit_gradient needs smooth thresholds: build the problem from "
                         "with_config(params, hard=False)")
    stages = _check_curriculum(curriculum)
    schedule = _schedule(stages)
    optimizer = _optimizer(float(learning_rate), float(clip_norm))
    settings = {"learning_rate": float(learning_rate), "clip_norm": float(clip_norm),
                "seed": int(seed), "init_noise": float(init_noise)}
    session = _Session("gradient", _fingerprint(problem, settings), checkpoint_dir,
                       checkpoint_every, keep, resume, log_path, progress, len(schedule))
    dtype = jnp.result_type(float)
    z = jnp.asarray(init_noise * np.random.default_rng(seed).standard_normal(problem.dim),
                    dtype)
    opt_state = optimizer.init(z)
    treedef = jtu.tree_structure(opt_state)
    done, history, best_z, best_cost = 0, [], z, None
    ckpt = session.restore()
    if ckpt is None:
        session.log({"event": "start", "provenance": provenance(), "dim": problem.dim,
                     "settings": settings, "curriculum": stages,
                     "paths": problem.parametrization.paths})
    else:
        a = ckpt.arrays
        z, best_z = jnp.asarray(a["z"]), jnp.asarray(a["best_z"])
        leaves = [a[f"opt_{i}"] for i in range(treedef.num_leaves)]
        template = jtu.tree_leaves(opt_state)
        if any(np.shape(x) != np.shape(t) or x.dtype != t.dtype
               for x, t in zip(leaves, template, strict=True)):
            raise CheckpointError(f"{ckpt.path}: optimizer state does not match this fit")
        opt_state = jtu.tree_unflatten(treedef, [jnp.asarray(x) for x in leaves])
        done, history, best_cost = ckpt.meta["iteration"], ckpt.meta["history"], ckpt.meta[
            "best_cost"]

    def save():
        arrays = {"z": np.asarray(z), "best_z": np.asarray(best_z),
                  **{f"opt_{i}": np.asarray(x) for i, x in enumerate(jtu.tree_leaves(opt_state))}}
        session.save(done, arrays, {"history": history, "best_cost": best_cost})

    last_stage = len(stages) - 1
    done_here, complete = 0, True
    while done < len(schedule):
        stage, seconds = schedule[done]
        n_steps = n_steps_for(problem.params, seconds)
        new_z, new_state, cost, terms, ok, gnorm = _gradient_step(z, opt_state, problem,
                                                                  n_steps, optimizer)
        cost_f, ok = _float(cost), bool(ok)
        if stage == last_stage and ok and cost_f is not None and (
                best_cost is None or cost_f < best_cost):
            best_z, best_cost = z, cost_f
        z, opt_state = new_z, new_state
        done += 1
        done_here += 1
        entry = {"iteration": done, "stage": stage, "seconds": seconds, "cost": cost_f,
                 "terms": _terms_json(terms), "finite": ok, "grad_norm": _float(gnorm),
                 "evaluations": done, "wall_s": session.wall()}
        history.append(entry)
        session.log({"event": "iteration", **entry})
        if not ok:
            session.log({"event": "skipped", "iteration": done,
                         "reason": "non-finite cost or gradient (or invalid parameters); "
                                   "update skipped"})
        if _finish_iteration(session, entry, done, done_here, len(schedule), save, callback,
                             stop_after, time_limit_s):
            complete = False
            break
    if best_cost is None:
        best_z = z
    session.log({"event": "done" if complete else "stopped", "iteration": done,
                 "best_cost": best_cost})
    return _finish("gradient", problem, z, best_z, best_cost, history, complete, session)


# ---------------------------------------------------------------------------------------
# CMA-ES fit


def fit_cmaes(problem: FitProblem, curriculum: Sequence[tuple[float, int]], *,
              sigma0: float = 0.3, population_size: int | None = None, seed: int = 0,
              checkpoint_dir: str | None = None, checkpoint_every: int = 5, keep: int = 3,
              resume: bool = False, log_path: str | None = None, progress: bool = True,
              stop_after: int | None = None, time_limit_s: float | None = None,
              callback: Callable[[dict], None] | None = None) -> FitResult:
    """Fit by CMA-ES (`cmaes.CMA`, ask/tell) on z, from mean 0 (the given params).

    Each generation's whole population is evaluated in one jitted `jax.vmap` of the rollout.
    Non-finite costs (including invalid members, `FitProblem.evaluate`) are told to CMA-ES as
    worse than every finite one (and counted in the log's `nonfinite`).

    **Arguments:**
    - `curriculum`: [(seconds, generations), ...]; the search distribution carries over
      between horizons.
    - `sigma0`: initial step size in z units. `population_size`: CMA-ES default
      (4 + 3 ln D) if None. `seed`: seeds CMA-ES's sampler.
    - the rest as `fit_gradient` (`iteration` counts generations).

    Each history entry: `iteration`, `stage`, `seconds`, `cost` (the generation's best) and its
    `terms`, `mean_cost` (finite mean of the population), `nonfinite` (count), `sigma`,
    `evaluations` (rollouts so far), `wall_s`.
    """
    from cmaes import CMA

    stages = _check_curriculum(curriculum)
    schedule = _schedule(stages)
    dim = problem.dim
    if dim < 2:
        raise ValueError(f"CMA-ES needs at least 2 trained values, got {dim}")
    cma = CMA(mean=np.zeros(dim), sigma=float(sigma0), seed=int(seed),
              population_size=population_size)
    pop = cma.population_size
    settings = {"sigma0": float(sigma0), "population_size": pop, "seed": int(seed)}
    session = _Session("cmaes", _fingerprint(problem, settings), checkpoint_dir,
                       checkpoint_every, keep, resume, log_path, progress, len(schedule))
    done, history, best_z, best_cost = 0, [], np.zeros(dim), None
    ckpt = session.restore()
    if ckpt is None:
        session.log({"event": "start", "provenance": provenance(), "dim": dim,
                     "settings": settings, "curriculum": stages,
                     "paths": problem.parametrization.paths})
    else:
        cma = restore_cma(ckpt.arrays, ckpt.meta["cma"])
        best_z = np.array(ckpt.arrays["best_z"])
        done, history, best_cost = ckpt.meta["iteration"], ckpt.meta["history"], ckpt.meta[
            "best_cost"]

    def save():
        arrays, scalars = cma_state(cma)
        session.save(done, {**arrays, "best_z": best_z},
                     {"history": history, "best_cost": best_cost, "cma": scalars})

    last_stage = len(stages) - 1
    done_here, complete = 0, True
    while done < len(schedule):
        stage, seconds = schedule[done]
        n_steps = n_steps_for(problem.params, seconds)
        xs = np.stack([cma.ask() for _ in range(pop)])
        values, terms = _population_cost(jnp.asarray(xs), problem, n_steps)
        values = np.asarray(values, dtype=float)
        finite = np.isfinite(values)
        worst = values[finite].max() if finite.any() else 0.0
        told = np.where(finite, values, worst + 1e12)
        cma.tell(list(zip(xs, told, strict=True)))
        i = int(np.argmin(told))
        cost_f = float(values[i]) if finite[i] else None
        if stage == last_stage and cost_f is not None and (best_cost is None
                                                          or cost_f < best_cost):
            best_z, best_cost = xs[i].copy(), cost_f
        done += 1
        done_here += 1
        entry = {"iteration": done, "stage": stage, "seconds": seconds, "cost": cost_f,
                 "terms": {k: _float(np.asarray(v)[i]) for k, v in terms.items()},
                 "mean_cost": _float(values[finite].mean()) if finite.any() else None,
                 "nonfinite": int((~finite).sum()), "sigma": float(cma._sigma),
                 "evaluations": done * pop, "wall_s": session.wall()}
        history.append(entry)
        session.log({"event": "iteration", **entry})
        if _finish_iteration(session, entry, done, done_here, len(schedule), save, callback,
                             stop_after, time_limit_s):
            complete = False
            break
    if best_cost is None:
        best_z = np.asarray(cma.mean)
    session.log({"event": "done" if complete else "stopped", "iteration": done,
                 "best_cost": best_cost})
    return _finish("cmaes", problem, jnp.asarray(cma.mean), jnp.asarray(best_z), best_cost,
                   history, complete, session)


# ---------------------------------------------------------------------------------------
# Comparison


def compare_methods(problem: FitProblem, seconds: float, *, iterations: int, generations: int,
                    gradient_options: dict | None = None,
                    cmaes_options: dict | None = None) -> dict:
    """Run `fit_gradient` (`iterations`) and `fit_cmaes` (`generations`) on the same problem and
    horizon and return both cost curves.

    **Returns:** `{"gradient": curve, "cmaes": curve, "results": {"gradient": FitResult,
    "cmaes": FitResult}}`, each curve `FitResult.cost_curve()`: `evaluations` (gradient: one per
    iteration, a forward plus backward pass, about 2-4 rollouts of work; CMA-ES: rollouts),
    `wall_s` (including compilation in the first entry), `cost`, `best_so_far`.
    """
    g = fit_gradient(problem, [(seconds, iterations)], **(gradient_options or {}))
    c = fit_cmaes(problem, [(seconds, generations)], **(cmaes_options or {}))
    return {"gradient": g.cost_curve(), "cmaes": c.cost_curve(),
            "results": {"gradient": g, "cmaes": c}}


__all__ = [
    "FitProblem", "FitResult", "Parametrization", "Trainable", "changes_between",
    "compare_methods", "fit_cmaes", "fit_gradient", "format_changes", "make_parametrization",
    "make_problem", "resolve", "trainable_filter",
]

