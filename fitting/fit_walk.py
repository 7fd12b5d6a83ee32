"""Calibrate a walking gait from the paper's parameters and ship it as `walk.json`.

Stages (see docs/notes/2026-12-12-calibration.md for why):

0. Rescale the synergy W_PG so each printed pulse gives a physiological isometric peak torque
   (`PULSE_TORQUES`): the printed commands make the muscles 2-17x too strong (SPEC 3a).
   Start from a planted stance foot (`speed_mode="planted"`), a small tonic co-activation.
1. CMA-ES, 5 s horizon: a step-gated, speed-capped objective (`stepping`): distance counts
   only while backed by alternating foot strikes (0.55 m each) and up to 1.2 m/s, plus survival
   time; penalties on trunk pitch, flight, stop torques, toe-only loading, torque above
   human limits.
2. CMA-ES, 10 s horizon, from stage 1's best: gait quality (`gait`): speed 1.21 m/s, stance
   0.59, total double support 0.18, trunk within 10 deg, heel loading, torque and ground-force
   limits, stride-to-stride regularity.

Every generation is one vmapped batch (`sbbw_jax.fit.fit_cmaes`), checkpointed, resumable
(`--resume`), with progress and a JSON-lines log. Writes `OUT/walk.json`, `OUT/changes.txt`
(every value that moved from the paper's), `OUT/history.json`; with `--ship` also copies the set
into the package (`sbbw_jax/data/params/walk.json`).

Usage: python fitting/fit_walk.py [--out fitting/out/walk] [--stage1 100] [--stage2 120]
                                  [--resume] [--ship] [--smoke]
"""

import argparse
import json
import pathlib
import shutil

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax import compile_cache, costs, fit
from sbbw_jax.constants import BFS, GC, GM, IP, LOA, REG, RET, SO, TA, THR, VA
from sbbw_jax.muscles import isometric_activation

# Stage 0: physiological peak torque [N m] of each pulse's muscle (Winter 1991 scale).
PULSE_TORQUES = {(GM, LOA): 60, (IP, REG): 30, (VA, REG): 40, (TA, REG): 10, (VA, THR): 20,
                 (SO, THR): 100, (IP, RET): 40, (BFS, RET): 20, (TA, RET): 8, (GC, THR): 2}
START_TONIC = {IP: 0.02, GM: 0.02, VA: 0.02, TA: 0.02, SO: 0.02}  # m
SPEED = 1.21  # m/s (P3)
BODY_WEIGHT = 786.4  # N


def starting_params():
    """Stage 0: the paper's model with W_PG rescaled to physiological torques."""
    params = sbbw_jax.with_config(sbbw_jax.paper_params(), speed_mode="planted")
    eta = float(params.pattern.intensity)
    synergy = np.zeros((9, 4))
    for (muscle, pulse), torque in PULSE_TORQUES.items():
        synergy[muscle, pulse] = isometric_activation(params.muscles, muscle, torque) / eta
    tonic = np.zeros(9)
    tonic[list(START_TONIC)] = list(START_TONIC.values())
    return eqx.tree_at(lambda p: (p.pattern.synergy, p.motor.tonic), params,
                       (jnp.asarray(synergy), jnp.asarray(tonic)))


def trainables(params):
    synergy = np.asarray(params.pattern.synergy)
    phase = np.asarray(params.pattern.phase)
    tonic_mask = np.zeros(9, bool)
    tonic_mask[list(START_TONIC)] = True
    return [
        fit.Trainable("pattern.synergy", lower=0.0, upper=3 * synergy + 0.05, mask=synergy > 0),
        fit.Trainable("pattern.phase", lower=phase - 0.08, upper=phase + 0.08),
        fit.Trainable("pattern.width", lower=0.05, upper=0.35),
        fit.Trainable("motor.tonic", lower=0.0, upper=0.3, mask=tonic_mask),
        fit.Trainable("cerebellum.gk", lower=[0.3, 3.0], upper=[30.0, 300.0]),
        fit.Trainable("cerebellum.f2", lower=0.03, upper=1.0, mask=[False, True]),
        fit.Trainable("cerebellum.i_a", lower=0.05, upper=5.0, mask=[True, False]),
        fit.Trainable("cerebellum.reference", lower=0.0, upper=0.4, mask=[True, False]),
        fit.Trainable("initial.planted_hip_speed", lower=0.6, upper=1.5),
        fit.Trainable("reflex.threshold", lower=[0.0, 0.2, 0.2], upper=[0.5, 1.2, 1.2]),
    ]


