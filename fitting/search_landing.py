"""Joint CMA-ES of the swing ankle's drive and inhibition against P5's foot slap (session 19).

Session 18 (docs/notes/2026-12-12-emg.md) traced the slap and the toe's GRF spike to the RET
pulse driving the swing ankle onto its dorsiflexion stop and the presynaptic inhibition that
then switches TA off into heel strike; single knobs either changed nothing or broke the walk.
This searches those knobs together (with the RET pulse's timing and two push-off entries that
can hold the speed), around a parameter set, in hard mode from its walking start: each
generation one vmapped batch of `--seconds` rollouts, scored in numpy on the landings after
`STEADY_S`:

- the foot's toe-lowering speed between heel and toe contact past P5's 6 rad/s, and the ankle
  at heel strike below `ANKLE_MIN_DEG` (Winter: about 0 deg);
- the vertical GRF of a foot past 1.5 body weights (issue 3 point 8; `--grf-limit`, weight
  `--grf-weight`, 20 per BW) after 2 s;
- hinges that keep what the set meets: speed 1.21 +- 0.04 m/s, stance 59 +- 2 %, double support
  9 +- 2 %, heel-first >= 95 %, trunk within 9.5 deg (`--trunk-limit`), stride RMS change
  < 0.8 deg, step asymmetry < 2.5 %, and the time a joint spends on a stop not above the set's.

A fall costs 100 plus 10 per second short of the horizon.

`--flat-weight W` adds W x the mean shortfall of the heel-to-toe time below 15 ms [per 5 ms]
(P5's flat-foot contact: under 10 ms), and the slap term then counts from 5 rad/s, a margin
below P5's 6. `--biphasic-weight W` adds W x the shortfall of each of the right foot's two
cycle-averaged vertical GRF peaks below 1.05 BW [per 0.05 BW] (P6: both > 1 BW);
`--smooth-weight W` adds W x issue 3 point 7 at the set's own eps (a smooth-mode copy of the
batch: 10 if it falls, else its speed's difference from hard mode's past 1.5 % per 0.5 %);
`--lesion-weight W` adds W per lesioned copy (no COM loop, trunk loop x0.3: issue 3 point 9, in
the same batch) that is still up at 8-10 s (0 if it fell by 8 s, 1 if it is up at 10 s);
`--torque-weight W` adds W x each joint's peak torque past `TORQUE_MARGIN_NM` under point 8's
bound (`assess_walk.TORQUE_BOUNDS_NM`) [per `TORQUE_MARGIN_NM`]; `--slow-weight W` adds W x the
fraction of the first `--slow-seconds` (default `search_walk.VARIANT_SECONDS`) that the slow
variant (issue 3 point 3: f_PG 0.8, eta_PG 0.9, from its own walking start, in the same batch)
is down (`search_walk.slow_term`).
`--hold NAME,...` keeps the named knobs at the base's values (session 29: the FOW pulse's centre
and width, which time `walk_fow`'s GM entry, while TA's and BFL's entries in it are searched).
`--emg-weight W` adds W x the shortfall of each of `EMG_SCORED`'s (or `--emg-muscles`') cycle
correlations (P7's r, `experiments/p07_emg.py`, of the rollout's analysed cycles) below
`fit_walk.EMG_TARGET_R` [per 0.05] (issue 3 point 4); `--knobs heel_ip` searches IP's drives
with the landing's knobs (session 30: IP's mid-stance plateau, docs/notes/2026-12-12-emg.md),
`--knobs heel_bfs` also BFS's terminal-swing inhibition and COM weight (session 31), and
`--knobs heel_trunk` also the trunk-pitch PD to the stance hip (session 33).
`--push-weight W` adds W x, for each of `PUSH_TESTS` (P10: 72 N forward at 0 % and 80 N
backward at 50 % of the 4th cycle, a margin past the paper's 70 / 75 N), a pushed copy's
fraction of the time from the push's onset on that it is down (session 41); `--push-tests
N@PHASE,...` replaces `PUSH_TESTS` (a ladder such as `60@0,66@0,72@0,-80@0.5` scores the
forces a point takes short of the largest; session 43); `--knobs heel_loops` also searches the
long loops' gains gk_COM, gk_trunk and x_com_ref.
`--radius-weight W` adds W x `search_walk.radius_term` (the stride map's largest |multiplier|
at F1's sections past 0.97; 0.6 s a member, `jax.lax.map`; session 32: `walk_fow`'s F1);
`--slow-radius-weight W` the same term of the slow variant (f_PG 0.8, eta_PG 0.9) at its
sections 12 and 20 (`search_walk.slow_radius_term`; session 34: a slow walk that survives 30 s
can still be an unstable orbit). `--robust-slow R,...` also runs the slow variant from starts
with the planted hip speed scaled by 1 + R, the shortest survival counting (session 42: an
unstable slow orbit walks from one start only, and in one precision); `--robust-slow-gains
PATH*S,...` does the same with one value scaled per copy (`cerebellum.gk[0]*1.01`).

Usage (from the repository root; KNOBS.npy: a unit-cube point of the chosen knobs):
  python fitting/search_landing.py search OUT.npy --generations 60 --sigma 0.2 --seed 1 \
      [--knobs printed|fow|braking|heel|heel_ip|heel_bfs|heel_trunk|heel_loops] \
      [--seconds 12] [--push-weight W] [--push-tests N@PHASE,...] \
      [--start KNOBS.npy] [--flat-weight W] [--robust EPS] [--robust-slow R,...] \
      [--robust-slow-gains PATH*S,...] [--robust-threshold RAD] \
      [--robust-heel D] [--biphasic-weight W] [--smooth-weight W] [--lesion-weight W] \
      [--torque-weight W] [--slow-weight W] [--slow-seconds S] [--grf-limit BW] \
      [--grf-weight W] [--hold NAME,...] [--emg-weight W] [--emg-muscles NAME,...] \
      [--trunk-limit DEG] [--trunk-weight W] [--radius-weight W] \
      [--slow-radius-weight W] [--speed-weight W] [--speed-tolerance M/S]
  python fitting/search_landing.py show KNOBS.npy [--knobs ...]  # its 30 s walk
  python fitting/search_landing.py export KNOBS.npy [--knobs ...] [--start-from SET] --out DIR
"""

