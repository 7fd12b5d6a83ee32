"""Ship a fitted set into the package, recording what moved in `walk.changes.txt`."""

import dataclasses
import pathlib
import shutil

import equinox as eqx

import sbbw_jax
from sbbw_jax import fit, params

TARGET = pathlib.Path(sbbw_jax.__file__).parent / "data" / "params"
# A set's start-up: the standing schedule and initiation pulse that the standing-start searches
# (`search_standing.py`, `search_initiation.py`) find after the walking values, as dotted paths.
START_PATHS = tuple(f"standing.{f.name}" for f in dataclasses.fields(params.StandingParams)) + (
    "pattern.initiation_amplitude", "pattern.initiation_onset", "pattern.initiation_duration",
    "pattern.initiation_leg")


def with_start_up(set_params, start_from):
    """`set_params` with the standing schedule and initiation pulse (`START_PATHS`) of the set
    `start_from` (a set name or file); `set_params` itself where `start_from` is None."""
    if start_from is None:
        return set_params
    base = sbbw_jax.load_params(start_from)
    for path in START_PATHS:
        set_params = eqx.tree_at(lambda p, path=path: fit.resolve(p, path), set_params,
                                 fit.resolve(base, path))
    return set_params


def ship_set(params_json: pathlib.Path, section: str, name: str = "walk"):
    """Copy `params_json` to the package's `NAME.json` and put `section` (a paragraph whose
    first line names what it records) into `NAME.changes.txt` in place of the paragraph with
    the same first line, if any."""
    shutil.copy(params_json, TARGET / f"{name}.json")
    changes = TARGET / f"{name}.changes.txt"
    header = section.splitlines()[0]
    kept = [p for p in changes.read_text().strip("\n").split("\n\n")
            if p.splitlines() and p.splitlines()[0] != header]
    changes.write_text("\n\n".join(kept + [section.strip("\n")]) + "\n")
