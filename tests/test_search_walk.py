"""fitting/search_walk.py: knobs appended after the 32 of stages 1-6 keep old records' meaning."""

import inspect
import os
import pathlib
import subprocess
import sys
import types
import typing

import jax
import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fitting"))
import sbbw_jax  # noqa: E402
import search_walk  # noqa: E402
from sbbw_jax.constants import REG, SO  # noqa: E402

RECORDS = ROOT / "fitting" / "records"
STAGE6 = RECORDS / "2026-12-12-search-walk-stage6-humanlike.npy"
SHIPPED = ROOT / "sbbw_jax" / "data" / "params"


def test_old_record_is_padded_with_start_values():
    old = np.load(STAGE6)
    assert old.shape == (search_walk.ORIGINAL_KNOBS,)
    u = search_walk.load_knobs(STAGE6)
    assert u.shape == (len(search_walk.KNOBS),)
    np.testing.assert_array_equal(u[:old.size], old)
    start = search_walk.to_unit([k[3] for k in search_walk.KNOBS])
    np.testing.assert_array_equal(u[old.size:], start[old.size:])


def test_padded_record_sets_what_the_old_knobs_set():
    """The padded point's parameters equal those of the old 32 knobs applied alone."""
    old = np.load(STAGE6)
    padded = search_walk.params_at(search_walk.load_knobs(STAGE6))
    lo, hi = search_walk._scaled(search_walk.LOWER), search_walk._scaled(search_walk.UPPER)
    v = lo[:old.size] + np.clip(old, 0, 1) * (hi - lo)[:old.size]
    v = np.where(search_walk.IS_LOG[:old.size], np.exp(v), v)
    p = search_walk.START
    for i, knob in enumerate(search_walk.KNOBS[:old.size]):
        p = knob[4](p, np.float32(v[i]))
    for a, b in zip(jax.tree_util.tree_leaves(padded), jax.tree_util.tree_leaves(p), strict=True):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-6, atol=0)


def test_lesion_term_is_larger_when_the_lesioned_variants_keep_walking():
    """`--lesion-weight`'s term: lesioned distance in 10 s over the nominal's, clipped."""
    walks = float(search_walk.lesion_term(np.array([11.5, 12.0]), 12.0))
    falls = float(search_walk.lesion_term(np.array([1.0, 0.4]), 12.0))
    assert np.isclose(walks, (11.5 / 12 + 1.0) / 2)
    assert np.isclose(falls, (1.0 / 12 + 0.4 / 12) / 2)
    assert walks > falls
    # a nominal that falls early cannot make the ratio large; backwards counts as 0
    assert float(search_walk.lesion_term(np.array([3.0, 3.0]), 0.01)) == 1.5
    assert float(search_walk.lesion_term(np.array([-1.0, -1.0]), 12.0)) == 0.0


def test_nominal_distance_stops_at_the_fall_and_at_10_s():
    class Traj:  # a COM moving at 1 m/s, sampled every 0.5 s over 20 s
        t = np.arange(1, 41) * 0.5
        com = np.stack([t, np.zeros_like(t)], axis=1)
        status = np.zeros(40, int)
    assert np.isclose(float(search_walk.nominal_distance(Traj)), 9.5 - 0.5)
    Traj.status = np.where(Traj.t > 4.0, 1, 0)  # falls after 4 s
    assert np.isclose(float(search_walk.nominal_distance(Traj)), 4.0 - 0.5)


def test_pitch_term_is_zero_below_9_deg_and_linear_above():
    """`--pitch-weight`'s term: relu(max |trunk pitch| before the fall - 9 deg) [rad]."""
    def traj(peak_deg, fall_at=None, late_peak_deg=0.0):
        class Traj:  # trunk pitch (q[:, 2]) rising to -peak_deg at sample 50 of 100
            q = np.zeros((100, 9))
            status = np.zeros(100, int)
        Traj.q[:, 2] = -np.deg2rad(peak_deg) * np.sin(np.linspace(0, np.pi, 100))
        Traj.q[80, 2] = np.deg2rad(late_peak_deg)
        if fall_at is not None:
            Traj.status[fall_at:] = 1
        return Traj
    term = lambda t: float(search_walk.pitch_term(t))  # noqa: E731
    peak = np.max(np.sin(np.linspace(0, np.pi, 100)))  # the sampled sine peak (< 1)
    for below in (0.0, 5.0, 8.99 / peak):
        assert term(traj(below)) == 0.0
    excess = [term(traj(d / peak)) for d in (10.0, 11.0, 13.0)]
    np.testing.assert_allclose(excess, np.deg2rad([1.0, 2.0, 4.0]), rtol=1e-5)
    # the largest |pitch| counts whichever the sign; samples after the fall do not
    assert np.isclose(term(traj(5.0, late_peak_deg=12.0)), np.deg2rad(3.0), rtol=1e-5)
    assert term(traj(5.0, fall_at=70, late_peak_deg=12.0)) == 0.0


