"""Probe for docs/notes/performance.md, session 27: K environments stepped one after another in
one scan body (no `vmap`), so that the compiled loop holds K independent copies of the
single-environment step that the core could overlap.

Walking starts of `paper_params()` (joint speeds perturbed, as the benchmark's batches), 1 s,
float32, the parameters passed as an argument (as the benchmark's single rollout), each K
compiled once and timed alternately ROUNDS times; env-steps/s counts K environments a step.
Pin it to one core (`taskset -c 1`).

Usage: python docs/notes/interleave_probe.py [K,...] [ROUNDS]
"""

import sys
import time

import jax
import jax.tree_util as jtu

import sbbw_jax
from controller_share_probe import perturbed_starts, print_rates, time_alternately  # beside this
from sbbw_jax.step import step


def interleaved_rollout(k: int, drive):
    """(params, tuple of k states) -> the k final states, one scan over `drive`."""
    def run(params, states):
        def body(carry, d):
            return tuple(step(params, s, d)[0] for s in carry), None
        return jax.lax.scan(body, states, drive)[0]
    return run


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    ks = [int(k) for k in argv[0].split(",")] if argv else [1, 2, 4]
    rounds = int(argv[1]) if len(argv) > 1 else 3
    params = sbbw_jax.paper_params()
    batch, drive, n = perturbed_starts(params, max(ks))
    runs = {}
    for k in ks:
        states = tuple(jtu.tree_map(lambda x, i=i: x[i], batch) for i in range(k))
        start = time.perf_counter()
        compiled = jax.jit(interleaved_rollout(k, drive)).lower(params, states).compile()
        print(f"K={k}: compile {time.perf_counter() - start:.1f} s", flush=True)
        runs[f"K={k}"] = (lambda s, c=compiled: c(params, s), states, n, k)
    rates = time_alternately({v: r[:3] for v, r in runs.items()}, 1, rounds)
    print_rates({v: [x * runs[v][3] for x in r] for v, r in rates.items()})


if __name__ == "__main__":
    main()
