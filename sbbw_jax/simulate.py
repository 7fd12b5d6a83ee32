"""Rollouts: `lax.scan` of `step`, checkpointed in chunks so reverse-mode memory stays bounded."""

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu

from .params import ModelParams
from .state import ModelState
from .step import Drive, StepOutput, step
from .validate import check_drive, check_params, check_seconds, check_state, mark_invalid


def n_steps_for(params: ModelParams, seconds: float) -> int:
    """Number of steps covering `seconds` at `params.config.dt`."""
    if seconds <= 0:
        raise ValueError(f"seconds must be > 0, got {seconds}")
    return int(round(seconds / params.config.dt))


def drive_sequence(drive: Drive | None, n_steps: int, dtype) -> Drive:
    """A `Drive` with a leading time axis of length `n_steps` (constants are broadcast)."""
    drive = Drive() if drive is None else drive
    push = jnp.asarray(drive.push_force, dtype)
    command = jnp.asarray(drive.muscle_command, dtype)
    if push.ndim == 0:
        push = jnp.broadcast_to(push, (n_steps,))
    if command.ndim < 3:
        command = jnp.broadcast_to(command, (n_steps, 2, 9))
    if push.shape != (n_steps,) or command.shape != (n_steps, 2, 9):
        raise ValueError(f"Drive with a time axis must have push_force ({n_steps},) and "
                         f"muscle_command ({n_steps}, 2, 9); got {push.shape} and "
                         f"{command.shape}")
    return Drive(push_force=push, muscle_command=command)


def is_checkpointed(params: ModelParams, n_steps: int) -> bool:
    """Whether `rollout` runs `n_steps` in `jax.checkpoint` chunks (more than one chunk's
    worth of steps); a single chunk would store the same intermediates and compute them twice."""
    return n_steps > params.config.checkpoint_every


def rollout(params: ModelParams, state: ModelState, drive: Drive, n_steps: int):
    """Scan `step` over `drive` (leading axis `n_steps`): returns (final state, outputs).

    A rollout longer than `Config.checkpoint_every` steps runs in chunks of that many steps
    under `jax.checkpoint`, so its gradient stores one state per chunk and one chunk's
    intermediates instead of every step's; a shorter one is a plain scan. Like
    `step`, it does not look at the parameters' values: for traced ones, start from
    `validate.mark_invalid(params, state)` (as `simulate` does).
    """
    def body(s, d):
        return step(params, s, d)

    if not is_checkpointed(params, n_steps):
        return jax.lax.scan(body, state, drive)
    chunk = params.config.checkpoint_every
    n_chunks, remainder = divmod(n_steps, chunk)

    @jax.checkpoint
    def run_chunk(s, d):
        return jax.lax.scan(body, s, d)

    main = jtu.tree_map(lambda x: x[: n_chunks * chunk].reshape(n_chunks, chunk, *x.shape[1:]),
                        drive)
    state, outputs = jax.lax.scan(run_chunk, state, main)
    outputs = jtu.tree_map(lambda x: x.reshape(n_chunks * chunk, *x.shape[2:]), outputs)
    if remainder:
        rest = jtu.tree_map(lambda x: x[n_chunks * chunk:], drive)
        state, tail = jax.lax.scan(body, state, rest)
        outputs = jtu.tree_map(lambda a, b: jnp.concatenate([a, b]), outputs, tail)
    return state, outputs


@eqx.filter_jit
def _simulate(params, state, seconds, drive):
    n = n_steps_for(params, seconds)
    return rollout(params, mark_invalid(params, state), drive_sequence(drive, n, state.t.dtype),
                   n)[1]


def _strongly_typed(tree):
    """Arrays without JAX's weak type, so `jnp.asarray(1.0)` edits do not trigger recompiles."""
    return jtu.tree_map(lambda x: jnp.asarray(x, dtype=x.dtype)
                        if isinstance(x, jax.Array) and x.weak_type else x, tree)


def simulate(params: ModelParams, state: ModelState, seconds: float,
             drive: Drive | None = None) -> StepOutput:
    """Roll the model out for `seconds` (static) from `state`; jitted, compiled once per
    `Config`, `seconds` and array shapes.

    **Arguments:**
    - `drive`: None, a constant `Drive`, or a `Drive` whose leaves have a leading time axis of
      `n_steps_for(params, seconds)` steps.

    **Returns:** the trajectory, a `StepOutput` whose leaves have time as leading axis. Under
    `jax.vmap` over parameters, a member whose values break a rule (`validate.params_valid`)
    has status "invalid" (`STATUS_INVALID`) from the first output and stays at `state`.
    """
    check_params(params)
    check_seconds(params, seconds)
    check_state(params, state)
    check_drive(params, drive, n_steps_for(params, seconds))
    return _simulate(_strongly_typed(params), _strongly_typed(state), seconds,
                     _strongly_typed(drive))
