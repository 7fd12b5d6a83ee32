"""Crash-safe checkpoints: atomic write-then-rename, content checksum, fallback on corruption.

File layout (`.ckpt`): the magic `SBBWCKPT1\\n`, three little-endian uint64 (length of the meta
JSON, length of the array payload) and the 32-byte SHA-256 of meta + payload, then the meta JSON
(UTF-8) and the arrays as an `.npz` (no pickles: loading never runs code). A file is written to
a temporary name in the same folder, flushed and fsync'ed, then renamed over the final name, so
a reader sees a whole old file or a whole new one. A killed writer leaves only a stale temporary
file (ignored and cleaned up). On load, a wrong magic, a short or long file, a checksum mismatch
or an unreadable payload raise `CheckpointError` with the reason; `CheckpointManager.latest`
then falls back to the previous checkpoint and reports the one it refused.

JSON floats are written with `repr`, so Python floats round-trip exactly; arrays keep their
dtype and bits. `cma_state` and `restore_cma` write a `cmaes.CMA` search (its RNG included) as
such arrays and meta and read it back, so a resumed search asks the same points.
"""

import dataclasses
import hashlib
import io
import json
import os
import re
import struct
from collections.abc import Mapping

import numpy as np

MAGIC = b"SBBWCKPT1\n"
_HEADER = struct.Struct("<QQ32s")
_NAME = re.compile(r"^ckpt-(\d{9})\.ckpt$")


class CheckpointError(ValueError):
    """A checkpoint file that is truncated, corrupted or not a checkpoint."""


@dataclasses.dataclass(frozen=True)
class Checkpoint:
    """A loaded checkpoint: `arrays` (name -> np.ndarray), `meta` (JSON data), `path`."""

    arrays: dict
    meta: dict
    path: str


def _json_safe(x):
    """`x` with non-finite floats as None and numpy scalars as Python numbers."""
    if isinstance(x, Mapping):
        return {str(k): _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer, int)):
        return int(x)
    if isinstance(x, (np.floating, float)):
        return float(x) if np.isfinite(x) else None
    if isinstance(x, np.ndarray) and x.ndim == 0:
        return _json_safe(x.item())
    return x


def dumps_json(x) -> str:
    """Strict JSON text of `x` (non-finite floats as null)."""
    return json.dumps(_json_safe(x), allow_nan=False)


def hash_arrays(h, arrays) -> None:
    """Feed each array's dtype, shape and bytes to `h` (a `hashlib` hash), in order: the
    value part of a run's fingerprint (a checkpoint is resumed only by the same run)."""
    for x in arrays:
        a = np.asarray(x)
        h.update(str(a.dtype).encode() + str(a.shape).encode() + a.tobytes())


def save_checkpoint(path: str | os.PathLike, arrays: Mapping[str, np.ndarray],
                    meta: Mapping) -> None:
    """Write a checkpoint atomically (temporary file, fsync, rename).

    **Arguments:**
    - `arrays`: name -> array (any numeric dtype; bit-exact on reload).
    - `meta`: JSON-serializable data (non-finite floats become null).
    """
    path = os.fspath(path)
    meta_bytes = dumps_json(meta).encode()
    buffer = io.BytesIO()
    np.savez(buffer, **{k: np.asarray(v) for k, v in arrays.items()})
    payload = buffer.getvalue()
    digest = hashlib.sha256(meta_bytes + payload).digest()
    directory = os.path.dirname(os.path.abspath(path))
    tmp = os.path.join(directory, f".{os.path.basename(path)}.tmp.{os.getpid()}")
    with open(tmp, "wb") as f:
        f.write(MAGIC + _HEADER.pack(len(meta_bytes), len(payload), digest))
        f.write(meta_bytes)
        f.write(payload)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    try:  # make the rename itself durable
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError:
        pass


