"""fitting/search_landing.py: its landing measures, its knobs, and the set it exported."""

import dataclasses
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fitting"))
import sbbw_jax  # noqa: E402
import search_landing  # noqa: E402
from sbbw_jax.constants import BFL, BFS, IP, KNEE, RET, TA  # noqa: E402

DT = 0.0005
# Each landing-searched set: (its file, knob record, --knobs, --hold, base, start-up), paths as
# its changes file names them.
RECORDS, R25 = "fitting/records/2026-12-24-", "fitting/records/2026-12-25-"
HELD = "swing_phase,swing_width"
EXPORTS = [
    ("sbbw_jax/data/params/walk_braking.json", RECORDS + "braking-follow-point.npy", "heel", "",
     RECORDS + "walk-follow-point-r532.json", RECORDS + "braking-follow-point-standing.json"),
    (R25 + "walk-fow-s35.json", RECORDS + "fow-landing-sr6-sr8-mid.npy", "heel_trunk", HELD,
     RECORDS + "fow-gm4-ip4-f9.json", RECORDS + "fow-mid-launch-standing.json"),
    ("sbbw_jax/data/params/walk_fow.json", R25 + "fow-pol1.npy", "heel_loops", HELD,
     R25 + "walk-fow-s35.json", R25 + "fow-pol1-launch-standing.json"),
]


def _landing_trajectory(lag_s: float, lowering: float, ankle: float) -> dict:
    """6 s with one right-foot stance from 4.2 s: the heel loads first, the toe `lag_s` later;
    between them the right ankle plantarflexes at `lowering` rad/s (the foot's only rate); the
    ankle is at `ankle` rad at heel strike. The left foot stays in the air."""
    n = int(6.0 / DT)
    t = np.arange(n) * DT
    heel_on, toe_on, off = (int(round(x / DT)) for x in (4.2, 4.2 + lag_s, 4.8))
    force = np.zeros((n, 4, 2))
    force[heel_on:off, 0, 1] = 300.0
    force[toe_on:off, 1, 1] = 300.0
    tactile = np.zeros((n, 2))
    tactile[heel_on:off, 0] = 1.0
    q, qd = np.zeros((n, 9)), np.zeros((n, 9))
    q[:, 3] = ankle
    qd[heel_on:toe_on + 1, 3] = -lowering  # segment angle rate of the right foot: +qd[3]
    return {"t": t, "tactile": tactile, "ground_force": force, "q": q, "qd": qd,
            "status": np.zeros(n, int)}


@pytest.mark.parametrize("lag_s, lowering", [(0.012, 7.5), (0.040, 3.0)])
def test_landing_measures_read_the_heel_to_toe_time_and_the_lowering_speed(lag_s, lowering):
    params = sbbw_jax.paper_params()
    tr = _landing_trajectory(lag_s, lowering, 0.05)
    land = search_landing.landing_measures(tr, params)
    np.testing.assert_allclose(land["toe_lag_s"], [lag_s], atol=DT / 2)
    np.testing.assert_allclose(land["lowering"], [lowering], rtol=1e-12)
    np.testing.assert_allclose(land["ankle_deg"], [np.rad2deg(0.05)], rtol=1e-12)


def test_a_landing_before_the_steady_window_is_not_scored():
    params = sbbw_jax.paper_params()
    tr = _landing_trajectory(0.012, 7.5, 0.05)
    for key in ("ground_force", "tactile", "qd"):  # the same stance 1 s earlier
        tr[key] = np.roll(tr[key], -int(round(1.0 / DT)), axis=0)
    assert search_landing.landing_measures(tr, params)["lowering"].size == 0


