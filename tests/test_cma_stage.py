"""fitting/cma_stage.py: the unit-cube CMA-ES stage searches only its free coordinates."""

import json
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "fitting"))
import cma_stage  # noqa: E402


def test_only_the_free_coordinates_move_and_they_reach_the_minimum(tmp_path):
    """A quadratic bowl at 0.3 in every coordinate, searched over coordinates 0 and 2 of a
    4-d start at 0.5: the held ones stay 0.5 exactly (best point and saved mean), the free
    ones end near 0.3, and the history records every generation's best so far."""
    def evaluate(xs):
        return np.sum((np.asarray(xs) - 0.3) ** 2, axis=1)

    out = tmp_path / "best.npy"
    best = cma_stage.run(evaluate, np.full(4, 0.5), 0.1, 0, 40, out, population=8,
                         free=[0, 2], start_competes=False, save_mean=True)
    np.testing.assert_array_equal(best[[1, 3]], [0.5, 0.5])
    np.testing.assert_allclose(best[[0, 2]], 0.3, atol=0.02)
    np.testing.assert_array_equal(np.load(out), best)
    mean = np.load(out.with_suffix(".mean.npy"))
    np.testing.assert_array_equal(mean[[1, 3]], [0.5, 0.5])
    history = json.loads(out.with_suffix(".history.json").read_text())
    assert len(history) == 40
    assert history[-1]["best"] == evaluate(best[None])[0]
    assert all(a["best"] >= b["best"] for a, b in zip(history, history[1:]))


def test_the_command_line_passes_its_scale_to_the_search_and_refuses_one_past_1(tmp_path,
                                                                                 capsys):
    """`main`'s `--scale` reaches `search(base, out, scale)` (a start-up search's generations
    multiplier) and the exported knobs are the search's; a scale past 1 is refused by name."""
    seen = {}

    def search(base, out, scale):
        seen["scale"] = scale
        return np.full(3, 0.25)

    def export(base, u, out, ship):
        seen["u"], seen["ship"] = u, ship

    cma_stage.main("a search", str(tmp_path), search, export,
                   argv=["--params", "paper", "--out", str(tmp_path), "--scale", "0.05"])
    assert seen["scale"] == 0.05 and not seen["ship"]
    np.testing.assert_array_equal(seen["u"], np.full(3, 0.25))
    with pytest.raises(SystemExit):
        cma_stage.main("a search", str(tmp_path), search, export, argv=["--scale", "2"])
    assert "--scale must be in (0, 1], got 2.0" in capsys.readouterr().err
