"""Probes of the slow variant's orbit and the nominal rows it trades with (floquet notebook,
sessions 34-35).

  line A.npy B.npy ALPHAS    the points (1 - a) A + a B (a in the comma-separated ALPHAS) of
                             `search_landing.py --knobs heel_trunk`'s unit cube, on `walk_fow`'s
                             base with the FOW pulse's timing held: the nominal's 30 s speed, trunk
                             pitch and GRF after 2 s, and the slow variant's stride-map radii at
                             `assess_walk.SLOW_SECTIONS`, in one vmapped batch
  perturb SET... [--nominal] each set's slow variant (f_PG 0.8, eta_PG 0.9; `--nominal`: the set
                             itself) under `CHANGES`, 16 small changes, 30 s hard mode in one
                             vmapped batch: how many walk, and their speeds and GRF after 2 s

SET: a knob record of those knobs (.npy) or a set name or file. From the repository root;
`JAX_ENABLE_X64=1` for float64. About 1-3 min a command on one core.
"""

import argparse
import pathlib
import sys

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax import floquet, metrics

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "fitting"))
import assess_walk  # noqa: E402
import search_landing  # noqa: E402
import search_walk  # noqa: E402

BASE = ROOT / "fitting" / "records" / "2026-12-24-fow-gm4-ip4-f9.json"  # walk_fow's base
PROBE = search_landing.Probe("heel_trunk", hold=("swing_phase", "swing_width"))
SECONDS = 30.0


def _scaled(get, rel):
    """A change multiplying the leaf `get(params)` by (1 + rel)."""
    return lambda p: eqx.tree_at(get, p, get(p) * (1 + rel))


CHANGES = {  # name -> params -> params (session 34's 16 small changes)
    **{f"hip speed {s:+.1%}": _scaled(lambda q: q.initial.planted_hip_speed, s)
       for s in (-0.004, -0.002, 0.002, 0.004)},
    **{f"ankle threshold {d:+.3f} rad": (lambda p, d=d: search_landing.lower_ankle_threshold(p, d))
       for d in (-0.005, 0.005)},
    **{f"heel pad {d:+.2f}": (lambda p, d=d: search_landing.stiffer_heel(p, d))
       for d in (-0.01, 0.01)},
    **{f"mass {s:+.0%}": _scaled(lambda q: q.body.mass, s) for s in (-0.01, 0.01)},
    **{f"gk {s:+.0%}": _scaled(lambda q: q.cerebellum.gk, s) for s in (-0.02, 0.02)},
    **{f"trunk kd {s:+.0%}": _scaled(lambda q: q.extensions.trunk_rate_gain, s)
       for s in (-0.05, 0.05)},
    **{f"trunk kp {s:+.0%}": _scaled(lambda q: q.extensions.trunk_gain, s) for s in (-0.05, 0.05)},
}


def load(name):
    """A set: a knob record of `PROBE` on `BASE`, or a set name or file."""
    if name.endswith(".npy"):
        return PROBE.at(sbbw_jax.load_params(str(BASE)), np.load(name))
    return sbbw_jax.load_params(name)


def _stack(trees):
    return jax.tree.map(lambda *x: jnp.stack(x), *trees)


def _walks(members):
    """30 s walks of `members` from their walking starts, one vmapped batch: per member
    (fell, speed [m/s], max |trunk pitch| [deg], peak GRF after 2 s [BW])."""
    states = [sbbw_jax.initial_state(m, "walking") for m in members]
    batch = jax.jit(jax.vmap(lambda p, s: sbbw_jax.simulate(p, s, SECONDS)))(
        _stack(members), _stack(states))
    out = metrics.trajectory_to_numpy(batch)
    rows = []
    for i, m in enumerate(members):
        tr = {k: v[i] for k, v in out.items()}
        g = metrics.gait_metrics(tr, m)
        rows.append((g["fell"], g["speed_mps"], g["max_abs_trunk_pitch_deg"],
                     assess_walk.peak_foot_grf_after_bw(tr, m)))
    return rows


def _slow_radii(members):
    """The slow variants' stride-map radii at `assess_walk.SLOW_SECTIONS`, (n, 2), and status."""
    slow = _stack([search_walk.slow_params(m) for m in members])
    radii, status = jax.jit(lambda ps: jax.lax.map(
        lambda p: floquet.section_radii(p, search_walk.SLOW_STRIDE_STEPS,
                                        assess_walk.SLOW_SECTIONS, search_walk.RADIUS_KRYLOV),
        ps))(slow)
    return np.asarray(radii), np.asarray(status)


def line(a, b, alphas):
    ua, ub = np.load(a), np.load(b)
    base = sbbw_jax.load_params(str(BASE))
    members = [PROBE.at(base, (1 - t) * ua + t * ub) for t in alphas]
    radii, status = _slow_radii(members)
    for t, (fell, v, pitch, grf), r, s in zip(alphas, _walks(members), radii, status):
        print(f"a {t:5.2f} | nominal {'falls' if fell else 'walks'}, {v:.4f} m/s, trunk "
              f"{pitch:.2f} deg, GRF after 2 s {grf:.3f} BW | slow radii "
              f"{' / '.join(f'{x:.2f}' for x in r)}{'' if s == 0 else f' (status {s})'}",
              flush=True)


def perturb(names, nominal):
    for name in names:
        p = load(name)
        p = p if nominal else search_walk.slow_params(p)
        rows = _walks([change(p) for change in CHANGES.values()])
        print(f"{name} ({'nominal' if nominal else 'slow variant'}): walks under "
              f"{sum(not r[0] for r in rows)} of {len(rows)}", flush=True)
        for label, (fell, v, _, grf) in zip(CHANGES, rows):
            print(f"  {label:26s} {'falls' if fell else 'walks'}, {v:.3f} m/s, "
                  f"GRF after 2 s {grf:.3f} BW", flush=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="mode", required=True)
    p_line = sub.add_parser("line")
    p_line.add_argument("a")
    p_line.add_argument("b")
    p_line.add_argument("alphas", type=lambda s: [float(x) for x in s.split(",")])
    p_perturb = sub.add_parser("perturb")
    p_perturb.add_argument("sets", nargs="+")
    p_perturb.add_argument("--nominal", action="store_true")
    args = parser.parse_args(argv)
    if args.mode == "line":
        line(args.a, args.b, args.alphas)
    else:
        perturb(args.sets, args.nominal)


if __name__ == "__main__":
    main()
