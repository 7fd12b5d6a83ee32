"""Probe for the calibration notebook (sessions 42-43): the line in `fitting/search_landing.py
--knobs heel_loops`' unit cube from A to B (`--hold swing_phase,swing_width`, around the shipped
`walk_fow`), as session 35's midpoint of sr6 and sr8. Per point a (A + a (B - A)): the 30 s hard
walk (fall or speed; the GRF after 2 s and the hip's torque), P10's pushes over 15 s (+60 N and
+70 N at 0 %, -90 N at 50 % of the 4th cycle: fall or speed over the last 2 s), and the slow
variant over 30 s as it is and under `slow_robustness_probe.GAIN_CHANGES` (how many of the 11
walk). One vmapped batch a kind of rollout, 4 points a batch, in the current precision.

`random CENTRE.npy SIGMA N SEED DIR`: the same of N random points about CENTRE, each coordinate
normal with SD SIGMA (as CMA-ES samples), the points saved to DIR (`random7.npy`,
`random28.npy`, ...): the slow walk survives 30 s as by a coin toss beyond about 0.01 of a point
(session 43), so screening many points for the rows a search cannot follow is cheaper than
searching.

Usage: python docs/notes/push_line_probe.py A.npy B.npy 0,0.25,0.5,0.75,1
       python docs/notes/push_line_probe.py random B.npy 0.01 32 0 DIR
       (A.npy "walk_fow": the shipped set's own point)
"""

import pathlib
import sys

import numpy as np

import sbbw_jax
from sbbw_jax import metrics

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "fitting"))
sys.path.insert(0, str(ROOT / "docs" / "notes"))
import assess_walk  # noqa: E402
import search_landing  # noqa: E402
import search_walk  # noqa: E402
from slow_robustness_probe import GAIN_CHANGES, rollouts  # noqa: E402

PUSHES = ((60.0, 0.0), (70.0, 0.0), (-90.0, 0.5))  # (N, forward +; onset phase)
WINDOW_S = 2.0  # s: the speed window at the end of a pushed rollout (P10's)


def fall_or_speed(out, i, params, window=None):
    """'F t' if rollout i fell, else its speed [m/s] (over the last `window` s if given)."""
    tr = {k: v[i] for k, v in out.items()}
    m = metrics.gait_metrics(tr, params)
    if m["fell"]:
        return f"F {m['fall_time_s']:.1f}"
    if window is None:
        return f"{m['speed_mps']:.2f}"
    late = tr["t"] >= tr["t"][-1] - window
    x = tr["com"][late, 0]
    return f"{(x[-1] - x[0]) / (tr['t'][late][-1] - tr['t'][late][0]):.2f}"


def nominal_peaks(out, i, params) -> str:
    """Point 8's two thinnest rows of rollout i: the GRF peak after 2 s [BW] and the hip's peak
    torque [N m] ("" if it fell)."""
    tr = {k: v[i] for k, v in out.items()}
    m = metrics.gait_metrics(tr, params)
    if m["fell"]:
        return ""
    grf = assess_walk.peak_foot_grf_after_bw(tr, params)
    return f" (GRF {grf:.3f} BW, hip {m['peak_joint_torque_nm']['hip']:.1f} N m)"


def screen(points, labels, chunk: int = 4):
    """Print each point's 30 s walk, `PUSHES` and slow-variant robustness, `chunk` points a
    batch (the trajectories of a batch are held in memory)."""
    per = 1 + len(GAIN_CHANGES)
    for at in range(0, len(points), chunk):
        batch = points[at:at + chunk]
        walks = rollouts(batch, 30.0)
        pushed = rollouts([p for p in batch for _ in PUSHES], 15.0, [
            search_landing.push_forces(p, 15.0, f, ph) for p in batch for f, ph in PUSHES])
        slow = [search_walk.slow_params(p) for p in batch]
        slow_members = [q for s in slow
                        for q in (s, *search_landing.scaled_copies(s, GAIN_CHANGES))]
        slowed = rollouts(slow_members, 30.0)
        for k, (label, p) in enumerate(zip(labels[at:at + chunk], batch, strict=True)):
            cells = [fall_or_speed(pushed, k * len(PUSHES) + j, p, WINDOW_S)
                     for j in range(len(PUSHES))]
            slow_up = [not metrics.gait_metrics(
                {key: v[k * per + j] for key, v in slowed.items()},
                slow_members[k * per + j])["fell"] for j in range(per)]
            print(f"{label}: walk {fall_or_speed(walks, k, p)}{nominal_peaks(walks, k, p)}  "
                  + "  ".join(f"{f:+.0f}@{ph:g}: {c}" for (f, ph), c in zip(PUSHES, cells))
                  + f"  slow {'walks' if slow_up[0] else 'falls'}, {sum(slow_up)} of {per} up",
                  flush=True)


if __name__ == "__main__":
    probe = search_landing.Probe("heel_loops", hold=("swing_phase", "swing_width"))
    base = sbbw_jax.load_params("walk_fow")
    unit = lambda f: probe.unit(base) if f == "walk_fow" else np.load(f)  # noqa: E731
    if sys.argv[1] == "random":
        centre, sigma, n, seed = unit(sys.argv[2]), float(sys.argv[3]), *map(int, sys.argv[4:6])
        us = [centre] + search_landing.screen_points(centre, sigma, n, seed)
        labels = ["centre"] + [f"random {k:2d}" for k in range(n)]
        for label, u in zip(labels, us, strict=True):
            np.save(pathlib.Path(sys.argv[6]) / f"{label.replace(' ', '')}.npy", u)
    else:
        a_u, b_u = unit(sys.argv[1]), unit(sys.argv[2])
        alphas = [float(a) for a in sys.argv[3].split(",")]
        us = [a_u + a * (b_u - a_u) for a in alphas]
        labels = [f"a {a:4.2f}" for a in alphas]
    screen([probe.at(base, u) for u in us], labels)
