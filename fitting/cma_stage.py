"""One CMA-ES stage in a unit cube (`run`: each generation one call of a jitted, vmapped
evaluator), shared by `search_walk.py` and the start-up searches, and the start-up searches'
command line (`main`).
"""

import argparse
import json
import pathlib
import sys
import time

import jax.numpy as jnp
import numpy as np
from cmaes import CMA

import sbbw_jax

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
    """
    path, mean = pathlib.Path(path), np.asarray(mean, dtype=float)
    free = np.arange(len(mean)) if free is None else np.asarray(free, dtype=int)
    cma = CMA(mean=np.clip(mean[free], 0.01, 0.99), sigma=sigma, seed=seed,
              bounds=np.array([[0.0, 1.0]] * free.size), population_size=population)

    def point(x):  # `mean` with the searched coordinates set to x
        full = mean.copy()
        full[free] = x
        return full

    def costs(xs):
        out = evaluate(jnp.asarray(xs))
        cost, extra = (out, None) if diagnostic is None else out
        cost = np.asarray(cost)
        return np.where(np.isfinite(cost), cost, 1e3), extra

    t0, best, history = time.time(), (np.inf, None), []
    if start_competes:
        cost = costs(np.repeat(mean[None], population, 0))[0]
        best = (float(cost[0]) if cost[0] < 1e3 else np.inf, mean)
        np.save(path, mean)
    for g in range(generations):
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
        note = "" if diagnostic is None else f" ({diagnostic} {entry[diagnostic]:.3g})"
        print(f"{path.stem} gen {g} {entry['wall_s']:.0f} s best {best[0]:.4f}{note}",
              file=sys.stderr, flush=True)
    return best[1]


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
