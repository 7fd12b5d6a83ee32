"""gait_metrics on hand-built trajectories whose events and values are known exactly."""

import dataclasses
import json

import equinox as eqx
import numpy as np
import pytest

import sbbw_jax as sj
from sbbw_jax.body import total_mass
from sbbw_jax.metrics import (
    PATHOLOGICAL_CRITERIA,
    foot_landings,
    gait_metrics,
    ground_contact,
    trajectory_to_numpy,
)

PARAMS = sj.paper_params()
DT = PARAMS.config.dt
CYCLE = int(round(1.0 / DT))  # samples per 1 s gait cycle
LEAD = 8  # samples the first contact point touches before the tactile signal rises
WEIGHT = float(total_mass(PARAMS.body) * PARAMS.body.gravity)


def synthetic_gait(seconds=8.0, right_step=0.65, left_step=0.55, fall_at=None,
                   touch_gap_s=(0.034, 0.034), slap_speed=(0.0, 0.0), stance_knee_deg=5.0,
                   swing_knee_deg=(60.0, 60.0), pitch_deg=lambda phase: 0.0 * phase):
    """A 1 s gait cycle: right foot down for phase [0, 0.6), left for [0.5, 1.1).

    Per foot, the first contact point touches `LEAD` samples before the tactile rise and the
    other `touch_gap_s` later (heel first if positive, toe first if negative); during that
    interval the ankle plantarflexes at `slap_speed` [rad/s]. Heels land at known x; the COM
    moves at (right_step + left_step) m/s. Right and left hip torques 10 sin(2 pi t) and
    10 N m with joint rate sin(2 pi t); right ankle torque -50 N m at zero rate.
    """
    n = int(round(seconds / DT))
    i = np.arange(n)
    t = i * DT
    phase = (i % CYCLE) / CYCLE
    on = np.stack([phase < 0.6, (phase >= 0.5) | (phase < 0.1)], axis=1)
    stride = right_step + left_step
    heel_x = np.stack([stride * (i // CYCLE),
                       stride * ((i - CYCLE // 2) // CYCLE) + left_step], axis=1)

    force = np.zeros((n, 4, 2))
    q, qd = np.zeros((n, 9)), np.zeros((n, 9))
    q[:, 2] = np.deg2rad(pitch_deg(phase))
    qd[:, [5, 8]] = np.sin(2 * np.pi * t)[:, None]
    for leg in (0, 1):
        first, second = (2 * leg, 2 * leg + 1) if touch_gap_s[leg] > 0 else (2 * leg + 1, 2 * leg)
        gap = int(round(abs(touch_gap_s[leg]) / DT))
        strikes = np.flatnonzero(on[1:, leg] & ~on[:-1, leg]) + 1
        lead = np.zeros(n, bool)
        for s in strikes:
            lead[s - LEAD:s] = True
            qd[s - LEAD:s - LEAD + gap + 1, 3 + 3 * leg] = -slap_speed[leg]
        down = on[:, leg] | lead
        late = down.copy()
        for s in strikes:
            late[s - LEAD:s - LEAD + gap] = False
        force[down, first, 1] = 400.0
        force[late, second, 1] = 400.0
        swing = ~on[:, leg]
        swing_phase = (phase - (0.6 if leg == 0 else 0.1)) % 1.0 / 0.4
        q[:, 4 + 3 * leg] = np.where(swing, swing_knee_deg[leg] * np.sin(np.pi * swing_phase),
                                     stance_knee_deg)
    q[:, [4, 7]] = np.deg2rad(q[:, [4, 7]])
    force[3 * CYCLE:3 * CYCLE + 1, 0, 1] = 1.5 * WEIGHT  # right heel spike at a heel strike
    torque = np.zeros((n, 2, 3))
    torque[:, 0, 2] = 10 * np.sin(2 * np.pi * t)
    torque[:, 1, 2] = 10.0
    torque[:, 0, 0] = -50.0
    contact_position = np.zeros((n, 4, 2))
    contact_position[:, [0, 2], 0] = heel_x
    status = np.zeros(n, np.int32)
    if fall_at is not None:
        status[t >= fall_at] = 1
        force[t >= fall_at] = 1e5  # after the fall: must not count
    com = np.stack([stride * t, np.full(n, 0.9)], axis=1)
    return {"t": t, "q": q, "qd": qd, "com": com, "contact_position": contact_position,
            "ground_force": force, "tactile": on.astype(float), "muscle_torque": torque,
            "status": status}


def test_known_gait():
    m = gait_metrics(synthetic_gait(), PARAMS)
    assert m["cycles"] == 6 and m["cycles_analyzed"] == 5
    assert m["cycle_times_s"] == pytest.approx([2, 3, 4, 5, 6, 7])
    assert m["speed_mps"] == pytest.approx(1.2)
    assert m["stance_fraction"] == pytest.approx(0.6)
    assert m["double_support_fraction"] == pytest.approx(0.1)
    assert m["double_support_total_fraction"] == pytest.approx(0.2)
    assert m["cadence_steps_per_min"] == pytest.approx(120)
    assert m["step_length_m"] == pytest.approx(0.6)
    assert m["step_length_asymmetry"] == pytest.approx(0.1 / 0.6)
    assert m["heel_first_fraction"] == 1.0
    # Positive hip power: 10 sin^2 (right) + 10 max(sin, 0) (left), mean 5 + 10 / pi W.
    assert m["c_mt"] == pytest.approx((5 + 10 / np.pi) / (WEIGHT * 1.2), rel=1e-4)
    assert not m["fell"] and m["fall_time_s"] is None and m["status"] == "ok"
    assert m["distance_m"] == pytest.approx(1.2 * (8.0 - DT))
    assert m["peak_vertical_grf_bw"] == pytest.approx(1.5)
    assert m["peak_joint_torque_nm"] == pytest.approx({"ankle": 50, "knee": 0, "hip": 10})
    assert m["max_abs_trunk_pitch_deg"] == 0.0
    assert m["pathological_features"] == {
        "foot_slap": False, "flat_foot_contact": False, "knee_hyperextension": False,
        "inadequate_swing_knee_flexion": False, "excessive_forward_trunk_lean": False,
        "backward_trunk_lean_at_loading": False, "asymmetric_step_length": True}
    assert m["pathological_measures"]["inadequate_swing_knee_flexion"] == pytest.approx(60)
    assert set(m["pathological_criteria"]) == set(PATHOLOGICAL_CRITERIA)
    json.dumps(m, allow_nan=False)


def test_fall_truncates_everything():
    m = gait_metrics(synthetic_gait(fall_at=6.3), PARAMS)
    assert m["fell"] is True and m["status"] == "fell"
    assert m["fall_time_s"] == pytest.approx(6.3)
    assert m["cycles"] == 5 and m["cycle_times_s"] == pytest.approx([1, 2, 3, 4, 5, 6])
    assert m["distance_m"] == pytest.approx(1.2 * (6.3 - DT))
    assert m["peak_vertical_grf_bw"] == pytest.approx(1.5)  # post-fall 1e5 N ignored


def test_no_complete_cycle_gives_none_not_nan():
    m = gait_metrics(synthetic_gait(seconds=0.8), PARAMS)
    assert m["cycles"] == 0 and m["cycles_analyzed"] == 0
    for key in ("speed_mps", "stance_fraction", "double_support_fraction", "c_mt",
                "cadence_steps_per_min", "step_length_m", "step_length_asymmetry",
                "heel_first_fraction"):
        assert m[key] is None, key
    assert set(m["pathological_features"]) == set(PATHOLOGICAL_CRITERIA)
    assert all(v is None for v in m["pathological_features"].values())
    assert set(m) == set(gait_metrics(synthetic_gait(), PARAMS))
    json.dumps(m, allow_nan=False)


def test_symmetric_steps():
    m = gait_metrics(synthetic_gait(right_step=0.6, left_step=0.6), PARAMS)
    assert m["step_length_asymmetry"] == pytest.approx(0.0, abs=1e-9)
    assert m["pathological_features"]["asymmetric_step_length"] is False


def test_contact_bounce_is_bridged():
    clean = synthetic_gait()
    bouncy = synthetic_gait()
    for k in range(8):  # a 5 ms lift-off 0.1 s after every right heel strike
        bouncy["tactile"][k * CYCLE + 200:k * CYCLE + 210, 0] = 0.0
        bouncy["ground_force"][k * CYCLE + 200:k * CYCLE + 210, :2, 1] = 0.0
    assert gait_metrics(bouncy, PARAMS) == gait_metrics(clean, PARAMS)


def test_a_foot_that_lifts_and_relands_mid_stride_is_one_landing():
    """A 60 ms lift-off (longer than the bounce bridge) 0.1 s after each right heel strike, as a
    toe scuff or a re-landing: still one landing per stride (PG period 1 / f_PG)."""
    p = eqx.tree_at(lambda p: p.pattern.frequency, PARAMS, 1.0)  # the synthetic 1 s cycle
    clean = synthetic_gait()
    relanding = synthetic_gait()
    for k in range(8):
        relanding["tactile"][k * CYCLE + 200:k * CYCLE + 320, 0] = 0.0
        relanding["ground_force"][k * CYCLE + 200:k * CYCLE + 320, :2, 1] = 0.0
    clean_m, m = gait_metrics(clean, p), gait_metrics(relanding, p)
    for key in ("cycles", "cycles_analyzed", "cadence_steps_per_min", "step_length_m",
                "heel_first_fraction", "cycle_times_s"):
        assert m[key] == clean_m[key], key
    landings = [foot_landings(ground_contact(g["tactile"], p.config.dt), p)
                for g in (clean, relanding)]  # P2's cycle boundaries
    np.testing.assert_array_equal(landings[1][0], landings[0][0])
    assert len(landings[1][0]) == clean_m["cycles"] + 1


@pytest.mark.parametrize("gap, heel_first, flat", [
    ((0.034, -0.034), 0.5, False),  # left lands toe first: half the landings
    ((-0.034, -0.034), 0.0, True),
    ((0.005, 0.005), 1.0, True),  # heel first but toe within 10 ms
    ((0.0, 0.0), 0.0, True),  # heel and toe in the same step: not heel first
])
def test_landing_order(gap, heel_first, flat):
    m = gait_metrics(synthetic_gait(touch_gap_s=gap), PARAMS)
    assert m["heel_first_fraction"] == heel_first
    assert m["pathological_features"]["flat_foot_contact"] is flat


@pytest.mark.parametrize("speed, slap", [((8.0, 8.0), True), ((8.0, 0.0), False),
                                         ((4.0, 4.0), False)])
def test_foot_slap(speed, slap):
    m = gait_metrics(synthetic_gait(slap_speed=speed), PARAMS)
    assert m["pathological_features"]["foot_slap"] is slap


@pytest.mark.parametrize("kwargs, feature", [
    ({"stance_knee_deg": -3.0}, "knee_hyperextension"),
    ({"swing_knee_deg": (30.0, 30.0)}, "inadequate_swing_knee_flexion"),
    ({"pitch_deg": lambda p: np.where((p > 0.2) & (p < 0.3), 12.0, 0.0)},
     "excessive_forward_trunk_lean"),
    ({"pitch_deg": lambda p: np.where(p < 0.1, -8.0, 0.0)}, "backward_trunk_lean_at_loading"),
])
def test_each_feature_flips_alone(kwargs, feature):
    features = gait_metrics(synthetic_gait(right_step=0.6, left_step=0.6, **kwargs),
                            PARAMS)["pathological_features"]
    assert features == {name: name == feature for name in PATHOLOGICAL_CRITERIA}


@pytest.mark.parametrize("kwargs", [
    {"stance_knee_deg": -1.0},
    {"swing_knee_deg": (60.0, 30.0)},  # median of the swing peaks is 45 deg
    {"pitch_deg": lambda p: np.where((p > 0.3) & (p < 0.4), -8.0, 0.0)},  # mid-stance only
])
def test_below_threshold_is_healthy(kwargs):
    features = gait_metrics(synthetic_gait(right_step=0.6, left_step=0.6, **kwargs),
                            PARAMS)["pathological_features"]
    assert not any(features.values())


def test_step_output_and_mapping_agree():
    data = synthetic_gait(seconds=3.0)
    n = len(data["t"])
    shapes = {"com_velocity": (2,), "pulses": (2, 4), "cerebellar_command": (2, 2),
              "command": (2, 9), "activation": (2, 9), "tension": (2, 9), "limit_torque": (2, 3)}
    out = sj.StepOutput(**data, **{k: np.zeros((n, *s)) for k, s in shapes.items()})
    arrays = trajectory_to_numpy(out)
    assert set(arrays) == {f.name for f in dataclasses.fields(sj.StepOutput)}
    assert all(isinstance(v, np.ndarray) and len(v) == n for v in arrays.values())
    assert gait_metrics(out, PARAMS) == gait_metrics(data, PARAMS)
