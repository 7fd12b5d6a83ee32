"""Measure a parameter set against every acceptance point of the calibrated-gait issue (0-9).

Runs, in hard mode from the paper's initial conditions unless said:

- point 1 and 8: a 30 s walk at the set's f_PG, eta_PG: fall, speed, stance, double support,
  step asymmetry, stride-to-stride joint-angle RMS change over the last 5 strides, heel-first
  landings, trunk pitch, peak vertical GRF (whole run and after the first 2 s), peak torques,
  swing knee flexion, time on a range-of-motion stop;
- point 3: 30 s at f_PG 0.8, eta_PG 0.9; point 7: 10 s in smooth mode (the set's own
  `smoothing.eps`, and eps 10 where gradients match finite differences) against hard mode;
- points 0, 2, 4, 6 (biphasic GRF), 9: the experiment scripts P1, P2, P6, P7 and P13
  (`experiments/run_all.py --only ...`), whose result.json files it reads.

Points 5 and 6 (fitting script, kill/resume) are about the fitting code, not the set: see the
notebook and `tests/test_fit.py`. Writes `OUT/assessment.json` and `OUT/assessment.md`.

Usage: python fitting/assess_walk.py [--params walk] [--out fitting/out/assess]
"""

import argparse
import json
import pathlib
import sys

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax import analysis, floquet

ROOT = pathlib.Path(__file__).resolve().parent.parent
EXPERIMENTS = ("P1", "P2", "P6", "P7", "P13")
STOP_TORQUE_NM = 1.0  # a joint is on its stop while |stop torque| exceeds this
# Point 8: peak joint torques within 2x human walking values [N m]
TORQUE_BOUNDS_NM = {"ankle": 250.0, "knee": 150.0, "hip": 150.0}


def stride_rms_change_deg(tr: dict, cycle_times, n_strides: int = 5) -> float | None:
    """Mean over the last `n_strides` consecutive stride pairs of the RMS difference [deg] of
    the 6 joint angles, each stride resampled to 100 points between right heel strikes."""
    if len(cycle_times) < 3:
        return None
    t = tr["t"]
    strides = [np.stack([np.interp(np.linspace(a, b, 100, endpoint=False), t,
                                   np.rad2deg(tr["q"][:, j])) for j in range(3, 9)])
               for a, b in zip(cycle_times[:-1], cycle_times[1:])][-(n_strides + 1):]
    return float(np.mean([np.sqrt(np.mean((b - a) ** 2))
                          for a, b in zip(strides[:-1], strides[1:])]))


def foot_vertical_grf(tr: dict, n: int) -> np.ndarray:
    """Vertical GRF of each foot (heel + toe) [N] over the first `n` samples, (n, 2)."""
    return tr["ground_force"][:n, :, 1].reshape(n, 2, 2).sum(axis=2)


def peak_foot_grf_after_bw(tr: dict, params, after_s: float = 2.0) -> float | None:
    """Peak vertical GRF of a foot (heel + toe) [body weights] over the samples after
    `after_s` [s] and before a fall; None if there are none (point 8 without the start)."""
    n = analysis.valid_length(tr)
    weight = float(sbbw_jax.body.total_mass(params.body) * params.body.gravity)
    late = tr["t"][:n] > after_s
    return float(foot_vertical_grf(tr, n)[late].max()) / weight if late.any() else None


def peak_foot_grf_moment(tr: dict) -> dict | None:
    """When and where the whole run's peak vertical foot GRF falls, before a fall: its time
    [s] and foot ("right"/"left"), and that foot's heel at the start: height above the lowest
    contact point [m], first touch [s] and vertical speed just before it [m/s]."""
    n = analysis.valid_length(tr)
    if n < 2:
        return None
    grf = foot_vertical_grf(tr, n)
    i, foot = np.unravel_index(int(np.argmax(grf)), grf.shape)
    heel_y = tr["contact_position"][:n, 2 * foot, 1]
    touch = int(np.argmax(tr["ground_force"][:n, 2 * foot, 1] > 0))
    speed = (heel_y[touch] - heel_y[touch - 1]) / (tr["t"][touch] - tr["t"][touch - 1]) \
        if touch else 0.0
    return {"t_s": float(tr["t"][i]), "foot": ("right", "left")[foot],
            "heel_height_at_start_m": float(heel_y[0] - tr["contact_position"][0, :, 1].min()),
            "heel_first_touch_s": float(tr["t"][touch]), "heel_touch_speed_mps": float(speed)}


