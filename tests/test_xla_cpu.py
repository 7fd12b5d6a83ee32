"""The XLA CPU setting that compiles a rollout's loop as one function (`sbbw_jax._xla_cpu`)."""

import os

import equinox as eqx
import jax
import jax.numpy as jnp

import sbbw_jax
from sbbw_jax import _xla_cpu
from sbbw_jax.simulate import drive_sequence, rollout


def test_this_process_compiles_the_rollout_loop_as_one_function(params):
    """Importing sbbw_jax set the flag, and this jaxlib honours it: the scan is hoisted."""
    assert _xla_cpu.hoisting_enabled()
    state = sbbw_jax.initial_state(params)
    n = 8
    drive = drive_sequence(None, n, state.t.dtype)
    text = jax.jit(lambda s: rollout(params, s, drive, n)[0].plant.q).lower(state).compile() \
        .as_text()
    assert "xla_cpu_small_call" in text


def test_a_vmapped_batch_of_rollouts_is_compiled_as_one_function_too(params):
    """No dot, scatter or library reduction in the batched loop: the einsums and the delay
    pushes take their loop-friendly forms under vmap (`_numerics.einsum`, `delays._set_row`)."""
    state = sbbw_jax.initial_state(params)
    n = 8
    drive = drive_sequence(None, n, state.t.dtype)
    states = jax.vmap(lambda e: jax.tree.map(lambda x: x, state))(jnp.arange(512))
    text = jax.jit(jax.vmap(lambda s: rollout(params, s, drive, n)[0].plant.q)).lower(states) \
        .compile().as_text()
    assert "xla_cpu_small_call" in text


def test_apply_adds_the_flags_once(monkeypatch):
    monkeypatch.setattr(_xla_cpu, "_backends_exist", lambda: False)
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_enable_fast_math=false")
    monkeypatch.delenv("SBBW_JAX_XLA_CPU", raising=False)
    _xla_cpu.apply()
    _xla_cpu.apply()
    assert os.environ["XLA_FLAGS"] == ("--xla_cpu_enable_fast_math=false "
                                       f"{_xla_cpu.FLAG} {_xla_cpu.REDUCTIONS_FLAG}")


def test_apply_leaves_xla_flags_alone_when_asked_or_when_too_late(monkeypatch):
    monkeypatch.setattr(_xla_cpu, "_backends_exist", lambda: False)
    monkeypatch.setenv("XLA_FLAGS", "")
    monkeypatch.setenv("SBBW_JAX_XLA_CPU", "0")
    _xla_cpu.apply()
    assert os.environ["XLA_FLAGS"] == ""

    monkeypatch.delenv("SBBW_JAX_XLA_CPU")
    own = "--xla_backend_extra_options=xla_cpu_small_while_loop_byte_threshold=5"
    monkeypatch.setenv("XLA_FLAGS", own)  # the user's own extra options stand
    _xla_cpu.apply()
    assert os.environ["XLA_FLAGS"] == own

    monkeypatch.setenv("XLA_FLAGS", "")
    monkeypatch.setattr(_xla_cpu, "_backends_exist", lambda: True)  # JAX already read the flags
    _xla_cpu.apply()
    assert os.environ["XLA_FLAGS"] == ""
    assert not _xla_cpu.hoisting_enabled()


def test_backends_exist_in_a_process_that_has_computed():
    jnp.zeros(1).block_until_ready()
    assert _xla_cpu._backends_exist()


def test_use_every_core_asks_for_one_cpu_device_per_core(monkeypatch):
    monkeypatch.setattr(_xla_cpu, "_backends_exist", lambda: False)
    monkeypatch.setattr(os, "cpu_count", lambda: 4)
    monkeypatch.delenv("SBBW_JAX_XLA_CPU", raising=False)
    monkeypatch.setenv("XLA_FLAGS", "--a=1")
    _xla_cpu.use_every_core()
    _xla_cpu.use_every_core()
    assert os.environ["XLA_FLAGS"] == "--a=1 --xla_force_host_platform_device_count=4"
    monkeypatch.setenv("XLA_FLAGS", "--xla_force_host_platform_device_count=3")
    _xla_cpu.use_every_core()
    assert os.environ["XLA_FLAGS"] == "--xla_force_host_platform_device_count=3"
    monkeypatch.setattr(os, "cpu_count", lambda: 1)
    monkeypatch.setenv("XLA_FLAGS", "")
    _xla_cpu.use_every_core()
    assert os.environ["XLA_FLAGS"] == ""


def test_a_tangent_rollout_is_compiled_as_one_function(params):
    """`jax.jvp` of a rollout has no dot in its loop (the Floquet products' path): the einsums'
    tangents are products and sums (`_numerics.einsum`)."""
    state = sbbw_jax.initial_state(params)
    n = 8
    drive = drive_sequence(None, n, state.t.dtype)

    def tangent(qd):
        def final_q(v):
            s = eqx.tree_at(lambda s: s.plant.qd, state, v)
            return rollout(params, s, drive, n)[0].plant.q
        return jax.jvp(final_q, (qd,), (jnp.ones_like(qd),))[1]

    text = jax.jit(tangent).lower(state.plant.qd).compile().as_text()
    assert "xla_cpu_small_call" in text
