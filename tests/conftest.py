"""Strict, float64 test environment shared by every test module.

Compiled executables are cached on disk for the session (JAX's persistent compilation cache,
in a fresh temporary folder unless JAX_COMPILATION_CACHE_DIR is set): tests and the scripts they
run in subprocesses build the same rollouts through different jitted wrappers, and XLA then
compiles each only once. The folder is removed at the end of the session.

The suite's time is mostly XLA compiling many short rollouts, and most of that is LLVM
optimizing the compiled loops (a reverse-mode rollout's loop is one large function). So the
suite compiles at LLVM's -O0 (`TEST_XLA_FLAGS`, added to XLA_FLAGS and so inherited by the
subprocesses the tests start): the same optimized HLO, so the same algorithms and loops, with
results equal up to roundoff. Compiles are 2.5-4x faster and runs 4-6x slower than at XLA's
default level, and the suite takes 2.4x less time (docs/notes/performance.md, session 15). Set
`--xla_backend_optimization_level` in XLA_FLAGS yourself to test at another level."""

import os
import shutil
import tempfile

TEST_XLA_FLAGS = "--xla_backend_optimization_level=0"
if "xla_backend_optimization_level" not in os.environ.get("XLA_FLAGS", ""):
    os.environ["XLA_FLAGS"] = f"{os.environ.get('XLA_FLAGS', '')} {TEST_XLA_FLAGS}".strip()

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)

import pytest  # noqa: E402

_OWN_CACHE = "JAX_COMPILATION_CACHE_DIR" not in os.environ
if _OWN_CACHE:  # inherited by the subprocesses the tests start
    os.environ["JAX_COMPILATION_CACHE_DIR"] = tempfile.mkdtemp(prefix="sbbw-jax-cache-")
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0.5")
jax.config.update("jax_compilation_cache_dir", os.environ["JAX_COMPILATION_CACHE_DIR"])
jax.config.update("jax_persistent_cache_min_compile_time_secs",
                  float(os.environ["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"]))


def pytest_collection_modifyitems(items):
    """Modules with a slow test first (stable otherwise), so that pytest-xdist starts its
    longest work units first and the two workers finish together (`--no-loadscope-reorder`
    in `pyproject.toml`: by default xdist reorders modules by their number of tests, which
    put the one-test `run_all` halves last)."""
    slow_modules = {item.module.__name__ for item in items
                    if item.get_closest_marker("slow") is not None}
    items.sort(key=lambda item: item.module.__name__ not in slow_modules)


def pytest_unconfigure(config):
    if _OWN_CACHE:
        shutil.rmtree(os.environ["JAX_COMPILATION_CACHE_DIR"], ignore_errors=True)

import sbbw_jax  # noqa: E402


@pytest.fixture(scope="session")
def params():
    """The paper's parameters, hard thresholds, dt 0.5 ms."""
    return sbbw_jax.paper_params()


@pytest.fixture(scope="session")
def smooth_params(params):
    """The paper's parameters with smooth thresholds (eps = 1)."""
    return sbbw_jax.with_config(params, hard=False)


@pytest.fixture(scope="session")
def passive_params(params):
    """Rigid bodies only: muscles, contact, joint stops and neural control off."""
    return sbbw_jax.with_config(params, muscles=False, contact=False, joint_limits=False,
                                neural=False)
