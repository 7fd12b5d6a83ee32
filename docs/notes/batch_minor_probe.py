"""Probe for docs/notes/performance.md, session 26: a batched rollout with the batch as the
minor axis of the loop's arrays, without rewriting the step.

Vmapped batches of `paper_params()` walking starts (joint speeds perturbed, as the benchmark's
batches), 1 s, float32, one `lax.scan` over a vmapped `step`, each variant compiled once and
timed alternately ROUNDS times against `lead` (the batch the leading axis, as `vmap` of
`rollout` gives):

- `vmap_minor`: the carry's batch the last axis of every leaf, `vmap(step, in_axes=-1,
  out_axes=-1)`;
- `layout_all`: the carry as `lead`, its leaves of rank >= 2 constrained to a batch-minor
  physical layout (`jax.experimental.layout.with_layout_constraint`) before and after the step;
- `layout_small`: the same for the leaves under 64 numbers an environment (not the delay lines).

Prints each variant's compile time, the transposes and copies in its optimized HLO, the largest
difference of its final state from `lead`'s, and best / median env-steps/s. Pin it to one core
(`taskset -c 1`).

Usage: python docs/notes/batch_minor_probe.py [BATCH] [VARIANT,...] [ROUNDS]
"""

import sys
import time

import jax
import jax.numpy as jnp
import jax.tree_util as jtu
from jax.experimental.layout import Layout, with_layout_constraint

import sbbw_jax
from controller_share_probe import perturbed_starts, print_rates, time_alternately  # beside this
from sbbw_jax.step import step


def batch_minor(x, batch: int, max_numbers: int | None):
    """`x` (batch leading) constrained to a layout whose minor axis is the batch."""
    if x.ndim < 2 or (max_numbers is not None and x.size > batch * max_numbers):
        return x
    return with_layout_constraint(x, Layout(major_to_minor=tuple(range(1, x.ndim)) + (0,)))


def variant_rollout(variant: str, params, drive, batch: int):
    """(compiled rollout, its input layout: to_input(states), from_output(final))."""
    identity = lambda tree: tree  # noqa: E731
    if variant == "vmap_minor":
        body = jax.vmap(lambda s, d: step(params, s, d)[0], in_axes=(-1, None), out_axes=-1)
        to_minor = lambda tree: jtu.tree_map(lambda x: jnp.moveaxis(x, 0, -1), tree)  # noqa
        from_minor = lambda tree: jtu.tree_map(lambda x: jnp.moveaxis(x, -1, 0), tree)  # noqa
        return (lambda s0: jax.lax.scan(lambda s, d: (body(s, d), None), s0, drive)[0],
                to_minor, from_minor)
    body = jax.vmap(lambda s, d: step(params, s, d)[0], in_axes=(0, None))
    if variant == "lead":
        return (lambda s0: jax.lax.scan(lambda s, d: (body(s, d), None), s0, drive)[0],
                identity, identity)
    limit = {"layout_all": None, "layout_small": 64}[variant]

    def constrained(s, d):
        s = jtu.tree_map(lambda x: batch_minor(x, batch, limit), s)
        return jtu.tree_map(lambda x: batch_minor(x, batch, limit), body(s, d)), None
    return lambda s0: jax.lax.scan(constrained, s0, drive)[0], identity, identity


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    batch = int(argv[0]) if argv else 512
    variants = argv[1].split(",") if len(argv) > 1 else ["layout_small"]
    rounds = int(argv[2]) if len(argv) > 2 else 4
    params = sbbw_jax.paper_params()
    states, drive, n = perturbed_starts(params, batch)
    runs, reference = {}, None
    for v in ["lead"] + [v for v in variants if v != "lead"]:
        fn, to_input, from_output = variant_rollout(v, params, drive, batch)
        arg = jax.device_put(to_input(states))
        start = time.perf_counter()
        compiled = jax.jit(fn).lower(arg).compile()
        hlo = compiled.as_text()
        final = from_output(compiled(arg))
        reference = final if reference is None else reference
        diffs = {jtu.keystr(path): float(jnp.max(jnp.abs(a - b))) for (path, a), b in
                 zip(jtu.tree_leaves_with_path(final), jtu.tree_leaves(reference)) if a.ndim}
        worst = max(diffs, key=diffs.get)
        print(f"{v:13s} compile {time.perf_counter() - start:5.1f} s, transposes "
              f"{hlo.count('transpose(')}, copies {hlo.count(' copy(')}, max |final - lead| "
              f"{diffs[worst]:.3g} ({worst})", flush=True)
        runs[v] = (compiled, arg, n)
    print_rates(time_alternately(runs, batch, rounds))


if __name__ == "__main__":
    main()
