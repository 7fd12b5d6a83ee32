"""P1: standing with ankle co-activation (paper: stable stance).

Pattern generator off, tonic co-activation of TA and SO at several levels, from
`initial_state(params, "standing")`; one vmapped batch of rollouts. Writes
`experiments/out/P1/result.json` with how long each level stands.

Usage: python experiments/p01_standing.py [--seconds 10] [--params FILE]
"""

import argparse
import json
import pathlib

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax.constants import SO, STATUS_OK, TA

LEVELS = (0.0, 0.02, 0.05, 0.1, 0.15, 0.2)  # m of tonic activation on TA and SO


def standing_params(params, level):
    """`params` with the pattern generator and initiation pulse off and TA+SO co-activated."""
    tonic = jnp.zeros(9).at[TA].set(level).at[SO].set(level)
    return eqx.tree_at(lambda p: (p.pattern.intensity, p.pattern.initiation_amplitude,
                                  p.motor.tonic), params,
                       (jnp.asarray(0.0), jnp.asarray(0.0), tonic))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--params", default=None, help="parameter file (default: the paper's)")
    parser.add_argument("--out", default="experiments/out/P1")
    args = parser.parse_args(argv)
    params = sbbw_jax.paper_params()
    if args.params:
        from sbbw_jax.param_io import load_params
        params = load_params(args.params)
    levels = jnp.asarray(LEVELS)
    batch = jax.vmap(lambda lv: standing_params(params, lv))(levels)
    state = jax.vmap(lambda p: sbbw_jax.initial_state(p, "standing"))(batch)
    traj = jax.vmap(lambda p, s: sbbw_jax.simulate(p, s, args.seconds))(batch, state)
    status = np.asarray(traj.status)
    t = np.asarray(traj.t)
    rows = []
    for i, level in enumerate(LEVELS):
        fell = bool(np.any(status[i] != STATUS_OK))
        stood = float(t[i, np.argmax(status[i] != STATUS_OK)]) if fell else args.seconds
        rows.append({"tonic_ta_so_m": level, "stood_s": stood, "fell": fell,
                     "final_trunk_pitch_rad": float(traj.q[i, -1, 2])})
        print(f"tonic {level:.2f} m: stood {stood:.2f} s{' (fell)' if fell else ''}")
    best = max(r["stood_s"] for r in rows)
    result = {
        "id": "P1", "result": "stands with ankle co-activation",
        "paper": "stable stance", "ours": f"longest stance {best:.2f} s of {args.seconds} s",
        "verdict": "match" if best >= args.seconds else "differs",
        "levels": rows,
        "versions": {"sbbw_jax": sbbw_jax.__version__, "jax": jax.__version__},
    }
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "result.json").write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