def test_emg_shortfall_aligns_the_human_cycle_at_the_runs_own_touch_downs():
    """`--cost humanlike_emg`'s term: 0 for activations shaped like the human envelopes (the
    cycle starting at this run's touch-downs, not at the default PG offset), > 0 when late."""
    import jax.numpy as jnp  # noqa: PLC0415

    import fit_walk  # noqa: PLC0415
    import sbbw_jax  # noqa: PLC0415
    from sbbw_jax import costs  # noqa: PLC0415

    params = sbbw_jax.paper_params()
    t = np.arange(2000) * 0.005  # 10 s
    phase = float(params.pattern.phase0[0]) + float(params.pattern.frequency) * t
    touch_down = 0.37  # PG phase of the right foot's touch-down, far from the default 0.10
    reference = costs.human_emg_reference(0.6, 100)  # (9, 100)

    def trajectory(lag):  # right-leg activations `lag` cycles behind the human envelopes
        cycle = (phase - touch_down) % 1.0
        grid = np.arange(101) / 100
        act = np.stack([np.interp((cycle - lag) % 1.0, grid, np.append(m, m[0]))
                        for m in reference], axis=1)
        force = np.zeros((t.size, 4, 2))
        force[:, 0, 1] = np.where(cycle < 0.6, 400.0, 0.0)  # right heel loaded in stance

        class Traj:
            pass
        Traj.t, Traj.status = jnp.asarray(t), jnp.zeros(t.size, int)
        Traj.ground_force = jnp.asarray(force)
        Traj.activation = jnp.asarray(np.stack([act, act], axis=1))
        return Traj

    assert float(fit_walk.emg_shortfall(trajectory(0.0), params)) < 0.02
    late = float(fit_walk.emg_shortfall(trajectory(0.2), params))
    assert late > 0.5


def test_knee_stop_torque_is_graded_on_the_stop_and_ignores_the_fall():
    """`--cost humanlike_unlock`'s term: the knees' mean |stop torque| before the fall over
    `KNEE_STOP_SCALE_NM`, proportional to how hard they press where the time on the stop is
    not (a knee at 40 N m and one at 20 N m, both on the stop half the time)."""
    import jax.numpy as jnp  # noqa: PLC0415

    import fit_walk  # noqa: PLC0415

    def traj(press_nm, fall_at=None):
        limit = np.zeros((100, 2, 3))
        limit[::2, :, 1] = -press_nm  # knees on their extension stop every other sample
        limit[:, :, 0] = 500.0  # a hip stop: not the knee's term
        status = np.zeros(100, int)
        if fall_at is not None:
            status[fall_at:] = 2
            limit[fall_at:, :, 1] = -1e4  # after the fall: ignored
        return types.SimpleNamespace(limit_torque=jnp.asarray(limit), status=jnp.asarray(status))

    hard, soft = (float(fit_walk.knee_stop_torque(traj(f))) for f in (40.0, 20.0))
    assert hard == pytest.approx(20.0 / fit_walk.KNEE_STOP_SCALE_NM, rel=1e-6)
    assert soft == pytest.approx(hard / 2, rel=1e-6)
    assert float(fit_walk.knee_stop_torque(traj(40.0, fall_at=50))) == pytest.approx(hard)


