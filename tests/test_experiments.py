"""End to end: `experiments/run_all.py --quick` writes every result.json and REPORT.md."""

import json
import pathlib
import subprocess
import sys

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
