"""Gait cost terms: pure, differentiable JAX functions of a rollout.

Every term has the signature `term(trajectory, params, targets) -> scalar` where `trajectory` is
a time-major `StepOutput` (from `simulate` or `rollout`; any object with the same fields works),
`params` the `ModelParams` it was run with and `targets` a `Targets`. All are smooth in the
trajectory (use `Config(hard=False)` for gradients through the model). `total_cost` sums the
terms named in a weights dict. `TERMS` maps each name to its function.

Windows. "Late window": the samples from `targets.late_start` (a fraction of the horizon) to the
end, for the steady-gait terms (speed, stance, double support, symmetry, regularity, EMG, joint
angles, GRF dip, cost of transport). The safety terms (staying up, lean, torque, flight,
stops) use every sample. After a fall the model freezes, so the frozen (fallen) outputs keep
counting: falling early costs more in every term that measures the fall.

Gait-cycle clock. The pattern generator's phase of leg `l` at time `t` is
`phase0[l] + f_PG t` [cycles] (`pattern_phase`). Its LOA pulse starts at phase 0.10, about heel
strike, so human "% of the gait cycle from heel strike" c maps to phase `c + targets.cycle_offset`
(default 0.10): `human_cycle(phase) = frac(phase - cycle_offset)`. The EMG, joint-angle and GRF
terms read human curves at each sample's `human_cycle`.

Human data (see `sbbw_jax/data/README.md`, cite the sources where a result uses them): Santuz et
al. (2020) EMG envelopes, Perry (1992) on/off timings (IP <- iliacus, BFS <- biceps femoris short
head), Winter (1991) joint angles.
"""

import csv
import functools
from importlib import resources

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from . import body as body_
from . import contact
from .constants import MUSCLES
from .human_data import winter_joint_angles
from .params import ModelParams

SANTUZ_2020 = "data/santuz2020/santuz_15subj_emg_mean_sd_200pts.csv"
PERRY_1992 = "data/perry1992/perry1992_emg_onoff_percent_gait_cycle.csv"
CYCLE_POINTS = 100  # samples of each human reference curve over one cycle

# Model muscle -> Santuz 2020 columns (averaged) or a Perry 1992 burst (muscle name).
EMG_SOURCES = {
    "IP": ("perry", "IL"),
    "GM": ("santuz", ("gluteus_maximus",)),
    "VA": ("santuz", ("vastus_medialis", "vastus_lateralis")),
    "BFS": ("perry", "BFSH"),
    "TA": ("santuz", ("tibialis_anterior",)),
    "SO": ("santuz", ("soleus",)),
    "RF": ("santuz", ("rectus_femoris",)),
    "BFL": ("santuz", ("biceps_femoris",)),
    "GC": ("santuz", ("gastrocnemius_medialis", "gastrocnemius_lateralis")),
}


def _a(x) -> Array:
    return jnp.asarray(x, dtype=jnp.result_type(float))