def test_distance_and_up_stop_at_each_rollouts_fall():
    """The variants' outcome: distance up to the last sample before the fall, fraction up."""
    class Traj:  # two rollouts, COM at 1 m/s sampled every 0.5 s over 10 s; the second falls
        t = np.arange(20) * 0.5
        com = np.stack([np.stack([t, np.zeros_like(t)], axis=1)] * 2)
        status = np.stack([np.zeros(20, int), np.where(np.arange(20) >= 8, 1, 0)])
    distance, up = (np.asarray(x) for x in search_walk.distance_and_up(Traj))
    np.testing.assert_allclose(distance, [9.5, 3.5])
    np.testing.assert_allclose(up, [1.0, 0.4])


def test_slow_weight_adds_w_times_the_fraction_the_slow_variant_is_down(monkeypatch):
    """`--slow-weight W`: the cost + W x (1 - the slow variant's survival fraction)."""
    monkeypatch.setattr(search_walk.sbbw_jax, "simulate",
                        lambda p, state, seconds: jax.numpy.zeros(()))  # no rollout
    monkeypatch.setattr(search_walk, "slow_outcome",
                        lambda p: (jax.numpy.asarray(2.0), jax.numpy.asarray(0.25)))
    cost = lambda traj, p, targets: jax.numpy.asarray(-3.0)  # noqa: E731
    u = search_walk.load_knobs(STAGE6)[None]
    plain = float(search_walk.evaluator(30.0, cost)(u)[0])
    slow = float(search_walk.evaluator(30.0, cost, slow_weight=2.0)(u)[0])
    assert plain == -3.0
    assert np.isclose(slow, -3.0 + 2.0 * 0.75)
    assert float(search_walk.slow_term(1.0)) == 0.0


class _Trajectory(typing.NamedTuple):  # a stub rollout's outputs (a pytree)
    status: jax.Array
    com: jax.Array


def test_slow_variant_starts_at_its_own_speeds_and_the_lesions_at_the_nominals(monkeypatch):
    """As the assessment reads point 3: the slow variant from its own walking start (Appendix
    B's speeds at f_PG 0.8, 0.783 x the nominal's); the lesioned variants share the nominal's
    start (a lesion does not change it). The stub walks each rollout's COM at its start's
    forward base speed for 3 samples, so the distance reads that speed."""
    def start_speed_walk(p, state, seconds):
        x = jax.numpy.arange(4.0) * state.plant.qd[0]
        return _Trajectory(status=jax.numpy.zeros(4, int), com=jax.numpy.stack([x, 0 * x], 1))

    monkeypatch.setattr(search_walk.sbbw_jax, "simulate", start_speed_walk)
    params = sbbw_jax.load_params("walk")
    nominal = float(sbbw_jax.initial_state(params).plant.qd[0])
    assert nominal > 1.0
    slow, _ = search_walk.slow_outcome(params)
    lesioned, _ = search_walk.lesion_outcome(params)
    rule = (0.8 + 1) / (float(params.initial.speeds_frequency) + 1)
    np.testing.assert_allclose(float(slow), 3 * rule * nominal, rtol=1e-5)
    np.testing.assert_allclose(np.asarray(lesioned), 3 * nominal, rtol=1e-6)


def test_slow_weight_option_reaches_the_search(monkeypatch, tmp_path):
    """`--slow-weight` is passed to the refinement (`--slow` was stage 7's W 10)."""
    seen = {}
    monkeypatch.setattr(search_walk, "search", lambda *a, **k: seen.update(k) or a[3])
    monkeypatch.setattr(search_walk, "export", lambda *a: None)
    search_walk.main(["--refine", str(STAGE6), "--slow-weight", "2.5", "--out", str(tmp_path)])
    assert seen["slow_weight"] == 2.5


def test_lyapunov_weight_adds_w_times_the_term_member_by_member(monkeypatch, tmp_path):
    """`--lyapunov-weight W`: the cost + W x `lyapunov_term` of each member, and the option
    reaches the refinement."""
    monkeypatch.setattr(search_walk.sbbw_jax, "simulate",
                        lambda p, state, seconds: jax.numpy.zeros(()))  # no rollout
    monkeypatch.setattr(search_walk, "lyapunov_term",
                        lambda p, strides: p.cerebellum.gk[0] * 0 + jax.numpy.asarray(0.25))
    cost = lambda traj, p, targets: jax.numpy.asarray(-3.0)  # noqa: E731
    u = jax.numpy.stack([search_walk.load_knobs(STAGE6)] * 2)
    out = np.asarray(search_walk.evaluator(30.0, cost, lyapunov_weight=4.0)(u))
    np.testing.assert_allclose(out, [-2.0, -2.0])
    seen = {}
    monkeypatch.setattr(search_walk, "search", lambda *a, **k: seen.update(k) or a[3])
    monkeypatch.setattr(search_walk, "export", lambda *a: None)
    search_walk.main(["--refine", str(STAGE6), "--lyapunov-weight", "20", "--out",
                      str(tmp_path)])
    assert seen["lyapunov_weight"] == 20.0