def load_checkpoint(path: str | os.PathLike) -> Checkpoint:
    """Read and verify a checkpoint.

    **Raises:** `CheckpointError` saying why the file is refused (not a checkpoint, truncated,
    checksum mismatch, unreadable payload); `FileNotFoundError` if it does not exist.
    """
    path = os.fspath(path)
    with open(path, "rb") as f:
        data = f.read()
    head = len(MAGIC) + _HEADER.size
    if not data.startswith(MAGIC):
        raise CheckpointError(f"{path}: not an sbbw_jax checkpoint (bad magic)")
    if len(data) < head:
        raise CheckpointError(f"{path}: truncated ({len(data)} bytes, header incomplete)")
    n_meta, n_payload, digest = _HEADER.unpack(data[len(MAGIC):head])
    if len(data) != head + n_meta + n_payload:
        raise CheckpointError(f"{path}: truncated or padded ({len(data)} bytes, expected "
                              f"{head + n_meta + n_payload})")
    body = data[head:]
    if hashlib.sha256(body).digest() != digest:
        raise CheckpointError(f"{path}: checksum mismatch (corrupted content)")
    try:
        meta = json.loads(body[:n_meta].decode())
        with np.load(io.BytesIO(body[n_meta:]), allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    except Exception as e:  # checksum passed, so this is a writer bug, still refuse it
        raise CheckpointError(f"{path}: unreadable payload ({e})") from None
    return Checkpoint(arrays=arrays, meta=meta, path=path)


class CheckpointManager:
    """Numbered checkpoints `ckpt-<step>.ckpt` in a folder, keeping the newest `keep`.

    **Arguments:**
    - `directory`: created if missing. `keep`: how many checkpoints to keep (>= 2 so that a
      corrupted newest one has a predecessor to fall back to).
    """

    def __init__(self, directory: str | os.PathLike, keep: int = 3):
        if keep < 1:
            raise ValueError(f"keep must be >= 1, got {keep}")
        self.directory = os.fspath(directory)
        self.keep = keep
        os.makedirs(self.directory, exist_ok=True)

    def path(self, step: int) -> str:
        return os.path.join(self.directory, f"ckpt-{step:09d}.ckpt")

    def steps(self) -> list[int]:
        """Steps of the checkpoint files present, oldest first."""
        found = [_NAME.match(name) for name in os.listdir(self.directory)]
        return sorted(int(m.group(1)) for m in found if m)

    def save(self, step: int, arrays: Mapping[str, np.ndarray], meta: Mapping) -> str:
        """Write checkpoint `step`, then delete stale temporary files and old checkpoints."""
        path = self.path(step)
        save_checkpoint(path, arrays, meta)
        for name in os.listdir(self.directory):
            if name.startswith(".ckpt-") and ".tmp." in name:
                pid = name.rsplit(".", 1)[-1]
                if pid != str(os.getpid()):
                    try:
                        os.remove(os.path.join(self.directory, name))
                    except OSError:
                        pass
        for old in self.steps()[:-self.keep]:
            try:
                os.remove(self.path(old))
            except OSError:
                pass
        return path

    def latest(self) -> tuple[Checkpoint | None, list[str]]:
        """The newest valid checkpoint (None if the folder has none) and the refusal messages
        of newer files that failed verification.

        **Raises:** `CheckpointError` if checkpoint files exist but every one is refused.
        """
        refused = []
        for step in reversed(self.steps()):
            try:
                return load_checkpoint(self.path(step)), refused
            except (CheckpointError, OSError) as e:
                refused.append(str(e))
        if refused:
            raise CheckpointError("no valid checkpoint in " + self.directory + "; refused: "
                                  + "; ".join(refused))
        return None, refused


def open_manager(directory: str | os.PathLike | None, keep: int, resume: bool,
                 run: str) -> CheckpointManager | None:
    """The `CheckpointManager` of a run's checkpoint folder, or None without a folder.

    **Raises:** `ValueError` if `resume` is set without a folder, or if the folder already
    holds checkpoints and `resume` is not set (a new `run`, e.g. "fit", would overwrite them).
    """
    if resume and directory is None:
        raise ValueError("resume=True needs checkpoint_dir")
    if directory is None:
        return None
    manager = CheckpointManager(directory, keep)
    if not resume and manager.steps():
        raise ValueError(f"{os.fspath(directory)} already holds checkpoints; pass resume=True "
                         f"to continue that {run}, or use an empty folder")
    return manager


def cma_state(cma) -> tuple[dict, dict]:
    """A `cmaes.CMA`'s full state (attributes and RNG) as (arrays, JSON meta), exactly.

    Pickling is avoided: `CMA.__getstate__` drops the RNG (a resumed run would differ) and
    loading pickles runs code.
    """
    arrays, scalars = {}, {}
    for name, value in vars(cma).items():
        if isinstance(value, np.random.RandomState):
            kind, keys, pos, has_gauss, cached = value.get_state()
            arrays["cma_rng_keys"] = keys
            scalars[name] = ["rng", [kind, int(pos), int(has_gauss), float(cached)]]
        elif isinstance(value, np.ndarray):
            arrays[f"cma_{name}"] = value
            scalars[name] = ["array", None]
        elif value is None:
            scalars[name] = ["none", None]
        elif isinstance(value, (bool, np.bool_)):
            scalars[name] = ["bool", bool(value)]
        elif isinstance(value, (int, np.integer)):
            scalars[name] = ["int", int(value)]
        elif isinstance(value, np.float64):
            scalars[name] = ["float64", repr(float(value))]
        elif isinstance(value, float):
            scalars[name] = ["float", repr(value)]
        else:
            raise TypeError(f"cannot checkpoint CMA attribute {name} of type {type(value)}")
    return arrays, scalars


def restore_cma(arrays: dict, scalars: dict):
    """The `cmaes.CMA` that `cma_state` wrote as (arrays, scalars), bit for bit."""
    from cmaes import CMA

    cma = CMA.__new__(CMA)
    state = {}
    for name, (kind, value) in scalars.items():
        if kind == "rng":
            rng = np.random.RandomState()
            rng.set_state((value[0], arrays["cma_rng_keys"], value[1], value[2], value[3]))
            state[name] = rng
        elif kind == "array":
            state[name] = np.array(arrays[f"cma_{name}"])
        elif kind == "none":
            state[name] = None
        elif kind == "bool":
            state[name] = value
        elif kind == "int":
            state[name] = int(value)
        elif kind == "float64":
            state[name] = np.float64(float(value))
        else:
            state[name] = float(value)
    cma.__dict__.update(state)
    return cma
