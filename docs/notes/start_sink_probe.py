"""Probe for the calibration notebook (session 40): the walking start with the body lowered by
each SINK [mm] (the stance foot pre-compressed toward its static sink), 30 s hard walks: the
whole run's peak vertical GRF, when and where, the GRF after 2 s, and each landing's peak in the
first 4 s.

Usage: python docs/notes/start_sink_probe.py SET SINK_MM [SINK_MM ...]
"""
import pathlib
import sys

import numpy as np

import sbbw_jax
from sbbw_jax import analysis
from sbbw_jax import state as st

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "fitting"))
import assess_walk as aw  # noqa: E402

SINK = [0.0]  # m, read by the patched placement when the start is traced
_place = st._place_on_ground


def _lowered(params, theta, pitch, stance):
    return _place(params, theta, pitch, stance).at[1].add(-SINK[0])


def landing_peaks(tr: dict, params, until_s: float = 4.0) -> list[list[tuple[float, float]]]:
    """Per foot, (touch-down time [s], peak vertical GRF over the next 50 ms [BW])."""
    n = analysis.valid_length(tr)
    weight = float(sbbw_jax.body.total_mass(params.body) * params.body.gravity)
    grf, t = aw.foot_vertical_grf(tr, n) / weight, tr["t"][:n]
    window = int(round(0.05 / params.config.dt))
    out = []
    for foot in (0, 1):
        on = grf[:, foot] > 0.02
        starts = np.flatnonzero(on[1:] & ~on[:-1]) + 1
        out.append([(round(float(t[a]), 2), round(float(grf[a:a + window, foot].max()), 2))
                    for a in starts if t[a] < until_s])
    return out


def main(name: str, sinks_mm: list[float]) -> None:
    st._place_on_ground = _lowered
    params = sbbw_jax.load_params(name)
    for sink in sinks_mm:
        SINK[0] = sink * 1e-3
        start = st._initial_state.__wrapped__(params, "walking")  # uncompiled: traced afresh
        report(f"sink {sink:5.1f} mm", params, start)


def report(label: str, params, start) -> None:
    """Walk 30 s from `start` and print the whole run's GRF peak, the GRF after 2 s, the time on
    a stop and each landing's peak in the first 4 s."""
    tr, m = analysis.walk(params, 30.0, state=start)
    at = aw.peak_foot_grf_moment(tr)
    print(f"{label}: fell {m['fell']} speed {m['speed_mps']:.3f} m/s, peak "
          f"{m['peak_vertical_grf_bw']:.2f} BW at {at['t_s']:.2f} s ({at['foot']}, heel "
          f"touching at {at['heel_touch_speed_mps']:.2f} m/s), after 2 s "
          f"{aw.peak_foot_grf_after_bw(tr, params):.2f} BW, on a stop "
          f"{aw.time_on_a_stop_fraction(tr):.3f}", flush=True)
    for foot, peaks in zip(("right", "left"), landing_peaks(tr, params), strict=True):
        print(f"   {foot} landings (s, BW): {peaks}")


if __name__ == "__main__":
    main(sys.argv[1], [float(x) for x in sys.argv[2:]])
