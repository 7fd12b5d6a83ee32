"""fitting/assess_walk.py: when and where the whole run's GRF peak falls, and its row text."""

import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fitting"))
import assess_walk  # noqa: E402

DT = 0.0005


def _first_landing_trajectory() -> dict:
    """1 s: the right foot flat on the ground carrying 700 N; the left heel starts 3 cm up,
    falls at 0.6 m/s, touches down at 0.05 s and loads to a 1500 N peak at 0.07 s."""
    n = int(1.0 / DT)
    t = np.arange(n) * DT
    position = np.zeros((n, 4, 2))  # right heel, right toe, left heel, left toe; (x, y)
    heel_y = np.maximum(0.03 - 0.6 * t, 0.0)
    position[:, 2, 1] = heel_y
    position[:, 3, 1] = heel_y + 0.05
    force = np.zeros((n, 4, 2))
    force[:, 0, 1] = force[:, 1, 1] = 350.0
    touch = t >= 0.05
    force[touch, 2, 1] = 1500.0 * np.exp(-((t[touch] - 0.07) / 0.01) ** 2)
    return {"t": t, "status": np.zeros(n, int), "ground_force": force,
            "contact_position": position}


def test_peak_grf_moment_finds_the_first_landing_and_its_touch_down():
    at = assess_walk.peak_foot_grf_moment(_first_landing_trajectory())
    assert at["foot"] == "left"
    assert abs(at["t_s"] - 0.07) < DT
    assert abs(at["heel_height_at_start_m"] - 0.03) < 1e-9
    assert abs(at["heel_first_touch_s"] - 0.05) < DT
    assert abs(at["heel_touch_speed_mps"] + 0.6) < 1e-6


def test_grf_row_names_the_first_landing_only_when_the_peak_is_in_it():
    at = assess_walk.peak_foot_grf_moment(_first_landing_trajectory())
    text = assess_walk._grf_text({"peak_vertical_grf_bw": 1.9, "peak_vertical_grf_moment": at})
    assert text == ("1.9 (left foot, 0.07 s: its first landing, the heel 3.0 cm up at t = 0, "
                    "touching down at 0.050 s at 0.60 m/s)")
    later = dict(at, t_s=2.5)  # a peak in a later stride names only its time and foot
    assert assess_walk._grf_text({"peak_vertical_grf_bw": 1.9,
                                  "peak_vertical_grf_moment": later}) == "1.9 (left foot, 2.50 s)"
    assert assess_walk._grf_text({"peak_vertical_grf_bw": None,
                                  "peak_vertical_grf_moment": None}) == "n/a"


def test_slow_row_gives_the_orbits_radii_only_for_a_walk_that_stays_up():
    walking = {"fell": False, "fall_time_s": None, "speed_mps": 0.5724,
               "stride_map_radii": [4.404, 5.2246], "sections_s": [15.0, 25.0]}
    assert assess_walk._slow_text(walking) == (
        "no fall, 0.572 m/s; stride-map radius 4.40 / 5.22 at 15 / 25 s")
    fallen = {"fell": True, "fall_time_s": 6.5015, "speed_mps": 0.5083,
              "stride_map_radii": None, "sections_s": [15.0, 25.0]}
    assert assess_walk._slow_text(fallen) == "fell at 6.50 s, 0.508 m/s"