import argparse
import pathlib
import re
import sys

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax import analysis, body, fit, metrics, sweep
from sbbw_jax.constants import ANKLE, BFL, BFS, GC, IP, KNEE, MUSCLES, REG, RET, SO, TA, THR
from sbbw_jax.simulate import n_steps_for

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "fitting"))
sys.path.insert(0, str(ROOT / "experiments"))
import assess_walk  # noqa: E402
import cma_stage  # noqa: E402
import fit_walk  # noqa: E402
import p06_grf  # noqa: E402
import p07_emg  # noqa: E402
import search_walk  # noqa: E402
import shipping  # noqa: E402

STEADY_S = 4.0  # s: landings after this are scored
ANKLE_MIN_DEG = -5.0
SLAP_SPEED = metrics.SLAP_SPEED  # rad/s
TORQUE_MARGIN_NM = 5.0  # the torque term's hinge sits this far under point 8's bounds
# The muscles of `--emg-weight` by default: point 4's less BFS, whose row no knob of `walk` or
# `walk_braking` meets with a heel-first landing (docs/notes/2026-12-12-emg.md, session 25);
# `--emg-muscles` names others.
EMG_SCORED = ("GM", "SO", "IP")
COM_CHANNEL, TRUNK_CHANNEL = 0, 1  # the columns of W_C (`cerebellum.distribution`)

# (name, getter, index, lower, upper) of each searched value, in a unit cube.
KNOBS = [
    ("W_TA_RET", lambda p: p.pattern.synergy, (TA, RET), 0.2, 0.7),
    ("th_ankle", lambda p: p.reflex.threshold, ANKLE, 0.30, 0.515),
    ("inhibition_TA", lambda p: p.reflex.weights, (TA, ANKLE), 0.0, 4.0),
    ("tonic_TA", lambda p: p.motor.tonic, TA, 0.05, 0.35),
    ("phase_RET", lambda p: p.pattern.phase, RET, 0.70, 0.86),
    ("width_RET", lambda p: p.pattern.width, RET, 0.22, 0.42),
    ("W_SO_THR", lambda p: p.pattern.synergy, (SO, THR), 0.0, 0.2),
    ("W_GC_THR", lambda p: p.pattern.synergy, (GC, THR), 0.05, 0.3),
]
# With `--fow`: TA's entry in the optional fifth (FOW) pulse of `params.ExtensionParams`, off
# as printed, and the pulse's centre and width: a terminal-swing TA burst that the printed
# W_PG lacks (extensions.swing_phase and swing_width are scalars: index None).
FOW_KNOBS = [
    ("swing_TA", lambda p: p.extensions.swing_synergy, TA, 0.0, 0.4),
    ("swing_phase", lambda p: p.extensions.swing_phase, None, 0.80, 0.98),
    ("swing_width", lambda p: p.extensions.swing_width, None, 0.06, 0.2),
]
# "braking" adds BFL's entry in the same pulse, terminal-swing hamstring braking (the knee
# reaches its extension stop in terminal swing on the shank's momentum:
# docs/notes/2026-12-12-stance-knee.md, hypothesis (a)), and a cost term on the time a joint
# spends on its stop (`LOCK_WEIGHT` per percentage point).
BRAKING_KNOBS = FOW_KNOBS + [("swing_BFL", lambda p: p.extensions.swing_synergy, BFL, 0.0, 0.5)]
# "heel" adds the heel pad's vertical stiffness relative to the toe's (`contact.heel_pad[0]`,
# 1 as printed; the softer heel pad of issue 3's extensions), which lowers the landing's GRF
# peak but, alone, slows the walk (session 20 notes).
HEEL_KNOBS = [("heel_K", lambda p: p.contact.heel_pad, 0, 0.5, 1.2)]
# "heel_ip" adds IP's drives: its tonic level, its REG (mid-stance) and RET (swing) entries of
# W_PG and its share of the trunk loop's output (`cerebellum.distribution[IP, 1]`), which set
# the mid-stance plateau that holds IP's point-4 r under 0.6 (session 29's f9).
IP_KNOBS = [
    ("tonic_IP", lambda p: p.motor.tonic, IP, 0.0, 0.3),
    ("W_IP_REG", lambda p: p.pattern.synergy, (IP, REG), 0.0, 0.3),
    ("W_IP_RET", lambda p: p.pattern.synergy, (IP, RET), 0.1, 0.5),
    ("trunk_IP", lambda p: p.cerebellum.distribution, (IP, TRUNK_CHANNEL), 0.0, 8.0),
]
# "heel_bfs" adds the two weights that drive BFS negative in terminal swing, over Perry's BFS
# box: the knee -> BFS presynaptic inhibition (Eq. 18's rho, 2 as printed) and the COM
# channel's BFS weight (-5 as printed); on `walk_fow` rho x0.2 still lands heel first with BFS's
# point-4 r 0.39 (session 31).
BFS_KNOBS = [
    ("rho_BFS", lambda p: p.reflex.weights, (BFS, KNEE), 0.0, 2.5),
    ("com_BFS", lambda p: p.cerebellum.distribution, (BFS, COM_CHANNEL), -6.0, 0.0),
]
# "heel_trunk" adds the short-latency trunk-pitch PD to the stance hip (issue 3's optional
# extension, `extensions.trunk_to_stance_hip`, off as printed): on session 32's `walk_fow` (bfs11)
# its rate gain 0.005 m s/rad alone lowers the start's trunk-pitch peak 9.98 -> 9.62 deg at
# 0.01 m/s of speed, where the proportional gain costs 0.16 m/s for 0.3 deg (session 33).
TRUNK_KNOBS = [
    ("trunk_kp", lambda p: p.extensions.trunk_gain, None, 0.0, 0.03),
    ("trunk_kd", lambda p: p.extensions.trunk_rate_gain, None, 0.0, 0.006),
]
# "heel_loops" adds the long loops' gains and the COM reference (session 41: P10's forward push
# at toe-off is survived only with gk_trunk x1.4, at a lower speed, session 40).
LOOP_KNOBS = [
    ("gk_COM", lambda p: p.cerebellum.gk, 0, 1.5, 4.5),
    ("gk_trunk", lambda p: p.cerebellum.gk, 1, 4.0, 10.0),
    ("x_com_ref", lambda p: p.cerebellum.reference, 0, 0.25, 0.45),
]
_HEEL = KNOBS + BRAKING_KNOBS + HEEL_KNOBS
_TRUNK = _HEEL + IP_KNOBS + BFS_KNOBS + TRUNK_KNOBS
KNOB_SETS = {"printed": KNOBS, "fow": KNOBS + FOW_KNOBS, "braking": KNOBS + BRAKING_KNOBS,
             "heel": _HEEL, "heel_ip": _HEEL + IP_KNOBS, "heel_bfs": _HEEL + IP_KNOBS + BFS_KNOBS,
             "heel_trunk": _TRUNK, "heel_loops": _TRUNK + LOOP_KNOBS}
