"""Checks at the boundary: parameters, `Config`, states, drives and horizons.

Every error is a `ValueError` that names the dotted field (`body.mass`, `config.dt`,
`state.plant.q`, `drive.push_force`) and the values it allows.

Two layers, as in diffrax:

- Structure (types, shapes from the jaxtyping annotations, dtypes, `Config` values, delay-line
  lengths) is static, so it is checked even when the values are traced (inside `vmap`, `grad`
  or `jit`).
- Values (finiteness, ranges, the explicit stability bound on `dt`, feet below the ground) are
  checked on concrete arrays only; a rule whose inputs are traced is skipped. Traced values
  are reported instead: `params_valid` is the same rule table as a traceable predicate (one
  flag per member under `vmap`, so one bad member never poisons a batch): `mark_invalid`
  starts such a member's rollout with status "invalid" (frozen from the first step), and a
  rollout's `status` says whether a trajectory stayed finite.

`simulate` calls `check_params`, `check_state`, `check_drive` and `check_seconds`;
`load_params` calls `check_params`.
"""

import dataclasses
import math
import operator
from collections.abc import Callable

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from . import body as body_
from .constants import CONTACT_POINTS, JOINTS, LEGS, STATUS_INVALID, STATUS_NAMES
from .contact import penetration
from .params import Config, ModelParams

# Feet may start this far below the ground [m] (a foot resting on its springs sinks about
# m g / (2 k_y) = 13 mm under the whole body weight); deeper starts give a ground-force kick.
STATE_PENETRATION_TOLERANCE = 0.02

# Joint angles may start this far outside their range [rad] (a compliant stop under load).
JOINT_RANGE_TOLERANCE = 0.05

# Channels per delay line of `ModelState` (see `state.py`).
DELAY_CHANNELS = {"sensory": 9, "cortical": 4, "motor": 18}


# ---------------------------------------------------------------------------------------
# Shapes, from the annotations (the same logic as parameter files: `param_io`)


def _shape_tools():
    # param_io imports this module (for check_params), so its helpers are imported lazily.
    from . import param_io

    return param_io


def _is_tracer(x) -> bool:
    return isinstance(x, jax.core.Tracer)


def _check_leaf_type(value, where: str) -> None:
    if isinstance(value, (bool, np.bool_)) or not (
            isinstance(value, (int, float, np.ndarray, np.generic, jax.Array))):
        raise ValueError(f"{where}: must be a float array (jax.Array or numpy), got "
                         f"{type(value).__name__}")
    dtype = np.result_type(value) if not isinstance(value, jax.Array) else value.dtype
    if not (jnp.issubdtype(dtype, jnp.floating) or jnp.issubdtype(dtype, jnp.integer)):
        raise ValueError(f"{where}: must be a float array, got dtype {dtype}")


def check_structure(module, where: str) -> None:
    """Check every leaf of an `equinox.Module` tree against its field's jaxtyping annotation.

    Each leaf must be an array (or number) whose shape matches the annotation; a named
    dimension (`K`, `n_taps`) may take any size, the same within one Module. Works on traced
    leaves (shapes are static).

    **Raises:** `ValueError` naming the field (`where.field`) and the expected shape.
    """
    pio = _shape_tools()
    if not isinstance(module, eqx.Module):
        raise ValueError(f"{where}: expected an equinox Module, got {type(module).__name__}")
    sizes = {}
    for f in pio._fields(type(module), static=False):
        name = f"{where}.{f.name}" if where else f.name
        value = getattr(module, f.name)
        if pio._is_module(f.type):
            if not isinstance(value, f.type):
                raise ValueError(f"{name}: expected a {f.type.__name__}, got "
                                 f"{type(value).__name__}")
            check_structure(value, name)
            continue
        _check_leaf_type(value, name)
        # Shape and named-dimension binding exactly as a parameter file's array is checked.
        pio._array(np.zeros(np.shape(value)), pio._dims(f.type), sizes, name)


