"""Probes for docs/notes/2026-12-12-emg.md, session 25: what shapes BFS's activation (point 4).

One vmapped batch of 30 s hard-mode walks from each member's walking start. A member is
RHO/COM[/SWING]: RHO scales the knee -> BFS presynaptic inhibition (`reflex.weights[BFS,
knee]`, rho 2 as printed), COM scales the COM channel's BFS weight (`cerebellum.distribution
[BFS, COM]`, -5 as printed) and SWING, if given, sets BFS's entry in the optional swing synergy
(`extensions.swing_synergy[BFS]`, 0 in every shipped set) [m]. Per member: fall time, speed,
heel-first fraction, step asymmetry, stride-to-stride RMS [deg], the worst joint's time on a
stop, the first cycle durations and P7's r of GM, SO, BFS and IP (`fitting/probe_fow.py`'s
`p7_correlations`, as `experiments/p07_emg.py` computes them).

Usage: python docs/notes/bfs_inhibition_probes.py SET MEMBER [MEMBER ...]
       e.g. python docs/notes/bfs_inhibition_probes.py walk 1/1 0.55/1 0.5/1 1/0.6
"""

import pathlib
import sys

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax import analysis
from sbbw_jax.constants import BFS
from sbbw_jax.metrics import trajectory_to_numpy

sys.path.insert(0, str(pathlib.Path(__file__).parents[2] / "fitting"))
from assess_walk import stride_rms_change_deg, time_on_a_stop_fraction  # noqa: E402
from probe_fow import p7_correlations  # noqa: E402

KNEE, COM = 1, 0  # reflex.weights' joint column, cerebellum.distribution's channel column
SECONDS = 30.0


def member(params, rho: float, com: float, swing: float | None = None):
    """`params` with the knee -> BFS inhibition and the COM channel's BFS weight scaled and,
    unless None, BFS's swing-synergy entry set."""
    params = eqx.tree_at(lambda p: (p.reflex.weights, p.cerebellum.distribution), params,
                         (params.reflex.weights.at[BFS, KNEE].multiply(rho),
                          params.cerebellum.distribution.at[BFS, COM].multiply(com)))
    if swing is None:
        return params
    return eqx.tree_at(lambda p: p.extensions.swing_synergy, params,
                       params.extensions.swing_synergy.at[BFS].set(swing))


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    base = sbbw_jax.load_params(argv[0])
    specs = [tuple(float(x) for x in text.split("/")) for text in argv[1:]]
    members = [member(base, *s) for s in specs]
    batch = jax.tree.map(lambda *x: jnp.stack(x), *members)
    run = jax.jit(jax.vmap(lambda p: sbbw_jax.simulate(p, sbbw_jax.initial_state(p), SECONDS)))
    out = trajectory_to_numpy(run(batch))
    for i, (spec, p) in enumerate(zip(specs, members)):
        tr = {k: v[i] for k, v in out.items()}
        m = analysis.plausible_cycles(sbbw_jax.gait_metrics(tr, p), p)
        n = analysis.valid_length(tr)
        cycles = m.get("cycle_times_s") or []
        r = p7_correlations(tr, m)
        fell = "-" if n == len(tr["t"]) else f"{tr['t'][n]:.2f} s"
        rms = stride_rms_change_deg(tr, cycles) if len(cycles) > 5 else None
        rs = " ".join(f"{k} {r['r'][k]:.2f}" for k in ("GM", "SO", "BFS", "IP")) if r else "-"
        print(f"{'/'.join(f'{x:g}' for x in spec)}: "
              f"fell {fell}, "
              f"speed {analysis.fmt(m.get('speed_mps'))}, "
              f"heel-first {analysis.fmt(m.get('heel_first_fraction'))}, "
              f"asymmetry {analysis.fmt(m.get('step_length_asymmetry'))}, "
              f"stride RMS {analysis.fmt(rms)}, "
              f"on a stop {analysis.fmt(time_on_a_stop_fraction(tr))}, "
              f"cycles {np.round(np.diff(cycles), 2)[:5]} | {rs}", flush=True)


if __name__ == "__main__":
    main()