def test_braking_knobs_set_their_values_and_nothing_else():
    """A unit-cube point maps to each knob's range linearly and back; the FOW knobs write
    TA's and BFL's entries of the swing synergy and its centre and width only."""
    probe = search_landing.Probe("braking")
    base = sbbw_jax.load_params("walk")
    u = np.linspace(0.1, 0.9, len(probe.knobs))
    p = probe.at(base, u)
    np.testing.assert_allclose(probe.unit(p), u, atol=1e-6)
    names = [k[0] for k in probe.knobs]
    w = np.asarray(p.extensions.swing_synergy)
    expected = np.zeros(9)
    expected[TA] = probe.lower[names.index("swing_TA")] + u[names.index("swing_TA")] * 0.4
    expected[BFL] = u[names.index("swing_BFL")] * 0.5
    np.testing.assert_allclose(w, expected, rtol=1e-6)
    np.testing.assert_array_equal(np.asarray(p.cerebellum.gk), np.asarray(base.cerebellum.gk))
    np.testing.assert_array_equal(np.asarray(p.muscles.k_pass), np.asarray(base.muscles.k_pass))


def test_ip_knobs_write_ips_drives_only():
    """`heel_ip`'s last four knobs write IP's tonic level, its REG and RET entries of W_PG and
    its trunk-loop share, and no other muscle's."""
    probe = search_landing.Probe("heel_ip")
    base = sbbw_jax.load_params("walk_fow")
    u = probe.unit(base)
    u[-4:] = 1.0  # each IP knob at its upper bound
    p = probe.at(base, u)
    assert float(p.motor.tonic[IP]) == pytest.approx(0.3, rel=1e-6)
    np.testing.assert_allclose(np.asarray(p.pattern.synergy)[IP], [0.3, 0.0, 0.5, 0.0],
                               rtol=1e-6)
    assert float(p.cerebellum.distribution[IP, 1]) == pytest.approx(8.0, rel=1e-6)
    for field in (lambda q: q.motor.tonic, lambda q: q.pattern.synergy,
                  lambda q: q.cerebellum.distribution):
        others = np.delete(np.asarray(field(p)), IP, axis=0)
        np.testing.assert_allclose(others, np.delete(np.asarray(field(base)), IP, axis=0),
                                   rtol=1e-6)


def test_bfs_knobs_write_the_knee_inhibition_and_com_weight_of_bfs_only():
    """`heel_bfs`'s last two knobs set rho (`reflex.weights[BFS, knee]`) and the COM channel's
    BFS weight, at their lower bounds here; every other entry of both matrices stays; an
    unknown EMG muscle is refused by name."""
    probe = search_landing.Probe("heel_bfs")
    base = sbbw_jax.load_params("walk_fow")
    u = probe.unit(base)
    u[-2:] = 0.0
    p = probe.at(base, u)
    assert float(p.reflex.weights[BFS, KNEE]) == 0.0
    assert float(p.cerebellum.distribution[BFS, 0]) == pytest.approx(-6.0, rel=1e-6)
    for field, index in ((lambda q: q.reflex.weights, (BFS, KNEE)),
                         (lambda q: q.cerebellum.distribution, (BFS, 0))):
        moved = np.asarray(field(p)) != np.asarray(field(base))
        assert moved.sum() == 1 and moved[index]
    with pytest.raises(ValueError, match="emg_muscles: \\['BF'\\] not among"):
        search_landing.Probe("heel_bfs", emg_muscles=("GM", "BF"))


def _with_appended_knobs_at(knobs: str, previous: str, u: float):
    """(`walk_fow` with the knobs that `knobs` appends to `previous` at unit-cube value `u`,
    `walk_fow`), after checking that the shared knobs read the same (the FOW pulse's timing held
    as `walk_fow`'s searches hold it: its centre lies past its bounds)."""
    hold = ("swing_phase", "swing_width")
    probe, before = (search_landing.Probe(k, hold=hold) for k in (knobs, previous))
    base = sbbw_jax.load_params("walk_fow")
    point, shared = probe.unit(base), len(before.knobs)
    np.testing.assert_allclose(point[:shared], before.unit(base), rtol=1e-6)
    point[shared:] = u
    return probe.at(base, point), base