def _float_dtypes(tree) -> set:
    return {np.dtype(x.dtype) for x in jax.tree_util.tree_leaves(tree)
            if hasattr(x, "dtype") and jnp.issubdtype(x.dtype, jnp.floating)}


def _check_one_float_dtype(tree, where: str, expected=None) -> None:
    dtypes = _float_dtypes(tree)
    if expected is not None:
        dtypes = dtypes | {np.dtype(expected)}
    if len(dtypes) > 1:
        names = ", ".join(sorted(str(d) for d in dtypes))
        raise ValueError(f"{where}: float leaves must share one dtype (float32 or float64, as "
                         f"jax_enable_x64 gives), got {names}"
                         + ("" if expected is None else f"; the parameters are {expected}"))


# ---------------------------------------------------------------------------------------
# Config


def check_config(config: Config) -> None:
    """Check a `Config`'s static fields (types, choices, finite positive numbers).

    **Raises:** `ValueError` naming `config.<field>` and what it allows.
    """
    if not isinstance(config, Config):
        raise ValueError(f"config: expected a sbbw_jax.Config, got {type(config).__name__}")
    pio = _shape_tools()
    for f in dataclasses.fields(Config):
        value = getattr(config, f.name)
        if isinstance(value, np.generic):  # numpy scalars count as the Python number
            value = value.item()
        ok, allowed = pio._config_rule(f)
        if not ok(value):
            raise ValueError(f"config.{f.name}: must be {allowed}, got {value!r}")


# ---------------------------------------------------------------------------------------
# Parameter values: one table of rules, checked on the host and as a traceable predicate


@dataclasses.dataclass(frozen=True)
class Rule:
    """A range rule: `test(value, params)` is True (elementwise) where `value` is allowed.

    `allowed(params)` is the text after "must be" in the error (the allowed range); `when`
    says if the rule applies under a `Config` (a subsystem switched off is not checked).
    """

    name: str
    test: Callable
    allowed: Callable
    get: Callable | None = None
    when: Callable = lambda config: True  # whether the rule applies under this Config

    def value(self, params):
        return (self.get or operator.attrgetter(self.name))(params)


def _positive(name):
    return Rule(name, lambda v, p: v > 0, lambda p: "> 0")


def _non_negative(name):
    return Rule(name, lambda v, p: v >= 0, lambda p: ">= 0")


def _closed(name, lo, hi):
    return Rule(name, lambda v, p: (v >= lo) & (v <= hi), lambda p: f"in [{lo:g}, {hi:g}]")


def _open(name, lo, hi):
    return Rule(name, lambda v, p: (v > lo) & (v < hi), lambda p: f"in ({lo:g}, {hi:g})")


def _joint_range(p, joint=None):
    lo, hi = np.asarray(p.joint_limits.lower), np.asarray(p.joint_limits.upper)
    if joint is not None:
        return f"[{lo[joint]:.4g}, {hi[joint]:.4g}] rad"
    return ", ".join(f"{j} [{a:.4g}, {b:.4g}]" for j, a, b in zip(JOINTS, lo, hi)) + " rad"


def _within_limits(v, p):
    return (v >= p.joint_limits.lower) & (v <= p.joint_limits.upper)


def _delay_rule(name):
    return Rule(name, lambda v, p: (v >= 0) & (v <= p.config.max_delay),
                lambda p: f"<= config.max_delay = {p.config.max_delay:g} s and >= 0 (the delay "
                          f"buffer's length; raise config.max_delay for longer delays)")


PHASE_GAP_TOLERANCE = 1e-6  # cycles: float32 phases written to a file and read back


