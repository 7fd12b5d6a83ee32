"""The command-line tools' on-disk cache of compiled functions (`sbbw_jax.compile_cache`)."""

import os

import jax
import pytest

from sbbw_jax import compile_cache


@pytest.fixture
def jax_cache_dir():
    """This process's JAX cache folder, restored after the test."""
    before = jax.config.jax_compilation_cache_dir
    yield before
    jax.config.update("jax_compilation_cache_dir", before)


def test_enable_uses_the_folder_in_the_environment(monkeypatch, tmp_path, jax_cache_dir):
    """A folder named by JAX_COMPILATION_CACHE_DIR (as the suite's, or a user's) is kept."""
    monkeypatch.setenv(compile_cache.ENV_DIR, str(tmp_path / "mine"))
    assert compile_cache.enable() == str(tmp_path / "mine")
    assert jax.config.jax_compilation_cache_dir == str(tmp_path / "mine")


def test_enable_defaults_to_the_user_cache_folder_and_exports_it(monkeypatch, tmp_path,
                                                                 jax_cache_dir):
    """Unset, the folder is $XDG_CACHE_HOME/sbbw_jax/xla, written to the environment so that
    subprocesses (`sbbw reproduce` runs run_all in one) share it."""
    monkeypatch.delenv(compile_cache.ENV_DIR)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    path = compile_cache.enable()
    assert path == str(tmp_path / "sbbw_jax" / "xla")
    assert jax.config.jax_compilation_cache_dir == path
    assert os.environ[compile_cache.ENV_DIR] == path


def test_switched_off_it_leaves_jax_alone(monkeypatch, tmp_path, jax_cache_dir):
    monkeypatch.setenv(compile_cache.ENV_SWITCH, "0")
    monkeypatch.setenv(compile_cache.ENV_DIR, str(tmp_path / "unused"))
    assert compile_cache.enable() is None
    assert jax.config.jax_compilation_cache_dir == jax_cache_dir