LOCK_WEIGHT = 0.2


class Probe:
    """The searched knobs (a `KNOB_SETS` entry less those named in `hold`, which keep the base's
    values) and the cost's settings."""

    def __init__(self, knobs: str = "printed", seconds: float = 12.0, flat_weight: float = 0.0,
                 biphasic_weight: float = 0.0, smooth_weight: float = 0.0,
                 lesion_weight: float = 0.0, grf_limit: float = 1.5,
                 torque_weight: float = 0.0, hold: tuple[str, ...] = (),
                 slow_weight: float = 0.0, emg_weight: float = 0.0,
                 emg_muscles: tuple[str, ...] = EMG_SCORED, trunk_limit: float = 9.5,
                 trunk_weight: float = 5.0, radius_weight: float = 0.0,
                 slow_seconds: float = search_walk.VARIANT_SECONDS, grf_weight: float = 20.0,
                 slow_radius_weight: float = 0.0, speed_weight: float = 10.0,
                 speed_tolerance: float = 0.04, push_weight: float = 0.0,
                 push_tests: tuple | None = None):
        unknown = set(hold) - {k[0] for k in KNOB_SETS[knobs]}
        if unknown:
            raise ValueError(f"hold: {sorted(unknown)} not among the '{knobs}' knobs "
                             f"{[k[0] for k in KNOB_SETS[knobs]]}")
        self.name, self.hold = knobs, tuple(hold)
        self.knobs = [k for k in KNOB_SETS[knobs] if k[0] not in hold]
        self.seconds, self.flat_weight = seconds, flat_weight
        self.biphasic_weight, self.smooth_weight = biphasic_weight, smooth_weight
        self.lesion_weight, self.grf_limit, self.grf_weight = lesion_weight, grf_limit, grf_weight
        self.trunk_limit, self.trunk_weight = trunk_limit, trunk_weight
        self.radius_weight, self.slow_radius_weight = radius_weight, slow_radius_weight
        self.speed_weight, self.speed_tolerance = speed_weight, speed_tolerance
        self.push_weight = push_weight
        self.push_tests = PUSH_TESTS if push_tests is None else tuple(push_tests)
        for newtons, phase in self.push_tests:
            if newtons == 0 or not 0 <= phase < 1:
                raise ValueError(f"push_tests: ({newtons} N, phase {phase}), allowed a nonzero "
                                 f"force and a phase in [0, 1)")
        if not 0 < slow_seconds <= seconds:
            raise ValueError(f"slow_seconds: {slow_seconds} s, allowed (0, seconds = {seconds}]")
        self.slow_seconds = slow_seconds
        self.torque_weight, self.slow_weight = torque_weight, slow_weight
        unknown = set(emg_muscles) - set(MUSCLES)
        if unknown:
            raise ValueError(f"emg_muscles: {sorted(unknown)} not among {MUSCLES}")
        self.emg_weight, self.emg_muscles = emg_weight, tuple(emg_muscles)
        self.lock_weight = 0.0 if knobs in ("printed", "fow") else LOCK_WEIGHT
        self.lower = np.array([k[3] for k in self.knobs])
        self.upper = np.array([k[4] for k in self.knobs])

    def values_of(self, params) -> np.ndarray:
        return np.array([float(np.asarray(get(params))[() if i is None else i])
                         for _, get, i, _, _ in self.knobs])

    def with_values(self, params, values):
        for (_, get, i, _, _), v in zip(self.knobs, values):
            old = get(params)
            params = eqx.tree_at(get, params, jnp.asarray(v, old.dtype) if i is None
                                 else old.at[i].set(v))
        return params

    def at(self, base, u):
        """`base` with the knobs at unit-cube point `u`."""
        return self.with_values(base, self.lower + np.clip(u, 0, 1) * (self.upper - self.lower))

    def unit(self, params) -> np.ndarray:
        return (self.values_of(params) - self.lower) / (self.upper - self.lower)


