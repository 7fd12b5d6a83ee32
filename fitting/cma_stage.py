"""One CMA-ES stage in a unit cube (`run`: each generation one call of a jitted, vmapped
evaluator), shared by `search_walk.py` and the start-up searches, and the start-up searches'
command line (`main`).
"""

import argparse
import hashlib
import json
import pathlib
import sys
import time

import jax.numpy as jnp
import numpy as np
from cmaes import CMA

import sbbw_jax
from sbbw_jax import checkpoint as checkpoint_io

POPULATION = 16


def run(evaluate, mean, sigma: float, seed: int, generations: int, path: pathlib.Path, *,
        population: int = POPULATION, free=None, start_competes: bool = True,
        diagnostic: str | None = None, save_mean: bool = False) -> np.ndarray:
    """Minimize `evaluate` from unit-cube point `mean`; returns the best point seen.

    `evaluate` maps points (n, d) to costs (n,), or with `diagnostic` to (costs, values) whose
    value for the generation's best is logged under that name. Only the coordinates at the
    indices `free` are searched (default: all); the rest stay at `mean`'s. `start_competes`: the
    start itself is evaluated first (a batch of copies: no second compilation) and returned if
    nothing beats it. The best point goes to `path`, the cost history (per generation: wall
    time, best so far, the generation's best) to `path` with suffix `.history.json` and, with
    `save_mean`, the CMA-ES mean to suffix `.mean.npy`.

    After every generation the whole search (CMA-ES state and RNG, best point, history) is
    checkpointed to `path` with suffix `.ckpt`. A rerun with the same arguments resumes from
    it and ends where an uninterrupted search would, bit for bit (see `_resumed`); a
    checkpoint of other arguments or of another `evaluate` is set aside and the search starts
    afresh. The history's wall times then run on from the checkpoint's.
    """
    path, mean = pathlib.Path(path), np.asarray(mean, dtype=float)
    free = np.arange(len(mean)) if free is None else np.asarray(free, dtype=int)

    def point(x):  # `mean` with the searched coordinates set to x
        full = mean.copy()
        full[free] = x
        return full

    def costs(xs):
        out = evaluate(jnp.asarray(xs))
        cost, extra = (out, None) if diagnostic is None else out
        cost = np.asarray(cost)
        return np.where(np.isfinite(cost), cost, 1e3), extra

    checkpoint = path.with_suffix(".ckpt")
    settings = _fingerprint(mean, sigma, seed, population, free, start_competes, diagnostic)
    t0, resumed = time.time(), _resumed(checkpoint, settings, generations, costs)
    if resumed is not None:
        cma, best, history, done = resumed
        t0 -= history[-1]["wall_s"]
    else:
        cma = CMA(mean=np.clip(mean[free], 0.01, 0.99), sigma=sigma, seed=seed,
                  bounds=np.array([[0.0, 1.0]] * free.size), population_size=population)
        best, history, done = (np.inf, mean), [], 0
        if start_competes:
            cost = costs(np.repeat(mean[None], population, 0))[0]
            best = (float(cost[0]) if cost[0] < 1e3 else np.inf, mean)
            np.save(path, mean)
    for g in range(done, generations):
        xs = np.stack([point(cma.ask()) for _ in range(population)])
        cost, extra = costs(xs)
        cma.tell(list(zip(xs[:, free], cost)))
        i = int(np.argmin(cost))
        if cost[i] < best[0]:
            best = (float(cost[i]), xs[i])
            np.save(path, xs[i])
        entry = {"generation": g, "wall_s": time.time() - t0, "best": best[0],
                 "generation_min": float(cost[i])}
        if diagnostic is not None:
            entry[diagnostic] = float(np.asarray(extra)[i])
        history.append(entry)
        path.with_suffix(".history.json").write_text(json.dumps(history))
        if save_mean:
            np.save(path.with_suffix(".mean.npy"), point(cma.mean))
        arrays, scalars = checkpoint_io.cma_state(cma)
        checkpoint_io.save_checkpoint(
            checkpoint, {**arrays, "best_x": best[1], "last_xs": xs, "last_costs": cost},
            {"settings": settings, "generation": g + 1, "best_cost": best[0],
             "history": history, "cma": scalars})
        note = "" if diagnostic is None else f" ({diagnostic} {entry[diagnostic]:.3g})"
        print(f"{path.stem} gen {g} {entry['wall_s']:.0f} s best {best[0]:.4f}{note}",
              file=sys.stderr, flush=True)
    return best[1]


