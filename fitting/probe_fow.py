"""Probe the optional FOW swing synergy (`params.ExtensionParams`) on a parameter set.

One vmapped batch of walking-start rollouts of SET with `extensions.swing_synergy` entries,
`swing_phase` and `swing_width` set per member (and, with keys MUSCLE@PULSE such as SO@REG,
entries of the pattern generator's synergy matrix W_PG); per member it prints whether it falls, its
speed, the fraction of landings with a foot slap (P5) and P7's cycle correlations (right leg,
activations averaged over the analysed cycles from the right heel strikes, against
`costs.human_emg_reference` at the run's stance fraction), as `experiments/p07_emg.py` computes
them. With `--profiles` it also prints the first member's
and the human curves in 5 % bins of the cycle. docs/notes/2026-12-12-emg.md.

Usage:
  python fitting/probe_fow.py [--params walk] [--seconds 10] --member GM=0.1,phase=0.96 ...
  python fitting/probe_fow.py --params walk_fow --member IP@REG=0,SO@REG=0.05 ...
"""

import argparse

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax import analysis, costs
from sbbw_jax.constants import MUSCLES, PULSES
from sbbw_jax.metrics import trajectory_to_numpy


def with_swing(params, spec: dict):
    """`params` with the swing synergy of `spec` ({muscle name: weight [m], 'phase': cycles,
    'width': duty}) and its W_PG entries ({'MUSCLE@PULSE': weight [m]}, e.g. 'SO@REG'); keys it
    lacks keep `params`' values."""
    synergy = params.pattern.synergy
    for key, value in spec.items():
        if "@" in key:
            muscle, pulse = key.split("@")
            synergy = synergy.at[MUSCLES.index(muscle), PULSES.index(pulse)].set(value)
    params = eqx.tree_at(lambda p: p.pattern.synergy, params, synergy)
    ext = params.extensions
    w = ext.swing_synergy
    for name, value in spec.items():
        if name in MUSCLES:
            w = w.at[MUSCLES.index(name)].set(value)
    phase = spec.get("phase", ext.swing_phase)
    width = spec.get("width", ext.swing_width)
    return eqx.tree_at(lambda p: (p.extensions.swing_synergy, p.extensions.swing_phase,
                                  p.extensions.swing_width), params,
                       (w, jnp.asarray(phase, w.dtype), jnp.asarray(width, w.dtype)))


def p7_correlations(tr: dict, m: dict, positive: bool = False) -> dict | None:
    """P7's per-muscle r (right leg) and the cycle-averaged curves, or None without cycles;
    `positive`: of the activations' positive part (a diagnostic, not P7's measure)."""
    n = analysis.valid_length(tr)
    act = tr["activation"][:n, 0]
    act = np.maximum(act, 0.0) if positive else act
    avg = analysis.cycle_average(tr["t"][:n], act, m["cycle_times_s"] or [], n_points=100)
    if avg is None:
        return None
    human = costs.human_emg_reference(m["stance_fraction"] or 0.6, 100)
    model = avg["mean"].T
    r = {}
    for i, name in enumerate(MUSCLES):
        a, b = model[i] - model[i].mean(), human[i] - human[i].mean()
        den = np.sqrt((a**2).sum() * (b**2).sum())
        r[name] = float((a * b).sum() / den) if den > 0 else float("nan")
    return {"r": r, "model": model, "human": human}


def probe(params, specs: list[dict], seconds: float, positive: bool = False) -> list[dict]:
    members = [with_swing(params, s) for s in specs]
    batch = jax.tree.map(lambda *x: jnp.stack(x), *members)
    run = jax.jit(jax.vmap(lambda p: sbbw_jax.simulate(p, sbbw_jax.initial_state(p), seconds)))
    out = trajectory_to_numpy(run(batch))
    rows = []
    for i, (spec, p) in enumerate(zip(specs, members)):
        tr = {k: v[i] for k, v in out.items()}
        tr_m = analysis.plausible_cycles(sbbw_jax.gait_metrics(tr, p), p)
        n = analysis.valid_length(tr)
        rows.append({"spec": spec, "fell_s": None if n == len(tr["t"]) else float(tr["t"][n]),
                     "speed": tr_m.get("speed_mps"), "stance": tr_m.get("stance_fraction"),
                     "cycles": tr_m.get("cycles_analyzed"),
                     "foot_slap": (tr_m.get("pathological_measures") or {}).get("foot_slap"),
                     "p7": p7_correlations(tr, tr_m, positive)})
    return rows


def _spec(text: str) -> dict:
    out = {}
    for item in filter(None, text.split(",")):
        key, value = item.split("=")
        out[key] = float(value)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", default="walk")
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--member", action="append", default=[],
                        help="e.g. GM=0.1,phase=0.96,width=0.2 (empty string: the set as is)")
    parser.add_argument("--profiles", action="store_true")
    parser.add_argument("--positive", action="store_true",
                        help="r of the activations' positive part (diagnostic, not P7's)")
    args = parser.parse_args(argv)
    params = sbbw_jax.load_params(args.params)
    specs = [_spec(s) for s in args.member] or [{}]
    rows = probe(params, specs, args.seconds, args.positive)
    for row in rows:
        r = row["p7"]["r"] if row["p7"] else {}
        print(row["spec"], "fell", row["fell_s"], "speed", analysis.fmt(row["speed"]),
              "stance", analysis.fmt(row["stance"]), "cycles", row["cycles"],
              "slap", analysis.fmt(row["foot_slap"]), "|",
              " ".join(f"{k} {v:.2f}" for k, v in r.items()), flush=True)
    if args.profiles and rows[0]["p7"]:
        np.set_printoptions(precision=2, linewidth=200, suppress=True)
        for i, name in enumerate(MUSCLES):
            print(f"{name:4s} model", rows[0]["p7"]["model"][i][::5])
            print(f"{name:4s} human", rows[0]["p7"]["human"][i][::5])


if __name__ == "__main__":
    main()