def landing_measures(tr: dict, params) -> dict:
    """Per landing after `STEADY_S` (both feet): ankle at heel strike [deg], peak toe-lowering
    speed between heel and toe contact [rad/s] (P5's slap measure), heel-to-toe time [s]."""
    n, dt = analysis.valid_length(tr), params.config.dt
    contact = metrics.ground_contact(tr["tactile"][:n], dt)
    touch = tr["ground_force"][:n, :, 1] > 0
    foot_rates = tr["qd"][:n] @ body.ANGLE_JACOBIAN[metrics.FOOT_SEGMENTS, :].T
    ankle, lowering, lag = [], [], []
    for leg, landings in enumerate(metrics.foot_landings(contact, params)):
        heel, toe = touch[:, metrics.HEEL[leg]], touch[:, metrics.TOE[leg]]
        for i in landings:
            if tr["t"][i] < STEADY_S:
                continue
            heel_at = i + np.flatnonzero(heel[i:i + 200])[:1]
            toe_at = i + np.flatnonzero(toe[i:i + 200])[:1]
            if not (heel_at.size and toe_at.size) or toe_at[0] <= heel_at[0]:
                lowering.append(0.0)  # toe first or flat: no lowering to brake
                lag.append(0.0)
            else:
                lowering.append(float(-foot_rates[heel_at[0]:toe_at[0] + 1, leg].min()))
                lag.append(float(toe_at[0] - heel_at[0]) * dt)
            ankle.append(float(np.rad2deg(tr["q"][i, 3 + 3 * leg])))
    return {"ankle_deg": np.array(ankle), "lowering": np.array(lowering),
            "toe_lag_s": np.array(lag)}


def torque_excess(peaks: dict) -> float:
    """Sum over joints of the peak torque [N m] past `TORQUE_MARGIN_NM` under point 8's bound,
    per `TORQUE_MARGIN_NM`; `peaks` maps joint names to peak |torque| [N m]."""
    return sum(max(peaks[joint] - bound + TORQUE_MARGIN_NM, 0.0)
               for joint, bound in assess_walk.TORQUE_BOUNDS_NM.items()) / TORQUE_MARGIN_NM


def emg_correlations(tr: dict, m: dict, muscles=EMG_SCORED) -> dict:
    """P7's cycle correlation r of each of `muscles` (-1 where it is undefined) of a
    trajectory `tr` and its `m = gait_metrics` with cycles."""
    model, human = p07_emg.cycle_profiles(tr, m)
    r = {name: p07_emg.pearson(model[MUSCLES.index(name)], human[MUSCLES.index(name)])
         for name in muscles}
    return {name: -1.0 if v is None else v for name, v in r.items()}


def emg_shortfall(r: dict) -> float:
    """Sum of each r's shortfall below `fit_walk.EMG_TARGET_R`, per 0.05."""
    return sum(max(fit_walk.EMG_TARGET_R - v, 0.0) for v in r.values()) / 0.05


def score(probe: Probe, tr: dict, params, stop_limit: float) -> tuple[float, dict]:
    """(cost, measures) of one trajectory."""
    m = analysis.plausible_cycles(metrics.gait_metrics(tr, params), params)
    if m["fell"]:
        return 100.0 + 10.0 * (probe.seconds - m["fall_time_s"]), {"fell": m["fall_time_s"]}
    if not m["cycles_analyzed"]:
        return 100.0, {"fell": None}
    n = analysis.valid_length(tr)
    land = landing_measures(tr, params)
    weight = float(body.total_mass(params.body) * params.body.gravity)
    grf = assess_walk.peak_foot_grf_after_bw(tr, params)
    on_stop = assess_walk.time_on_a_stop_fraction(tr)
    rms = assess_walk.stride_rms_change_deg(tr, m["cycle_times_s"])
    hinge = lambda x: max(float(x), 0.0)  # noqa: E731
    avg = analysis.cycle_average(tr["t"][:n], tr["ground_force"][:n, :2, 1] / weight,
                                 m["cycle_times_s"])
    shape = p06_grf.biphasic(avg["mean"].sum(axis=1)) if avg else {}
    peaks = [shape.get("first_peak_bw"), shape.get("second_peak_bw")]
    slap_from = SLAP_SPEED - (1.0 if probe.flat_weight else 0.0)
    out = {
        "slap": np.maximum(land["lowering"] - slap_from, 0).mean() / SLAP_SPEED,
        "ankle": np.maximum(ANKLE_MIN_DEG - land["ankle_deg"], 0).mean() / 5.0,
        "flat": np.maximum(0.015 - land["toe_lag_s"], 0).mean() / 0.005,
        "grf": hinge(grf - probe.grf_limit),
        "speed": hinge(abs(m["speed_mps"] - 1.21) - probe.speed_tolerance) / 0.04,
        "stance": hinge(abs(m["stance_fraction"] - 0.59) - 0.02) / 0.01,
        "double": hinge(abs(m["double_support_fraction"] - 0.09) - 0.02) / 0.01,
        "heel_first": hinge(0.95 - m["heel_first_fraction"]) / 0.05,
        "trunk": hinge(m["max_abs_trunk_pitch_deg"] - probe.trunk_limit),
        "regularity": hinge((rms if rms is not None else 5.0) - 0.8),
        "asymmetry": hinge((m["step_length_asymmetry"] or 1.0) - 0.025) / 0.01,
        "stop": hinge(on_stop - stop_limit) / 0.01,
        "lock": on_stop / 0.01,
        "biphasic": sum(5.0 if v is None else hinge(1.05 - v) / 0.05 for v in peaks),
        "torque": torque_excess(m["peak_joint_torque_nm"]),
    }
    r = emg_correlations(tr, m, probe.emg_muscles) if probe.emg_weight else {}
    if r:
        out["emg"] = emg_shortfall(r)
    weights = {"slap": 10, "ankle": 5, "flat": probe.flat_weight, "grf": probe.grf_weight,
               "speed": probe.speed_weight, "stance": 3, "double": 3, "heel_first": 10,
               "trunk": probe.trunk_weight, "regularity": 5, "asymmetry": 3, "stop": 2,
               "lock": probe.lock_weight, "biphasic": probe.biphasic_weight,
               "torque": probe.torque_weight, "emg": probe.emg_weight}
    cost = sum(weights[k] * v for k, v in out.items())
    out.update(speed_mps=m["speed_mps"], grf_bw=grf, on_stop=on_stop,
               slap_fraction=float((land["lowering"] > SLAP_SPEED).mean()),
               flat_fraction=float((land["toe_lag_s"] < metrics.FLAT_GAP_S).mean()),
               ankle_mean_deg=float(land["ankle_deg"].mean()), grf_peaks_bw=peaks,
               **{f"r_{name}": v for name, v in r.items()})
    return float(cost), out


