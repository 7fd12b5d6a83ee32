"""Parameter files: `ModelParams` as JSON, bit-exact, validated on load.

Layout: one object per parameter group of `ModelParams` (`body`, `joint_limits`, `muscles`,
...) mapping each field to a number or nested lists (arrays), a `config` object with the static
`Config` fields, and `format`. Floats are written by `json` with `repr`, the shortest text that
reads back to the same double, so save -> load is bit-exact at the loading dtype. Fields are
found from the Modules' dataclass fields and shapes from their jaxtyping annotations (a named
dimension such as `K` may take any size, the same within its group), so the format follows
`params.py` without a hand-written list. Values are then checked by `validate.check_params`.
"""

import dataclasses
import importlib.resources
import json
import math
import os
import typing

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .params import Config, ModelParams, paper_params
from .validate import check_params

FORMAT = "sbbw_jax.params/1"


def _fields(module_type, static: bool) -> list[dataclasses.Field]:
    """The dataclass fields of a Module type that are (or are not) static."""
    return [f for f in dataclasses.fields(module_type) if f.metadata.get("static", False) == static]


def _to_json(module) -> dict:
    """A Module's non-static fields as nested dicts and lists."""
    out = {}
    for f in _fields(type(module), static=False):
        value = getattr(module, f.name)
        out[f.name] = _to_json(value) if isinstance(value, eqx.Module) else np.asarray(
            value).tolist()
    return out


def _dumps(data: dict) -> str:
    """JSON text with one line per field of each group (arrays as inline nested lists)."""
    def inline(value):
        return json.dumps(value, allow_nan=False)

    def group(value):
        if not isinstance(value, dict):
            return inline(value)
        return "{\n" + ",\n".join(f"  {inline(k)}: {inline(v)}" for k, v in value.items()) + "\n }"

    return "{\n" + ",\n".join(f" {inline(k)}: {group(v)}" for k, v in data.items()) + "\n}\n"


def save_params(params: ModelParams, path: str | os.PathLike) -> None:
    """Write `params` (including its `Config`) to the JSON file `path`."""
    data = {"format": FORMAT,
            "config": {f.name: getattr(params.config, f.name) for f in dataclasses.fields(Config)},
            **_to_json(params)}
    with open(path, "w") as f:
        f.write(_dumps(data))


def _reject_unknown(data, allowed, where: str):
    """Raise unless `data` is an object whose keys are all in `allowed`."""
    if not isinstance(data, dict):
        raise ValueError(f"{where or 'file'}: expected an object with fields "
                         f"{', '.join(allowed)}")
    unknown = sorted(set(data) - set(allowed))
    if unknown:
        raise ValueError(f"{where}{'.' if where else ''}{unknown[0]}: unknown field; allowed "
                         f"here: {', '.join(allowed)}")


def _config_rule(f: dataclasses.Field):
    """(test, description) of the values a static `Config` field accepts."""
    if typing.get_origin(f.type) is typing.Literal:
        choices = typing.get_args(f.type)
        return (lambda v: v in choices), f"one of {', '.join(map(repr, choices))}"
    if f.type is bool:
        return (lambda v: isinstance(v, bool)), "true or false"
    if f.type is int:
        return (lambda v: type(v) is int and v >= 1), "an integer >= 1"
    return (lambda v: type(v) in (int, float) and math.isfinite(v) and v > 0), \
        "a finite number > 0"


def _config(data) -> Config:
    fields = dataclasses.fields(Config)
    _reject_unknown(data, [f.name for f in fields], "config")
    for f in fields:
        ok, allowed = _config_rule(f)
        if f.name not in data:
            raise ValueError(f"config.{f.name}: missing; expected {allowed}")
        if not ok(data[f.name]):
            raise ValueError(f"config.{f.name}: must be {allowed}, got {data[f.name]!r}")
    return Config(**data)


def _dims(annotation) -> list[str]:
    """The dimensions of a jaxtyping annotation: sizes ("4") or names ("K")."""
    return annotation.dim_str.split()