def time_on_a_stop_fraction(tr: dict) -> float | None:
    """The largest fraction of the samples before a fall that a joint spends on its
    range-of-motion stop (stop torque above `STOP_TORQUE_NM`); None for no samples."""
    n = analysis.valid_length(tr)
    on_stop = np.abs(tr["limit_torque"][:n]) > STOP_TORQUE_NM
    return float(on_stop.mean(axis=0).max()) if n else None


def walk_points(params, seconds: float = 30.0) -> dict:
    """Points 1 and 8 from one hard-mode walk."""
    tr, m = analysis.walk(params, seconds)
    return {
        "fell": m["fell"], "fall_time_s": m["fall_time_s"], "speed_mps": m["speed_mps"],
        "stance_fraction": m["stance_fraction"],
        "double_support_fraction": m["double_support_fraction"],
        "step_length_asymmetry": m["step_length_asymmetry"],
        "stride_rms_change_deg": stride_rms_change_deg(tr, m["cycle_times_s"]),
        "heel_first_fraction": m["heel_first_fraction"],
        "max_abs_trunk_pitch_deg": m["max_abs_trunk_pitch_deg"],
        "peak_vertical_grf_bw": m["peak_vertical_grf_bw"],
        "peak_vertical_grf_moment": peak_foot_grf_moment(tr),
        "peak_vertical_grf_after_2s_bw": peak_foot_grf_after_bw(tr, params),
        "peak_joint_torque_nm": m["peak_joint_torque_nm"],
        "swing_knee_flexion_deg": m["pathological_measures"]["inadequate_swing_knee_flexion"],
        "max_time_on_a_stop_fraction": time_on_a_stop_fraction(tr),
    }


def _speed(params, seconds, smooth_eps=None):
    p = params if smooth_eps is None else analysis.smooth(params, smooth_eps)
    _, m = analysis.walk(p, seconds)
    return {"fell": m["fell"], "fall_time_s": m["fall_time_s"], "speed_mps": m["speed_mps"],
            "distance_m": m["distance_m"]}


SLOW_SECTIONS = (12, 20)  # strides: where the slow walk's stride map is linearized


def slow_walk(params) -> dict:
    """Point 3: f_PG 0.8, eta_PG 0.9, 30 s, no refitting; and, if it walks, the largest
    |multiplier| of its stride map at `SLOW_SECTIONS` (`floquet.section_radii`, 10 Arnoldi
    steps): a walk can last 30 s on an unstable orbit and fall under a 1 % change of a gain
    (session 34, floquet notebook)."""
    slow = eqx.tree_at(lambda p: (p.pattern.frequency, p.pattern.intensity), params,
                       (jnp.asarray(0.8), jnp.asarray(0.9)))
    out = _speed(slow, 30.0)
    n = floquet.stride_steps(slow)
    out["sections_s"] = [k * n * float(slow.config.dt) for k in SLOW_SECTIONS]
    out["stride_map_radii"] = None
    if not out["fell"]:
        radii, status = jax.jit(lambda p: floquet.section_radii(p, n, SLOW_SECTIONS))(slow)
        if int(status) == 0:
            out["stride_map_radii"] = np.asarray(radii).tolist()
    return out


def _slow_text(slow: dict) -> str:
    """Point 3's measured column: the fall or its absence, the speed, the orbit's radii."""
    text = (f"{'fell at {:.2f} s'.format(slow['fall_time_s']) if slow['fell'] else 'no fall'}, "
            f"{analysis.fmt(slow['speed_mps'])} m/s")
    if slow.get("stride_map_radii"):
        text += ("; stride-map radius " + " / ".join(f"{r:.2f}" for r in slow["stride_map_radii"])
                 + " at " + " / ".join(f"{t:g}" for t in slow["sections_s"]) + " s")
    return text