# Issue 3 point 9: each of these (Fig. 19a, b) must trip or fall within `LESION_FALL_S`.
POINT9_LESIONS = sweep.lesion_axis(("no_com_loop", "weak_trunk_loop"))
LESION_FALL_S = 10.0


def axis_copies(params, axis: sweep.Axis) -> list:
    """`params` under each entry of a sweep `axis`, one copy per entry."""
    batch = sweep.grid_members(params, [axis]).params
    return [jax.tree.map(lambda x: x[i], batch) for i in range(len(axis))]


def lesioned_copies(params) -> list:
    """`params` under each of `POINT9_LESIONS` (`sweep.LESIONS`' scale factors)."""
    return axis_copies(params, POINT9_LESIONS)


# P10 (Fig. 16): the paper's model survives 70 N forward at 0 % and 75 N backward at 50 % of
# the cycle; `--push-weight` asks each point to survive these, a margin above the paper's.
PUSH_TESTS = ((72.0, 0.0), (-80.0, 0.5))  # (N, forward +; onset phase, cycle fraction)


def push_forces(params, seconds: float, newtons: float, phase: float):
    """The push force [N] at each step of a `seconds` rollout (`sweep.push_schedule`)."""
    n = n_steps_for(params, seconds)
    return sweep.push_schedule(params, n, jnp.asarray(newtons, params.pattern.frequency.dtype),
                               phase)


def parse_push_tests(text: str) -> tuple:
    """`N@PHASE,...` -> ((newtons, phase), ...) (forward +, phase a cycle fraction);
    ValueError naming the malformed item."""
    tests = []
    for item in filter(None, text.split(",")):
        try:
            newtons, phase = (float(x) for x in item.split("@"))
        except ValueError:
            raise ValueError(f"push_tests: {item!r}, expected N@PHASE such as 72@0 or "
                             f"-80@0.5") from None
        tests.append((newtons, phase))
    return tuple(tests)


def push_down_fraction(status: np.ndarray, onset_step: int) -> float:
    """The fraction of the steps from a push's onset on that a rollout (`status`, (n,)) is down."""
    return float((status[onset_step:] != 0).mean())


def lower_ankle_threshold(params, delta: float):
    """`params` with the ankle's stretch-reflex threshold (the onset of TA's presynaptic
    inhibition) lowered by `delta` [rad]."""
    return eqx.tree_at(lambda p: p.reflex.threshold, params,
                       params.reflex.threshold.at[ANKLE].add(-delta))


def stiffer_heel(params, delta: float):
    """`params` with the heel pad's stiffness scale (`contact.heel_pad[0]`) raised by `delta`."""
    return eqx.tree_at(lambda p: p.contact.heel_pad, params,
                       params.contact.heel_pad.at[0].add(delta))


def faster_start(params, robust: float):
    """`params` with the walking start's planted hip speed scaled by 1 + `robust`."""
    return eqx.tree_at(lambda p: p.initial.planted_hip_speed, params,
                       params.initial.planted_hip_speed * (1.0 + robust))


def scaled_copies(params, changes) -> list:
    """`params` under each (target path, scale) of `changes` (`sweep.Axis` targets such as
    `cerebellum.gk[0]`), one copy per change."""
    paths = tuple(dict.fromkeys(path for path, _ in changes))
    values = [[scale if p == path else 1.0 for p in paths] for path, scale in changes]
    return axis_copies(params, sweep.Axis(
        "change", tuple(f"{path}*{scale:g}" for path, scale in changes), paths,
        np.asarray(values), mode="scale"))


def screen_points(centre, sigma: float, n: int, seed: int) -> list:
    """`n` random unit-cube points about `centre` (d,): `centre` + `sigma` x row k of seed
    `seed`'s standard normal draw (n, d), clipped to [0, 1] (session 43's screens; row k is the
    same for every n > k)."""
    centre = np.asarray(centre)
    moves = sigma * np.random.default_rng(seed).standard_normal((n, centre.size))
    return [np.clip(centre + d, 0.0, 1.0) for d in moves]


def parse_changes(text: str) -> tuple:
    """`PATH*SCALE,...` -> ((path, scale), ...), commas inside a path's index kept
    (`pattern.synergy[0,2]*0.99`); ValueError naming the malformed item."""
    changes = []
    for item in filter(None, re.split(r",(?![^\[]*\])", text)):
        path, _, scale = item.rpartition("*")
        try:
            value = float(scale)
        except ValueError:
            path = ""
        if not path:
            raise ValueError(f"robust_slow_gains: {item!r}, expected PATH*SCALE such as "
                             f"cerebellum.gk[0]*1.01")
        changes.append((path, value))
    return tuple(changes)


