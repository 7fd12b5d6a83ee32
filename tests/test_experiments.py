"""End to end: `experiments/run_all.py --quick` writes every result.json and REPORT.md."""

import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_run_all_quick(tmp_path):
    out, report = tmp_path / "out", tmp_path / "REPORT.md"
    proc = subprocess.run([sys.executable, str(ROOT / "experiments" / "run_all.py"), "--quick",
                           "--out", str(out), "--report", str(report)],
                          capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "run_all [" in proc.stderr  # the progress bar
    text = report.read_text()
    ids = [f"P{i}" for i in range(1, 16)] + ["F1"]
    for exp_id in ids:
        data = json.loads((out / exp_id / "result.json").read_text())
        assert data["id"] == exp_id
        assert {"paper", "ours", "verdict", "params", "versions"} <= set(data)
        assert not data["verdict"].startswith("error"), data
        assert f"| {exp_id} |" in text
    assert "Parameter set:" in text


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
