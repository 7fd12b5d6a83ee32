"""fitting/search_initiation.py: the launch knobs appended after the pulse's keep a set
without a launch exactly without one, old (shorter) records still export, and the legs'
pattern generators start half a cycle apart (IA-3) whatever the record."""

import pathlib
import sys

import numpy as np
import pytest

import sbbw_jax

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fitting"))
import search_initiation as si  # noqa: E402

# a set without a launch: the `walk` shipped until session 27 (every shipped set has one since
# session 28)
NO_LAUNCH = str(ROOT / "fitting" / "records" / "2026-12-20-walk-force-matched.json")


def test_the_sets_own_point_has_no_launch_exactly():
    base = sbbw_jax.load_params(NO_LAUNCH)
    p = si.with_pulse(base, si.start_point(base))
    for name in si.SIZES:
        assert float(getattr(p.standing, name)) == 0.0
    np.testing.assert_allclose(p.pattern.initiation_amplitude,
                               base.pattern.initiation_amplitude, rtol=1e-6)
    np.testing.assert_allclose(p.standing.phase, base.standing.phase, atol=1e-6)


def test_launch_knobs_set_the_launch_fields():
    base = sbbw_jax.load_params("walk")
    u = si.start_point(base)
    u[si.N_PHASED:] = 0.5  # the middle of each launch range
    p = si.with_pulse(base, u)
    for name, lo, hi in si.LAUNCH_KNOBS:
        np.testing.assert_allclose(getattr(p.standing, name), 0.5 * (lo + hi), rtol=1e-6)


def test_a_pulse_and_phase_record_is_padded_with_the_sets_values(tmp_path):
    base = sbbw_jax.load_params(NO_LAUNCH)
    old = np.full(si.N_PHASED, 0.3)
    u = si.padded(base, old)
    assert u.shape == (len(si.KNOBS),)
    np.testing.assert_array_equal(u[:si.N_PHASED], old)
    np.testing.assert_array_equal(u[si.N_PHASED:], si.start_point(base)[si.N_PHASED:])
    si.export(base, old, tmp_path, ship=False)
    p = sbbw_jax.load_params(tmp_path / "walk.json")
    assert float(p.standing.lean) == 0.0
    assert "standing.lean: 0 m" in (tmp_path / "initiation.changes.txt").read_text()


def _flat(points):
    """An evaluator under which nothing beats the start: (cost 0, up 1) for every point."""
    n = points.shape[0]
    return np.zeros(n), np.ones(n)


def test_launch_stages_seed_only_a_set_without_a_launch(tmp_path):
    base = sbbw_jax.load_params(NO_LAUNCH)
    best = si.search_launch(base, tmp_path, scale=1 / si.GENERATIONS, evaluate=_flat)
    values = si.LOWER + best * (si.UPPER - si.LOWER)
    for (name, _, _), value in zip(si.LAUNCH_KNOBS, values[si.N_PHASED:], strict=True):
        np.testing.assert_allclose(value, si.LAUNCH_SEED[name], rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(best[:si.N_PHASED], si.start_point(base)[:si.N_PHASED])
    given = np.full(len(si.KNOBS), 0.4)  # an explicit start is kept, launch included
    np.testing.assert_array_equal(
        si.search_launch(base, tmp_path, 1 / si.GENERATIONS, start=given, evaluate=_flat), given)


@pytest.mark.parametrize("n_old", [si.N_PHASED + 1, len(si.KNOBS) + 1])
def test_a_record_with_each_legs_phase_drops_the_left_one(n_old):
    """Records from before session 26 searched each leg's phase (knobs 4 and 5): the right
    leg's is kept, the left starts half a cycle behind it, and the knobs after move up."""
    base = sbbw_jax.load_params("walk")
    old = np.linspace(0.1, 0.9, n_old)
    u = si.padded(base, old)
    np.testing.assert_array_equal(u[:si.N_PHASED], old[:si.N_PHASED])
    np.testing.assert_array_equal(u[si.N_PHASED:n_old - 1], old[si.N_PHASED + 1:])
    phase = np.asarray(si.with_pulse(base, u).standing.phase)
    np.testing.assert_allclose(phase, [old[4], old[4] - 0.5], rtol=1e-6)