def evaluator(probe: Probe, base, robust: float = 0.0, robust_threshold: float = 0.0,
              robust_heel: float = 0.0, robust_slow: tuple[float, ...] = (),
              robust_slow_gains: tuple = ()):
    """Unit-cube points (n, d) -> (costs (n,), slap fractions (n,)), one vmapped batch. With
    `robust` > 0 each point also runs from a walking start whose planted hip speed is scaled by
    1 + `robust` (as `fitting/search_walk.py --robust`), and its cost is the worse of the two:
    a gait that walks on one rounding of its rollout only (vmapped and single rollouts round
    differently) is not kept. With `robust_threshold` > 0 each point also runs with the
    ankle's reflex threshold lowered by that much [rad], and the worst cost counts: the lower
    the threshold the lower the GRF peak, until the walk falls (session 28: within 0.004 rad
    of the searched point), so without it the search settles on that edge. With `robust_heel`
    > 0 each point also runs with its heel pad that much stiffer (`stiffer_heel`; session 31:
    `walk_fow`'s GRF after 2 s crosses 1.5 BW at +0.02), and again the worst cost counts. For
    each r of `robust_slow` the slow variant of `--slow-weight` also runs from its own start
    with the planted hip speed scaled by 1 + r, and the shortest survival counts (session 42:
    push7's slow orbit, stride-map radius 1.66, walks 30 s from its start in float32 but falls
    from r -0.002 and +0.005, and in float64; the shipped `walk_fow`'s walks from all). Each
    (path, scale) of `robust_slow_gains` adds a slow copy with that value scaled
    (`scaled_copies`), the shortest survival again counting (session 42: push9's slow walk,
    up from every perturbed start, falls under 3 of 10 gain changes of 1-2 % in float32)."""
    if (robust_slow or robust_slow_gains) and not probe.slow_weight:
        raise ValueError("robust_slow: needs the probe's slow_weight > 0")
    stop_limit = assess_walk.walk_points(base, probe.seconds)["max_time_on_a_stop_fraction"]
    starts = [sbbw_jax.initial_state(base, "walking")]
    if robust:
        starts.append(sbbw_jax.initial_state(faster_start(base, robust), "walking"))
    batched = jax.jit(jax.vmap(lambda p, s, f: sbbw_jax.simulate(
        p, s, probe.seconds, sbbw_jax.Drive(push_force=f))))
    unpushed = push_forces(base, probe.seconds, 0.0, 0.0)

    def evaluate(us):
        members = [probe.at(base, u) for u in np.asarray(us)]
        runs = [(p, s) for s in starts for p in members]
        if robust_threshold:
            runs += [(lower_ankle_threshold(p, robust_threshold), starts[0]) for p in members]
        if robust_heel:
            runs += [(stiffer_heel(p, robust_heel), starts[0]) for p in members]
        copies = [lesioned_copies(p) for p in members] if probe.lesion_weight else []
        lesioned = [(c[i], starts[0]) for i in range(len(POINT9_LESIONS)) for c in copies]
        stack = lambda *x: jnp.stack(x)  # noqa: E731
        slow = [search_walk.slow_params(p) for p in members] if probe.slow_weight else []
        slowed = [(p, sbbw_jax.initial_state(p, "walking")) for p in slow]
        slowed += [(p, sbbw_jax.initial_state(faster_start(p, r), "walking"))
                   for r in robust_slow for p in slow]
        changed = [scaled_copies(p, robust_slow_gains) for p in slow] if robust_slow_gains else []
        slowed += [(c, sbbw_jax.initial_state(c, "walking"))
                   for copies in zip(*changed) for c in copies]  # change-major, as the rest
        tests = probe.push_tests if probe.push_weight else ()
        pushed = [(p, starts[0]) for _ in tests for p in members]
        both = runs + lesioned + slowed + pushed
        pushes = [unpushed] * (len(both) - len(pushed)) + [
            push_forces(p, probe.seconds, f, ph) for f, ph in tests for p in members]
        out = metrics.trajectory_to_numpy(batched(jax.tree.map(stack, *[p for p, _ in both]),
                                                  jax.tree.map(stack, *[s for _, s in both]),
                                                  jnp.stack(pushes)))
        scored = [score(probe, {k: v[i] for k, v in out.items()}, p, stop_limit)
                  for i, (p, _) in enumerate(runs)]
        costs = np.array([c for c, _ in scored]).reshape(-1, len(members)).max(axis=0)
        if probe.lesion_weight:
            down = out["status"][len(runs):len(runs) + len(lesioned)] != 0
            fall_s = np.where(down.any(axis=1), down.argmax(axis=1) * base.config.dt,
                              probe.seconds)
            survived = np.clip((fall_s - LESION_FALL_S + 2.0) / 2.0, 0.0, 1.0)
            costs = costs + probe.lesion_weight * survived.reshape(len(POINT9_LESIONS), -1).sum(0)
        if pushed:
            onsets = [int(np.argmax(np.asarray(f) != 0)) for f in pushes[-len(pushed):]]
            down = [push_down_fraction(status, at) for status, at
                    in zip(out["status"][-len(pushed):], onsets, strict=True)]
            costs = costs + probe.push_weight * np.reshape(down, (len(tests), -1)).sum(0)
        if probe.slow_weight:
            at = len(runs) + len(lesioned)
            window = out["status"][at:at + len(slowed), :int(round(
                probe.slow_seconds / base.config.dt))]
            up = (window == 0).mean(axis=1).reshape(-1, len(members)).min(axis=0)
            costs = costs + probe.slow_weight * search_walk.slow_term(up)
        slap = np.array([m.get("slap_fraction", 1.0) for _, m in scored[:len(members)]])
        for weight, terms in ((probe.radius_weight, radius_terms),
                              (probe.slow_radius_weight, slow_radius_terms)):
            if weight:
                costs = costs + weight * np.asarray(terms(jax.tree.map(stack, *members)))
        if probe.smooth_weight:
            hard_speed = [m.get("speed_mps") for _, m in scored[:len(members)]]
            costs = costs + probe.smooth_weight * smooth_terms(
                [analysis.smooth(p, eps) for p in members], hard_speed)
        return costs, slap

    radius_terms = jax.jit(lambda ps: jax.lax.map(search_walk.radius_term, ps))
    slow_radius_terms = jax.jit(lambda ps: jax.lax.map(search_walk.slow_radius_term, ps))
    eps = float(base.smoothing.eps)
    smooth_batch = jax.jit(jax.vmap(lambda p: sbbw_jax.simulate(p, starts[0], probe.seconds)))

    def smooth_terms(members, hard_speed) -> np.ndarray:
        """Issue 3 point 7 at the set's own eps: 10 for a smooth gait that falls or has no
        cycle, else its speed's relative difference from hard mode's past 1.5 % [per 0.5 %]."""
        out = metrics.trajectory_to_numpy(smooth_batch(jax.tree.map(
            lambda *x: jnp.stack(x), *members)))
        terms = []
        for i, (p, v_hard) in enumerate(zip(members, hard_speed)):
            m = analysis.plausible_cycles(
                metrics.gait_metrics({k: v[i] for k, v in out.items()}, p), p)
            v = m["speed_mps"]
            terms.append(10.0 if m["fell"] or v is None or v_hard is None
                         else max(abs(v / v_hard - 1) - 0.015, 0.0) / 0.005)
        return np.array(terms)
    return evaluate