def _legs_half_a_cycle_apart(name):
    """The two legs' pulse generators run 180 degrees apart: the paper enforces it (Sects.
    3.2.1 and 3.3, assumption IA-3), and a gap off by 0.01 cycle already slowed the walk
    shipped in session 26 from 1.23 to 1.15 m/s (docs/notes/2026-12-12-calibration.md)."""
    return Rule(name, lambda v, p: abs((v[0] - v[1]) % 1.0 - 0.5) <= PHASE_GAP_TOLERANCE,
                lambda p: f"half a cycle apart: {name}[0] - {name}[1] = 0.5 (mod 1) within "
                          f"{PHASE_GAP_TOLERANCE:g} cycles (the paper runs the legs' pulse "
                          f"generators 180 degrees apart, assumption IA-3)")


POSITIVE = ["body.mass", "body.inertia", "body.thigh_length", "body.shank_length",
            "body.trunk_com_height", "body.trunk_length", "muscles.l_eq", "muscles.k_pass",
            "muscles.rho", "contact.k_y", "contact.k_x", "contact.heel_pad",
            "joint_limits.stiffness", "pattern.frequency", "fall.min_hip_height", "smoothing.eps",
            "standing.lean_time", "standing.launch_time", "initial.speeds_frequency"]
NON_NEGATIVE = ["body.gravity", "muscles.b_pass", "muscles.active_ratio", "muscles.alpha",
                "muscles.beta", "muscles.gamma", "contact.b_y", "contact.b_x", "contact.mu_s",
                "contact.mu_k", "contact.tactile_threshold", "joint_limits.damping",
                "pattern.intensity", "pattern.initiation_onset", "pattern.initiation_duration",
                "cerebellum.i_a", "cerebellum.i2"]
DELAYS = ["delays.afferent", "delays.efferent", "delays.cortical", "delays.vestibular",
          "delays.tactile", "extensions.trunk_delay"]

RULES: list[Rule] = [
    *map(_positive, POSITIVE),
    *map(_non_negative, NON_NEGATIVE),
    _closed("body.thigh_com_ratio", 0.0, 1.0),
    _closed("body.shank_com_ratio", 0.0, 1.0),
    Rule("body.heel", lambda v, p: v[0] < p.body.toe[0],
         lambda p: f"behind the toe: heel[0] < body.toe[0] = {float(p.body.toe[0]):.4g} m"),
    Rule("joint_limits.lower", lambda v, p: v <= p.joint_limits.upper,  # equal: a locked joint
         lambda p: "<= joint_limits.upper (per joint: " + ", ".join(
             f"{j} {float(u):.4g}" for j, u in zip(JOINTS, p.joint_limits.upper)) + " rad)"),
    Rule("contact.mu_k", lambda v, p: v <= p.contact.mu_s,
         lambda p: f"<= contact.mu_s = {float(p.contact.mu_s)} (kinetic <= static friction)"),
    Rule("contact.ground_x", lambda v, p: v[1:] - v[:-1] > 0,
         lambda p: "strictly increasing (knots of the ground profile, matching "
                   "contact.ground_y in shape)"),
    _open("pattern.width", 0.0, 1.0),
    _legs_half_a_cycle_apart("pattern.phase0"),
    _legs_half_a_cycle_apart("standing.phase"),
    _open("extensions.swing_width", 0.0, 1.0),
    Rule("reflex.threshold", _within_limits,
         lambda p: f"within the joint range [joint_limits.lower, joint_limits.upper]: "
                   f"{_joint_range(p)}", when=lambda c: c.neural),
    *map(_delay_rule, DELAYS),
    Rule("delays.muscle_joint",
         lambda v, p: (v >= 0).all(axis=1) & (v @ p.delays.efferent <= p.config.max_delay),
         lambda p: f">= 0, with each muscle's efferent delay (delays.muscle_joint @ "
                   f"delays.efferent) <= config.max_delay = {p.config.max_delay:g} s (one-hot "
                   f"rows pick the joint whose delay the muscle uses)"),
    Rule("fall.max_trunk_pitch", lambda v, p: (v > 0) & (v <= np.pi), lambda p: "in (0, pi] rad"),
    Rule("standing.lean", lambda v, p: (v >= p.body.heel[0]) & (v <= p.body.toe[0]),
         lambda p: f"within the foot, [body.heel[0], body.toe[0]] = [{float(p.body.heel[0]):.4g}, "
                   f"{float(p.body.toe[0]):.4g}] m (a lean of the COM reference past the foot "
                   f"is a fall)"),
    Rule("standing.launch_pitch",
         lambda v, p: (v > -p.fall.max_trunk_pitch) & (v < p.fall.max_trunk_pitch),
         lambda p: f"|launch_pitch| < fall.max_trunk_pitch = "
                   f"{float(p.fall.max_trunk_pitch):.4g} rad"),
    Rule("standing.launch_intensity", lambda v, p: v > -1,
         lambda p: "> -1 (eta_PG times 1 + launch_intensity must stay >= 0)"),
]


