"""Fitting configs (`sbbw fit`): validation and one smoke run through the CLI."""

import json

import pytest

from sbbw_jax import cli, fit_config
from sbbw_jax.param_io import load_params

BASE = {"trainables": [{"path": "pattern.intensity", "lower": 0.5, "upper": 2.0},
                       {"path": "cerebellum.gk", "lower": 0.0}],
        "weights": {"upright": 1.0, "staying_up": 1.0}}


def _write(tmp_path, config):
    path = tmp_path / "config.json"
    path.write_text(json.dumps(config))
    return path


@pytest.mark.parametrize("change, message", [
    ({"learning_rate": 1}, "unknown key 'learning_rate'"),
    ({"method": "annealing"}, "method must be one of"),
    ({"weights": {"beauty": 1.0}}, "unknown cost term 'beauty'"),
])
def test_bad_configs_are_refused(tmp_path, change, message):
    with pytest.raises(ValueError, match=message):
        fit_config.load_config(_write(tmp_path, {**BASE, **change}))


def test_missing_key_is_refused(tmp_path):
    with pytest.raises(ValueError, match="missing key 'weights'"):
        fit_config.load_config(_write(tmp_path, {"trainables": BASE["trainables"]}))


def test_shipped_default_config_is_valid():
    config = fit_config.load_config(fit_config.default_config_path())
    assert config["method"] in fit_config.METHODS and config["trainables"]


def test_sbbw_fit_smoke_writes_a_loadable_parameter_file(tmp_path):
    config = {**BASE, "smooth": False, "method": "cmaes",
              "cmaes": {"population_size": 4, "sigma0": 0.1}}
    path = _write(tmp_path, config)
    out = tmp_path / "out"
    assert cli.main(["fit", "--config", str(path), "--out", str(out), "--smoke"]) == 0
    params = load_params(out / "cmaes_best_params.json")
    assert params.config.hard
    history = json.loads((out / "cmaes_history.json").read_text())
    assert len(history["history"]) == 2 and "jax" in history["provenance"]
