"""The segment between two knob records: does the nominal gait walk, its slow variant, its lesions?

Points u(a) = (1 - a) A + a B of `search_walk`'s unit cube for `--steps` values of a in [0, 1];
each point's nominal rollout and its slow variant (f_PG 0.8, eta_PG 0.9, issue 3 point 3), each
over `--seconds` from its own walking start (the slow one's speeds at f_PG 0.8 since session 23,
as `initial_state` reads Appendix B; the nominal's before), and its `search_walk.LESIONED` variants
over `search_walk.VARIANT_SECONDS` (as `--lesion-weight` sees them), in one vmapped batch. Prints
per point: the nominal's fall time, speed and max trunk pitch, the slow variant's fall time,
speed and failure, each lesioned variant's fall time.

Usage: python fitting/probe_slow_line.py A.npy B.npy [--steps 11] [--seconds 30]

The lesions' columns were added after the first line (shipped -> stage 7) was run.
"""

import argparse
import pathlib
import sys

import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax import analysis
from sbbw_jax.metrics import gait_metrics, trajectory_to_numpy

sys.path.insert(0, str(pathlib.Path(__file__).parent))
import search_walk  # noqa: E402


def _fall(up):
    """A variant's fall time from its fraction of `VARIANT_SECONDS` up ('-': no fall)."""
    return "-" if up == 1 else f"{up * search_walk.VARIANT_SECONDS:.2f} s"


def _outcome(metrics):
    """'fell at T s' or 'ok' for a rollout's gait metrics."""
    return f"fell at {metrics['fall_time_s']:.2f} s" if metrics["fell"] else "ok"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a")
    parser.add_argument("b")
    parser.add_argument("--steps", type=int, default=11)
    parser.add_argument("--seconds", type=float, default=30.0)
    args = parser.parse_args(argv)
    ua, ub = search_walk.load_knobs(args.a), search_walk.load_knobs(args.b)
    alphas = np.linspace(0.0, 1.0, args.steps)
    points = jnp.asarray([(1 - a) * ua + a * ub for a in alphas])

    def both(u):
        p = search_walk.params_at(u)
        slow = search_walk.slow_params(p)
        return (sbbw_jax.simulate(p, sbbw_jax.initial_state(p), args.seconds),
                sbbw_jax.simulate(slow, sbbw_jax.initial_state(slow), args.seconds), p, slow,
                search_walk.lesion_survival(p))

    nominal, slow, p, ps, lesion_up = jax.jit(jax.vmap(both))(points)
    for i, a in enumerate(alphas):
        out = []
        for traj, params in ((nominal, p), (slow, ps)):
            one = jax.tree_util.tree_map(lambda x, i=i: np.asarray(x[i]), traj)
            p_i = jax.tree_util.tree_map(lambda x, i=i: x[i], params)
            m = analysis.plausible_cycles(gait_metrics(one, p_i), p_i)
            out.append((m, analysis.failure_mode(trajectory_to_numpy(one), p_i)))
        (mn, _), (ms, fs) = out
        print(f"a {a:.2f} | nominal {_outcome(mn)}"
              f", {analysis.fmt(mn['speed_mps'])} m/s, pitch {mn['max_abs_trunk_pitch_deg']:.2f}"
              f" | slow {_outcome(ms)}, "
              f"{analysis.fmt(ms['speed_mps'])} m/s, {fs} | lesions fall at "
              + ", ".join(f"{name} {_fall(u)}"
                          for name, u in zip(search_walk.LESIONED, np.asarray(lesion_up[i]))),
              flush=True)


if __name__ == "__main__":
    main()