def _moved_fields(module, base) -> list[str]:
    """The fields of a parameter module whose values differ from `base`'s (rtol 1e-6)."""
    return [f.name for f in dataclasses.fields(base)
            if not np.allclose(getattr(module, f.name), getattr(base, f.name), rtol=1e-6, atol=0)]


def test_trunk_knobs_write_the_trunk_pathways_two_gains_only():
    """`heel_trunk` is `heel_bfs` plus the trunk-pitch PD's gains (kp, kd, the last two knobs):
    at their upper bounds they read 0.03 m/rad and 0.006 m s/rad, and every `heel_bfs` knob and
    every other extension value keeps the base's."""
    p, base = _with_appended_knobs_at("heel_trunk", "heel_bfs", 1.0)
    assert float(p.extensions.trunk_gain) == pytest.approx(0.03, rel=1e-6)
    assert float(p.extensions.trunk_rate_gain) == pytest.approx(0.006, rel=1e-6)
    assert _moved_fields(p.extensions, base.extensions) == ["trunk_gain", "trunk_rate_gain"]


def test_loop_knobs_write_the_long_loops_gains_and_com_reference_only():
    """`heel_loops` is `heel_trunk` plus gk_COM, gk_trunk and x_com_ref (the last three knobs):
    at their lower bounds they read 1.5, 4.0 and 0.25 m, and every other cerebellar value keeps
    the base's."""
    p, base = _with_appended_knobs_at("heel_loops", "heel_trunk", 0.0)
    np.testing.assert_allclose(np.asarray(p.cerebellum.gk), [1.5, 4.0], rtol=1e-6)
    assert float(p.cerebellum.reference[0]) == pytest.approx(0.25, rel=1e-6)
    assert _moved_fields(p.cerebellum, base.cerebellum) == ["gk", "reference"]