def test_radius_weight_adds_w_times_the_term_member_by_member(monkeypatch, tmp_path):
    """`--radius-weight W`: the cost + W x `radius_term` of each member (beside the growth
    term when both are asked for), and the option reaches the refinement."""
    monkeypatch.setattr(search_walk.sbbw_jax, "simulate",
                        lambda p, state, seconds: jax.numpy.zeros(()))  # no rollout
    monkeypatch.setattr(search_walk, "radius_term",
                        lambda p: p.cerebellum.gk[0] * 0 + jax.numpy.asarray(0.5))
    monkeypatch.setattr(search_walk, "lyapunov_term",
                        lambda p, strides: p.cerebellum.gk[0] * 0 + jax.numpy.asarray(0.25))
    cost = lambda traj, p, targets: jax.numpy.asarray(-3.0)  # noqa: E731
    u = jax.numpy.stack([search_walk.load_knobs(STAGE6)] * 2)
    np.testing.assert_allclose(np.asarray(search_walk.evaluator(30.0, cost, radius_weight=4.0)(u)),
                               [-1.0, -1.0])
    both = search_walk.evaluator(30.0, cost, lyapunov_weight=4.0, radius_weight=4.0)(u)
    np.testing.assert_allclose(np.asarray(both), [0.0, 0.0])
    seen = {}
    monkeypatch.setattr(search_walk, "search", lambda *a, **k: seen.update(k) or a[3])
    monkeypatch.setattr(search_walk, "export", lambda *a: None)
    search_walk.main(["--refine", str(STAGE6), "--radius-weight", "30", "--out", str(tmp_path)])
    assert seen["radius_weight"] == 30.0


def test_radius_term_hinges_each_section_past_the_target(monkeypatch):
    """`radius_term` sums relu(log(radius / 0.97)) over the sections: radii 0.9 and 1.1 at two
    sections give log(1.1 / 0.97); a walk that is down costs `RADIUS_FALLEN` a section."""
    p = search_walk.params_at(search_walk.load_knobs(STAGE6))
    monkeypatch.setattr(search_walk.floquet, "section_radii",
                        lambda params, n, sections, krylov: (jax.numpy.asarray([0.9, 1.1]), 0))
    np.testing.assert_allclose(float(search_walk.radius_term(p)), np.log(1.1 / 0.97), rtol=1e-6)
    monkeypatch.setattr(search_walk.floquet, "section_radii",
                        lambda params, n, sections, krylov: (jax.numpy.asarray([0.9, 1.1]), 2))
    assert float(search_walk.radius_term(p)) == search_walk.RADIUS_FALLEN * 4


@pytest.mark.parametrize("record, start, exported", [
    ("2026-12-24-follow-point-r532.npy", "2026-12-23-follow-point-r511-launch.json",
     SHIPPED / "walk.json"),
    ("2026-12-24-fow-gm4-ip4-f9.npy", "2026-12-24-fow-follow-point-standing.json",
     RECORDS / "2026-12-24-fow-gm4-ip4-f9.json")])
def test_each_knob_record_is_exported_byte_for_byte(record, start, exported, tmp_path):
    """The printed structure's set (`walk`) and the base of the extended one (`walk_fow`'s EMG
    refinement f9, GM and IP weighted, around which `fitting/search_landing.py` then searched
    the landing knobs: test_search_landing) are their knob records exported with the
    standing schedule, initiation pulse and launch of their start-up searches (search_walk's
    docstring) and Eq. 13's slip anchor, byte for byte: the command, in its own process (the
    package's default float32, where this suite runs float64)."""
    subprocess.run([sys.executable, str(ROOT / "fitting" / "search_walk.py"), "--export",
                    str(RECORDS / record), "--start-from", str(RECORDS / start),
                    "--slip-anchor", "follow_point", "--out", str(tmp_path)], check=True,
                   capture_output=True,
                   env={**os.environ, "JAX_ENABLE_X64": "0"})
    assert (tmp_path / "walk.json").read_bytes() == exported.read_bytes()


