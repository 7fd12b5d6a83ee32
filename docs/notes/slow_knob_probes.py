"""Probe for docs/notes/2026-12-12-calibration.md, session 25: which knobs carry the slow gait.

Between two `fitting/search_walk.py` knob records A (default: the shipped `walk`'s,
records/2026-12-20-radius-r6.npy) and B (default: session 6's slow-walking run 3,
records/2026-12-12-slow-w10b-notshipped.npy): `add` sets each knob that differs, one at a time,
from A to M = A + ALPHA (B - A); `remove` sets it back from M to A. One vmapped batch; per point,
over SECONDS from each variant's own walking start: the nominal's time up [s] and mean speed
[m/s], the slow variant's (f_PG 0.8, eta_PG 0.9, point 3) and the `search_walk.LESIONED`
variants' time up over `search_walk.VARIANT_SECONDS` (point 9).

Usage: python docs/notes/slow_knob_probes.py add|remove [SECONDS] [ALPHA] [A.npy B.npy]
"""

import pathlib
import sys

import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax

ROOT = pathlib.Path(__file__).parents[2]
sys.path.insert(0, str(ROOT / "fitting"))
import search_walk  # noqa: E402

RECORDS = ROOT / "fitting" / "records"
DEFAULT_A = RECORDS / "2026-12-20-radius-r6.npy"
DEFAULT_B = RECORDS / "2026-12-12-slow-w10b-notshipped.npy"


def points(a, b, mode: str, alpha: float):
    """(unit-cube points (n, knobs), labels): A, M, then one point per knob that differs."""
    middle = a + alpha * (b - a)
    differ = [i for i in range(len(a)) if abs(a[i] - b[i]) > 1e-6]
    rows, labels = [a, middle], ["A", f"M (alpha {alpha:g})"]
    for i in differ:
        u = (a if mode == "add" else middle).copy()
        u[i] = middle[i] if mode == "add" else a[i]
        rows.append(u)
        labels.append(f"{search_walk.KNOBS[i][0]} (A {a[i]:.3f}, B {b[i]:.3f})")
    return jnp.asarray(np.stack(rows)), labels


def outcomes(u, seconds: float):
    """(nominal up [s], nominal speed, slow up [s], slow speed, lesioned up [s] (2,))."""
    p = search_walk.params_at(u)
    slow = search_walk.slow_params(p)

    def up_and_speed(q):
        trajectory = sbbw_jax.simulate(q, sbbw_jax.initial_state(q), seconds)
        up = trajectory.status == 0
        speed = jnp.sum(up * trajectory.com_velocity[:, 0]) / jnp.maximum(jnp.sum(up), 1)
        return jnp.mean(up) * seconds, speed

    return (*up_and_speed(p), *up_and_speed(slow),
            search_walk.lesion_survival(p) * search_walk.VARIANT_SECONDS)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    mode = argv[0]
    seconds = float(argv[1]) if len(argv) > 1 else 10.0
    alpha = float(argv[2]) if len(argv) > 2 else 1.0
    a_path, b_path = (argv[3], argv[4]) if len(argv) > 4 else (DEFAULT_A, DEFAULT_B)
    if mode not in ("add", "remove"):
        raise SystemExit("mode must be add or remove")
    u, labels = points(search_walk.load_knobs(a_path), search_walk.load_knobs(b_path), mode,
                       alpha)
    result = [np.asarray(x) for x in jax.jit(jax.vmap(lambda x: outcomes(x, seconds)))(u)]
    print(f"{mode}, {seconds:g} s: nominal up / speed | slow up / speed | lesions up "
          f"({search_walk.VARIANT_SECONDS:g} s: {', '.join(search_walk.LESIONED)})")
    for j, label in enumerate(labels):
        print(f"{label:42s} {result[0][j]:5.2f} s {result[1][j]:5.2f} | {result[2][j]:5.2f} s "
              f"{result[3][j]:5.2f} | {result[4][j][0]:5.2f} {result[4][j][1]:5.2f}", flush=True)


if __name__ == "__main__":
    main()
