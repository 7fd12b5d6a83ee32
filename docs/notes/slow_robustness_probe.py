"""Probe for the calibration notebook (sessions 42-43): does a set's slow variant (f_PG 0.8,
eta_PG 0.9, issue 3 point 3) keep walking 30 s hard from perturbed starts and under small gain
changes? One vmapped batch in the current precision (`JAX_ENABLE_X64=1` for float64).

`starts SET R,...`: from its walking start and from starts with the planted hip speed scaled by
1 + R (`fitting/search_landing.faster_start`). `gains SET`: under `GAIN_CHANGES`, one value
scaled per rollout (`fitting/search_landing.scaled_copies`). `knobs SET D`: each knob of the
landing search (`fitting/search_landing.py --knobs heel_loops --hold swing_phase,swing_width`)
moved by -D and +D in its unit cube, one at a time; `random SET SIGMA N SEED`: N moves of all
those knobs at once, each coordinate normal with SD SIGMA (as a CMA-ES sample). Prints each
rollout's fall time or mean speed.

Usage: python docs/notes/slow_robustness_probe.py starts walk_fow 0.001,0.002,-0.002,0.005
       python docs/notes/slow_robustness_probe.py gains walk_fow
       python docs/notes/slow_robustness_probe.py knobs walk_fow 0.01
       python docs/notes/slow_robustness_probe.py random walk_fow 0.007 16 0
"""

import pathlib
import sys

import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax import metrics

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "fitting"))
import search_landing  # noqa: E402
import search_walk  # noqa: E402

SECONDS = 30.0
# (target path, scale): the trunk loop's gain +-1-2 %, the COM loop's gain and reference +-1 %,
# IP's RET entry of W_PG -1-2 % (IP, RET = 0, 2).
GAIN_CHANGES = (*(("cerebellum.gk[1]", s) for s in (0.98, 0.99, 1.01, 1.02)),
                *(("cerebellum.gk[0]", s) for s in (0.99, 1.01)),
                *(("cerebellum.reference[0]", s) for s in (0.99, 1.01)),
                *(("pattern.synergy[0,2]", s) for s in (0.98, 0.99)))


def rollouts(members, seconds: float, pushes=None) -> dict:
    """Numpy trajectories of `members`, one vmapped batch from each member's walking start,
    each with its push force per step [N] (`pushes`; none by default)."""
    stack = lambda *x: jnp.stack(x)  # noqa: E731
    starts = [sbbw_jax.initial_state(p, "walking") for p in members]
    forces = pushes if pushes is not None else [
        search_landing.push_forces(p, seconds, 0.0, 0.0) for p in members]
    run = jax.jit(jax.vmap(lambda p, s, f: sbbw_jax.simulate(
        p, s, seconds, sbbw_jax.Drive(push_force=f))))
    return metrics.trajectory_to_numpy(run(jax.tree.map(stack, *members),
                                           jax.tree.map(stack, *starts), jnp.stack(forces)))


def run(members, labels):
    """Print each member's 30 s slow walk from its own walking start: fall time or speed."""
    out = rollouts(members, SECONDS)
    for i, (p, label) in enumerate(zip(members, labels, strict=True)):
        m = metrics.gait_metrics({k: v[i] for k, v in out.items()}, p)
        print(f"{label:28s} " + (f"falls {m['fall_time_s']:.1f} s" if m["fell"]
                                 else f"walks, {m['speed_mps']:.2f} m/s"))


if __name__ == "__main__":
    mode, name = sys.argv[1], sys.argv[2]
    slow = search_walk.slow_params(sbbw_jax.load_params(name))
    if mode == "starts":
        scales = [0.0] + [float(r) for r in sys.argv[3].split(",")]
        run([search_landing.faster_start(slow, r) for r in scales],
            [f"planted hip speed x(1 {r:+g})" for r in scales])
    elif mode in ("knobs", "random"):
        base = sbbw_jax.load_params(name)
        probe = search_landing.Probe("heel_loops", hold=("swing_phase", "swing_width"))
        u0, size = probe.unit(base), float(sys.argv[3])
        if mode == "knobs":
            moves = [(f"{knob} {sign * size:+g}", sign * size * np.eye(u0.size)[i])
                     for i, (knob, *_) in enumerate(probe.knobs) for sign in (-1, 1)]
        else:
            rng = np.random.default_rng(int(sys.argv[5]))
            moves = [(f"random {k}, |move| {np.linalg.norm(d):.3f}", d) for k, d in
                     enumerate(size * rng.standard_normal((int(sys.argv[4]), u0.size)))]
        run([slow] + [search_walk.slow_params(probe.at(base, u0 + d)) for _, d in moves],
            ["as it is"] + [label for label, _ in moves])
    else:
        run([slow, *search_landing.scaled_copies(slow, GAIN_CHANGES)],
            ["as it is"] + [f"{path} x{s:g}" for path, s in GAIN_CHANGES])
