"""Ship a fitted set into the package, recording what moved in `walk.changes.txt`."""

import pathlib
import shutil

import sbbw_jax

TARGET = pathlib.Path(sbbw_jax.__file__).parent / "data" / "params"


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