def _leaves_with_names(params: ModelParams):
    """(dotted name, leaf) of every array field of `params`."""
    pio = _shape_tools()
    out = []

    def walk(module, where):
        for f in pio._fields(type(module), static=False):
            name = f"{where}.{f.name}" if where else f.name
            value = getattr(module, f.name)
            if isinstance(value, eqx.Module):
                walk(value, name)
            else:
                out.append((name, value))

    walk(params, "")
    return out


def _first_bad(ok: np.ndarray) -> str:
    if ok.ndim == 0:
        return ""
    index = tuple(int(i) for i in np.argwhere(~ok)[0])
    return f" (first bad element {list(index)})"


def _text(value) -> str:
    return np.array2string(np.asarray(value), precision=6, threshold=20)


def stability_limits(params: ModelParams) -> dict[str, tuple[float, str]]:
    """Explicit stability bounds on dt [s] of the stiff explicitly-integrated terms.

    The plant step (`solver`) treats damping implicitly but springs and filters explicitly
    (semi-implicit Euler for q: stable while dt * omega < 2). Bounds, each `2 / omega`:

    - `contact.k_y`, `contact.k_x`: a foot on its two ground springs, omega = sqrt(2 k / m_foot)
      (vertically the heel's spring is scaled by `contact.heel_pad[0]`).
    - `joint_limits.stiffness`: the ankle stop on the foot (shank held), omega = sqrt(K / I)
      with I the foot's inertia about the ankle; the knee and hip stops move heavier chains.
    - `muscles.rho`: explicit Euler of the activation filter's pole, omega = rho.
    - `cerebellum.i2`: explicit Euler of the cerebellar filter's leak, omega = max(I2).

    **Returns:** term -> (bound [s], what it is), concrete params only.
    """
    params = _host(params)
    b = params.body
    m_foot = float(b.mass[3])
    i_ankle = float(b.inertia[3]) + m_foot * float(np.sum(np.asarray(b.foot_com) ** 2))
    limits = {
        "contact.k_y": (2.0 / math.sqrt((1 + float(params.contact.heel_pad[0]))
                                        * float(params.contact.k_y) / m_foot),
                        "foot on its two vertical ground springs, heel scaled by "
                        "contact.heel_pad[0], 2 / sqrt((1 + heel_pad[0]) k_y / m_foot)"),
        "contact.k_x": (2.0 / math.sqrt(2 * float(params.contact.k_x) / m_foot),
                        "foot on its two horizontal ground springs, 2 / sqrt(2 k_x / m_foot)"),
        "joint_limits.stiffness": (
            2.0 / math.sqrt(float(params.joint_limits.stiffness[0]) / i_ankle),
            "ankle stop on the foot, 2 / sqrt(K_ankle / I_foot about the ankle)"),
        "muscles.rho": (2.0 / float(params.muscles.rho), "activation filter, 2 / rho"),
    }
    i2 = float(np.max(np.asarray(params.cerebellum.i2)))
    if params.config.neural and i2 > 0:
        limits["cerebellum.i2"] = (2.0 / i2, "cerebellar filter leak, 2 / max(I2)")
    if not params.config.contact:
        del limits["contact.k_y"], limits["contact.k_x"]
    if not params.config.joint_limits:
        del limits["joint_limits.stiffness"]
    if not params.config.muscles:
        del limits["muscles.rho"]
    return limits