def test_a_record_without_the_fow_knobs_leaves_the_swing_synergy_as_printed():
    """The knobs appended after the 36 (FOW swing synergy, SO's REG entry, the COM channel's
    F2) pad a 36-knob record with the printed values exactly: weights 0, centre 0.96, width
    0.2, F2 0.6 (`paper_params()`'s)."""
    record = ROOT / "fitting" / "records" / "2026-12-12-trunk-w50.npy"
    assert np.load(record).shape == (36,)
    names = [k[0] for k in search_walk.KNOBS]
    assert names[36:39] == ["swing_GM", "swing_phase", "swing_width"]
    assert names[39:] == [f"W_{SO}_{REG}", "f2_com"]
    ext = search_walk.params_at(search_walk.load_knobs(record)).extensions
    printed = search_walk.sbbw_jax.paper_params().extensions
    for field in ("swing_synergy", "swing_phase", "swing_width"):
        np.testing.assert_array_equal(np.asarray(getattr(ext, field)),
                                      np.asarray(getattr(printed, field)))
    # the same in float32 (the package's default dtype, what `--export` writes: a knob range
    # whose float32 midpoint is not the start value changes walk.json's last bits)
    lo, hi = (search_walk._scaled(b).astype(np.float32) for b in (search_walk.LOWER,
                                                                   search_walk.UPPER))
    u32 = search_walk.load_knobs(record).astype(np.float32)
    v = lo + np.clip(u32, np.float32(0), np.float32(1)) * (hi - lo)
    np.testing.assert_array_equal(v[36:], np.float32([0.0, 0.96, 0.2, 0.0, 0.6]))
    # a point that moves the GM knob moves GM's entry only
    u = search_walk.load_knobs(record)
    u[names.index("swing_GM")] = 0.25
    w = np.asarray(search_walk.params_at(u).extensions.swing_synergy)
    np.testing.assert_allclose(w, np.eye(9)[search_walk.GM] * 0.1, rtol=1e-6)


def _periodic_traj(period_s, dt, seconds, growth=0.0, fall_at=None):
    """q, qd = (1 + growth)^(t / period) sin(2 pi t / period + 1) in every coordinate."""
    class Traj:
        t = np.arange(int(seconds / dt)) * dt
        status = np.zeros(t.shape[0], int)
    wave = (1 + growth) ** (Traj.t / period_s) * np.sin(2 * np.pi * Traj.t / period_s + 1.0)
    Traj.q = Traj.qd = np.repeat(wave[:, None], 9, axis=1)
    if fall_at is not None:
        Traj.status[int(fall_at / dt):] = 1
    return Traj


def test_stride_differences_vanish_on_a_periodic_signal_whose_period_is_not_whole_steps():
    """The sections are interpolated at t_k = k / f_PG: a periodic signal of period 1 / f_PG
    (1538.46 steps at the shipped f_PG 1.3, dt 0.5 ms) repeats to interpolation error, where
    sampling at whole steps would leave |x'| x 0.46 dt; a signal growing 1 % a period does not."""
    p = search_walk.START
    period = 1.0 / float(p.pattern.frequency)
    dt = float(p.config.dt)
    assert abs(period / dt - round(period / dt)) > 0.3  # not a whole number of steps
    flat = np.asarray(search_walk.stride_differences(_periodic_traj(period, dt, 10.0), p))
    assert flat.shape == (int(10.0 / period) - 2,)
    assert np.max(flat) < 1e-4
    grown = np.asarray(search_walk.stride_differences(
        _periodic_traj(period, dt, 10.0, growth=0.01), p))
    assert np.min(grown) > 1e-4 * 100
    assert float(search_walk.orbit_term(_periodic_traj(period, dt, 10.0), p)) == 0.0