def _shape_text(dims: list[str]) -> str:
    return "(" + ", ".join(dims) + ("," if len(dims) == 1 else "") + ")"


def _array(value, dims: list[str], sizes: dict, where: str):
    """`value` as a float array of shape `dims`; binds named dimensions in `sizes`."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: must be a number or nested lists of numbers of shape "
                         f"{_shape_text(dims)}") from None
    if array.ndim != len(dims):
        raise ValueError(f"{where}: expected shape {_shape_text(dims)}, got {array.shape}")
    for dim, size in zip(dims, array.shape, strict=True):
        expected = int(dim) if dim.isdigit() else sizes.setdefault(dim, size)
        if size != expected:
            raise ValueError(f"{where}: expected shape {_shape_text(dims)} with {dim} = "
                             f"{expected}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{where}: values must be finite, got {value}")
    return array


def _is_module(annotation) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, eqx.Module)


def _from_json(module_type, data, config: Config, where: str):
    """Build `module_type` from its JSON object `data` (fields of `where`), checking each."""
    fields = _fields(module_type, static=False)
    _reject_unknown(data, [f.name for f in fields], where)
    sizes, values = {}, {}
    for f in fields:
        name = f"{where}.{f.name}" if where else f.name
        if f.name not in data:
            expected = (f"an object with fields "
                        f"{', '.join(g.name for g in _fields(f.type, static=False))}"
                        if _is_module(f.type) else f"shape {_shape_text(_dims(f.type))}")
            raise ValueError(f"{name}: missing; expected {expected}")
        if _is_module(f.type):
            values[f.name] = _from_json(f.type, data[f.name], config, name)
        else:
            array = _array(data[f.name], _dims(f.type), sizes, name)
            values[f.name] = jnp.asarray(array, dtype=jnp.result_type(float))
    if module_type is ModelParams:
        values["config"] = config
    return module_type(**values)


def shipped_sets() -> list[str]:
    """Names of the parameter sets shipped in `sbbw_jax/data/params/` (e.g. "walk")."""
    folder = importlib.resources.files("sbbw_jax") / "data" / "params"
    if not folder.is_dir():
        return []
    return sorted(f.name[:-5] for f in folder.iterdir() if f.name.endswith(".json"))


def default_params() -> ModelParams:
    """The shipped calibrated walking set "walk" if the package has one, else `paper_params()`."""
    return load_params("walk") if "walk" in shipped_sets() else paper_params()


def load_params(path: str | os.PathLike, config: Config | None = None) -> ModelParams:
    """Read a parameter file written by `save_params`, or a shipped set by name.

    **Arguments:**
    - `path`: a file path, the name of a shipped set (`shipped_sets()`, e.g. "walk"), or
      "paper" for `paper_params()`.
    - `config`: a `Config` to use instead of the file's `config` section (which is then
      optional).

    **Returns:** `ModelParams` with float leaves of JAX's default float dtype.

    **Raises:** `ValueError` naming the dotted field (e.g. `body.mass`) and what it allows, for
    an unknown or missing field, a wrong shape or type, a non-finite value, or a value out of
    its range (`validate.check_params`: masses, inertias, stiffnesses > 0, dampings >= 0, delays
    within `config.max_delay`, dt within its stability bound, ...).
    """
    if str(path) == "paper":
        return paper_params(config)
    if str(path) in shipped_sets():
        path = importlib.resources.files("sbbw_jax") / "data" / "params" / f"{path}.json"
    with open(path) as f:
        try:
            data = json.load(f)
        except json.JSONDecodeError as e:
            raise ValueError(f"{path}: not valid JSON ({e})") from None
    groups = [f.name for f in _fields(ModelParams, static=False)]
    _reject_unknown(data, ["format", "config", *groups], "")
    if data.get("format") != FORMAT:
        raise ValueError(f"format: must be {FORMAT!r}, got {data.get('format')!r}")
    if config is None:
        if "config" not in data:
            raise ValueError("config: missing (or pass config= to load_params)")
        config = _config(data["config"])
    params = _from_json(ModelParams, {g: data[g] for g in groups if g in data}, config, "")
    check_params(params)
    return params
