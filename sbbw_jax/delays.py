"""Ring-buffer delay lines for neural transmission delays.

The buffer length is static (from `Config.max_delay / dt`); the delay values are parameters.
A read at a delay of d steps linearly interpolates between the taps floor(d) and floor(d) + 1,
so it is exact at integer delays and differentiable in the delay. Push before reading: a delay
of 0 returns the sample just pushed.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.custom_batching import custom_vmap
from jaxtyping import Array, Float, Int


class DelayLine(eqx.Module):
    """A ring buffer of `n_taps` samples of `n_channels` signals."""

    buffer: Float[Array, "n_taps n_channels"]
    head: Int[Array, ""]  # index of the newest sample


def delay_line(n_taps: int, initial: Float[Array, " n_channels"]) -> DelayLine:
    """A delay line whose whole history equals `initial` (a signal constant before t = 0)."""
    return DelayLine(jnp.tile(initial, (n_taps, 1)), jnp.zeros((), jnp.int32))


def push(line: DelayLine, sample: Float[Array, " n_channels"]) -> DelayLine:
    """Append the newest sample, overwriting the oldest."""
    n_taps = line.buffer.shape[0]
    head = (line.head + 1) % n_taps
    return DelayLine(_set_row(line.buffer, head, sample), head)


def read(line: DelayLine, delay_steps: Float[Array, " n_channels"]) -> Float[Array, " n_channels"]:
    """Each channel's value `delay_steps` steps ago (fractional steps interpolate linearly)."""
    n_taps = line.buffer.shape[0]
    whole = jnp.floor(delay_steps)
    frac = delay_steps - whole
    newer = (line.head - whole.astype(jnp.int32)) % n_taps
    older = (newer - 1) % n_taps
    channels = jnp.arange(line.buffer.shape[1])
    return (1 - frac) * line.buffer[newer, channels] + frac * line.buffer[older, channels]


# The pair below lets a step read its delayed signals and commit its push separately, so that a
# step that must not advance (a frozen, fallen trajectory) leaves the buffer alone by writing one
# row, instead of selecting between two whole buffers, and no buffer is copied for the reads
# (see docs/notes/performance.md).


def read_pushed(line: DelayLine, sample: Float[Array, " n_channels"],
                delay_steps: Float[Array, " n"], channels=None) -> Float[Array, " n"]:
    """`read(push(line, sample), delay_steps)`, read from `line` itself (no updated buffer).

    `channels` (static ints, default every channel in order) picks which channel each
    entry of `delay_steps` reads; a channel may appear more than once (at other delays).
    """
    n_taps = line.buffer.shape[0]
    whole = jnp.floor(delay_steps)
    frac = delay_steps - whole
    lag = whole.astype(jnp.int32)
    every = channels is None
    channels = np.arange(line.buffer.shape[1]) if every else np.asarray(channels)

    # Static picks and one-element slices, not gathers: their transposes are pads and slice
    # updates, not scatter-adds, so reverse mode's loop is compiled as one function too
    # (docs/notes/performance.md, session 14). Every channel in order reads the sample itself:
    # picked one by one, a batch would evaluate each channel in a kernel of its own (session 22).
    picked = sample if every else jnp.stack([sample[int(c)] for c in channels])

    def tap(k):  # k steps before the pushed sample: k = 0 is the sample, else the old buffer
        rows = (line.head + 1 - k) % n_taps
        value = jnp.stack([
            jax.lax.dynamic_slice(line.buffer, (rows[i], jnp.asarray(int(c), rows.dtype)),
                                  (1, 1))[0, 0]
            for i, c in enumerate(channels)])
        return jnp.where(k == 0, picked, value)

    return (1 - frac) * tap(lag) + frac * tap(lag + 1)


def push_if(line: DelayLine, sample: Float[Array, " n_channels"], advance) -> DelayLine:
    """`push(line, sample)` where `advance`, else `line`, writing a single row."""
    n_taps = line.buffer.shape[0]
    head = (line.head + 1) % n_taps
    row = jnp.where(advance, sample, line.buffer[head])
    return DelayLine(_set_row(line.buffer, head, row), jnp.where(advance, head, line.head))


@jax.custom_jvp
def _set_row(buffer, index, row):
    """`buffer.at[index].set(row)`. Under `vmap` with a batched `index` this is a loop of
    one-row writes over the batch, not XLA's scatter, which would keep the rollout's loop
    from being compiled as one function (`sbbw_jax._xla_cpu`). Tangent: a slice update of the
    buffer's tangent (no scatter in reverse mode either)."""
    return _set_row_batchable(buffer, index, row)


@_set_row.defjvp
def _set_row_jvp(primals, tangents):  # linear in the buffer and the row
    buffer, index, row = primals
    zero = jnp.zeros((), jnp.asarray(index).dtype)
    return _set_row(buffer, index, row), jax.lax.dynamic_update_slice(
        tangents[0], tangents[2][None], (index, zero))


@custom_vmap
def _set_row_batchable(buffer, index, row):
    return buffer.at[index].set(row)


@_set_row_batchable.def_vmap
def _set_rows(axis_size, in_batched, buffer, index, row):
    buffer_batched, index_batched, row_batched = in_batched
    if not buffer_batched:
        buffer = jnp.broadcast_to(buffer, (axis_size, *buffer.shape))
    if not row_batched:
        row = jnp.broadcast_to(row, (axis_size, *row.shape))
    if not index_batched:  # one row for all: a single slice update
        return buffer.at[:, index].set(row), True
    zero = jnp.zeros((), index.dtype)

    def write(b, out):
        return jax.lax.dynamic_update_slice(out, row[b][None, None],
                                            (b.astype(index.dtype), index[b], zero))

    return jax.lax.fori_loop(0, axis_size, write, buffer), True