def show(probe: Probe, base, u):
    """Print the knobs at `u`, both sets' scores and the knobs' 30 s `walk_points`."""
    params = probe.at(base, u)
    for (name, *_), v0, v in zip(probe.knobs, probe.values_of(base), probe.values_of(params)):
        print(f"{name:14s} {v0:8.4f} -> {v:8.4f}")
    for name, p in (("start", base), ("knobs", params)):
        cost, measures = score(probe, analysis.walk(p, probe.seconds)[0], p, 1.0)
        print(name, f"cost (no stop term) {cost:.3f}",
              {k: np.round(np.asarray(v, float), 3).tolist() for k, v in measures.items()})
    tr, m = analysis.walk(params, 30.0)
    land = landing_measures(tr, params)
    print(f"30 s, landings after {STEADY_S:g} s: ankle at heel strike "
          f"{land['ankle_deg'].mean():.2f} deg, slap fraction "
          f"{(land['lowering'] > SLAP_SPEED).mean():.3f}, median lowering speed "
          f"{np.median(land['lowering']):.2f} rad/s, median heel-to-toe "
          f"{1e3 * np.median(land['toe_lag_s']):.1f} ms")
    for key, value in assess_walk.walk_points(params, 30.0).items():
        print(key, value)
    print("P5 features", m["pathological_features"])
    if probe.radius_weight:
        print("radius_term", float(jax.jit(search_walk.radius_term)(params)))
    if probe.slow_radius_weight:
        print("slow_radius_term", float(jax.jit(search_walk.slow_radius_term)(params)))
    return params


CHANGED_FIELDS = ("pattern.synergy", "pattern.phase", "pattern.width", "reflex.threshold",
                  "reflex.weights", "motor.tonic", "extensions.swing_synergy",
                  "extensions.swing_phase", "extensions.swing_width", "contact.heel_pad",
                  "cerebellum.distribution", "extensions.trunk_gain",
                  "extensions.trunk_rate_gain", "cerebellum.gk", "cerebellum.reference",
                  *shipping.START_PATHS)  # the start-up of `--start-from`