def _check_stability(params: ModelParams) -> None:
    dt = params.config.dt
    limits = stability_limits(params)
    if not limits:
        return
    name = min(limits, key=lambda k: limits[k][0])
    bound, what = limits[name]
    if dt >= bound:
        others = ", ".join(f"{k} {v[0]:.3g} s" for k, v in sorted(limits.items(),
                                                                  key=lambda kv: kv[1][0])
                           if k != name)
        raise ValueError(f"config.dt = {dt} s is too large for {name}: the explicit stability "
                         f"bound is dt < {bound:.3g} s ({what}); reduce config.dt or {name}"
                         + (f" (other bounds: {others})" if others else ""))


def check_params(params: ModelParams) -> None:
    """Raise `ValueError` naming the first invalid field and its allowed range.

    Checks, in order: the `Config`; every leaf's type and shape against its annotation and
    one float dtype (also when traced); then, on concrete values: finiteness of every leaf,
    the range rules (`RULES`: masses, inertias, stiffnesses > 0; dampings >= 0; thresholds in
    range; delays within the buffer; ...) and the explicit stability bound on `dt`
    (`stability_limits`, naming the term that limits it). Rules whose inputs are traced are
    skipped (see `params_valid` for a traceable check).
    """
    if not isinstance(params, ModelParams):
        raise ValueError(f"params: expected sbbw_jax.ModelParams, got {type(params).__name__}")
    check_config(params.config)
    check_structure(params, "")
    _check_one_float_dtype(params, "params")
    leaves = _leaves_with_names(params)
    for name, value in leaves:
        if not _is_tracer(value) and not np.all(np.isfinite(np.asarray(value))):
            raise ValueError(f"{name} must be finite, got {_text(value)}")
    host = _host(params)
    for rule in RULES:
        if not rule.when(params.config):
            continue
        try:
            value = np.asarray(rule.value(params))
            ok = np.asarray(rule.test(value, host))
        except _TRACED:  # the rule reads traced values: see `params_valid`
            continue
        if not np.all(ok):
            raise ValueError(f"{rule.name} must be {rule.allowed(host)}, got "
                             f"{_text(value)}{_first_bad(ok)}")
    if not any(_is_tracer(v) for _, v in leaves):
        _check_stability(params)


_TRACED = (jax.errors.TracerArrayConversionError, jax.errors.ConcretizationTypeError,
           jax.errors.TracerBoolConversionError)


def _host(params: ModelParams) -> ModelParams:
    """`params` with concrete leaves as numpy arrays (rules then run in numpy)."""
    return jax.tree_util.tree_map(lambda x: x if _is_tracer(x) else np.asarray(x), params)


def violations(params: ModelParams) -> dict:
    """Rule name -> traced bool scalar (True: the rule holds), plus "finite" for all leaves.

    Traceable: under `vmap` each member gets its own flags.
    """
    out = {"finite": jnp.all(jnp.stack([jnp.all(jnp.isfinite(jnp.asarray(v)))
                                        for _, v in _leaves_with_names(params)]))}
    for rule in RULES:
        if not rule.when(params.config):
            continue
        out[rule.name] = jnp.all(rule.test(jnp.asarray(rule.value(params)), params))
    return out


def params_valid(params: ModelParams):
    """True (a traced bool scalar) where every value rule of `check_params` holds.

    For traced parameters (a `vmap`ped batch, a fit's iterate), where `check_params` cannot
    look at values: `jax.vmap(params_valid)(batch)` flags each member, so a sweep or fit can
    mark a bad member's result without raising for the whole batch. The `dt` stability bound
    is not included (it needs concrete values; it is checked on the base parameters).
    """
    return jnp.all(jnp.stack(list(violations(params).values())))