GRADIENT_EPS = 10.0  # the smoothing at which gradients match finite differences (tests)


def smooth_vs_hard(params, seconds: float = 10.0) -> dict:
    """Point 7: speed of the smooth-mode gaits (the set's own `smoothing.eps`, and
    `GRADIENT_EPS`) against hard mode."""
    hard = _speed(params, seconds)
    out = {"hard": hard}
    for name, eps in (("own", float(params.smoothing.eps)), ("gradient", GRADIENT_EPS)):
        smooth = _speed(params, seconds, eps)
        rel = (None if hard["speed_mps"] is None or smooth["speed_mps"] is None
               else abs(smooth["speed_mps"] / hard["speed_mps"] - 1))
        out[f"smooth_{name}"] = {**smooth, "eps": eps, "relative_speed_difference": rel}
    return out


def experiment_points(params_arg: str, out: pathlib.Path) -> dict:
    """Points 0, 2, 4, 6 (biphasic), 9 from the experiment scripts' result files."""
    sys.path.insert(0, str(ROOT / "experiments"))
    import run_all  # noqa: E402

    folder = out / "experiments"
    run_all.main(["--params", params_arg, "--out", str(folder), "--report",
                  str(out / "experiments_report.md"), "--only", ",".join(EXPERIMENTS)])
    return {e: json.loads((folder / e / "result.json").read_text()) for e in EXPERIMENTS}


def _ok(value, test):
    return None if value is None else bool(test(value))


def table(walk: dict, slow: dict, smooth: dict, exp: dict) -> list[dict]:
    """One row per checkable target: point, target, measured, met."""
    torque = walk["peak_joint_torque_nm"]
    emg = exp["P7"].get("correlations", {})
    lesions = {row["lesion"]: row for row in exp["P13"].get("lesions", [])}
    rows = [
        ("0", "stands 10 s (P1)", exp["P1"]["ours"], exp["P1"]["verdict"].startswith("reproduced")),
        ("1", "walks 30 s", "fell" if walk["fell"] else "no fall", not walk["fell"]),
        ("1", "speed 1.21 +- 0.06 m/s", walk["speed_mps"],
         _ok(walk["speed_mps"], lambda v: abs(v - 1.21) <= 0.06)),
        ("1", "stance 59 +- 3 %", walk["stance_fraction"],
         _ok(walk["stance_fraction"], lambda v: abs(v - 0.59) <= 0.03)),
        ("1", "double support 9 +- 3 %", walk["double_support_fraction"],
         _ok(walk["double_support_fraction"], lambda v: abs(v - 0.09) <= 0.03)),
        ("1", "step asymmetry < 3 %", walk["step_length_asymmetry"],
         _ok(walk["step_length_asymmetry"], lambda v: v < 0.03)),
        ("1", "stride-to-stride RMS < 1 deg", walk["stride_rms_change_deg"],
         _ok(walk["stride_rms_change_deg"], lambda v: v < 1.0)),
        ("2", "initiation steady by cycle 3 (P2)", exp["P2"]["ours"],
         exp["P2"]["verdict"].startswith("reproduced")),
        ("3", "walks at f 0.8, eta 0.9 (paper 0.72 m/s)", _slow_text(slow), not slow["fell"]),
        *[("4", f"EMG r {m} >= 0.6", emg.get(m), _ok(emg.get(m), lambda v: v >= 0.6))
          for m in ("GM", "SO", "BFS", "IP")],
        *[("7", f"smooth (eps {smooth[k]['eps']:g}) vs hard speed within 2 %",
           smooth[k]["relative_speed_difference"] if not smooth[k]["fell"] else
           f"smooth falls at {smooth[k]['fall_time_s']:.2f} s",
           False if smooth[k]["fell"] else
           _ok(smooth[k]["relative_speed_difference"], lambda v: v <= 0.02))
          for k in ("smooth_own", "smooth_gradient")],
        ("8", "heel-first >= 90 %", walk["heel_first_fraction"],
         _ok(walk["heel_first_fraction"], lambda v: v >= 0.9)),
        ("8", "trunk pitch within 10 deg", walk["max_abs_trunk_pitch_deg"],
         _ok(walk["max_abs_trunk_pitch_deg"], lambda v: v <= 10)),
        ("8", "peak vertical GRF <= 1.5 BW", _grf_text(walk),
         _ok(walk["peak_vertical_grf_bw"], lambda v: v <= 1.5)),
        ("8", "  same, after the first 2 s", walk["peak_vertical_grf_after_2s_bw"],
         _ok(walk["peak_vertical_grf_after_2s_bw"], lambda v: v <= 1.5)),
        ("8", "GRF biphasic (P6)", exp["P6"]["ours"],
         exp["P6"]["verdict"].startswith("reproduced")),
        *[("8", f"{joint} torque <= {bound:g} N m", torque[joint],
           _ok(torque[joint], lambda v, b=bound: v <= b))
          for joint, bound in TORQUE_BOUNDS_NM.items()],
        ("8", "swing knee flexion >= 50 deg", walk["swing_knee_flexion_deg"],
         _ok(walk["swing_knee_flexion_deg"], lambda v: v >= 50)),
        ("8", "time on a joint stop (max over joints) < 5 %", walk["max_time_on_a_stop_fraction"],
         _ok(walk["max_time_on_a_stop_fraction"], lambda v: v < 0.05)),
        *[("9", f"lesion {name} trips or falls in 10 s",
           lesions[name]["failure_mode"] if name in lesions else None,
           lesions[name]["fell"] if name in lesions else None)
          for name in ("no_com_loop", "weak_trunk_loop")],
        ("9", "nominal walks (P13)", lesions.get("none", {}).get("failure_mode"),
         None if "none" not in lesions else not lesions["none"]["fell"]),
    ]
    return [{"point": p, "target": t, "measured": v, "met": ok} for p, t, v, ok in rows]


