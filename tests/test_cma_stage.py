"""fitting/cma_stage.py: the unit-cube CMA-ES stage searches only its free coordinates, and a
search cut off resumes from its checkpoint to the uninterrupted search's end."""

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


def _bowl(xs):
    """A tilted quadratic bowl, (costs, values): the values are logged as a diagnostic."""
    xs = np.asarray(xs)
    return np.sum((xs - 0.3) ** 2 * np.arange(1, xs.shape[1] + 1), axis=1), xs[:, 0]


class _Cut(Exception):
    pass


def _search(path, evaluate=_bowl, generations=12, seed=3):
    return cma_stage.run(evaluate, np.full(5, 0.6), 0.1, seed, generations, path, population=6,
                         free=[0, 1, 3, 4], diagnostic="x0", save_mean=True)


def _outputs(path):
    """Everything a search leaves but its wall times: best point, mean, per-generation costs."""
    history = json.loads(path.with_suffix(".history.json").read_text())
    return (np.load(path), np.load(path.with_suffix(".mean.npy")),
            [{k: v for k, v in h.items() if k != "wall_s"} for h in history])


def _assert_same(a, b):
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert a[2] == b[2]


def test_a_search_cut_off_resumes_to_the_uninterrupted_end(tmp_path, capsys):
    """Cut off in generation 6 (its evaluation raises), the rerun resumes after generation 5
    and ends with the uninterrupted search's best point, mean and every generation's costs,
    bit for bit; its wall times run on from the checkpoint's. A rerun of the finished search
    only re-evaluates its last generation and returns the same point."""
    whole = tmp_path / "whole.npy"
    best = _search(whole)
    calls = []

    def cut(xs):  # the start's batch, then generations 0-5; the 8th call is cut off
        calls.append(1)
        if len(calls) == 8:
            raise _Cut
        return _bowl(xs)

    part = tmp_path / "part.npy"
    with pytest.raises(_Cut):
        _search(part, cut)
    walls = [h["wall_s"] for h in json.loads(part.with_suffix(".history.json").read_text())]
    assert len(walls) == 6
    capsys.readouterr()
    np.testing.assert_array_equal(_search(part), best)
    assert "resuming after generation 5" in capsys.readouterr().err
    _assert_same(_outputs(part), _outputs(whole))
    resumed = [h["wall_s"] for h in json.loads(part.with_suffix(".history.json").read_text())]
    assert resumed[:6] == walls and all(b >= a for a, b in zip(resumed, resumed[1:]))
    np.testing.assert_array_equal(_search(part), best)
    _assert_same(_outputs(part), _outputs(whole))


def test_a_longer_rerun_goes_on_and_another_search_starts_afresh(tmp_path, capsys):
    """A finished 8-generation search rerun for 12 generations ends as an uninterrupted 12;
    the checkpoint is set aside (with a note) for another seed, a shorter search, or an
    evaluator whose costs have changed, each then ending as its own fresh search."""
    twelve = tmp_path / "twelve.npy"
    _search(twelve)
    path = tmp_path / "search.npy"
    _search(path, generations=8)
    _search(path)
    _assert_same(_outputs(path), _outputs(twelve))

    def steeper(xs):
        costs, values = _bowl(xs)
        return 2 * costs, values

    for kwargs, name in ((dict(seed=4), "seed"), (dict(generations=5), "shorter"),
                         (dict(evaluate=steeper), "steeper")):
        capsys.readouterr()
        _search(path, **kwargs)
        assert "starting afresh" in capsys.readouterr().err, name
        _search(tmp_path / f"{name}.npy", **kwargs)
        _assert_same(_outputs(path), _outputs(tmp_path / f"{name}.npy"))
        _search(path)  # back to the 12-generation search, from a fresh start
        _assert_same(_outputs(path), _outputs(twelve))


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