# ---------------------------------------------------------------------------------------
# Search objectives (hard mode: counts and thresholds are fine for CMA-ES)

def _stance(traj):
    """Per-foot contact (time, 2) with impact bounces bridged by an 80 ms moving average."""
    raw = (traj.tactile > 0.5).astype(float)
    kernel = jnp.ones(160) / 160
    smooth = jax.vmap(lambda c: jnp.convolve(c, kernel, mode="same"), 1, 1)(raw)
    return smooth > 0.5


def _landing_events(stance, alive):
    """(time, 2) bool: a foot's filtered contact switches on (a landing) while alive."""
    rise = stance[1:] & ~stance[:-1] & alive[1:, None]
    return jnp.concatenate([jnp.zeros((1, 2), bool), rise])


def _alternating_strikes(stance, alive):
    rise = _landing_events(stance, alive)

    def count(last, r):
        leg = jnp.where(r[0], 0, jnp.where(r[1], 1, -1))
        return jnp.where(leg >= 0, leg, last), (leg >= 0) & (leg != last)
    return jnp.sum(jax.lax.scan(count, jnp.asarray(-1), rise)[1])


def _common(traj, params):
    dt = params.config.dt
    alive = traj.status == 0
    n = jnp.sum(alive)
    w = alive.astype(float)
    mean = lambda x: jnp.sum(w * x) / jnp.maximum(n, 1)  # noqa: E731
    stance = _stance(traj)
    heel = traj.ground_force[:, ::2, 1] > 0
    toe = traj.ground_force[:, 1::2, 1] > 0
    torque = jnp.max(jnp.abs(traj.muscle_torque) * w[:, None, None], axis=(0, 1))
    return dict(
        alive=alive, n=n, w=w, T=n * dt, stance=stance,
        strikes=_alternating_strikes(stance, alive),
        distance=traj.com[jnp.maximum(n - 1, 0), 0] - traj.com[0, 0],
        stops=mean(jnp.abs(traj.limit_torque).sum(axis=(1, 2))) / 6,
        toe_only=mean((toe & ~heel).sum(axis=1)) / 2,
        over=jnp.sum(jax.nn.relu(torque - jnp.asarray([250.0, 150.0, 150.0]))) / 100,
        mean=mean,
    )


def stepping(traj, params, targets):
    """Stage 1 cost: -(gated, capped distance + 0.3 survival time) + penalties."""
    del targets
    c = _common(traj, params)
    d_eff = jnp.minimum(jnp.minimum(c["distance"], 1.2 * c["T"]), 0.55 * c["strikes"])
    speed_err = (c["distance"] / jnp.maximum(c["T"], 0.5) - 1.2) ** 2 * (c["T"] / 3.0)
    flight = c["mean"](~c["stance"][:, 0] & ~c["stance"][:, 1])
    return (-(d_eff + 0.3 * c["T"]) + 2.0 * speed_err + 3.0 * c["mean"](traj.q[:, 2] ** 2)
            + flight + 0.02 * c["stops"] + 0.5 * c["toe_only"] + c["over"])


