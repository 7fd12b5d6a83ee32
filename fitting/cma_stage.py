"""One CMA-ES stage in a unit cube and the command line, shared by the start-up searches
(`search_standing.py`, `search_initiation.py`).

`run(evaluate, mean, sigma, seed, generations, out, name)`: each generation is one call of
`evaluate` (a jitted, vmapped map of unit-cube points (n, d) to (cost (n,), diagnostic (n,)));
the best knobs go to `OUT/NAME.npy` and the cost history (per generation: wall time, best so
far, the generation's best and its diagnostic) to `OUT/NAME.history.json`.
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


def run(evaluate, mean, sigma: float, seed: int, generations: int, out: pathlib.Path,
        name: str, diagnostic: str = "diagnostic") -> np.ndarray:
    """Minimize `evaluate` from `mean`; returns the best unit-cube point seen, the start
    included."""
    cma = CMA(mean=np.clip(mean, 0.01, 0.99), sigma=sigma, seed=seed,
              bounds=np.array([[0.0, 1.0]] * len(mean)), population_size=POPULATION)
    t0 = time.time()
    # the start itself competes (a batch of copies: no second compilation)
    cost, _ = map(np.asarray, evaluate(jnp.asarray(np.repeat(mean[None], POPULATION, 0))))
    best, history = (float(cost[0]) if np.isfinite(cost[0]) else np.inf, np.asarray(mean)), []
    np.save(out / f"{name}.npy", best[1])
    for g in range(generations):
        xs = np.stack([cma.ask() for _ in range(cma.population_size)])
        cost, extra = map(np.asarray, evaluate(jnp.asarray(xs)))
        cost = np.where(np.isfinite(cost), cost, 1e3)
        cma.tell(list(zip(xs, cost)))
        i = int(np.argmin(cost))
        if cost[i] < best[0]:
            best = (float(cost[i]), xs[i])
            np.save(out / f"{name}.npy", xs[i])
        history.append({"generation": g, "wall_s": time.time() - t0, "best": best[0],
                        "generation_min": float(cost[i]), diagnostic: float(extra[i])})
        (out / f"{name}.history.json").write_text(json.dumps(history))
        print(f"{name} gen {g} {time.time() - t0:.0f} s best {best[0]:.4f} "
              f"({diagnostic} {extra[i]:.3g})", file=sys.stderr, flush=True)
    return best[1]


def main(doc: str, default_out: str, search, export, argv=None):
    """Command line of a start-up search: `search(base, out) -> knobs` then
    `export(base, knobs, out, ship=False)`, or with `--export KNOBS.npy` only the export
    (`--ship`: into the package)."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--params", default="walk", help="the set whose start is searched")
    parser.add_argument("--out", default=default_out)
    parser.add_argument("--export", metavar="KNOBS.npy", help="only write the set from knobs")
    parser.add_argument("--ship", action="store_true",
                        help="with --export: copy the set into sbbw_jax/data/params")
    args = parser.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    base = sbbw_jax.load_params(args.params)
    if args.export:
        export(base, np.load(args.export), out, args.ship)
    else:
        export(base, search(base, out), out, False)