def test_orbit_term_is_log10_of_the_late_difference_over_the_floor_and_capped_when_down():
    p = search_walk.START
    period, dt = 1.0 / float(p.pattern.frequency), float(p.config.dt)
    traj = _periodic_traj(period, dt, 12.0, growth=0.01)
    late = np.mean(np.asarray(search_walk.stride_differences(traj, p))[-10:])
    assert np.isclose(float(search_walk.orbit_term(traj, p)),
                      np.log10(late / search_walk.ORBIT_FLOOR), rtol=1e-4)
    down = _periodic_traj(period, dt, 12.0, fall_at=11.0)
    assert float(search_walk.orbit_term(down, p)) == search_walk.ORBIT_FALLEN


def test_regularity_term_is_the_late_stride_change_in_degrees_past_the_margin():
    """On q = a(t) sin(2 pi t / T), a growing by g a period, q(t + T) - q(t) = g a(t) sin(...):
    an RMS of g rms(a) / sqrt(2) over the last 5 periods; 0 on a periodic signal; capped when
    down."""
    p = search_walk.START
    period, dt = 1.0 / float(p.pattern.frequency), float(p.config.dt)
    g = 0.03
    traj = _periodic_traj(period, dt, 12.0, growth=g)
    t_end = traj.t[-1]
    window = (traj.t + period >= t_end - 5 * period) & (traj.t + period <= t_end)
    amplitude = (1 + g) ** (traj.t[window] / period)
    expected = np.rad2deg(g * np.sqrt(np.mean(amplitude ** 2) / 2))
    assert expected > 2 * search_walk.REGULARITY_MARGIN_DEG
    assert float(search_walk.regularity_term(traj, p)) == pytest.approx(
        expected - search_walk.REGULARITY_MARGIN_DEG, rel=0.03)
    assert float(search_walk.regularity_term(_periodic_traj(period, dt, 12.0), p)) == 0.0
    down = _periodic_traj(period, dt, 12.0, growth=g, fall_at=11.0)
    assert float(search_walk.regularity_term(down, p)) == search_walk.REGULARITY_FALLEN_DEG