def export(probe: Probe, base_name: str, u, out: pathlib.Path, start_from=None):
    """Write the set at unit-cube point `u` around `base_name` as `OUT/walk.json` and what
    moved from the base as `OUT/changes.txt`; with `start_from` (a set name or file), its
    standing schedule and initiation pulse (`shipping.START_PATHS`) in place of the base's."""
    base = sbbw_jax.load_params(base_name)
    params = shipping.with_start_up(probe.at(base, u), start_from)
    out.mkdir(parents=True, exist_ok=True)
    sbbw_jax.save_params(params, out / "walk.json")
    held = f" --hold {','.join(probe.hold)}" if probe.hold else ""
    changes = fit.changes_between(base, params, [fit.Trainable(f) for f in CHANGED_FIELDS])
    (out / "changes.txt").write_text(
        f"Values moved from the set '{base_name}' by fitting/search_landing.py "
        f"(--knobs {probe.name}{held}; the\nruns of docs/notes/2026-12-12-emg.md, sessions "
        f"19-20 and 28-33, of docs/notes/2026-12-12-floquet.md,\nsessions 34-35, and of "
        f"docs/notes/2026-12-12-calibration.md, sessions 41-43); every other value\nis "
        f"'{base_name}''s.\n\n"
        + fit.format_changes(changes) + "\n")
    return params


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=("search", "show", "export"))
    parser.add_argument("knobs_file", metavar="KNOBS.npy", help="search: where the best goes")
    parser.add_argument("--params", default="walk", help="the set searched around")
    parser.add_argument("--knobs", default="printed", choices=tuple(KNOB_SETS))
    parser.add_argument("--seconds", type=float, default=12.0)
    parser.add_argument("--flat-weight", type=float, default=0.0)
    parser.add_argument("--generations", type=int, default=60)
    parser.add_argument("--sigma", type=float, default=0.2)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--start", metavar="KNOBS.npy", help="search from this point")
    parser.add_argument("--robust", type=float, default=0.0, metavar="EPS")
    parser.add_argument("--robust-slow", default="", metavar="R,...",
                        help="also run the slow variant from starts with the planted hip speed "
                             "scaled by 1 + R; the shortest survival counts")
    parser.add_argument("--robust-slow-gains", default="", metavar="PATH*S,...",
                        help="also run the slow variant with each PATH (a sweep target such as "
                             "cerebellum.gk[0]) scaled by S; the shortest survival counts")
    parser.add_argument("--robust-heel", type=float, default=0.0, metavar="D",
                        help="also score each point with the heel pad's stiffness scale this "
                             "much higher; the worse counts")
    parser.add_argument("--robust-threshold", type=float, default=0.0, metavar="RAD",
                        help="also score each point with the ankle's reflex threshold this "
                             "much lower; the worse counts")
    parser.add_argument("--biphasic-weight", type=float, default=0.0)
    parser.add_argument("--smooth-weight", type=float, default=0.0)
    parser.add_argument("--lesion-weight", type=float, default=0.0)
    parser.add_argument("--torque-weight", type=float, default=0.0)
    parser.add_argument("--slow-weight", type=float, default=0.0)
    parser.add_argument("--emg-weight", type=float, default=0.0)
    parser.add_argument("--emg-muscles", default=",".join(EMG_SCORED), metavar="NAME,...",
                        help="the muscles whose r --emg-weight scores")
    parser.add_argument("--grf-limit", type=float, default=1.5, metavar="BW",
                        help="the GRF term's hinge (point 8: 1.5 BW)")
    parser.add_argument("--grf-weight", type=float, default=20.0,
                        help="the GRF term's weight [per BW past --grf-limit]")
    parser.add_argument("--trunk-limit", type=float, default=9.5, metavar="DEG",
                        help="the trunk term's hinge (point 8: 10 deg)")
    parser.add_argument("--trunk-weight", type=float, default=5.0,
                        help="the trunk term's weight [per deg past --trunk-limit]")
    parser.add_argument("--slow-seconds", type=float, default=search_walk.VARIANT_SECONDS,
                        help="the window --slow-weight scores (at most --seconds)")
    parser.add_argument("--radius-weight", type=float, default=0.0, metavar="W",
                        help="adds W x search_walk.radius_term (F1's stride-map radii past "
                             "0.97)")
    parser.add_argument("--speed-weight", type=float, default=10.0,
                        help="the speed term's weight [per 0.04 m/s past --speed-tolerance]")
    parser.add_argument("--speed-tolerance", type=float, default=0.04, metavar="M/S",
                        help="the speed term's hinge: |speed - 1.21 m/s| beyond this costs")
    parser.add_argument("--slow-radius-weight", type=float, default=0.0, metavar="W",
                        help="adds W x search_walk.slow_radius_term (the same of the slow "
                             "variant, sections 12 and 20)")
    parser.add_argument("--push-weight", type=float, default=0.0, metavar="W",
                        help="adds W x each PUSH_TESTS copy's fraction of the time from its "
                             "push's onset on that it is down (P10)")
    parser.add_argument("--push-tests", default="", metavar="N@PHASE,...",
                        help="the pushes of --push-weight in place of PUSH_TESTS (N forward +, "
                             "onset phase a fraction of the 4th cycle)")
    parser.add_argument("--hold", default="", metavar="NAME,...",
                        help="knobs of --knobs kept at the base's values (not searched)")
    parser.add_argument("--start-from", metavar="SET",
                        help="export: the standing schedule and initiation pulse of this set")
    parser.add_argument("--out", default="fitting/out/landing",
                        help="export: the folder of walk.json and changes.txt")
    args = parser.parse_args(argv)
    probe = Probe(args.knobs, args.seconds, flat_weight=args.flat_weight,
                  biphasic_weight=args.biphasic_weight, smooth_weight=args.smooth_weight,
                  lesion_weight=args.lesion_weight, grf_limit=args.grf_limit,
                  torque_weight=args.torque_weight, hold=tuple(filter(None, args.hold.split(","))),
                  slow_weight=args.slow_weight, emg_weight=args.emg_weight,
                  emg_muscles=tuple(filter(None, args.emg_muscles.split(","))),
                  trunk_limit=args.trunk_limit, trunk_weight=args.trunk_weight,
                  radius_weight=args.radius_weight, slow_seconds=args.slow_seconds,
                  grf_weight=args.grf_weight, slow_radius_weight=args.slow_radius_weight,
                  speed_weight=args.speed_weight, speed_tolerance=args.speed_tolerance,
                  push_weight=args.push_weight,
                  push_tests=parse_push_tests(args.push_tests) or None)
    if args.mode == "export":
        export(probe, args.params, np.load(args.knobs_file), pathlib.Path(args.out),
               args.start_from)
        return
    base = sbbw_jax.load_params(args.params)
    if args.mode == "search":
        start = np.load(args.start) if args.start else probe.unit(base)
        robust_slow = tuple(float(r) for r in filter(None, args.robust_slow.split(",")))
        cma_stage.run(evaluator(probe, base, args.robust, args.robust_threshold,
                                args.robust_heel, robust_slow,
                                parse_changes(args.robust_slow_gains)), start,
                      args.sigma, args.seed, args.generations, pathlib.Path(args.knobs_file),
                      diagnostic="slap_fraction")
    show(probe, base, np.load(args.knobs_file))


if __name__ == "__main__":
    main()
