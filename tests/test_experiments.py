"""End to end: `experiments/run_all.py --quick` writes every result.json and REPORT.md (the
walking half here, the perturbation half in `test_experiments_perturbations.py`)."""

import sys

import numpy as np
import pytest

from helpers import PERTURBATION_RESULTS, ROOT, WALKING_RESULTS, run_all_quick


@pytest.mark.slow
def test_run_all_quick_walking_results(tmp_path):
    """The results of the unperturbed walk, the speed grid, the sensitivities and F1; the
    perturbation results run in `test_experiments_perturbations.py`."""
    run_all_quick(WALKING_RESULTS, tmp_path)


def test_the_two_halves_cover_every_result_once():
    ids = WALKING_RESULTS + PERTURBATION_RESULTS
    assert sorted(ids) == sorted([f"P{i}" for i in range(1, 16)] + ["F1"])


def test_p6_biphasic_ignores_the_next_strike():
    """A cycle-averaged curve ends on the next heel strike's loading; that tail is not stance."""
    sys.path.insert(0, str(ROOT / "experiments"))
    from p06_grf import biphasic

    x = np.linspace(0, 1, 101)
    stance = np.where(x < 0.6, 1.5 * np.exp(-((x - 0.1) / 0.06) ** 2)
                      + 1.1 * np.exp(-((x - 0.42) / 0.08) ** 2) + 0.5 * (x < 0.6), 0.0)
    curve = stance.copy()
    curve[-2:] = 0.5  # the next strike
    shape = biphasic(curve)
    assert shape["biphasic"], shape
    assert shape["second_peak_bw"] == pytest.approx(stance[30:60].max())
    assert biphasic(stance) == shape
    assert not biphasic(np.where(x < 0.6, 1.5 * np.exp(-((x - 0.1) / 0.06) ** 2) + 0.5,
                                 0.0))["biphasic"]


def test_f1_calls_an_orbit_stable_only_if_it_is_inside_the_circle_at_every_section():
    sys.path.insert(0, str(ROOT / "experiments"))
    from p16_floquet import orbit_verdict

    inside = {"valid": True, "residual": 0.02, "stable": True}
    outside = {"valid": True, "residual": 0.08, "stable": False}
    wandering = {"valid": True, "residual": 0.12, "stable": True}
    assert orbit_verdict([inside, inside]) == "computed: stable limit cycle"
    assert orbit_verdict([inside, outside]).startswith("computed: unstable")
    assert orbit_verdict([inside, wandering]).startswith("computed: orbit not periodic")


def test_p9_slope_fits_the_walking_members_only():
    """d speed / d x_com_ref over the members that walk (NaN: fell); under 3 of them, none."""
    sys.path.insert(0, str(ROOT / "experiments"))
    from p09_speed import _slope

    x = np.array([0.25, 0.3, 0.35, 0.4, 0.45])
    speed = 0.8 + 1.5 * (x - 0.25)
    assert _slope(x, speed) == pytest.approx(1.5)
    assert _slope(x, np.where(x > 0.3, speed, np.nan)) == pytest.approx(1.5)
    assert _slope(x, np.where(x > 0.35, speed, np.nan)) is None


def test_p15_schedule_walks_before_the_onset_and_holds_after_it():
    """Before the onset only the slow-down acts; once every ramp is over the pattern generator
    is off and the long loop holds the COM estimate of the onset, offset by dx."""
    sys.path.insert(0, str(ROOT / "experiments"))
    import jax.numpy as jnp

    from p15_stopping import SLOW, knobs, schedule
    from sbbw_jax import load_params

    p = load_params("walk")
    kn = knobs(jnp.zeros(12))  # decel 2.75 s, level 0.5, onset 3.75 s, ramps <= 0.55 s
    before = schedule(p, kn, 0.0, held_com=0.1)
    assert float(before.pattern.frequency) == pytest.approx(float(p.pattern.frequency))
    assert np.allclose(before.cerebellum.reference, p.cerebellum.reference)
    slowed = schedule(p, kn, float(kn["decel"]), held_com=0.1)
    assert float(slowed.pattern.intensity) == pytest.approx(
        float(p.pattern.intensity) + 0.5 * (SLOW[1] - float(p.pattern.intensity)), rel=1e-5)
    held = schedule(p, kn, float(kn["onset"]) + 1.1, held_com=0.1)
    assert float(held.pattern.intensity) == 0.0 and float(held.pattern.frequency) == 0.0
    assert np.allclose(held.cerebellum.reference, [0.1 + float(kn["dx"]), float(kn["dpitch"])])
    assert np.allclose(held.motor.tonic, float(kn["tonic_scale"]) * p.standing.tonic)


def test_p13_measures_each_landings_step_and_swing_knee():
    """A synthetic 1 s gait cycle (stance 60 %, legs half a cycle apart, heels 0.3 m apart at
    each landing): every landing but the start's is found, with its step and the swing's knee
    peak, and the lesion's last swing (knee 80 deg against 60) reads as the paper's no_reflex."""
    sys.path.insert(0, str(ROOT / "experiments"))
    from p13_lesions import gait_reference, mechanism, mechanism_as_in_paper, steps_and_swings
    from sbbw_jax import load_params

    p = load_params("walk")
    t = np.arange(0.0, 4.0, float(p.config.dt))
    phase = np.stack([t % 1.0, (t + 0.5) % 1.0], axis=1)  # right, left
    contact = phase < 0.6
    # each foot rests where it landed and moves 0.6 m a cycle during its swing
    cycles = np.stack([t, t + 0.5], axis=1) - phase - [0.0, 0.5]
    heel_x = 0.6 * (cycles + np.where(contact, 0.0, (phase - 0.6) / 0.4))
    peak = np.where(t[:, None] > 3.1, 80.0, 60.0)
    knee = np.where(contact, 0.0, peak * np.sin(np.pi * (phase - 0.6) / 0.4))
    q = np.zeros((len(t), 9))
    q[:, [4, 7]] = np.deg2rad(knee)
    position = np.zeros((len(t), 4, 2))
    position[:, [0, 2], 0] = heel_x
    tr = {"t": t, "status": np.zeros(len(t), int), "tactile": contact.astype(float),
          "contact_position": position, "q": q}
    rows = steps_and_swings(tr, p)
    assert np.allclose(rows[:, 0], [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5], atol=2e-3)
    assert np.allclose(rows[:, 1], 0.3, atol=2e-3)
    assert np.allclose(rows[1:, 2], [60, 60, 60, 60, 60, 80], atol=0.1)
    reference = gait_reference(tr, p)
    assert reference == pytest.approx({"step_m": 0.3, "swing_knee_deg": 60.0}, abs=2e-3)
    m = mechanism(tr, p, reference)
    assert m["swing_knee_ratio"] == pytest.approx(80 / 60, abs=1e-3)
    assert m["step_ratio"] == pytest.approx(1.0, abs=1e-2)
    assert mechanism_as_in_paper({"lesion": "no_reflex", "mechanism": m})
    assert not mechanism_as_in_paper({"lesion": "no_com_loop", "mechanism": m})