def mark_invalid(params: ModelParams, state):
    """`state` with status `STATUS_INVALID` where `params_valid(params)` is False (traceable).

    Every rollout that can see traced parameters starts from this (`simulate`,
    `sweep.summarize`, the fits' rollouts, `analysis` and `floquet` batches): `step` advances
    only an ok state, so an invalid member stays frozen at its start from the first step and
    reports status "invalid" instead of meaningless numbers. Concrete parameters are checked
    by `check_params` before they get here, so for them this is the identity.
    """
    status = jnp.where(params_valid(params), state.status, STATUS_INVALID).astype(
        state.status.dtype)
    return eqx.tree_at(lambda s: s.status, state, status)


# ---------------------------------------------------------------------------------------
# States, drives, horizons


def check_state(params: ModelParams, state) -> None:
    """Check an initial `ModelState` against `params` (and its `Config`).

    Structure (also when traced): every field's shape per its annotation, each delay line's
    length `config.n_taps` and channel count, one float dtype matching the parameters'.
    Values (concrete only): every leaf finite, `status` a known code, ring-buffer heads in
    range, `contact.slipping` in [0, 1], joint angles within their range up to
    `JOINT_RANGE_TOLERANCE` (when the stops are on), and no contact point more than
    `STATE_PENETRATION_TOLERANCE` below the ground (when contact is on).

    **Raises:** `ValueError` naming `state.<field>` and what it allows.
    """
    from .state import ModelState

    if not isinstance(state, ModelState):
        raise ValueError(f"state: expected sbbw_jax.ModelState (from initial_state), got "
                         f"{type(state).__name__}")
    check_structure(state, "state")
    cfg = params.config
    for line, channels in DELAY_CHANNELS.items():
        shape = getattr(state, line).buffer.shape
        if shape != (cfg.n_taps, channels):
            raise ValueError(f"state.{line}.buffer: expected shape (n_taps, {channels}) with "
                             f"n_taps = config.n_taps = {cfg.n_taps} (max_delay / dt + 2 for "
                             f"this Config), got {shape}; build the state with "
                             f"initial_state(params) for the same Config")
    param_dtypes = _float_dtypes(params)
    _check_one_float_dtype(state, "state",
                           next(iter(param_dtypes)) if len(param_dtypes) == 1 else None)
    named = []

    def walk(module, where):
        for f in dataclasses.fields(module):
            value = getattr(module, f.name)
            if isinstance(value, eqx.Module):
                walk(value, f"{where}.{f.name}")
            else:
                named.append((f"{where}.{f.name}", value))

    walk(state, "state")
    for name, value in named:
        if not _is_tracer(value) and not np.all(np.isfinite(np.asarray(value))):
            raise ValueError(f"{name} must be finite, got {_text(value)}")
    if not _is_tracer(state.status) and int(state.status) not in range(len(STATUS_NAMES)):
        raise ValueError(f"state.status must be one of {list(range(len(STATUS_NAMES)))} "
                         f"({', '.join(STATUS_NAMES)}), got {int(state.status)}")
    for line in DELAY_CHANNELS:
        head = getattr(state, line).head
        if not _is_tracer(head) and not 0 <= int(head) < cfg.n_taps:
            raise ValueError(f"state.{line}.head must be in [0, {cfg.n_taps}) (config.n_taps), "
                             f"got {int(head)}")
    slipping = state.contact.slipping
    if not _is_tracer(slipping) and not np.all((np.asarray(slipping) >= 0)
                                               & (np.asarray(slipping) <= 1)):
        raise ValueError(f"state.contact.slipping must be in [0, 1], got {_text(slipping)}")
    q = state.plant.q
    limits = params.joint_limits
    if cfg.joint_limits and not _is_tracer(q) and not any(
            _is_tracer(x) for x in (limits.lower, limits.upper)):
        theta = np.asarray(q)[3:].reshape(2, 3)
        lower, upper = np.asarray(limits.lower), np.asarray(limits.upper)
        beyond = np.maximum(lower - theta, theta - upper)
        leg, joint = np.unravel_index(int(np.argmax(beyond)), beyond.shape)
        if beyond[leg, joint] > JOINT_RANGE_TOLERANCE:
            raise ValueError(f"state.plant.q: the {LEGS[leg]} {JOINTS[joint]} angle "
                             f"{theta[leg, joint]:.4g} rad is outside the joint range "
                             f"[joint_limits.lower, joint_limits.upper] = [{lower[joint]:.4g}, "
                             f"{upper[joint]:.4g}] rad by more than {JOINT_RANGE_TOLERANCE} rad "
                             f"(validate.JOINT_RANGE_TOLERANCE)")
    if cfg.contact and not _is_tracer(q) and not any(
            _is_tracer(x) for x in jax.tree_util.tree_leaves((params.body, params.contact))):
        with jax.ensure_compile_time_eval():  # concrete even when called under an outer jit
            depth = np.asarray(_contact_depths(params.body, params.contact, q))
        worst = int(np.argmax(depth))
        if depth[worst] > STATE_PENETRATION_TOLERANCE:
            raise ValueError(f"state.plant.q: the {CONTACT_POINTS[worst]} point is "
                             f"{depth[worst]:.4g} m below the ground; allowed: at most "
                             f"{STATE_PENETRATION_TOLERANCE} m "
                             f"(validate.STATE_PENETRATION_TOLERANCE); raise the hip "
                             f"(q[1]) or start from initial_state(params)")


