"""Shared test helpers."""

import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import equinox as eqx
import jax
import jax.numpy as jnp

import sbbw_jax
from sbbw_jax.checkpoint import CheckpointManager


def airborne(params, state, height=1.5, qd=None):
    """`state` lifted so the feet are far above the ground, with optional speeds `qd`."""
    plant = state.plant
    q = plant.q.at[1].add(height)
    plant = eqx.tree_at(lambda p: (p.q, p.qd), plant, (q, plant.qd if qd is None else qd))
    return eqx.tree_at(lambda s: s.plant, state, plant)


SWING_SPEEDS = jnp.asarray([0.3, -0.2, 0.5, 2.0, -3.0, 1.5, -1.0, 2.5, -2.0])


def total_energy(params, trajectory):
    """Mechanical energy [J] along a trajectory (time axis first)."""
    return jax.vmap(lambda q, qd: sbbw_jax.body.mechanical_energy(params.body, q, qd))(
        trajectory.q, trajectory.qd)


def sigkill_after_checkpoint(script: str, folder, step: int, timeout_s: float = 240) -> list[int]:
    """Run `script` in a Python subprocess, SIGKILL it once `folder` holds a checkpoint of
    `step` or later, and return the checkpoint steps it left (it must still be running)."""
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    deadline = time.monotonic() + timeout_s
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if os.path.isdir(folder) and any(s >= step for s in CheckpointManager(folder).steps()):
                break
            time.sleep(0.02)
        assert proc.poll() is None, proc.stderr.read().decode()[-2000:]
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
        proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL
    return CheckpointManager(folder).steps()


ROOT = pathlib.Path(__file__).resolve().parents[1]
# `run_all.py --quick` in two halves of about equal time, one a test module, so that two
# pytest-xdist workers (pyproject's addopts) run them side by side.
WALKING_RESULTS = [f"P{i}" for i in range(1, 10)] + ["P12", "F1"]
PERTURBATION_RESULTS = ["P10", "P11", "P13", "P14", "P15"]


def run_all_quick(ids: list[str], tmp_path) -> None:
    """Run `experiments/run_all.py --quick --only IDS` in a subprocess and check that it showed
    its progress bar, wrote each id's result.json (no script raised) and a REPORT.md with each
    id's row, the parameter set and the command that regenerates it."""
    out, report = tmp_path / "out", tmp_path / "REPORT.md"
    proc = subprocess.run([sys.executable, str(ROOT / "experiments" / "run_all.py"), "--quick",
                           "--only", ",".join(ids), "--out", str(out), "--report", str(report)],
                          capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "run_all [" in proc.stderr  # the progress bar
    text = report.read_text()
    for exp_id in ids:
        data = json.loads((out / exp_id / "result.json").read_text())
        assert data["id"] == exp_id
        assert {"paper", "ours", "verdict", "params", "versions"} <= set(data)
        assert not data["verdict"].startswith("error"), data
        assert f"| {exp_id} |" in text
    assert "Parameter set:" in text
    assert f"--out {out.resolve()} --report {report.resolve()}`" in text  # not the defaults