def _periodic_resample(x: np.ndarray, y: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """y(x) on a cycle [0, 1), linearly interpolated (wrapping) at `grid`."""
    order = np.argsort(x)
    x, y = x[order], y[order]
    return np.interp(grid, np.concatenate([x, [x[0] + 1]]), np.concatenate([y, [y[0]]]))


@functools.lru_cache(maxsize=8)
def _emg_reference_cached(stance_fraction: float, n_points: int) -> np.ndarray:
    out = human_emg_reference(stance_fraction, n_points)
    out.setflags(write=False)
    return out


def human_emg_reference(stance_fraction: float = 0.6,
                        n_points: int = CYCLE_POINTS) -> np.ndarray:
    """Human EMG envelopes per model muscle on a uniform cycle grid, (9, n_points), in the order
    of `MUSCLES` (grid point k at cycle fraction k / n_points from heel strike).

    Santuz (2020) points 1-100 are stance and 101-200 swing, each normalized separately; they are
    mapped to the cycle with `stance_fraction` (point k of stance at k/100 * stance_fraction).
    Perry (1992) bursts (IP, BFS) are boxes: 1 from on to off, 0 elsewhere (primary patterns).
    """
    santuz = _santuz_table()
    point = santuz["point_1to200"] - 1
    cycle = np.where(point < 100, point / 100 * stance_fraction,
                     stance_fraction + (point - 100) / 100 * (1 - stance_fraction))
    grid = np.arange(n_points) / n_points
    perry = _perry_bursts()
    out = np.zeros((len(MUSCLES), n_points))
    for m, name in enumerate(MUSCLES):
        kind, source = EMG_SOURCES[name]
        if kind == "santuz":
            curve = np.mean([santuz[f"{column}_mean"] for column in source], axis=0)
            out[m] = _periodic_resample(cycle, curve, grid)
        else:
            percent = 100 * grid
            out[m] = np.any([(on <= percent) & (percent < off) for on, off in perry[source]],
                            axis=0).astype(float)
    return out


def _santuz_table() -> dict[str, np.ndarray]:
    """Santuz (2020) mean/SD table: numeric columns only (the `phase` column is text)."""
    with resources.files("sbbw_jax").joinpath(SANTUZ_2020).open(newline="") as f:
        rows = list(csv.DictReader(f))
    return {name: np.array([float(row[name]) for row in rows]) for name in rows[0]
            if name != "phase"}


def _perry_bursts() -> dict[str, list[tuple[float, float]]]:
    """Perry (1992) primary bursts: muscle -> [(on %, off %)] (the alternates left out)."""
    with resources.files("sbbw_jax").joinpath(PERRY_1992).open(newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["is_alternate"] == "0"]
    out: dict[str, list] = {}
    for r in rows:
        out.setdefault(r["muscle"], []).append((float(r["on_pct"]), float(r["off_pct"])))
    return out


def human_joint_reference(n_points: int = CYCLE_POINTS) -> np.ndarray:
    """Winter (1991) joint angles [rad], (3 joints (ankle, knee, hip), n_points), on the same
    cycle grid as `human_emg_reference`, in this package's convention (flexion positive)."""
    winter = winter_joint_angles()
    grid = np.arange(n_points) / n_points
    return np.stack([np.deg2rad(_periodic_resample(winter["percent"] / 100,
                                                   winter[f"{j}_deg"], grid))
                     for j in ("ankle", "knee", "hip")])


class Targets(eqx.Module):
    """Targets and settings of the cost terms (arrays, so changing them does not recompile).

    **Arguments** (all optional):
    - `speed`: forward speed [m/s] (1.2; paper 1.21). `stance`: stance fraction per leg (0.6;
      paper 59 %, human 60 %). `double_support`: one double-support period / cycle (0.09; paper
      9 %, the measure of `gait_metrics`' `double_support_fraction`).
    - `torque_limits`: (ankle, knee, hip) [N m] (250, 150, 150). `lean_limit`: trunk pitch [rad]
      (10 deg). `torque_width`, `lean_width`: smoothing of those hinges [N m], [rad].
    - `hip_margin`, `hip_scale` [m] (0.2, 0.03): the staying-up penalty on hip height grows
      from `fall.min_hip_height + hip_margin` down, softplus of width `hip_scale`.
      `pitch_margin`, `pitch_scale` [rad] (30 deg, 5 deg): same for |pitch| from
      `fall.max_trunk_pitch - pitch_margin` up.
    - `cycle_offset`: PG phase at human heel strike [cycles] (0.10, the start of LOA).
    - `emg_stance`: stance fraction used to map Santuz's stance/swing-normalized envelopes to the
      cycle (0.6). `emg_weights`: per muscle weight (9,) of the EMG term (ones).
    - `heel_load` [N] (20): a heel counts as unloaded below about this vertical force.
      `landing_memory` [s] (0.05): time constant of the "recently airborne" trace.
    - `grf_dip` [body weights] (0.3): the least mid-stance dip asked for (Winter: peaks about
      1.15, dip about 0.75 BW).
    - `late_start`: start of the late window as a fraction of the horizon (0.5; static).
    """

    speed: Array
    stance: Array
    double_support: Array
    torque_limits: Float[Array, "3"]
    torque_width: Array
    lean_limit: Array
    lean_width: Array
    hip_margin: Array
    hip_scale: Array
    pitch_margin: Array
    pitch_scale: Array
    cycle_offset: Array
    emg_weights: Float[Array, "9"]
    emg_reference: Float[Array, "9 N"]
    joint_reference: Float[Array, "3 N"]
    heel_load: Array
    landing_memory: Array
    grf_dip: Array
    late_start: float = eqx.field(static=True)

    def __init__(self, speed=1.2, stance=0.6, double_support=0.09,
                 torque_limits=(250.0, 150.0, 150.0), torque_width=5.0,
                 lean_limit=np.deg2rad(10.0), lean_width=0.01, hip_margin=0.2, hip_scale=0.03,
                 pitch_margin=np.deg2rad(30.0), pitch_scale=np.deg2rad(5.0), cycle_offset=0.10,
                 emg_stance=0.6, emg_weights=None, heel_load=20.0, landing_memory=0.05,
                 grf_dip=0.3, late_start=0.5):
        self.speed, self.stance, self.double_support = _a(speed), _a(stance), _a(double_support)
        self.torque_limits, self.torque_width = _a(torque_limits), _a(torque_width)
        self.lean_limit, self.lean_width = _a(lean_limit), _a(lean_width)
        self.hip_margin, self.hip_scale = _a(hip_margin), _a(hip_scale)
        self.pitch_margin, self.pitch_scale = _a(pitch_margin), _a(pitch_scale)
        self.cycle_offset = _a(cycle_offset)
        self.emg_weights = _a(np.ones(9) if emg_weights is None else emg_weights)
        self.emg_reference = _a(_emg_reference_cached(float(emg_stance), CYCLE_POINTS))
        self.joint_reference = _a(human_joint_reference())
        self.heel_load, self.landing_memory = _a(heel_load), _a(landing_memory)
        self.grf_dip = _a(grf_dip)
        if not 0 <= late_start < 1:
            raise ValueError(f"late_start must be in [0, 1), got {late_start}")
        self.late_start = float(late_start)


# ---------------------------------------------------------------------------------------
# Helpers


def _late(targets: Targets, x):
    """The late-window samples of a time-major array (static slice)."""
    return x[int(targets.late_start * x.shape[0]):]


def _body_weight(params: ModelParams):
    return body_.total_mass(params.body) * params.body.gravity


def _hinge(x, width):
    """Smooth [x]_+ (softplus of width `width`)."""
    return width * jax.nn.softplus(x / width)


def _weighted_mean(x, w, axis=0):
    return jnp.sum(w * x, axis=axis) / (jnp.sum(w, axis=axis) + 1e-12)


def pattern_phase(trajectory, params: ModelParams) -> Float[Array, "T 2"]:
    """Pattern-generator phase of each leg [cycles, unwrapped]: `phase0 + f_PG t`."""
    return params.pattern.phase0 + params.pattern.frequency * trajectory.t[:, None]


def human_cycle(trajectory, params: ModelParams, targets: Targets) -> Float[Array, "T 2"]:
    """Each leg's position in the human gait cycle [0, 1) from heel strike:
    `frac(phase - cycle_offset)`."""
    x = pattern_phase(trajectory, params) - targets.cycle_offset
    return x - jnp.floor(x)


def _periodic_lookup(curve: Float[Array, " N"], cycle):
    """A reference curve on the uniform cycle grid, interpolated (wrapping) at `cycle`."""
    n = curve.shape[-1]
    grid = jnp.arange(n + 1) / n
    return jnp.interp(cycle, grid, jnp.concatenate([curve, curve[:1]]))


def _foot_vertical_force(trajectory) -> Float[Array, "T 2"]:
    """Vertical ground force per foot (heel + toe) [N]."""
    fy = trajectory.ground_force[..., 1]
    return fy.reshape(fy.shape[0], 2, 2).sum(axis=2)


# ---------------------------------------------------------------------------------------
# Terms


def speed_cost(trajectory, params: ModelParams, targets: Targets):
    """(mean COM x velocity over the late window - `targets.speed`)^2 [m^2/s^2]."""
    return (jnp.mean(_late(targets, trajectory.com_velocity[:, 0])) - targets.speed) ** 2


def stance_fraction(trajectory, params: ModelParams, targets: Targets) -> Float[Array, "2"]:
    """Stance fraction per leg over the late window: mean of the tactile signal R_t (2,)."""
    return jnp.mean(_late(targets, trajectory.tactile), axis=0)


def stance_cost(trajectory, params: ModelParams, targets: Targets):
    """Mean over legs of (stance fraction - `targets.stance`)^2 [1]; stance fraction = mean
    tactile R_t over the late window."""
    return jnp.mean((stance_fraction(trajectory, params, targets) - targets.stance) ** 2)


def double_support_fraction(trajectory, params: ModelParams, targets: Targets):
    """Half the late-window mean of R_t,right * R_t,left: the mean of the product is the
    fraction of time in double support (both periods of a cycle), halved to the paper's and
    `gait_metrics`' per-period `double_support_fraction`."""
    tactile = _late(targets, trajectory.tactile)
    return 0.5 * jnp.mean(tactile[:, 0] * tactile[:, 1])


def double_support_cost(trajectory, params: ModelParams, targets: Targets):
    """(double_support_fraction - `targets.double_support`)^2 [1]."""
    return (double_support_fraction(trajectory, params, targets) - targets.double_support) ** 2


def symmetry_cost(trajectory, params: ModelParams, targets: Targets):
    """Step-length symmetry proxy [m^2]: (m_right - m_left)^2, where m_leg is the stance-weighted
    (R_t) mean over the late window of the foot's mid-point x (mean of heel and toe x) relative
    to the COM x. A symmetric gait places each foot equally far ahead/behind the COM over its
    stance; a longer step on one side shifts that leg's mean forward."""
    foot_x = trajectory.contact_position[:, :, 0].reshape(-1, 2, 2).mean(axis=2)
    relative = _late(targets, foot_x - trajectory.com[:, :1])
    m = _weighted_mean(relative, _late(targets, trajectory.tactile))
    return (m[0] - m[1]) ** 2


def upright_cost(trajectory, params: ModelParams, targets: Targets):
    """Mean squared trunk pitch over the whole trajectory [rad^2]."""
    return jnp.mean(trajectory.q[:, 2] ** 2)


def staying_up_cost(trajectory, params: ModelParams, targets: Targets):
    """Smooth fall-ahead penalty [1], mean over the whole trajectory of
    softplus((h_min + hip_margin - h) / hip_scale)
    + softplus((pitch - (p_max - pitch_margin)) / pitch_scale) + the same for -pitch,
    where h = hip height above the ground under it and h_min, p_max are the fall thresholds of
    `params.fall`. It rises smoothly (exponentially) as the hip sinks or the trunk tilts toward
    a fall, long before the fall detector fires (about 0.003 per sample while walking upright)."""
    hip = trajectory.q[:, 1] - contact.ground_height(params.contact, trajectory.q[:, 0])
    pitch = trajectory.q[:, 2]
    h_warn = params.fall.min_hip_height + targets.hip_margin
    p_warn = params.fall.max_trunk_pitch - targets.pitch_margin
    return jnp.mean(jax.nn.softplus((h_warn - hip) / targets.hip_scale)
                    + jax.nn.softplus((pitch - p_warn) / targets.pitch_scale)
                    + jax.nn.softplus((-pitch - p_warn) / targets.pitch_scale))


def stride_change_squared(trajectory, params: ModelParams, t_start):
    """Mean squared joint-angle change over one period [rad^2]: the mean over pairs (t, t + T),
    T = 1 / f_PG, with t + T in [`t_start` [s], the end], of (q[3:](t + T) - q[3:](t))^2 (mean
    over the 6 joints). q(t + T) is linearly interpolated in time, so the term is differentiable
    in f_PG. It is 0 when the window holds no such pair."""
    t, q = trajectory.t, trajectory.q[:, 3:]
    period = 1.0 / params.pattern.frequency
    ahead = jax.vmap(lambda column: jnp.interp(t + period, t, column), in_axes=1,
                     out_axes=1)(q)
    valid = ((t + period >= t_start) & (t + period <= t[-1])).astype(q.dtype)
    return _weighted_mean(jnp.mean((ahead - q) ** 2, axis=1), valid)


def regularity_cost(trajectory, params: ModelParams, targets: Targets):
    """Limit-cycle regularity [rad^2]: `stride_change_squared` over the late window. It is 0
    when the horizon holds no pair (horizon shorter than about T / (1 - late_start))."""
    t_start = trajectory.t[int(targets.late_start * trajectory.t.shape[0])]
    return stride_change_squared(trajectory, params, t_start)


def emg_correlations(trajectory, params: ModelParams, targets: Targets) -> Float[Array, "2 9"]:
    """Pearson correlation over the late window, per leg and muscle, between the model's
    activation and the human envelope read at the sample's `human_cycle` (2, 9). Samples are
    uniform in time and so in phase: over whole cycles this is the correlation over the cycle."""
    cycle = _late(targets, human_cycle(trajectory, params, targets))  # (T, 2)
    human = jax.vmap(lambda curve: _periodic_lookup(curve, cycle))(targets.emg_reference)
    human = jnp.moveaxis(human, 0, -1)  # (T, 2, 9)
    model = _late(targets, trajectory.activation)
    dm, dh = model - model.mean(axis=0), human - human.mean(axis=0)
    cov = jnp.mean(dm * dh, axis=0)
    return cov / jnp.sqrt(jnp.mean(dm**2, axis=0) * jnp.mean(dh**2, axis=0) + 1e-18)


def emg_cost(trajectory, params: ModelParams, targets: Targets):
    """EMG dissimilarity [1]: weighted mean over legs and muscles of 1 - r, r from
    `emg_correlations` (0 = shapes identical, 1 = uncorrelated, 2 = opposite); weights
    `targets.emg_weights`."""
    r = emg_correlations(trajectory, params, targets)
    w = targets.emg_weights
    return jnp.sum(w * jnp.mean(1.0 - r, axis=0)) / jnp.sum(w)


def joint_angle_cost(trajectory, params: ModelParams, targets: Targets):
    """Mean squared difference [rad^2] over the late window, legs and joints, between q[3:] and
    Winter's (1991) mean joint angles read at each leg's `human_cycle`."""
    cycle = _late(targets, human_cycle(trajectory, params, targets))  # (T, 2)
    human = jax.vmap(lambda curve: _periodic_lookup(curve, cycle))(targets.joint_reference)
    human = jnp.moveaxis(human, 0, -1)  # (T, 2, 3)
    q = _late(targets, trajectory.q[:, 3:]).reshape(-1, 2, 3)
    return jnp.mean((q - human) ** 2)


def _recently_airborne(trajectory, params: ModelParams, targets: Targets):
    """Per foot, a leaky trace of being off the ground, m_t = d m_{t-1} + (1 - d)(1 - R_t),
    d = exp(-dt / landing_memory): about 1 at a landing after swing, decaying after it."""
    decay = jnp.exp(-params.config.dt / targets.landing_memory)
    airborne = 1.0 - trajectory.tactile

    def body(m, a):
        m = decay * m + (1 - decay) * a
        return m, m

    return jax.lax.scan(body, airborne[0], airborne)[1]


def heel_first_cost(trajectory, params: ModelParams, targets: Targets):
    """Toe-first landing penalty [body weights]: mean over samples of the sum over feet of
    m_t F_toe / (m g) sigmoid((heel_load - F_heel) / (heel_load / 4)): toe load while the heel of
    the same foot is unloaded, counted only while the foot has recently been airborne (m_t of
    `_recently_airborne`), so a normal heel rise at push-off (long after landing) costs nothing."""
    fy = trajectory.ground_force[..., 1]
    heel, toe = fy[:, (0, 2)], fy[:, (1, 3)]
    unloaded = jax.nn.sigmoid((targets.heel_load - heel) / (targets.heel_load / 4))
    m = _recently_airborne(trajectory, params, targets)
    return jnp.mean(jnp.sum(m * toe * unloaded, axis=1)) / _body_weight(params)


def grf_dip(trajectory, params: ModelParams, targets: Targets) -> Float[Array, "2"]:
    """Mid-stance dip of each foot's vertical force [body weights] over the late window:
    mean of the early-stance (human cycle 5-20 %) and late-stance (40-55 %) means minus the
    mid-stance (22-38 %) mean (soft windows, edges 1 % wide). Winter's curve gives about 0.35."""
    cycle = _late(targets, human_cycle(trajectory, params, targets))
    force = _late(targets, _foot_vertical_force(trajectory)) / _body_weight(params)

    def window(a, b):
        w = jax.nn.sigmoid((cycle - a) / 0.01) * jax.nn.sigmoid((b - cycle) / 0.01)
        return _weighted_mean(force, w)

    return 0.5 * (window(0.05, 0.20) + window(0.40, 0.55)) - window(0.22, 0.38)


def grf_biphasic_cost(trajectory, params: ModelParams, targets: Targets):
    """Absence of the biphasic vertical GRF [body weights]: mean over feet of the smooth hinge
    [grf_dip target - grf_dip]_+ (width 0.02 BW); zero once both feet dip by `targets.grf_dip`."""
    return jnp.mean(_hinge(targets.grf_dip - grf_dip(trajectory, params, targets), 0.02))


def torque_cost(trajectory, params: ModelParams, targets: Targets):
    """Peak muscle torque penalty [1]: mean over samples of the sum over legs and joints of
    ([|tau| - limit]_+ / limit)^2 (smooth hinge of width `torque_width`), limits
    `targets.torque_limits` (ankle 250, knee 150, hip 150 N m)."""
    limits = targets.torque_limits
    excess = _hinge(jnp.abs(trajectory.muscle_torque) - limits, targets.torque_width) / limits
    return jnp.mean(jnp.sum(excess**2, axis=(1, 2)))


def lean_cost(trajectory, params: ModelParams, targets: Targets):
    """Trunk lean beyond +-`lean_limit` [rad^2]: mean over samples of [|pitch| - limit]_+^2
    (smooth hinge of width `lean_width`)."""
    pitch = trajectory.q[:, 2]
    return jnp.mean(_hinge(pitch - targets.lean_limit, targets.lean_width) ** 2
                    + _hinge(-pitch - targets.lean_limit, targets.lean_width) ** 2)


def flight_cost(trajectory, params: ModelParams, targets: Targets):
    """Fraction of time with both feet off the ground [1]: mean of (1 - R_t,R)(1 - R_t,L)."""
    off = 1.0 - trajectory.tactile
    return jnp.mean(off[:, 0] * off[:, 1])


def transport_cost(trajectory, params: ModelParams, targets: Targets):
    """Mechanical cost of transport over the late window [1] (paper Eq. 25, Collins and Ruina
    2005; `gait_metrics`' `c_mt`): the muscles' positive joint work, the integral of the sum over
    legs and joints of [tau * joint rate]_+, over body weight x the COM's forward travel (floored
    at 1 cm, so a body that does not move costs its work per centimetre)."""
    rates = _late(targets, trajectory.qd[:, 3:]).reshape(-1, 2, 3)
    power = jnp.maximum(_late(targets, trajectory.muscle_torque) * rates, 0.0)
    work = jnp.sum(power) * params.config.dt
    com_x = _late(targets, trajectory.com[:, 0])
    return work / (_body_weight(params) * jnp.maximum(com_x[-1] - com_x[0], 0.01))


def stop_cost(trajectory, params: ModelParams, targets: Targets):
    """Contact with the range-of-motion stops and the knee lock [N m]: mean over samples, legs
    and joints of |limit_torque|."""
    return jnp.mean(jnp.abs(trajectory.limit_torque))


TERMS = {
    "speed": speed_cost,
    "stance": stance_cost,
    "double_support": double_support_cost,
    "symmetry": symmetry_cost,
    "upright": upright_cost,
    "staying_up": staying_up_cost,
    "regularity": regularity_cost,
    "emg": emg_cost,
    "joint_angles": joint_angle_cost,
    "heel_first": heel_first_cost,
    "grf_biphasic": grf_biphasic_cost,
    "torque": torque_cost,
    "lean": lean_cost,
    "flight": flight_cost,
    "stops": stop_cost,
    "transport": transport_cost,
}


def total_cost(trajectory, params: ModelParams, weights: dict, targets: Targets | None = None,
               extra_terms: dict | None = None):
    """Weighted sum of cost terms.

    **Arguments:**
    - `weights`: term name -> weight; only the named terms are computed. Names are those of
      `TERMS` plus `extra_terms`.
    - `targets`: `Targets()` if None (building one reads the human data: pass it in loops).
    - `extra_terms`: name -> function of the same signature as the terms, for custom terms.

    **Returns:** `(total, terms)`, `terms` a dict name -> unweighted scalar.

    **Raises:** `KeyError` naming an unknown term.
    """
    targets = Targets() if targets is None else targets
    table = {**TERMS, **(extra_terms or {})}
    unknown = sorted(set(weights) - set(table))
    if unknown:
        raise KeyError(f"unknown cost term {unknown[0]!r}; known: {', '.join(table)}")
    terms = {name: table[name](trajectory, params, targets) for name in sorted(weights)}
    total = sum(jnp.asarray(weights[name]) * terms[name] for name in sorted(weights))
    return jnp.asarray(total), terms