def test_keep_term_weights_the_pitch_and_hip_hinges_past_their_margins():
    """A walk at 1.21 m/s with 60 deg swing knees meets the speed and knee margins; a trunk at
    12 deg and a hip torque of 160 N m cost 100 x (12 - 9.7) deg [rad] + 20 x 13 / 100."""
    n = 4000
    traj = types.SimpleNamespace(
        t=np.arange(n) * 5e-4, status=np.zeros(n, int), q=np.zeros((n, 9)),
        com=np.zeros((n, 2)), com_velocity=np.tile([1.21, 0.0], (n, 1)),
        ground_force=np.zeros((n, 4, 2)), limit_torque=np.zeros((n, 2, 3)),
        muscle_torque=np.zeros((n, 2, 3)), tactile=np.zeros((n, 2)))
    traj.q[:, 2] = np.deg2rad(12.0)
    traj.q[:, [4, 7]] = np.deg2rad(60.0)
    traj.muscle_torque[n // 2, 0, 2] = -160.0
    expected = 100.0 * np.deg2rad(12.0 - 9.7) + 20.0 * 13.0 / 100.0
    assert float(search_walk.keep_term(traj, search_walk.START)) == pytest.approx(expected,
                                                                                 rel=1e-5)
    traj.q[:, 2], traj.muscle_torque[:] = np.deg2rad(9.0), 100.0
    assert float(search_walk.keep_term(traj, search_walk.START)) == 0.0


def test_orbit_weight_and_n_free_options_reach_the_search(monkeypatch, tmp_path):
    seen = {}
    monkeypatch.setattr(search_walk, "search", lambda *a, **k: seen.update(k) or a[3])
    monkeypatch.setattr(search_walk, "export", lambda *a: None)
    search_walk.main(["--refine", str(STAGE6), "--orbit-weight", "2", "--n-free", "36",
                      "--regularity-weight", "4", "--keep-weight", "3", "--lyapunov-strides",
                      "40", "--out", str(tmp_path)])
    assert seen["orbit_weight"] == 2.0 and seen["n_free"] == 36
    assert seen["regularity_weight"] == 4.0 and seen["keep_weight"] == 3.0
    assert seen["lyapunov_strides"] == 40


def test_hold_keeps_the_named_knobs_out_of_the_search(monkeypatch, tmp_path):
    """`--hold` (with or without `--n-free`) takes the named knobs out of CMA-ES's coordinates;
    an unknown name is refused with the name."""
    seen = {}
    monkeypatch.setattr(search_walk.cma_stage, "run", lambda *a, **k: seen.update(k) or a[1])
    monkeypatch.setattr(search_walk, "export", lambda *a: None)
    search_walk.main(["--refine", str(STAGE6), "--hold", "swing_GM,swing_phase,swing_width",
                      "--out", str(tmp_path)])
    names = [k[0] for k in search_walk.KNOBS]
    assert [names[i] for i in seen["free"]] == names[:36] + names[39:]
    search_walk.main(["--refine", str(STAGE6), "--n-free", "36", "--hold", "gk1",
                      "--out", str(tmp_path)])
    assert [names[i] for i in seen["free"]] == [n for n in names[:36] if n != "gk1"]
    with pytest.raises(ValueError, match="unknown knob.*'nope'"):
        search_walk.main(["--refine", str(STAGE6), "--hold", "nope", "--out", str(tmp_path)])


def test_reproduce_chain_scales_trunk_w50_into_the_lyapunov_c_start_record():
    """`reproduce_walk.REFINEMENTS` runs `search` with its own keywords only, and its
    `lyapunov-c` step scales the `trunk-w50` record into the start that run used (gk_COM x1.05
    on a log knob, the COM channel's F2 0.6 -> 0.69 on a linear one)."""
    import reproduce_walk

    keywords = set(inspect.signature(search_walk.search).parameters)
    for step in reproduce_walk.REFINEMENTS:
        assert set(step.options) <= keywords, step.name
    step = next(s for s in reproduce_walk.REFINEMENTS if s.name == "lyapunov-c")
    knobs = search_walk.load_knobs(RECORDS / "2026-12-12-trunk-w50.npy")
    for name, factor in step.scale:
        knobs = reproduce_walk.times_knob(knobs, name, factor)
    np.testing.assert_allclose(knobs, np.load(RECORDS / "2026-12-17-lyapunov-c-start.npy"),
                               atol=1e-12)
    assert abs(float(search_walk.params_at(knobs).cerebellum.f2[0]) - 0.69) < 1e-6


def test_slow_radius_term_reads_the_slow_variants_map_and_a_fall_costs_the_most(monkeypatch):
    """`slow_radius_term` linearizes the slow variant's (f_PG 0.8, eta_PG 0.9) stride map, 2500
    steps of 0.5 ms, at sections 12 and 20; each section's hinge is capped at
    `SLOW_RADIUS_FALLEN`, which a fall costs per section, so that no unstable walk costs more
    than a fall (the nominal term's 1.0 a section would pay a slow walk for falling)."""
    p = search_walk.params_at(search_walk.load_knobs(STAGE6))
    seen = {}

    def radii(value, status):
        def section_radii(params, n, sections, krylov):
            seen.update(frequency=float(params.pattern.frequency),
                        intensity=float(params.pattern.intensity), n=n, sections=sections)
            return jax.numpy.asarray(value), status
        return section_radii

    cap = search_walk.SLOW_RADIUS_FALLEN
    monkeypatch.setattr(search_walk.floquet, "section_radii", radii([0.9, 1.1], 0))
    np.testing.assert_allclose(float(search_walk.slow_radius_term(p)), np.log(1.1 / 0.97),
                               rtol=1e-6)
    assert seen == {"frequency": 0.8, "intensity": pytest.approx(0.9), "n": 2500,
                    "sections": (12, 20)}
    monkeypatch.setattr(search_walk.floquet, "section_radii", radii([50.0, np.nan], 0))
    assert float(search_walk.slow_radius_term(p)) == pytest.approx(2 * cap)
    monkeypatch.setattr(search_walk.floquet, "section_radii", radii([0.9, 1.1], 1))
    assert float(search_walk.slow_radius_term(p)) == pytest.approx(2 * cap)
    assert np.log(19.0 / 0.97) < cap  # an unstable walk of radius 19 still costs less
