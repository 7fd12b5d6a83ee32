"""float32 vs float64: how far the same rollouts drift apart, and how much the metrics differ.

Runs the same rollouts in two fresh processes, one with `jax_enable_x64` off (float32) and one
with it on (float64), and compares: trajectories (max |q32 - q64| over the first 0.1 s, 0.5 s
and up to the earlier fall, and the time at which the difference first exceeds 1 mm / 1 mrad),
and `gait_metrics` (distance, fall time, speed, status). Cases: the walking and the standing
start with exact (hard) thresholds, and the walking start with smooth thresholds. The printed
model falls after about 0.8 s, so "speed of the calibrated gait" is compared where a case walks
and the fall time and distance otherwise (speed only where neither run fell).

Usage: python experiments/precision.py [--seconds 3] [--params FILE_OR_NAME]
Writes experiments/out/precision/result.json (result_<set>.json with --params).
"""

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile

import numpy as np

CASES = (("walking", "hard"), ("standing", "hard"), ("walking", "smooth"))
OUT = pathlib.Path(__file__).resolve().parent / "out" / "precision"
THRESHOLD = 1e-3  # m or rad: "drifted apart"


def worker(seconds: float, params_name: str | None, out: str) -> None:
    """Run every case in this process's precision and save trajectories and metrics."""
    import sbbw_jax as sj
    from sbbw_jax.metrics import gait_metrics
    from sbbw_jax.provenance import provenance

    base = sj.load_params(params_name) if params_name else sj.paper_params()
    arrays, meta = {}, {"provenance": provenance(), "cases": {}}
    for kind, mode in CASES:
        params = sj.with_config(base, hard=(mode == "hard"))
        traj = sj.simulate(params, sj.initial_state(params, kind), seconds)
        name = f"{kind}_{mode}"
        arrays[f"{name}_q"] = np.asarray(traj.q, np.float64)
        arrays[f"{name}_status"] = np.asarray(traj.status)
        meta["cases"][name] = gait_metrics(traj, params)
    np.savez(os.path.join(out, "trajectories.npz"), **arrays)
    with open(os.path.join(out, "meta.json"), "w") as f:
        json.dump(meta, f, allow_nan=True)


def _run_worker(x64: bool, seconds: float, params_name, folder: str) -> tuple[dict, dict]:
    env = {**os.environ, "JAX_ENABLE_X64": "1" if x64 else "0"}
    command = [sys.executable, __file__, "--worker", folder, "--seconds", str(seconds)]
    if params_name:
        command += ["--params", params_name]
    subprocess.run(command, env=env, check=True)
    with np.load(os.path.join(folder, "trajectories.npz")) as npz:
        arrays = {k: npz[k] for k in npz.files}
    with open(os.path.join(folder, "meta.json")) as f:
        return arrays, json.load(f)


def _rel(a, b):
    if a is None or b is None:
        return None
    return abs(a - b) / max(abs(b), 1e-12)


def compare(seconds: float, params_name=None) -> dict:
    with tempfile.TemporaryDirectory() as d32, tempfile.TemporaryDirectory() as d64:
        a32, m32 = _run_worker(False, seconds, params_name, d32)
        a64, m64 = _run_worker(True, seconds, params_name, d64)
    assert m32["provenance"]["x64"] is False and m64["provenance"]["x64"] is True
    dt = seconds / len(a64[f"{CASES[0][0]}_{CASES[0][1]}_q"])
    rows = {}
    for kind, mode in CASES:
        name = f"{kind}_{mode}"
        q32, q64 = a32[f"{name}_q"], a64[f"{name}_q"]
        ok = (a32[f"{name}_status"] == 0) & (a64[f"{name}_status"] == 0)
        n_ok = int(np.argmin(ok)) if not ok.all() else len(ok)
        diff = np.max(np.abs(q32 - q64), axis=1)
        apart = np.flatnonzero(diff[:n_ok] > THRESHOLD)
        g32, g64 = m32["cases"][name], m64["cases"][name]
        rows[name] = {
            "max_abs_q_diff_first_0.1s": float(diff[: int(0.1 / dt)].max()),
            "max_abs_q_diff_first_0.5s": float(diff[: int(0.5 / dt)].max()),
            "max_abs_q_diff_until_fall": float(diff[:n_ok].max()) if n_ok else None,
            "drift_above_1e-3_at_s": float(apart[0] * dt) if apart.size else None,
            "status_32": g32["status"], "status_64": g64["status"],
            "fall_time_s_32": g32["fall_time_s"], "fall_time_s_64": g64["fall_time_s"],
            "fall_time_diff_s": (None if g32["fall_time_s"] is None or g64["fall_time_s"] is None
                                 else g32["fall_time_s"] - g64["fall_time_s"]),
            "distance_m_32": g32["distance_m"], "distance_m_64": g64["distance_m"],
            "distance_rel_diff": _rel(g32["distance_m"], g64["distance_m"]),
            # Speed is a steady-gait metric: compared only where neither trajectory fell.
            "speed_mps_32": None if g32["fell"] else g32.get("speed_mps"),
            "speed_mps_64": None if g64["fell"] else g64.get("speed_mps"),
        }
        rows[name]["speed_rel_diff"] = _rel(rows[name]["speed_mps_32"],
                                            rows[name]["speed_mps_64"])
    speeds = [r["speed_rel_diff"] for r in rows.values() if r["speed_rel_diff"] is not None]
    return {
        "id": "precision", "seconds": seconds, "params": params_name or "paper",
        "cases": rows,
        "speed_within_1_percent": (all(s <= 0.01 for s in speeds) if speeds else None),
        "provenance": {"float32": m32["provenance"], "float64": m64["provenance"]},
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--params", help="parameter file or shipped set (default: paper)")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        return worker(args.seconds, args.params, args.worker)
    result = compare(args.seconds, args.params)
    OUT.mkdir(parents=True, exist_ok=True)
    name = "result.json" if not args.params else f"result_{pathlib.Path(args.params).stem}.json"
    path = OUT / name
    path.write_text(json.dumps(result, indent=1, allow_nan=False) + "\n")
    for name, r in result["cases"].items():
        print(f"{name:17s} |q32-q64| 0.1 s {r['max_abs_q_diff_first_0.1s']:.2e}, 0.5 s "
              f"{r['max_abs_q_diff_first_0.5s']:.2e}; apart (>1e-3) at "
              f"{r['drift_above_1e-3_at_s']} s; fall {r['fall_time_s_32']} vs "
              f"{r['fall_time_s_64']} s; distance {r['distance_m_32']} vs {r['distance_m_64']} m")
    print(f"speed within 1 %: {result['speed_within_1_percent']}; wrote {path}")


if __name__ == "__main__":
    main()
