"""Grid of a softer heel pad, a push-off entry and the ankle's reflex threshold (session 20).

The base is `--params` with the knobs of a `fitting/search_landing.py` record (default: `walk`
with session 19's run 7, the first `walk_braking`; `--record none`: the set as it is). One
vmapped batch of 30 s hard-mode rollouts from the base's walking start: every triple of an
offset added to the ankle's stretch-reflex threshold (`reflex.threshold[ANKLE]`, the onset of
TA's presynaptic inhibition), `contact.heel_pad[0]` (the heel's vertical stiffness relative to
the toe's, 1 as printed) and a scale of W_PG[MUSCLE, THR] (the push-off pulse's entry that holds
the speed). Prints per triple: fell, steady speed [m/s], the peak vertical GRF after 2 s [BW]
(issue 3 point 8), the median heel-to-toe time [ms], the peak hip torque [N m] (point 8: <=
150), SO's cycle correlation with the human EMG over the first 10 s (P7's measure; issue 3 point
4: >= 0.6) and the P5 features present. `--save TH,H,S OUT.npy` writes the triple's set as a
unit-cube point of `fitting/search_landing.py --knobs heel`, for its `show` and `export`.

Usage (from the repository root):
  python docs/notes/heel_pad_grid.py [--params walk] [--record KNOBS.npy --knobs braking] \
      [--muscle SO] [--thresholds 0,0.01] [--heels 1,0.97] [--scales 1,1.04] \
      [--save 0.015,0.96,1.06 OUT.npy]
"""

import argparse
import pathlib
import sys

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax import analysis, constants, metrics

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "fitting"))
sys.path.insert(0, str(ROOT / "experiments"))
import assess_walk  # noqa: E402
import p07_emg  # noqa: E402
import search_landing  # noqa: E402

RUN7 = ROOT / "fitting" / "records" / "2026-12-22-landing-grf-run7.npy"


def variant(base, threshold: float, heel: float, muscle: int, scale: float):
    """`base` with `threshold` added to the ankle's reflex threshold, the heel pad's stiffness
    `heel` and W_PG[muscle, THR] x `scale`."""
    p = eqx.tree_at(lambda q: q.reflex.threshold, base,
                    base.reflex.threshold.at[constants.ANKLE].add(threshold))
    p = eqx.tree_at(lambda q: q.contact.heel_pad, p, p.contact.heel_pad.at[0].set(heel))
    return eqx.tree_at(lambda q: q.pattern.synergy, p,
                       p.pattern.synergy.at[muscle, constants.THR].multiply(scale))


def so_correlation(tr: dict, params, seconds: float = 10.0) -> float | None:
    """SO's P7 correlation over the first `seconds` of trajectory `tr`."""
    first = {k: v[:int(round(seconds / params.config.dt))] for k, v in tr.items()}
    profiles = p07_emg.cycle_profiles(first, analysis.plausible_cycles(
        metrics.gait_metrics(first, params), params))
    if profiles is None:
        return None
    model, human = profiles
    return p07_emg.pearson(model[constants.SO], human[constants.SO])


def grid(base, thresholds, heels, muscle: int, scales, seconds: float = 30.0):
    """Print one row per (threshold, heel, scale) triple of one vmapped batch of rollouts."""
    triples = [(t, h, s) for t in thresholds for h in heels for s in scales]
    members = [variant(base, t, h, muscle, s) for t, h, s in triples]
    start = sbbw_jax.initial_state(base, "walking")
    stacked = jax.tree.map(lambda *x: jnp.stack(x), *members)
    out = metrics.trajectory_to_numpy(
        jax.jit(jax.vmap(lambda p: sbbw_jax.simulate(p, start, seconds)))(stacked))
    print("threshold  heel_pad[0]  scale  fell  speed [m/s]  GRF after 2 s [BW]  "
          "heel-to-toe [ms]  hip [N m]  SO r  P5 features")
    for i, ((t, h, s), p) in enumerate(zip(triples, members)):
        tr = {k: v[i] for k, v in out.items()}
        m = analysis.plausible_cycles(metrics.gait_metrics(tr, p), p)
        grf = assess_walk.peak_foot_grf_after_bw(tr, p)
        features = [f for f, on in (m.get("pathological_features") or {}).items() if on]
        speed = "-" if m["speed_mps"] is None else f"{m['speed_mps']:.3f}"
        lag = search_landing.landing_measures(tr, p)["toe_lag_s"]
        lag_ms = f"{1e3 * np.median(lag):.1f}" if lag.size else "-"
        grf_bw = "-" if grf is None else f"{grf:.3f}"
        hip = m["peak_joint_torque_nm"]["hip"]
        so_r = so_correlation(tr, p)
        print(f"{t:+9.3f}  {h:11.3f}  {s:5.2f}  {'yes' if m['fell'] else 'no':4s}  "
              f"{speed:>11s}  {grf_bw:>18s}  {lag_ms:>16s}  {hip:9.1f}  "
              f"{'-' if so_r is None else f'{so_r:.3f}':>5s}  "
              f"{', '.join(features) or 'none'}",
              flush=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", default="walk")
    parser.add_argument("--record", default=str(RUN7), metavar="KNOBS.npy",
                        help="'none': the set as it is")
    parser.add_argument("--knobs", default="braking", choices=tuple(search_landing.KNOB_SETS))
    parser.add_argument("--muscle", default="SO", choices=constants.MUSCLES)
    parser.add_argument("--thresholds", default="0")
    parser.add_argument("--heels", default="1,0.99,0.98,0.97,0.96,0.95,0.94")
    parser.add_argument("--scales", default="1,1.02,1.04,1.06,1.08,1.1")
    parser.add_argument("--save", nargs=2, metavar=("TH,H,S", "OUT.npy"))
    parser.add_argument("--seconds", type=float, default=30.0)
    args = parser.parse_args(argv)
    base = sbbw_jax.load_params(args.params)
    if args.record != "none":
        base = search_landing.Probe(args.knobs).at(base, np.load(args.record))
    muscle = constants.MUSCLES.index(args.muscle)
    if args.save:
        threshold, heel, scale = (float(x) for x in args.save[0].split(","))
        u = search_landing.Probe("heel").unit(variant(base, threshold, heel, muscle, scale))
        np.save(args.save[1], u)
        return
    values = lambda text: [float(x) for x in text.split(",")]  # noqa: E731
    grid(base, values(args.thresholds), values(args.heels), muscle, values(args.scales),
         args.seconds)


if __name__ == "__main__":
    main()
