"""Probe for docs/notes/performance.md, session 25: what the neural controller costs a batch.

Vmapped batches of `paper_params()` walking starts (joint speeds perturbed, as the benchmark's
batches), 1 s, float32, each variant compiled once and timed alternately ROUNDS times. A
variant replaces one part of the step by zeros of its shape (so XLA drops its work) or, for
`plant`, runs `Config(neural=False)`; `gather` reads the delay lines with one gather per tap
instead of `delays.read_pushed`'s one-element slices. Pin it to one core (`taskset -c 1`).

Usage: python docs/notes/controller_share_probe.py [BATCH] [VARIANT,...] [ROUNDS]
  variants: full plant no_pg no_reflex no_cb no_ext no_schedule no_reads no_push gather
            every_part (all the no_ replacements at once), all_but_no_X (all but one)
"""

import sys
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax import cerebellum, pattern_generator, reflex, standing
from sbbw_jax.simulate import drive_sequence, n_steps_for, rollout

step_module = sys.modules["sbbw_jax.step"]
ORIGINAL = {(module, name): getattr(module, name) for module, name in (
    (pattern_generator, "pulses"), (pattern_generator, "initiation_pulse"),
    (reflex, "presynaptic_inhibition"), (cerebellum, "command"), (cerebellum, "descending"),
    (standing, "at"), (step_module, "_extensions"), (step_module, "read_pushed"),
    (step_module, "push_if"))}


def _gather_reads(line, sample, delay_steps, channels=None):
    n_taps = line.buffer.shape[0]
    whole = jnp.floor(delay_steps)
    frac, lag = delay_steps - whole, whole.astype(jnp.int32)
    chosen = np.arange(line.buffer.shape[1]) if channels is None else np.asarray(channels)
    picked = sample if channels is None else jnp.stack([sample[int(c)] for c in chosen])

    def tap(k):
        return jnp.where(k == 0, picked, line.buffer[(line.head + 1 - k) % n_taps, chosen])

    return (1 - frac) * tap(lag) + frac * tap(lag + 1)


def _pushed_sample(line, sample, delay_steps, channels=None):
    picked = sample if channels is None else jnp.stack([sample[int(c)] for c in channels])
    return picked + 0 * delay_steps


REPLACEMENTS = {
    "no_pg": {(pattern_generator, "pulses"): lambda pat, sm, hard, phase: 0 * phase[:, None]
              + jnp.zeros((2, 4)),
              (pattern_generator, "initiation_pulse"): lambda *a: jnp.zeros((2, 9))},
    "no_reflex": {(reflex, "presynaptic_inhibition"):
                  lambda r, sm, hard, theta: 0 * theta[:, :1] + jnp.zeros((2, 9))},
    "no_cb": {(cerebellum, "command"): lambda c, z, y, rate, tactile: 0 * y,
              (cerebellum, "descending"): lambda c, u: 0 * u[:, :1] + jnp.zeros((2, 9))},
    "no_ext": {(step_module, "_extensions"): lambda p, s, sensory: jnp.zeros((2, 9))},
    "no_schedule": {(standing, "at"): lambda p, t, initiation: p},
    "no_reads": {(step_module, "read_pushed"): _pushed_sample},
    "no_push": {(step_module, "push_if"): lambda line, sample, advance: line},
    "gather": {(step_module, "read_pushed"): _gather_reads},
}
REPLACEMENTS["every_part"] = {k: v for name, r in REPLACEMENTS.items() if name != "gather"
                              for k, v in r.items()}


def compiled_batch(variant: str, batch: int):
    for (module, name), fn in ORIGINAL.items():
        setattr(module, name, fn)
    replaced = REPLACEMENTS.get(variant, {})
    if variant.startswith("all_but_"):  # every part replaced except one
        kept = REPLACEMENTS[variant[len("all_but_"):]]
        replaced = {k: v for k, v in REPLACEMENTS["every_part"].items() if k not in kept}
    for (module, name), fn in replaced.items():
        setattr(module, name, fn)
    params = sbbw_jax.paper_params()
    if variant == "plant":
        params = sbbw_jax.with_config(params, neural=False)
    states, drive, n = perturbed_starts(params, batch)
    fn = jax.jit(jax.vmap(lambda s: rollout(params, s, drive, n)[0])).lower(states).compile()
    return fn, states, n


def perturbed_starts(params, batch: int, seconds: float = 1.0):
    """(batch of walking starts with joint speeds perturbed by 0.05 rad/s noise, as the
    benchmark's batches; the drive of `seconds`; its steps)."""
    state = sbbw_jax.initial_state(params)
    n = n_steps_for(params, seconds)
    noise = 0.05 * jax.random.normal(jax.random.PRNGKey(0), (batch, 9))
    states = jax.vmap(lambda e: eqx.tree_at(lambda s: s.plant.qd, state,
                                            state.plant.qd + e))(noise)
    return states, drive_sequence(None, n, state.t.dtype), n


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    batch = int(argv[0]) if argv else 512
    variants = argv[1].split(",") if len(argv) > 1 else ["full", "plant", "no_reads"]
    rounds = int(argv[2]) if len(argv) > 2 else 6
    print_rates(time_alternately({v: compiled_batch(v, batch) for v in variants}, batch,
                                 rounds))


def time_alternately(runs: dict, batch: int, rounds: int) -> dict:
    """Name -> env-steps/s [thousands] of each round: `runs` maps a name to (compiled
    function, its argument, steps a call), each called once to warm and once timed a round,
    in turn."""
    rates = {v: [] for v in runs}
    for _ in range(rounds):
        for v, (fn, arg, n) in runs.items():
            jax.block_until_ready(fn(arg))
            start = time.perf_counter()
            jax.block_until_ready(fn(arg))
            rates[v].append(batch * n / (time.perf_counter() - start) / 1e3)
    return rates


def print_rates(rates: dict) -> None:
    for v, r in rates.items():
        print(f"{v:13s} best {max(r):4.0f}k, median {np.median(r):4.0f}k env-steps/s "
              f"({' '.join(f'{x:.0f}' for x in r)})")


if __name__ == "__main__":
    main()