def _grf_text(walk: dict) -> str:
    """The whole run's peak GRF [BW] with when and where it fell; for a peak in the first
    landing after the start, the landing heel's height at t = 0 and its touch-down speed."""
    bw, at = walk["peak_vertical_grf_bw"], walk.get("peak_vertical_grf_moment")
    if bw is None or at is None:
        return _text(bw)
    text = f"{bw:.3g} ({at['foot']} foot, {at['t_s']:.2f} s"
    if at["heel_first_touch_s"] <= at["t_s"] < at["heel_first_touch_s"] + 0.2:
        text += (f": its first landing, the heel {100 * at['heel_height_at_start_m']:.1f} cm "
                 f"up at t = 0, touching down at {at['heel_first_touch_s']:.3f} s at "
                 f"{abs(at['heel_touch_speed_mps']):.2f} m/s")
    return text + ")"


def _text(v):
    if isinstance(v, float):
        return f"{v:.3g}"
    return "n/a" if v is None else str(v)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", default="walk")
    parser.add_argument("--out", default="fitting/out/assess")
    args = parser.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    params = sbbw_jax.load_params(args.params)
    walk = walk_points(params)
    slow = slow_walk(params)
    smooth = smooth_vs_hard(params)
    exp = experiment_points(args.params, out)
    rows = table(walk, slow, smooth, exp)
    (out / "assessment.json").write_text(json.dumps(
        {"params": args.params, "walk": walk, "slow": slow, "smooth_vs_hard": smooth,
         "rows": rows, "provenance": analysis.versions()}, indent=1, default=float))
    lines = [f"# Issue 3 points for `{args.params}`", "", "| point | target | measured | met |",
             "| --- | --- | --- | --- |"]
    lines += [f"| {r['point']} | {r['target']} | {_text(r['measured'])} | "
              f"{ {True: 'yes', False: 'no', None: 'n/a'}[r['met']] } |" for r in rows]
    met = sum(r["met"] is True for r in rows)
    lines += ["", f"{met} of {len(rows)} targets met."]
    (out / "assessment.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