def test_the_push_term_counts_the_time_down_from_the_pushs_onset():
    """`push_forces` is `sweep.push_schedule`'s 0.2 s push from (3 + phase) / f_PG; a rollout
    down for the last quarter of the steps from the onset on scores 0.25."""
    params = sbbw_jax.load_params("walk_fow")
    force = np.asarray(search_landing.push_forces(params, 5.0, 72.0, 0.5))
    on = np.flatnonzero(force)
    f_pg = float(params.pattern.frequency)
    assert on[0] * DT == pytest.approx(3.5 / f_pg, abs=DT)
    assert len(on) * DT == pytest.approx(0.2, abs=DT) and np.all(force[on] == 72.0)
    status = np.zeros(force.size, int)
    after = force.size - on[0]
    status[force.size - after // 4:] = 1
    assert search_landing.push_down_fraction(status, int(on[0])) == \
        pytest.approx(0.25, abs=1.0 / after)


def test_a_push_ladder_replaces_the_default_tests_and_bad_pushes_are_refused():
    """`parse_push_tests` reads `N@PHASE` items into the probe's pushes (`PUSH_TESTS` when
    none are given); a malformed item, a zero force or a phase outside [0, 1) is an error."""
    ladder = search_landing.parse_push_tests("60@0,66@0,-80@0.5")
    assert ladder == ((60.0, 0.0), (66.0, 0.0), (-80.0, 0.5))
    assert search_landing.Probe("heel_loops", push_tests=ladder).push_tests == ladder
    assert search_landing.Probe("heel_loops").push_tests == search_landing.PUSH_TESTS
    with pytest.raises(ValueError, match="push_tests: '72', expected N@PHASE"):
        search_landing.parse_push_tests("72")
    for bad in ((0.0, 0.0), (72.0, 1.0), (72.0, -0.1)):
        with pytest.raises(ValueError, match="push_tests: .* allowed a nonzero force and a "
                                             "phase in \\[0, 1\\)"):
            search_landing.Probe("heel_loops", push_tests=(bad,))


def test_the_slow_variants_window_must_lie_inside_the_horizon():
    """`slow_seconds` defaults to `search_walk.VARIANT_SECONDS` (10 s) and may cover the whole
    `seconds` horizon of the batch's rollouts, not more: past it there is nothing to score."""
    assert search_landing.Probe("heel_bfs", seconds=20.0).slow_seconds == 10.0
    assert search_landing.Probe("heel_bfs", seconds=20.0, slow_seconds=20.0).slow_seconds == 20.0
    with pytest.raises(ValueError, match="slow_seconds: 25.0 s, allowed \\(0, seconds = 20.0\\]"):
        search_landing.Probe("heel_bfs", seconds=20.0, slow_seconds=25.0)


def test_the_slow_variants_perturbed_starts_scale_the_planted_hip_speed_only():
    """`faster_start(p, r)` scales `initial.planted_hip_speed` by 1 + r and keeps the rest;
    `robust_slow` without a slow variant in the batch is refused, before any rollout."""
    base = sbbw_jax.load_params("walk_fow")
    moved = search_landing.faster_start(base, -0.002)
    np.testing.assert_allclose(moved.initial.planted_hip_speed,
                               base.initial.planted_hip_speed * 0.998, rtol=1e-6)
    assert _moved_fields(moved.initial, base.initial) == ["planted_hip_speed"]
    with pytest.raises(ValueError, match="robust_slow: needs the probe's slow_weight > 0"):
        search_landing.evaluator(search_landing.Probe("heel_loops"), base, robust_slow=(0.005,))


def test_the_slow_variants_gain_changes_scale_one_value_per_copy():
    """`parse_changes` reads `PATH*SCALE` items, commas inside an index kept; each copy of
    `scaled_copies` has its one value scaled and every other as the base's."""
    changes = search_landing.parse_changes("cerebellum.gk[0]*1.01,pattern.synergy[0,2]*0.99")
    assert changes == (("cerebellum.gk[0]", 1.01), ("pattern.synergy[0,2]", 0.99))
    with pytest.raises(ValueError, match="robust_slow_gains: '1.01', expected PATH\\*SCALE"):
        search_landing.parse_changes("1.01")
    base = sbbw_jax.load_params("walk_fow")
    gk, synergy = search_landing.scaled_copies(base, changes)
    np.testing.assert_allclose(gk.cerebellum.gk, base.cerebellum.gk * np.array([1.01, 1.0]),
                               rtol=1e-6)
    assert _moved_fields(gk.pattern, base.pattern) == []
    expected = np.asarray(base.pattern.synergy).copy()
    expected[IP, RET] *= 0.99  # IP, RET = 0, 2
    np.testing.assert_allclose(synergy.pattern.synergy, expected, rtol=1e-6)
    assert _moved_fields(synergy.cerebellum, base.cerebellum) == []


def test_a_stiffer_heel_moves_the_heel_pads_stiffness_scale_only():
    """`stiffer_heel(p, 0.02)` raises `contact.heel_pad[0]` by 0.02 and keeps the rest."""
    base = sbbw_jax.load_params("walk_fow")
    pad, moved = np.asarray(base.contact.heel_pad), np.asarray(
        search_landing.stiffer_heel(base, 0.02).contact.heel_pad)
    np.testing.assert_allclose(moved[0], pad[0] + 0.02, rtol=1e-6)
    np.testing.assert_array_equal(moved[1:], pad[1:])


def test_the_emg_term_sums_each_muscles_shortfall_under_the_target():
    """r 0.70 / 0.60 / 0.55 against `fit_walk.EMG_TARGET_R` 0.65 fall short by 0, 0.05 and
    0.10: 3 units of 0.05; an undefined r counts as -1."""
    assert search_landing.emg_shortfall({"GM": 0.70, "SO": 0.60, "IP": 0.55}) == \
        pytest.approx(3.0, rel=1e-9)
    assert search_landing.emg_shortfall({"GM": -1.0}) == pytest.approx(33.0, rel=1e-9)


def test_held_knobs_keep_the_bases_values_and_unknown_names_are_refused():
    """`hold` drops the named knobs from the searched point, so the base's FOW pulse timing
    stays as it is while the other knobs move; a name outside the knob set is an error."""
    base = sbbw_jax.load_params("walk_fow")
    probe = search_landing.Probe("heel", hold=("swing_phase", "swing_width"))
    assert len(probe.knobs) == len(search_landing.KNOB_SETS["heel"]) - 2
    p = probe.at(base, np.full(len(probe.knobs), 0.3))
    assert float(p.extensions.swing_phase) == float(base.extensions.swing_phase)
    assert float(p.extensions.swing_width) == float(base.extensions.swing_width)
    assert float(p.contact.heel_pad[0]) == pytest.approx(0.5 + 0.3 * 0.7, rel=1e-6)
    with pytest.raises(ValueError, match="hold: \\['swing_GM'\\] not among the 'heel' knobs"):
        search_landing.Probe("heel", hold=("swing_GM",))


def test_walk_fows_knobs_are_the_midpoint_of_two_searched_records():
    """`walk_fow`'s knob record (session 35) is the midpoint of the slow-radius searches sr6 and
    sr8 in the unit cube (floquet notebook, session 35: sr6 misses point 1's speed in float64,
    sr8 point 8's ground force; their midpoint meets both)."""
    sr6, sr8, mid = (np.load(ROOT / (RECORDS + f"fow-landing-{name}.npy"))
                     for name in ("sr6-notshipped", "sr8-notshipped", "sr6-sr8-mid"))
    np.testing.assert_allclose(mid, 0.5 * sr6 + 0.5 * sr8, rtol=1e-15, atol=0)
    assert np.max(np.abs(sr6 - sr8)) > 0.01  # two different points, not one record twice


@pytest.mark.parametrize("target, record, knobs, hold, base, start_up", EXPORTS)
def test_each_landing_searched_set_is_its_record_exported(target, record, knobs, hold, base,
                                                          start_up, tmp_path):
    """`walk_braking` (the `walk` of session 27, frozen as its record, with the heel knobs),
    session 35's `walk_fow` (its EMG refinement f9 with the heel, IP, BFS and trunk knobs, the
    FOW pulse's timing held) and today's `walk_fow` (session 35's with the long loops' knobs
    too: the polish pol1 of session 43) are their records exported with the standing schedule
    found for each, byte for byte: the command, in its own process (the package's default
    float32, where this suite runs float64); the changes file lists exactly those values."""
    subprocess.run([sys.executable, str(ROOT / "fitting" / "search_landing.py"), "export",
                    record, "--knobs", knobs, "--hold", hold, "--params", base,
                    "--start-from", start_up, "--out", str(tmp_path)],
                   check=True, capture_output=True, cwd=ROOT,
                   env={**os.environ, "JAX_ENABLE_X64": "0"})
    target = ROOT / target
    for exported, kept in (("walk.json", target), ("changes.txt",
                                                   target.with_suffix(".changes.txt"))):
        assert (tmp_path / exported).read_bytes() == kept.read_bytes()


def test_the_torque_term_hinges_each_joint_a_margin_under_point_8s_bound():
    """Peaks of 100 / 148 / 160 N m (ankle / knee / hip; bounds 250 / 150 / 150, margin 5 N m)
    cost (148 - 145) / 5 + (160 - 145) / 5 = 3.6; the ankle, far under its bound, nothing."""
    peaks = {"ankle": 100.0, "knee": 148.0, "hip": 160.0}
    assert search_landing.torque_excess(peaks) == pytest.approx(3.6, rel=1e-12)
    assert search_landing.torque_excess({"ankle": 245.0, "knee": 145.0, "hip": 0.0}) == 0.0
