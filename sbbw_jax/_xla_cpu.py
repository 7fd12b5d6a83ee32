"""The XLA CPU compiler settings that make rollouts fast: compile their loops as one function.

XLA's CPU runtime runs each step of a `lax.scan` as a graph of about a hundred small kernels
("thunks"), dispatched one by one through a thread pool; for a step this small the dispatch,
not the arithmetic, is most of the time. XLA's small-while-loop hoisting pass instead compiles
a whole loop into a single function, but only for loops that access fewer bytes than
`xla_cpu_small_while_loop_byte_threshold` (default 1 kB) and contain no dot, convolution,
scatter, custom call or library (YNNPACK) fusion. Two flags make the model's rollouts such
loops:
- `FLAG` raises the threshold to `BYTE_THRESHOLD`: a single rollout runs about 1.9x faster
  (float64) and compiles faster (docs/notes/performance.md, v10);
- `REDUCTIONS_FLAG` keeps reductions out of YNNPACK, which XLA otherwise gives every reduction
  over more than a few hundred elements, as in a vmapped batch. With the einsums and delay-line
  pushes in their loop-friendly forms under `vmap` (`_numerics.einsum`, `delays._set_row`), a
  batch of rollouts is then one function too: 1.2-1.3x the default runtime's env-steps/s in
  float32, about the same in float64 (v11).
Reverse-mode passes keep their dots and scatters and stay in the default runtime.

The settings are XLA flags, read once when JAX creates its CPU backend, so they are added to
`XLA_FLAGS` when `sbbw_jax` is imported, unless:
- the environment variable `SBBW_JAX_XLA_CPU` is `0` (leave `XLA_FLAGS` alone), or
- `XLA_FLAGS` already sets `--xla_backend_extra_options` or the YNN option (the user's own
  values stand), or
- JAX's backends already exist (the flags would be ignored; `hoisting_enabled()` says so).

They change no result beyond floating-point roundoff (the loop's code comes from another
emitter): the shipped walk, float64, differs by 1e-15 in q after 1 s and 1.5e-10 after 10 s
(the gait amplifies roundoff about e-fold per second; both runs walk the 30 s). A batch's
members may differ from the same rollouts run alone, or in another batch size, by roundoff
(vector and scalar paths of the compiled loop contract to FMAs differently).
"""

import os

BYTE_THRESHOLD = 100_000_000  # bytes a loop may access and still be compiled as one function
_OPTION = "xla_cpu_small_while_loop_byte_threshold"
FLAG = f"--xla_backend_extra_options={_OPTION}={BYTE_THRESHOLD}"
# XLA hands reductions over more than a few hundred elements (a vmapped batch's) to YNNPACK
# as library fusions, which, like custom calls, keep a loop from being compiled as one function.
_YNN_OPTION = "xla_cpu_experimental_ynn_fusion_type"
REDUCTIONS_FLAG = f"--{_YNN_OPTION}=-reduce"


def _backends_exist() -> bool:
    try:
        from jax._src import xla_bridge
    except ImportError:  # pragma: no cover - layout of a future JAX
        return False
    return bool(getattr(xla_bridge, "backends_are_initialized", lambda: False)())


def _add_flag(flag: str, *already_set_by: str) -> None:
    """Append `flag` to `XLA_FLAGS`, unless `SBBW_JAX_XLA_CPU` is 0, `XLA_FLAGS` already
    contains any of `already_set_by` (the user's own settings stand), or JAX has read them."""
    flags = os.environ.get("XLA_FLAGS", "")
    if (os.environ.get("SBBW_JAX_XLA_CPU", "1") == "0"
            or any(option in flags for option in already_set_by) or _backends_exist()):
        return
    os.environ["XLA_FLAGS"] = f"{flags} {flag}".strip()


def apply() -> None:
    """Add the flags to `XLA_FLAGS` where that still has an effect (see the module docstring)."""
    _add_flag(f"{FLAG} {REDUCTIONS_FLAG}", "xla_backend_extra_options", _YNN_OPTION)


def use_every_core() -> None:
    """Let JAX see one CPU device per core (`--xla_force_host_platform_device_count`), so a
    batch sharded over the devices runs on every core (the benchmark's split batches: 1.5-2.1x
    one device on 2 cores, docs/notes/performance.md, v10). For batch commands only
    (`sbbw sweep`), on machines with more than one core; the same exceptions as `apply`."""
    cores = os.cpu_count() or 1
    if cores > 1:
        _add_flag(f"--xla_force_host_platform_device_count={cores}",
                  "xla_force_host_platform_device_count")


def hoisting_enabled() -> bool:
    """Whether this process's XLA compiles small loops as one function (the flag is set)."""
    return _OPTION in os.environ.get("XLA_FLAGS", "")
