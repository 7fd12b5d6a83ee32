"""An on-disk cache of compiled functions for the command-line tools (JAX's persistent cache).

XLA compiles a 10 s rollout in about 6 s and its reverse-mode gradient in about 50 s on a
2-core machine, and a new process compiles them again. JAX's persistent compilation cache
stores each executable that took over a second to compile (JAX's default threshold) on disk,
keyed by the program, the XLA flags and the JAX version, so a later run of the same command
loads it instead (the benchmark's "warm cache" row). Results are those of the compiled code,
bit for bit.

The folder is not size-bounded (JAX's eviction needs the `filelock` package); an executable
is 0.3-1 MB, and deleting the folder is safe. `sbbw`, `experiments/run_all.py`,
`fitting/fit_walk.py` and `fitting/reproduce_walk.py` call `enable()` (`sbbw bench`'s workers
drop the folder: they measure cold compiles); library users and other scripts set
`JAX_COMPILATION_CACHE_DIR` themselves (JAX reads it at import), or call `enable()`.
"""

import os
from pathlib import Path

import jax

ENV_SWITCH = "SBBW_JAX_CACHE"  # "0" leaves the cache off
ENV_DIR = "JAX_COMPILATION_CACHE_DIR"  # JAX's own setting; set, it names the folder


def default_dir() -> Path:
    """`$XDG_CACHE_HOME/sbbw_jax/xla`, or `~/.cache/sbbw_jax/xla`."""
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "sbbw_jax" / "xla"


def enable() -> str | None:
    """Store compiled functions in `JAX_COMPILATION_CACHE_DIR` (set to `default_dir()` when
    unset, so that subprocesses use the same folder), unless `SBBW_JAX_CACHE` is `0`.

    **Returns:** the folder, or None when the cache stays off.
    """
    if os.environ.get(ENV_SWITCH, "1") == "0":
        return None
    path = os.environ.setdefault(ENV_DIR, str(default_dir()))
    jax.config.update("jax_compilation_cache_dir", path)
    return path
