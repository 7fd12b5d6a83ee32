"""Search the standing schedule (`ModelParams.standing`) of a calibrated set by CMA-ES.

The walking values stay as they are: only the schedule a standing start holds until its
trigger is searched (`sbbw_jax.standing`): tonic drive of IP, GM, VA, TA and SO, and the
COM and trunk channels' gains gk, F2 and references. Each candidate is rolled out, hard mode,
with the trigger never reached, from `initial_state(p, "standing")` at each ankle angle of
the stage; cost = -10 x mean fraction of time up + mean squared sway (COM ahead of the mid-foot
[m], 0.3 x trunk pitch [rad]). Stages (docs/notes/2026-12-12-calibration.md, session 3):

A. one start (ankles 0.05 rad, Sect. 4.2), 10 s, sigma 0.25, seed 0, 80 generations, from the
   walking values with x_com_ref at the standing COM estimate and tonic TA 0.05, SO 0.1 m;
B. three starts (ankles 0.02, 0.05, 0.08 rad), 12 s, sigma 0.25, seed 1, 80 generations,
   from A's best.

Usage:
  python fitting/search_standing.py --params walk --out fitting/out/standing
  python fitting/search_standing.py --params walk --export KNOBS.npy --out DIR [--ship]
"""

import pathlib
import sys

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax.constants import GM, IP, MUSCLES, SO, TA, VA

sys.path.insert(0, str(pathlib.Path(__file__).parent))
import cma_stage  # noqa: E402
import shipping  # noqa: E402

NEVER_S = 1e6  # s: a trigger beyond any rollout
TONIC_MUSCLES = (IP, GM, VA, TA, SO)
# (name, lower, upper, log scale)
KNOBS = (("gk_com", 0.1, 300.0, True), ("gk_trunk", 0.5, 500.0, True),
         ("f2_com", 0.01, 10.0, True), ("f2_trunk", 0.01, 10.0, True),
         ("reference_com", -0.1, 0.4, False), ("reference_trunk", -0.3, 0.3, False),
         *((f"tonic_{MUSCLES[m]}", 0.0, 0.5 if m in (TA, SO) else 0.4, False)
           for m in TONIC_MUSCLES))
LOWER = np.array([np.log(k[1]) if k[3] else k[1] for k in KNOBS])
UPPER = np.array([np.log(k[2]) if k[3] else k[2] for k in KNOBS])
IS_LOG = np.array([k[3] for k in KNOBS])
STAGES = {"A": dict(ankles=(0.05,), seconds=10.0, sigma=0.25, seed=0, generations=80),
          "B": dict(ankles=(0.02, 0.05, 0.08), seconds=12.0, sigma=0.25, seed=1,
                    generations=80)}


def values_at(u):
    """Knob values at unit-cube point u (len(KNOBS),)."""
    v = jnp.asarray(LOWER) + jnp.clip(u, 0, 1) * jnp.asarray(UPPER - LOWER)
    return jnp.where(jnp.asarray(IS_LOG), jnp.exp(v), v)


def to_unit(values) -> np.ndarray:
    values = np.asarray(values, float)
    v = np.where(IS_LOG, np.log(np.where(IS_LOG, values, 1.0)), values)
    return (v - LOWER) / (UPPER - LOWER)


def with_schedule(base, u):
    """`base` with the standing schedule at u (walking values untouched)."""
    v = values_at(u)
    tonic = base.standing.tonic.at[jnp.asarray(TONIC_MUSCLES)].set(v[6:])
    schedule = eqx.tree_at(lambda s: (s.gk, s.f2, s.reference, s.tonic), base.standing,
                           (v[0:2], v[2:4], v[4:6], tonic))
    return eqx.tree_at(lambda p: p.standing, base, schedule)


def start_point(base) -> np.ndarray:
    """Stage A's start: the walking values, x_com_ref at the standing COM estimate (to 1 mm)."""
    cb = base.cerebellum
    y0 = round(float(sbbw_jax.initial_state(base, "standing").previous_estimate[0, 0]), 3)
    tonic = np.asarray(base.motor.tonic)[list(TONIC_MUSCLES)]
    tonic[[3, 4]] = 0.05, 0.1  # TA, SO
    return to_unit([*np.asarray(cb.gk), *np.asarray(cb.f2), float(y0),
                    float(cb.reference[1]), *tonic])


def evaluator(base, ankles, seconds):
    """Batched (cost, worst fraction of time up) of unit-cube points."""
    base = eqx.tree_at(lambda p: p.pattern.initiation_onset, base, jnp.asarray(NEVER_S))

    def one(u):
        p = with_schedule(base, u)

        def from_ankle(a):
            q = eqx.tree_at(lambda p: p.initial.standing_ankle, p, a)
            tr = sbbw_jax.simulate(q, sbbw_jax.initial_state(q, "standing"), seconds)
            up = (tr.status == 0).astype(tr.t.dtype)
            foot = tr.contact_position[:, :2, 0].mean(axis=1)
            sway = (tr.com[:, 0] - foot) ** 2 + 0.3 * tr.q[:, 2] ** 2
            return jnp.mean(up), jnp.sum(up * sway) / jnp.maximum(jnp.sum(up), 1)
        up, sway = jax.vmap(from_ankle)(jnp.asarray(ankles))
        return -10 * jnp.mean(up) + jnp.mean(sway), jnp.min(up)
    return jax.jit(jax.vmap(one))


def search(base, stage, mean, out: pathlib.Path, scale: float = 1.0):
    """One stage of `STAGES` (`scale` x its generations); returns its best knobs (also
    `OUT/stageX.npy`)."""
    cfg = STAGES[stage]
    return cma_stage.run(evaluator(base, cfg["ankles"], cfg["seconds"]), mean, cfg["sigma"],
                         cfg["seed"], max(1, round(scale * cfg["generations"])),
                         out / f"stage{stage}.npy", diagnostic="worst_start_up")


def export(base, u, out: pathlib.Path, ship: bool):
    """Write `OUT/walk.json` (base with the schedule at u) and `OUT/standing.changes.txt`."""
    params = with_schedule(base, jnp.asarray(u))
    sbbw_jax.save_params(params, out / "walk.json")
    v = np.asarray(values_at(jnp.asarray(u)))
    lines = [f"{name}: {value:.6g}" for (name, *_), value in zip(KNOBS, v, strict=True)]
    text = ("Standing schedule (ModelParams.standing) found by fitting/search_standing.py;\n"
            "the paper gives none (paper_params: the walking values, tonic 0):\n"
            + "\n".join(lines) + "\n")
    (out / "standing.changes.txt").write_text(text)
    if ship:
        shipping.ship_set(out / "walk.json", text)


def search_both(base, out: pathlib.Path, scale: float = 1.0):
    """Stages A then B; B's best knobs."""
    return search(base, "B", search(base, "A", start_point(base), out, scale), out, scale)


if __name__ == "__main__":
    cma_stage.main(__doc__, "fitting/out/standing", search_both, export)
