"""Channels in isolation: one knob at a time on a parameter set, the gait-quality metrics of each.

For each probe (a parameter path and a list of values), every value is one member of a single
vmapped batch (`sbbw_jax.sweep.grid_members`), rolled out for `--seconds` in hard mode from the
walking start (a probe of `initial.*`: each member from its own), and summarised with
`gait_metrics` (+ `analysis.plausible_cycles`): did it fall, speed, stance, heel-first
fraction, peak vertical GRF, max trunk pitch, swing knee flexion, peak torques, time a knee
presses on its stop, how it fell. The table goes to stdout and `OUT/probes.json`; the notebook
(docs/notes/) records what each probe showed. With `--slow` the probes act on the set's slow
variant (f_PG 0.8, eta_PG 0.9: issue 3 point 3).

Usage:
  python fitting/probe_channels.py [--params walk] [--seconds 10] [--out fitting/out/probes]
                                   [--only heel_pad,trunk_gain] [--smooth] [--slow]
"""

import argparse
import json
import pathlib
import sys

import jax
import numpy as np

import sbbw_jax
from sbbw_jax import analysis, sweep
from sbbw_jax.constants import BFS, GC, IP, TA, VA
from sbbw_jax.metrics import gait_metrics, trajectory_to_numpy

sys.path.insert(0, str(pathlib.Path(__file__).parent))
import search_walk  # noqa: E402

# name -> (target path, values, mode)
PROBES = {
    "heel_pad": ("contact.heel_pad[0]", [1.0, 0.5, 0.3, 0.2, 0.1], "set"),
    "heel_damping": ("contact.heel_pad[1]", [1.0, 0.5, 0.3, 0.2, 0.1], "set"),
    "trunk_gain": ("extensions.trunk_gain", [0.0, 0.05, 0.1, 0.2, 0.4], "set"),
    "trunk_rate_gain": ("extensions.trunk_rate_gain", [0.0, 0.005, 0.01, 0.02, 0.04], "set"),
    "swing_TA": (f"extensions.swing_synergy[{TA}]", [0.0, 0.1, 0.2, 0.4, 0.8], "set"),
    "swing_VA": (f"extensions.swing_synergy[{VA}]", [0.0, 0.05, 0.1, 0.2, 0.4], "set"),
    "ret_BFS": (f"pattern.synergy[{BFS},2]", [1.0, 1.5, 2.0, 3.0, 4.0], "scale"),
    "ret_IP": (f"pattern.synergy[{IP},2]", [1.0, 1.25, 1.5, 2.0, 3.0], "scale"),
    "gk_com": ("cerebellum.gk[0]", [1.0, 2.0, 4.0, 0.5, 0.0], "scale"),
    "gk_trunk": ("cerebellum.gk[1]", [1.0, 2.0, 4.0, 0.5, 0.0], "scale"),
    "ia_com": ("cerebellum.i_a[0]", [1.0, 3.0, 10.0, 30.0, 100.0], "scale"),
    "ia_trunk": ("cerebellum.i_a[1]", [1.0, 3.0, 10.0, 30.0, 100.0], "scale"),
    "smoothing_eps": ("smoothing.eps", [0.03, 0.1, 0.3, 1.0, 3.0], "set"),  # with --smooth
    "tonic_BFS": (f"motor.tonic[{BFS}]", [0.0, 0.02, 0.05, 0.1, 0.2], "set"),
    "tonic_GC": (f"motor.tonic[{GC}]", [0.0, 0.02, 0.05, 0.1, 0.2], "set"),
    "x_com_ref": ("cerebellum.reference[0]", [1.0, 0.85, 0.7, 0.5, 1.2], "scale"),
    "hip_speed": ("initial.planted_hip_speed", [1.0, 0.85, 0.7, 0.55, 0.4], "scale"),
}


def _swing_knee(metrics):
    return metrics["pathological_measures"].get("inadequate_swing_knee_flexion")


def knee_on_stop(traj) -> float:
    """Fraction of the time before a fall that either knee presses on its stop (> 1 N m)."""
    n = analysis.valid_length({"t": traj.t, "status": traj.status})
    return float(np.mean(np.abs(traj.limit_torque[:n, :, 1]) > 1.0)) if n else float("nan")


def row(value, metrics, traj, params):
    """The columns of one member."""
    torque = metrics["peak_joint_torque_nm"]
    return {
        "value": value, "fell": metrics["fell"], "fall_time_s": metrics["fall_time_s"],
        "distance_m": metrics["distance_m"], "speed_mps": metrics["speed_mps"],
        "stance": metrics["stance_fraction"], "double_support": metrics["double_support_fraction"],
        "heel_first": metrics["heel_first_fraction"],
        "peak_grf_bw": metrics["peak_vertical_grf_bw"],
        "max_pitch_deg": metrics["max_abs_trunk_pitch_deg"],
        "swing_knee_deg": _swing_knee(metrics),
        "torque_nm": [torque[j] for j in ("ankle", "knee", "hip")],
        "knee_on_stop": knee_on_stop(traj),
        "failure": analysis.failure_mode(trajectory_to_numpy(traj), params),
    }


def _fmt(x):
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "fell" if x else "ok"
    if isinstance(x, list):
        return "/".join(_fmt(v) for v in x)
    return f"{x:.3g}" if isinstance(x, float) else str(x)


def probe(params, name, seconds):
    """Rows of one probe: every value in one vmapped rollout."""
    target, values, mode = PROBES[name]
    axis = sweep.param_axis(target, values, scale=mode == "scale", name=name)
    members = sweep.grid_members(params, [axis])
    state = sbbw_jax.initial_state(params)
    own_start = target.startswith("initial.")  # a probe of the start: each member its own

    def rollout(p):
        return sbbw_jax.simulate(p, sbbw_jax.initial_state(p) if own_start else state, seconds)
    traj = jax.jit(jax.vmap(rollout))(members.params)
    rows = []
    for i, value in enumerate(values):
        one = jax.tree_util.tree_map(lambda x, i=i: np.asarray(x[i]), traj)
        p_i = jax.tree_util.tree_map(lambda x, i=i: x[i], members.params)
        rows.append(row(value, analysis.plausible_cycles(gait_metrics(one, p_i), p_i), one, p_i))
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", default="walk")
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--out", default="fitting/out/probes")
    parser.add_argument("--only", help="comma-separated probe names (default: all)")
    parser.add_argument("--smooth", action="store_true", help="smooth thresholds (hard=False)")
    parser.add_argument("--slow", action="store_true",
                        help="probe the set's f_PG 0.8, eta_PG 0.9 variant (point 3)")
    args = parser.parse_args(argv)
    params = sbbw_jax.load_params(args.params)
    if args.smooth:
        params = sbbw_jax.with_config(params, hard=False)
    if args.slow:
        params = search_walk.slow_params(params)
    names = args.only.split(",") if args.only else list(PROBES)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    columns = ["value", "fell", "fall_time_s", "speed_mps", "stance", "double_support",
               "heel_first", "peak_grf_bw", "max_pitch_deg", "swing_knee_deg", "torque_nm",
               "knee_on_stop", "failure"]
    for name in names:
        results[name] = probe(params, name, args.seconds)
        print(f"\n{name} ({PROBES[name][0]}, {PROBES[name][2]})")
        print(" | ".join(columns))
        for r in results[name]:
            print(" | ".join(_fmt(r[c]) for c in columns))
        sys.stdout.flush()
        (out / "probes.json").write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
