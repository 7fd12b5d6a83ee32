"""fitting/probe_loop_gains.py: the per-grid-point verdicts and the exact slow variant."""

import pathlib
import sys

import numpy as np

import sbbw_jax

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fitting"))
import probe_loop_gains  # noqa: E402


def _row(gk, variant, fall=None, speed=1.0, pitch=5.0):
    fell = fall is not None
    return {"gk_com": gk, "lesion": variant, "status": "fell" if fell else "ok", "fell": fell,
            "fall_time_s": fall, "speed_mps": None if fell else speed,
            "max_abs_trunk_pitch_deg": pitch}


def test_verdicts_need_all_four():
    rows = [_row("1", "none", speed=1.2), _row("1", "no_com_loop", 9.5),
            _row("1", "weak_trunk_loop", 2.0),
            _row("2", "none"), _row("2", "no_com_loop", 10.5),  # falls, but after 10 s
            _row("2", "weak_trunk_loop", 1.0)]
    slow = [{"gk_com": "1", "status": "ok", "fall_time_s": None, "speed_mps": 0.7},
            {"gk_com": "2", "status": "ok", "fall_time_s": None, "speed_mps": 0.8}]
    first, second = probe_loop_gains.verdicts(rows, slow, ["gk_com"])
    assert first["all_four"] and first["nominal_speed_mps"] == 1.2
    assert first["slow_speed_mps"] == 0.7 and first["no_com_loop_fall_s"] == 9.5
    assert not second["no_com_loop_falls"] and second["weak_trunk_loop_falls"]
    assert not second["all_four"]
    slow[0] = {"gk_com": "1", "status": "fell", "fall_time_s": 3.0, "speed_mps": None}
    assert not probe_loop_gains.verdicts(rows, slow, ["gk_com"])[0]["all_four"]


def test_slow_params_are_exact():
    p = probe_loop_gains.slow_params(sbbw_jax.paper_params())
    dtype = p.pattern.frequency.dtype
    assert np.asarray(p.pattern.frequency) == np.asarray(0.8, dtype)
    assert np.asarray(p.pattern.intensity) == np.asarray(0.9, dtype)
