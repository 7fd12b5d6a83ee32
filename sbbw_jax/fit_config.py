"""Fitting configs: a JSON file that says what to fit, against what, and how (`sbbw fit`).

A config is an object with the keys (all optional but `trainables` and `weights`):

- `start`: "paper" (`paper_params()`), a shipped set name ("walk") or a parameter file path.
- `smooth`: smooth thresholds (needed by the gradient method), default true.
- `method`: "gradient", "cmaes" or "compare" (both, with their cost curves).
- `trainables`: a list of `fit.Trainable` fields: `{"path": ..., "lower": ..., "upper": ...,
  "mask": ..., "scale": ...}`.
- `weights`: cost term -> weight (`costs.TERMS`); `targets`: `costs.Targets` keyword values.
- `curriculum`: `[[seconds, iterations], ...]`; `start_kind`: "walking" or "standing".
- `gradient`, `cmaes`: keyword options of `fit.fit_gradient` / `fit.fit_cmaes`.

`run_config` writes to its output folder, per method: `<method>_best_params.json` (a parameter
file), `<method>_changes.json` and `.txt` (every value that moved), `<method>_history.json`,
and with "compare" `comparison.json`; checkpoints and JSON-lines logs sit in `<method>/`.
"""

import importlib.resources
import json
import os

from . import costs, fit
from .checkpoint import dumps_json
from .param_io import load_params, save_params
from .params import paper_params, with_config
from .provenance import provenance

KEYS = {"start", "smooth", "method", "trainables", "weights", "targets", "curriculum",
        "start_kind", "gradient", "cmaes"}
METHODS = ("gradient", "cmaes", "compare")


def default_config_path():
    """The shipped example config (`sbbw_jax/data/fit_default.json`)."""
    return importlib.resources.files("sbbw_jax") / "data" / "fit_default.json"


def load_config(path) -> dict:
    """Read and check a config file; errors name the key and what it allows."""
    with open(path) as f:
        try:
            config = json.load(f)
        except json.JSONDecodeError as e:
            raise ValueError(f"{path}: not valid JSON ({e})") from None
    if not isinstance(config, dict):
        raise ValueError(f"{path}: a config must be a JSON object")
    unknown = sorted(set(config) - KEYS)
    if unknown:
        raise ValueError(f"{path}: unknown key {unknown[0]!r}; allowed: {', '.join(sorted(KEYS))}")
    for key in ("trainables", "weights"):
        if key not in config:
            raise ValueError(f"{path}: missing key {key!r}")
    if config.get("method", "gradient") not in METHODS:
        raise ValueError(f"{path}: method must be one of {METHODS}, got {config['method']!r}")
    unknown_terms = sorted(set(config["weights"]) - set(costs.TERMS))
    if unknown_terms:
        raise ValueError(f"{path}: weights: unknown cost term {unknown_terms[0]!r}; known: "
                         f"{', '.join(costs.TERMS)}")
    return config


def _start_params(config):
    start = config.get("start", "paper")
    params = paper_params() if start == "paper" else load_params(start)
    return with_config(params, hard=not config.get("smooth", True))


def run_config(config: dict, out: str, *, resume: bool = False, smoke: bool = False) -> dict:
    """Run the fit a config describes; returns method -> `fit.FitResult`.

    `smoke` replaces the curriculum by 2 iterations at 0.1 s (a check that it runs).
    """
    params = _start_params(config)
    trainables = [fit.Trainable(**spec) for spec in config["trainables"]]
    problem = fit.make_problem(params, trainables, config["weights"],
                               targets=costs.Targets(**config.get("targets", {})),
                               start=config.get("start_kind", "walking"))
    curriculum = [(0.1, 2)] if smoke else [tuple(c) for c in config.get("curriculum",
                                                                        [(0.5, 20)])]
    method = config.get("method", "gradient")
    os.makedirs(out, exist_ok=True)
    results = {}
    for name in ("gradient", "cmaes"):
        if method not in (name, "compare"):
            continue
        run = fit.fit_gradient if name == "gradient" else fit.fit_cmaes
        results[name] = run(problem, curriculum, checkpoint_dir=os.path.join(out, name),
                            resume=resume, log_path=os.path.join(out, f"{name}.jsonl"),
                            **config.get(name, {}))
    for name, result in results.items():
        path = lambda suffix: os.path.join(out, f"{name}_{suffix}")  # noqa: E731
        save_params(with_config(result.best_params, hard=True), path("best_params.json"))
        with open(path("changes.json"), "w") as f:
            f.write(dumps_json(result.changes))
        with open(path("changes.txt"), "w") as f:
            f.write(fit.format_changes(result.changes) + "\n")
        with open(path("history.json"), "w") as f:
            f.write(dumps_json({"provenance": provenance(), "history": result.history}))
    if len(results) == 2:
        curves = {k: {c: v.tolist() for c, v in r.cost_curve().items()}
                  for k, r in results.items()}
        with open(os.path.join(out, "comparison.json"), "w") as f:
            f.write(dumps_json(curves))
    return results
