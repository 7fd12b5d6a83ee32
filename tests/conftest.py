"""Strict, float64 test environment shared by every test module."""

import jax

jax.config.update("jax_enable_x64", True)

import pytest  # noqa: E402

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
