"""Probe for docs/notes/2026-12-12-calibration.md, session 25 (P2, point 2): a launch that
boosts one pattern-generator pulse instead of eta_PG.

`standing.launch`'s relative eta_PG boost, b exp(-(t - onset) / tau) with b =
`standing.launch_intensity` and tau = `standing.launch_time` (0 in every shipped set), is applied
here to the W_PG columns of the named pulses only (e.g. THR, or LOA+REG), by patching
`standing.scheduled`. One vmapped batch of 10 s standing starts, one member per B/TAU; per
member: fall time, the per-cycle speeds between right landings (as
`experiments/p02_initiation.py` counts them) and the spreads P2 grades from the third cycle on
(speeds: < 0.1 of their mean, durations: < 0.05).

Usage: python docs/notes/launch_pulse_probes.py SET PULSE[+PULSE] B/TAU [B/TAU ...]
"""

import sys

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax import analysis, standing
from sbbw_jax.constants import PULSES
from sbbw_jax.metrics import foot_landings, ground_contact, trajectory_to_numpy

SECONDS = 10.0
_SCHEDULED = standing.scheduled


def boosting(columns):
    """`standing.scheduled` with the launch's boost on the W_PG `columns`, not on eta_PG."""
    def scheduled(params, w, launched=(0.0, 0.0, 0.0)):
        com, pitch, boost = launched
        p = _SCHEDULED(params, w, (com, pitch, 0.0))
        factor = jnp.ones(len(PULSES)).at[jnp.asarray(columns)].set(1.0 + boost)
        return eqx.tree_at(lambda q: q.pattern.synergy, p, p.pattern.synergy * factor)
    return scheduled


def cycles(tr, params):
    """(durations [s], per-cycle speeds [m/s]) between right landings before any fall."""
    n = analysis.valid_length(tr)
    strikes = foot_landings(ground_contact(tr["tactile"][:n], params.config.dt), params)[0]
    t, x = tr["t"], tr["com"][:, 0]
    speeds = [(x[b] - x[a]) / (t[b] - t[a]) for a, b in zip(strikes[:-1], strikes[1:])]
    return np.diff(t[strikes]), np.asarray(speeds)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    base = sbbw_jax.load_params(argv[0])
    standing.scheduled = boosting([PULSES.index(c) for c in argv[1].split("+")])
    specs = [tuple(float(x) for x in text.split("/")) for text in argv[2:]]
    members = [eqx.tree_at(lambda p: (p.standing.launch_intensity, p.standing.launch_time),
                           base, (jnp.asarray(b), jnp.asarray(tau))) for b, tau in specs]
    batch = jax.tree.map(lambda *x: jnp.stack(x), *members)
    run = jax.jit(jax.vmap(lambda p: sbbw_jax.simulate(
        p, sbbw_jax.initial_state(p, "standing"), SECONDS)))
    out = trajectory_to_numpy(run(batch))
    for i, ((b, tau), p) in enumerate(zip(specs, members)):
        tr = {k: v[i] for k, v in out.items()}
        n = analysis.valid_length(tr)
        durations, speeds = cycles(tr, p)
        late_d, late_v = durations[2:], speeds[2:]
        spread_v = np.ptp(late_v) / abs(late_v.mean()) if late_v.size > 1 else np.nan
        spread_d = np.ptp(late_d) / late_d.mean() if late_d.size > 1 else np.nan
        fell = "-" if n == len(tr["t"]) else f"{tr['t'][n]:.2f} s"
        print(f"b {b:g}, tau {tau:g} s: fell {fell}, speeds {np.round(speeds[:8], 2)}, "
              f"spread from cycle 3: speeds {spread_v:.2f}, durations {spread_d:.3f}", flush=True)


if __name__ == "__main__":
    main()