@eqx.filter_jit
def _contact_depths(body, contact, q):
    """Depth [m] below the ground of the 4 contact points (heels, toes), shape (4,)."""
    return penetration(contact, body_.points(body, q)[7:])


def check_drive(params: ModelParams, drive, n_steps: int) -> None:
    """Check a `Drive` (or None) for a rollout of `n_steps` steps.

    `push_force` [N]: shape () or (n_steps,); `muscle_command` [m]: a shape that broadcasts to
    (2, 9), or (n_steps, 2, 9); float arrays, finite (concrete values only).

    **Raises:** `ValueError` naming `drive.<field>` and the allowed shapes.
    """
    from .step import Drive

    if drive is None:
        return
    if not isinstance(drive, Drive):
        raise ValueError(f"drive: expected sbbw_jax.Drive or None, got {type(drive).__name__}")
    for name in ("push_force", "muscle_command"):
        _check_leaf_type(getattr(drive, name), f"drive.{name}")
    push = np.shape(drive.push_force)
    if push not in ((), (n_steps,)):
        raise ValueError(f"drive.push_force: expected shape () (constant) or (n_steps,) = "
                         f"({n_steps},), got {push}")
    command = np.shape(drive.muscle_command)
    if len(command) == 3:
        fits = command == (n_steps, 2, 9)
    else:
        try:
            fits = len(command) < 3 and np.broadcast_shapes(command, (2, 9)) == (2, 9)
        except ValueError:
            fits = False
    if not fits:
        raise ValueError(f"drive.muscle_command: expected a shape that broadcasts to (2, 9) "
                         f"(constant) or (n_steps, 2, 9) = ({n_steps}, 2, 9), got {command}")
    for name in ("push_force", "muscle_command"):
        value = getattr(drive, name)
        if not _is_tracer(value) and not np.all(np.isfinite(np.asarray(value))):
            raise ValueError(f"drive.{name} must be finite, got {_text(value)}")


def check_seconds(params: ModelParams, seconds) -> None:
    """`seconds` must be a finite number of at least one step (`config.dt`)."""
    dt = params.config.dt
    if isinstance(seconds, (bool, np.bool_)) or not isinstance(seconds, (int, float,
                                                                          np.floating,
                                                                          np.integer)):
        raise ValueError(f"seconds must be a Python number (static), got "
                         f"{type(seconds).__name__}")
    if not math.isfinite(seconds) or round(seconds / dt) < 1:
        raise ValueError(f"seconds must be a finite number >= config.dt = {dt} s (at least one "
                         f"step), got {seconds}")
