"""fitting/reproduce_walk.py: the chain from `paper_params()` resumes where it was cut off."""

import json
import pathlib
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fitting"))
import cma_stage  # noqa: E402
import reproduce_walk  # noqa: E402


def test_a_rerun_after_an_interruption_runs_only_the_searches_not_finished(tmp_path,
                                                                           monkeypatch):
    """Every CMA-ES stage of the chain (walking, standing and initiation searches) replaced by
    one that returns its start: cut off in `trunk-w50`, the rerun runs that search and the ones
    after it only, and the chain's set and summary come out as from an uninterrupted run."""
    ran, cut = [], {"trunk-w50.npy"}

    def run(evaluate, mean, sigma, seed, generations, path, **options):
        path = pathlib.Path(path)
        ran.append(str(path.relative_to(tmp_path)))
        np.save(path, mean)  # as cma_stage.run: the best point so far is on disk at once
        if path.name in cut:
            cut.clear()
            raise KeyboardInterrupt
        path.with_suffix(".history.json").write_text(json.dumps(
            [{"generation": 0, "wall_s": 0.0, "best": float(seed), "generation_min": 0.0}]))
        return np.asarray(mean, dtype=float)

    monkeypatch.setattr(cma_stage, "run", run)
    with pytest.raises(KeyboardInterrupt):
        reproduce_walk.main(["--out", str(tmp_path), "--scale", "0.01"])
    first = list(ran)
    assert first[-1] == "trunk-w50.npy" and not (tmp_path / "summary.json").exists()
    ran.clear()
    reproduce_walk.main(["--out", str(tmp_path), "--scale", "0.01"])
    after = [r.name for r in reproduce_walk.REFINEMENTS][2:]  # trunk-w50 and the rest
    assert [r for r in ran if "/" not in r] == [f"{name}.npy" for name in after]
    assert not set(ran) & set(first[:-1])
    summary = json.loads((tmp_path / "summary.json").read_text())
    names = [s["stage"] for s in summary["stages"]]
    assert names[:5] == ["stage1", "stage2", "stage3-quality", "stage6-humanlike",
                         "stage6-standing"]
    assert len(names) == len(set(names)) == 4 + 2 + len(reproduce_walk.REFINEMENTS) + 3
    assert (tmp_path / "walk.json").exists() and (tmp_path / "cost_curves.png").exists()
