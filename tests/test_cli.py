"""The `sbbw` command line: one real `walk` run, argument errors, the push drive."""

import json
import subprocess
import sys

import numpy as np
import pytest

import sbbw_jax as sj
from sbbw_jax.cli import main, push_drive
from sbbw_jax.metrics import PATHOLOGICAL_CRITERIA, gait_metrics
from sbbw_jax.param_io import save_params

SPEC_KEYS = {"speed_mps", "stance_fraction", "double_support_fraction", "cadence_steps_per_min",
             "step_length_m", "step_length_asymmetry", "cycles", "fell", "fall_time_s", "c_mt",
             "pathological_features"}


def test_walk_writes_the_output_contract(tmp_path, capsys):
    params = sj.paper_params()
    params_file = tmp_path / "params.json"
    save_params(params, params_file)
    out = tmp_path / "run"
    assert main(["walk", "--seconds", "1", "--f-pg", "1.1", "--params", str(params_file),
                 "--out", str(out)]) == 0
    assert {p.name for p in out.iterdir()} == {"metrics.json", "stick_figure.png",
                                               "joint_angles.png", "trajectory.npz"}
    for png in ("stick_figure.png", "joint_angles.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    metrics = json.loads((out / "metrics.json").read_text())
    assert SPEC_KEYS <= set(metrics)
    assert isinstance(metrics["fell"], bool)
    assert metrics["fall_time_s"] is None or 0 < metrics["fall_time_s"] < 1
    assert set(metrics["pathological_features"]) == set(PATHOLOGICAL_CRITERIA)
    assert all(v is None or isinstance(v, bool) for v in metrics["pathological_features"].values())
    assert metrics["settings"]["f_pg"] == pytest.approx(1.1)
    assert metrics["settings"]["params"] == str(params_file)

    trajectory = np.load(out / "trajectory.npz")
    assert trajectory["q"].shape == (2000, 9) and trajectory["t"][-1] == pytest.approx(1 - 5e-4)
    assert metrics.pop("settings")["seconds"] == 1.0
    assert gait_metrics(trajectory, params) == metrics  # trajectory.npz holds the whole run
    assert "travelled" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["walk", "--push-phase", "1.5"], "must be in [0, 1)"),
    (["walk", "--seconds", "-1"], "must be > 0"),
    (["walk", "--seconds", "1", "--push-newtons", "50"], "the push starts at t = 2.308 s"),
    (["walk", "--kind", "running"], "invalid choice"),
    (["jump"], "invalid choice"),
])
def test_bad_arguments_exit_with_a_message(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err


def test_bad_params_file_names_the_field(tmp_path, capsys):
    path = tmp_path / "bad.json"
    save_params(sj.paper_params(), path)
    data = json.loads(path.read_text())
    data["body"]["mass"] = [1.0, 2.0]
    path.write_text(json.dumps(data))
    with pytest.raises(SystemExit):
        main(["walk", "--params", str(path)])
    assert "body.mass: expected shape (4,)" in capsys.readouterr().err


def test_push_drive_timing():
    params = sj.paper_params()
    start = (3 + 0.25) / 1.3
    drive = push_drive(params, 4.0, -75.0, start)
    t = np.arange(8000) * params.config.dt
    force = np.asarray(drive.push_force)
    assert force.shape == (8000,) and np.asarray(drive.muscle_command).shape == (8000, 2, 9)
    assert np.all(force[(t >= start) & (t < start + 0.2)] == -75.0)
    assert np.count_nonzero(force) == 400  # 0.2 s at dt 0.5 ms


def test_help_and_module_entry_point():
    run = subprocess.run([sys.executable, "-m", "sbbw_jax", "walk", "--help"],
                         capture_output=True, text=True, check=True)
    assert "example:" in run.stdout and "sbbw walk --seconds" in run.stdout


def test_import_does_not_load_matplotlib():
    code = "import sys, sbbw_jax; sys.exit('matplotlib' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0