def _fingerprint(mean, sigma, seed, population, free, start_competes, diagnostic) -> str:
    """The hash of a search's arguments (all but `generations`: a longer rerun goes on)."""
    h = hashlib.sha256(json.dumps([float(sigma), int(seed), int(population),
                                   bool(start_competes), diagnostic]).encode())
    checkpoint_io.hash_arrays(h, [np.asarray(mean, dtype=float), free])
    return h.hexdigest()


def _resumed(checkpoint: pathlib.Path, settings: str, generations: int, costs):
    """(cma, best, history, generations done) from `checkpoint`, or None to start
    afresh: no checkpoint, an unreadable one, one of other arguments, one past `generations`,
    or one whose last generation `costs` no longer reproduces to the bit (`evaluate` has
    changed; a batch of the same points is evaluated alike, so this costs one generation)."""
    if not checkpoint.exists():
        return None
    try:
        saved = checkpoint_io.load_checkpoint(checkpoint)
    except checkpoint_io.CheckpointError as e:
        print(f"{checkpoint}: {e}; starting afresh", file=sys.stderr, flush=True)
        return None
    meta, arrays = saved.meta, saved.arrays
    if meta["settings"] != settings or meta["generation"] > generations:
        print(f"{checkpoint}: another search's (arguments or generations differ); starting "
              "afresh", file=sys.stderr, flush=True)
        return None
    if not np.array_equal(costs(arrays["last_xs"])[0], arrays["last_costs"]):
        print(f"{checkpoint}: its last generation costs differently now (the evaluator has "
              "changed); starting afresh", file=sys.stderr, flush=True)
        return None
    best_cost = np.inf if meta["best_cost"] is None else meta["best_cost"]
    print(f"{checkpoint}: resuming after generation {meta['generation'] - 1}",
          file=sys.stderr, flush=True)
    return (checkpoint_io.restore_cma(arrays, meta["cma"]), (best_cost, arrays["best_x"]),
            meta["history"], meta["generation"])


def main(doc: str, default_out: str, search, export, argv=None, alternatives=None):
    """Command line of a start-up search: `search(base, out, scale) -> knobs` (`--scale`: the
    generations' multiplier, 1 by default) then `export(base, knobs, out, ship=False)`, or with
    `--export KNOBS.npy` only the export (`--ship`: into the package). `alternatives`: {flag:
    (help, search)}, searches the flag runs in place of `search`."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--params", default="walk", help="the set whose start is searched")
    parser.add_argument("--out", default=default_out)
    parser.add_argument("--export", metavar="KNOBS.npy", help="only write the set from knobs")
    parser.add_argument("--ship", action="store_true",
                        help="with --export: copy the set into sbbw_jax/data/params")
    parser.add_argument("--scale", type=float, default=1.0,
                        help="multiplies every stage's generations (0 < scale <= 1; at least 1)")
    alternatives = alternatives or {}
    for flag, (text, _) in alternatives.items():
        parser.add_argument(flag, action="store_true", help=text)
    args = parser.parse_args(argv)
    if not 0 < args.scale <= 1:
        parser.error(f"--scale must be in (0, 1], got {args.scale}")
    for flag, (_, other) in alternatives.items():
        if getattr(args, flag.lstrip("-").replace("-", "_")):
            search = other
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    base = sbbw_jax.load_params(args.params)
    if args.export:
        export(base, np.load(args.export), out, args.ship)
    else:
        export(base, search(base, out, args.scale), out, False)