def gait(traj, params, targets):
    """Stage 2 cost: survival and distance plus the gait-quality targets of P3-P6."""
    del targets
    c = _common(traj, params)
    n_total = traj.t.shape[0]
    late = (jnp.arange(n_total) > n_total // 2) & c["alive"]
    wl = late.astype(float)
    nl = jnp.maximum(wl.sum(), 1.0)
    late_mean = lambda x: jnp.sum(wl * x) / nl  # noqa: E731
    d_eff = jnp.minimum(jnp.minimum(c["distance"], SPEED * c["T"]), 0.6 * c["strikes"])
    speed_err = (late_mean(traj.com_velocity[:, 0]) - SPEED) ** 2 * (wl.sum() / (n_total / 2))
    stance = jnp.stack([late_mean(c["stance"][:, leg]) for leg in (0, 1)])
    double = late_mean(c["stance"][:, 0] & c["stance"][:, 1])
    lean = c["mean"](jax.nn.relu(jnp.abs(traj.q[:, 2]) - 0.17) ** 2)
    grf = jnp.max(c["w"] * traj.ground_force[:, :, 1].sum(axis=1)) / BODY_WEIGHT
    lag = int(round(1.0 / 1.3 / params.config.dt))  # one PG period at the nominal f_PG
    joints = traj.q[:, 3:]
    regular = jnp.sum((wl[lag:] * late[:-lag])[:, None] * (joints[lag:] - joints[:-lag]) ** 2)
    regular = regular / nl / 6
    return (-(d_eff + 0.5 * c["T"]) + 4.0 * speed_err + 40.0 * jnp.sum((stance - 0.59) ** 2)
            + 10.0 * (double - 0.18) ** 2 + 20.0 * lean + 0.02 * c["stops"] + c["toe_only"]
            + c["over"] + jax.nn.relu(grf - 1.5) + 2.0 * regular)


def max_trunk_pitch(traj):
    """Largest |trunk pitch| [rad] before the fall (`_point8_terms`' `pitch_over` hinge and
    `search_walk --pitch-weight` use it)."""
    return jnp.max(jnp.abs(traj.q[:, 2]) * (traj.status == 0))


def _point8_terms(traj, params) -> dict:
    """Human-likeness shortfalls of issue 3 point 8, each 0 when met.

    `toe_first`: fraction of landings whose toe is below its heel at touch-down (filtered
    contact); `toe_touches_first`: fraction of raw contact onsets (a foot's vertical force
    becoming > 0) where the toe carries force and the heel none, `gait_metrics`' heel-first
    test; `asymmetry`: |mean right - mean left step length| / mean step length at landings;
    `extra_landings`: landings beyond one per foot per PG period (toe scuffs, bounces);
    `knee_short`: swing knee flexion below 50 deg [rad] (mean over PG periods of each leg's
    peak); `lean`: mean squared trunk pitch beyond 8 deg; `pitch_over`: max pitch beyond 10 deg
    [rad]; `grf_over`: peak vertical ground force above 1.4 BW.
    """
    c = _common(traj, params)
    landing = _landing_events(c["stance"], c["alive"])
    heel_y = traj.contact_position[:, ::2, 1]
    toe_y = traj.contact_position[:, 1::2, 1]
    n_landings = jnp.maximum(jnp.sum(landing), 1)
    period = 1.0 / params.pattern.frequency
    expected = 2 * c["T"] / period
    lag = int(round(1.0 / 1.3 / params.config.dt))
    n_periods = traj.t.shape[0] // lag
    knee = traj.q[: n_periods * lag, [4, 7]].reshape(n_periods, lag, 2)
    alive_period = c["alive"][: n_periods * lag].reshape(n_periods, lag).all(axis=1)
    knee_peak = jnp.max(knee, axis=1)
    grf = jnp.max(c["w"] * traj.ground_force[:, :, 1].sum(axis=1)) / BODY_WEIGHT
    heel_on = traj.ground_force[:, ::2, 1] > 0
    toe_on = traj.ground_force[:, 1::2, 1] > 0
    touch = (heel_on | toe_on) & c["alive"][:, None]
    onset = touch[1:] & ~touch[:-1]
    heel_x = traj.contact_position[:, ::2, 0]
    step = (heel_x - heel_x[:, ::-1]) * landing  # landing heel ahead of the other, per leg
    n_leg = jnp.maximum(jnp.sum(landing, axis=0), 1)
    mean_step = jnp.sum(step, axis=0) / n_leg
    return {
        "toe_first": jnp.sum(landing & (toe_y < heel_y)) / n_landings,
        "toe_touches_first": jnp.sum(onset & toe_on[1:] & ~heel_on[1:])
        / jnp.maximum(jnp.sum(onset), 1),
        "asymmetry": jnp.abs(mean_step[0] - mean_step[1])
        / jnp.maximum(jnp.abs(jnp.mean(mean_step)), 0.05),
        "extra_landings": jax.nn.relu(jnp.sum(landing) / jnp.maximum(expected, 1.0) - 1.0),
        "knee_short": jnp.sum(alive_period[:, None] * jax.nn.relu(0.87 - knee_peak))
        / jnp.maximum(2 * jnp.sum(alive_period), 1),
        "lean": c["mean"](jax.nn.relu(jnp.abs(traj.q[:, 2]) - 0.14) ** 2),
        "pitch_over": jax.nn.relu(max_trunk_pitch(traj) - 0.17),
        "grf_over": jax.nn.relu(grf - 1.4),
    }


QUALITY_WEIGHTS = {"toe_first": 3.0, "extra_landings": 2.0, "knee_short": 4.0, "lean": 100.0,
                   "pitch_over": 5.0, "grf_over": 2.0, "toe_touches_first": 0.0,
                   "asymmetry": 0.0}


def quality(traj, params, targets):
    """Stage 3 cost: `gait` plus the point-8 shortfalls (`_point8_terms`, `QUALITY_WEIGHTS`)."""
    terms = _point8_terms(traj, params)
    return gait(traj, params, targets) + sum(QUALITY_WEIGHTS[k] * terms[k] for k in terms)


def steady(traj, params, targets):
    """Stage 4 cost: `quality` plus a steady gait over a long (20 s) horizon.

    Adds: the speed of the second half against 1.21 m/s (weighted up), speed drift (the third
    quarter's mean speed against the fourth's), and the peak vertical ground force after the
    first 2 s (the start's transient excluded) above 1.4 BW.
    """
    c = _common(traj, params)
    n = traj.t.shape[0]
    quarter = n // 4
    v = traj.com_velocity[:, 0]
    alive_to_end = c["alive"][-1]
    third, fourth = jnp.mean(v[2 * quarter:3 * quarter]), jnp.mean(v[3 * quarter:])
    late_speed = 0.5 * (third + fourth)
    steady_terms = jnp.where(alive_to_end, 20.0 * (late_speed - SPEED) ** 2
                             + 50.0 * (fourth - third) ** 2, 5.0)
    after_start = jnp.arange(n) * params.config.dt > 2.0
    grf = jnp.max(c["w"] * after_start * traj.ground_force[:, :, 1].sum(axis=1)) / BODY_WEIGHT
    return quality(traj, params, targets) + steady_terms + 3.0 * jax.nn.relu(grf - 1.4)


# On top of QUALITY_WEIGHTS. The stage-5 run of the notebook (commit 4d4d292) had
# only toe_first 5 and knee_short 6; toe_touches_first and asymmetry came after it.
HUMANLIKE_EXTRA = {"toe_first": 5.0, "knee_short": 6.0, "toe_touches_first": 8.0,
                   "asymmetry": 10.0}


def humanlike(traj, params, targets):
    """Stage 5 cost: `steady` plus no joint resting on its stop (the stance knee locked in
    extension), stance / double support pulled to 59 % / 9 % harder, and heel-first landing
    and swing knee flexion weighted up (`HUMANLIKE_EXTRA`): stage 4 traded them away."""
    c = _common(traj, params)
    on_stop = jnp.abs(traj.limit_torque) > 1.0  # N m
    stop_time = jnp.max(jnp.sum(c["w"][:, None, None] * on_stop, axis=0)) / jnp.maximum(c["n"], 1)
    stance = jnp.mean(c["stance"] * c["w"][:, None]) / jnp.maximum(jnp.mean(c["w"]), 1e-3)
    double = c["mean"](c["stance"][:, 0] & c["stance"][:, 1])
    terms = _point8_terms(traj, params)
    return (steady(traj, params, targets) + 10.0 * stop_time
            + 100.0 * (stance - 0.59) ** 2 + 100.0 * (double - 0.18) ** 2
            + sum(w * terms[k] for k, w in HUMANLIKE_EXTRA.items()))


def _after_landing_max(x, landing, start, width):
    """(peak, mean): peak[i, leg] = max(x[i + start : i + start + width, leg]) of `x` (time, 2)
    (windows past the end padded with x's last value), and its mean over the landings (i, leg)
    of the (time, 2) bool `landing`."""
    n = x.shape[0]
    pad = jnp.broadcast_to(x[-1], (start + width, 2))
    shifted = jnp.concatenate([x, pad])[start:start + n + width - 1]
    peak = jax.lax.reduce_window(shifted, -jnp.inf, jax.lax.max, (width, 1), (1, 1), "VALID")
    return peak, jnp.sum(landing * peak) / jnp.maximum(jnp.sum(landing), 1)


LOADING_KNEE = 0.17  # rad: 10 deg, the least stance knee flexion asked for in loading response
LOADING_WINDOW_S = 0.10  # s after the filtered landing: ~20 % of a 0.45 s stance


def stance_knee_terms(traj, params) -> dict:
    """Stance-knee and ground-force shortfalls (docs/notes/2026-12-12-stance-knee.md), 0 when met.

    `knee_loading_short`: mean over landings of 10 deg minus the landing leg's peak knee
    flexion in the first `LOADING_WINDOW_S` after its filtered landing [rad], floored at 0;
    `knee_on_stop`: the larger of the two knees' time fraction pressing on a stop (> 1 N m),
    what `assess_walk` reports as time on a stop when the knee is the worst joint;
    `grf_steady_over`: peak vertical ground force under one foot after the first 2 s above
    1.5 BW [BW] (`steady` sums both feet, which reads 2.5 BW where `assess_walk` reads 1.86);
    `second_peak_short`: mean over landings of 1 BW minus that foot's peak vertical force in the
    second half of a nominal stance (0.59 / 1.3 Hz) after each landing past 2 s [BW], floored
    at 0 (P6's second peak).
    """
    c = _common(traj, params)
    dt = params.config.dt
    landing = _landing_events(c["stance"], c["alive"])
    knee = traj.q[:, [4, 7]]
    window = int(round(LOADING_WINDOW_S / dt))
    peaks, _ = _after_landing_max(knee, landing, 0, window)
    n_landings = jnp.maximum(jnp.sum(landing), 1)
    knee_short = jnp.sum(landing * jax.nn.relu(LOADING_KNEE - peaks)) / n_landings
    on_stop = jnp.abs(traj.limit_torque[:, :, 1]) > 1.0  # (time, leg) knees
    knee_on_stop = jnp.max(jnp.sum(c["w"][:, None] * on_stop, axis=0)) / jnp.maximum(c["n"], 1)
    n = traj.t.shape[0]
    after_start = jnp.arange(n) * dt > 2.0
    foot = traj.ground_force[:, :, 1].reshape(n, 2, 2).sum(axis=2) / BODY_WEIGHT
    grf = jnp.max((c["w"] * after_start)[:, None] * foot)  # per foot, as assess_walk reads it
    half = int(round(0.5 * 0.59 / 1.3 / dt))  # at the nominal f_PG (static window)
    second, _ = _after_landing_max(foot * c["w"][:, None], landing, half, half)
    late_landing = landing & after_start[:, None]
    second_short = (jnp.sum(late_landing * jax.nn.relu(1.0 - second))
                    / jnp.maximum(jnp.sum(late_landing), 1))
    return {"knee_loading_short": knee_short, "knee_on_stop": knee_on_stop,
            "grf_steady_over": jax.nn.relu(grf - 1.5), "second_peak_short": second_short}


def keep_terms(traj, params) -> dict:
    """Hinges on targets the shipped set meets, 0 inside a margin of the acceptance band:
    `speed`: |mean speed of the second half - 1.21| beyond 0.04 m/s; `pitch`: max trunk pitch
    beyond 9.7 deg [rad]; `hip`: peak hip torque beyond 147 N m [/100 N m]; `swing_knee`: mean
    swing knee peak below 51 deg [rad]."""
    c = _common(traj, params)
    n = traj.t.shape[0]
    late = (jnp.arange(n) >= n // 2) & c["alive"]
    speed = jnp.sum(late * traj.com_velocity[:, 0]) / jnp.maximum(jnp.sum(late), 1)
    pitch = jnp.max(jnp.abs(traj.q[:, 2]) * c["w"])
    hip = jnp.max(jnp.abs(traj.muscle_torque[..., 2]) * c["w"][:, None])
    lag = int(round(1.0 / 1.3 / params.config.dt))
    n_periods = n // lag
    knee = traj.q[: n_periods * lag, [4, 7]].reshape(n_periods, lag, 2)
    alive_period = c["alive"][: n_periods * lag].reshape(n_periods, lag).all(axis=1)
    knee_peak = jnp.sum(alive_period[:, None] * jnp.max(knee, axis=1)) / jnp.maximum(
        2 * jnp.sum(alive_period), 1)
    return {"speed": jax.nn.relu(jnp.abs(speed - SPEED) - 0.04),
            "pitch": jax.nn.relu(pitch - jnp.deg2rad(9.7)),
            "hip": jax.nn.relu(hip - 147.0) / 100.0,
            "swing_knee": jax.nn.relu(jnp.deg2rad(51.0) - knee_peak)}


# Stage 8b's weights; stage 8a (attempt 1 of the stance-knee notes) had grf_steady_over 5.
KNEE_WEIGHTS = {"knee_loading_short": 20.0, "knee_on_stop": 5.0, "grf_steady_over": 15.0,
                "second_peak_short": 3.0}
KEEP_WEIGHTS = {"speed": 100.0, "pitch": 100.0, "hip": 20.0, "swing_knee": 30.0}


def weighted_keep_terms(traj, params):
    """`keep_terms` weighted by `KEEP_WEIGHTS`, summed: 0 inside the margins."""
    keep = keep_terms(traj, params)
    return sum(KEEP_WEIGHTS[k] * keep[k] for k in KEEP_WEIGHTS)


def humanlike_knee(traj, params, targets):
    """Stage 8 cost: `humanlike` plus the stance-knee and ground-force shortfalls
    (`stance_knee_terms`, `KNEE_WEIGHTS`) and hinges that keep the targets `humanlike`'s set
    meets (`keep_terms`, `KEEP_WEIGHTS`)."""
    knee = stance_knee_terms(traj, params)
    return (humanlike(traj, params, targets)
            + sum(KNEE_WEIGHTS[k] * knee[k] for k in KNEE_WEIGHTS)
            + weighted_keep_terms(traj, params))


KNEE_STOP_SCALE_NM = 10.0  # `knee_stop_torque`'s unit


def knee_stop_torque(traj) -> jax.Array:
    """Mean over the samples before a fall and both knees of the knee's range-of-motion stop
    torque [`KNEE_STOP_SCALE_NM`]: how hard the stance knee is pressed into its extension stop,
    graded where `knee_on_stop` (the time on it) and `knee_loading_short` are flat."""
    alive = (traj.status == 0).astype(float)
    torque = jnp.mean(jnp.abs(traj.limit_torque[:, :, 1]), axis=1)
    return jnp.sum(alive * torque) / jnp.maximum(jnp.sum(alive), 1) / KNEE_STOP_SCALE_NM


UNLOCK_WEIGHT = 5.0


def humanlike_unlock(traj, params, targets):
    """Session 13's cost: `humanlike_knee` plus `UNLOCK_WEIGHT` x `knee_stop_torque`, a slope
    towards a stance knee off its extension stop (issue 3 point 8's time on a stop and GRF)."""
    return humanlike_knee(traj, params, targets) + UNLOCK_WEIGHT * knee_stop_torque(traj)


# Issue 3 point 4: the paper's best-matched muscles, each asked for r >= 0.6 (with a margin).
EMG_MUSCLES = (GM, SO, BFS, IP)
EMG_TARGET_R = 0.65
EMG_WEIGHT = 10.0
_EMG_TARGETS = costs.Targets()


def emg_shortfall(traj, params):
    """Sum over GM, SO, BFS and IP of relu(`EMG_TARGET_R` - r), r the right leg's correlation
    over the late window with the human envelope (`costs.emg_correlations`), the human cycle
    aligned at this run's own right-foot touch-downs (the circular mean pattern-generator phase
    at the raw force onsets of the late window), as P7 aligns its cycles at heel strikes."""
    n = traj.t.shape[0]
    alive = traj.status == 0
    foot_on = (traj.ground_force[:, 0:2, 1] > 0).any(axis=1)  # right heel or toe loaded
    onset = foot_on[1:] & ~foot_on[:-1] & alive[1:] & (jnp.arange(1, n) > n // 2)
    angle = 2 * jnp.pi * costs.pattern_phase(traj, params)[1:, 0]
    offset = jnp.arctan2(jnp.sum(onset * jnp.sin(angle)), jnp.sum(onset * jnp.cos(angle)))
    targets = eqx.tree_at(lambda t: t.cycle_offset, _EMG_TARGETS, offset / (2 * jnp.pi))
    r = costs.emg_correlations(traj, params, targets)[0, jnp.asarray(EMG_MUSCLES)]
    return jnp.sum(jax.nn.relu(EMG_TARGET_R - r))


def humanlike_emg(traj, params, targets):
    """Stage 9 cost: `humanlike`, the hinges that keep what the shipped set meets
    (`keep_terms`), plus `EMG_WEIGHT` x `emg_shortfall` (issue 3 point 4)."""
    keep = keep_terms(traj, params)
    return (humanlike(traj, params, targets)
            + sum(KEEP_WEIGHTS[k] * keep[k] for k in KEEP_WEIGHTS)
            + EMG_WEIGHT * emg_shortfall(traj, params))


def run_stage(params, name, term, seconds, generations, out, resume, sigma0):
    problem = fit.make_problem(params, trainables(params), {name: 1.0},
                               extra_terms={name: term})
    result = fit.fit_cmaes(problem, [(seconds, generations)], sigma0=sigma0,
                           population_size=24, seed=0, checkpoint_dir=str(out / name),
                           checkpoint_every=5, resume=resume, log_path=str(out / f"{name}.jsonl"))
    return result


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="fitting/out/walk")
    parser.add_argument("--stage1", type=int, default=100, help="stage 1 generations")
    parser.add_argument("--stage2", type=int, default=120, help="stage 2 generations")
    parser.add_argument("--resume", action="store_true")
    parser.add_argument("--ship", action="store_true",
                        help="copy the result to sbbw_jax/data/params/walk.json")
    parser.add_argument("--smoke", action="store_true", help="a seconds-long check of the script")
    args = parser.parse_args(argv)
    compile_cache.enable()  # a resumed fit loads its compiled rollouts and gradients
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    horizons = (0.2, 0.2) if args.smoke else (5.0, 10.0)
    if args.smoke:
        args.stage1 = args.stage2 = 2
    paper = sbbw_jax.paper_params()
    start = starting_params()
    first = run_stage(start, "stepping", stepping, horizons[0], args.stage1, out, args.resume,
                      sigma0=0.6)
    second = run_stage(first.best_params, "gait", gait, horizons[1], args.stage2, out,
                       args.resume, sigma0=0.2)
    best = second.best_params
    sbbw_jax.save_params(best, out / "walk.json")
    changes = fit.changes_between(paper, best, trainables(start))
    (out / "changes.txt").write_text(
        "Values moved from paper_params() (stage 0 rescaling and stages 1-2 CMA-ES);\n"
        "config: speed_mode='planted'.\n\n" + fit.format_changes(changes) + "\n")
    (out / "history.json").write_text(json.dumps(
        {"stepping": first.history, "gait": second.history}, indent=1, default=float))
    print(f"best costs: stepping {first.best_cost:.3f}, gait {second.best_cost:.3f}")
    if args.ship:
        target = pathlib.Path(sbbw_jax.__file__).parent / "data" / "params"
        target.mkdir(exist_ok=True)
        shutil.copy(out / "walk.json", target / "walk.json")
        shutil.copy(out / "changes.txt", target / "walk.changes.txt")


if __name__ == "__main__":
    main()
