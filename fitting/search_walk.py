"""The exploratory gait search that produced the shipped `walk` set (2026-12-12 to 12-20).

CMA-ES stages in a unit cube of knobs (log scale for the loop gains), population 24, hard
mode, each generation one vmapped batch. Stages 1-6 searched the first 32 knobs
(`ORIGINAL_KNOBS`); four knee-flexor knobs were appended later (tonic BFS and GC, the LOA
pulse's VA and BFS entries, all starting at 0), then three of the optional FOW swing synergy
(GM's entry from 0, its centre 0.96 and width 0.2: docs/notes/2026-12-12-emg.md), and
`load_knobs` pads a shorter record with their start values, so an old record exports the same
set:

1. 5 s horizon, `fit_walk.stepping` cost, seed 0, sigma 0.15, from the stage-0 start
   (`fit_walk.starting_params`: W_PG rescaled to physiological torques, planted start);
   98 generations.
2. 10 s horizon, `fit_walk.gait` cost, seed 1, sigma 0.05, from stage 1's best, 110
   generations (the first shipped set; knobs in fitting/records/...-stage2.npy).
3. `--refine` stage 2, `fit_walk.quality` (point-8 terms), 10 s, seed 2, sigma 0.04, 120
   generations (records/...-stage3-quality.npy).
6. `--refine` stage 3, `fit_walk.humanlike`, 20 s, seed 6, sigma 0.03, 100 generations: the
   set shipped before session 5 (records/...-stage6-humanlike.npy). Stages 4-5 and the
   lesion-aware run (`--lesions`) were tried and not kept: docs/notes/2026-12-12-calibration.md.
   The set shipped in sessions 5-12 continues from stage 6 (notebook, sessions 4-5): gk_COM x4
   on stage 6's knobs (records/...-lesion-gk1x4-start.npy); `--refine` it with `humanlike`,
   20 s, seed 11, sigma 0.04, 15 generations, `--robust 0.002 --lesion-weight 5`
   (records/...-lesion-gk1x4-w5-notshipped.npy); `--refine` that over 30 s, seed 12, sigma
   0.02, 12 generations, same weights (records/...-lesion-30s-w5.npy); `--refine` that over
   30 s, seed 20, sigma 0.02, 25 generations, `--robust 0.002 --lesion-weight 5
   --pitch-weight 50`: its walking values (records/2026-12-12-trunk-w50.npy).
   The set shipped in sessions 13-26 continues from those knobs (`fitting/reproduce_walk.py`'s
   `REFINEMENTS` list every run's options; floquet notebook, sessions 9-13): gk_COM x1.05 and
   the COM channel's F2 x1.15, the growth term (`lyapunov-c`), the regularity hinge
   (`regularity-c`), then the radius term with the keep hinges (`radius-r2`, `r3`, `r5`) and
   last `--refine records/2026-12-18-radius-r5-notshipped.npy --cost humanlike --seconds 30
   --robust 0.002 --lesion-weight 5 --pitch-weight 100 --regularity-weight 10 --keep-weight 3
   --radius-weight 100 --hold swing_GM,swing_phase,swing_width,W_5_0 --sigma3 0.005 --seed3
   108 --stage3 15`: its walking values (records/2026-12-20-radius-r6.npy; F1 0.944).
   The set shipped since session 27 refits those knobs with Eq. 13's contact anchor
   (`--slip-anchor follow_point`; calibration notebook, session 27): `--refine
   records/2026-12-20-radius-r6.npy --slip-anchor follow_point --cost humanlike --seconds 20
   --lesion-weight 5 --pitch-weight 50 --hold swing_GM,swing_phase,swing_width,W_5_0 --sigma3
   0.04 --seed3 501 --stage3 150` (records/2026-12-23-follow-point-r501-notshipped.npy), then
   `--refine` that with `--keep-weight 3 --sigma3 0.02 --seed3 511 --stage3 60`, the rest
   alike (records/2026-12-23-follow-point-r511.npy), then that with `--keep-weight 3
   --radius-weight 100 --regularity-weight 10 --sigma3 0.005 --seed3 532 --stage3 15`: the
   shipped walking values (records/2026-12-24-follow-point-r532.npy; F1 0.891).
8. `--refine` stage 6 over all 36 knobs, `fit_walk.humanlike_knee` (stance knee flexion in
   loading response, per-foot GRF, hinges that keep stage 6's met targets), 20 s, seed 8,
   sigma 0.03: docs/notes/2026-12-12-stance-knee.md.

`--lesion-weight W` (session 4, point 9) adds W x `lesion_term` to the refinement
cost: the no-COM-loop and weak-trunk-loop variants' distance in 10 s over the nominal's, run in
the same vmapped batch. `--export ... --start-from SET` keeps SET's standing schedule and
initiation pulse: records/2026-12-24-follow-point-r532.npy exported `--slip-anchor
follow_point --start-from fitting/records/2026-12-23-follow-point-r511-launch.json` (r501's
standing schedule, `fitting/search_standing.py` stages A-B, and a launch searched on r511's
knobs graded by P2, `docs/notes/launch_criterion_probes.py search ... 100 10 5 11`) equals
walk.json byte for byte (records/2026-12-20-radius-r6.npy exported `--start-from
fitting/records/2026-12-20-radius-r6-init.json`, its own pulse from
records/2026-12-18-regularity-c-init-notshipped.json, is the set shipped in sessions 13-26,
records/2026-12-20-walk-force-matched.json, and the set shipped in sessions 5-12 was
trunk-w50's record exported with the lesion2-init pulse);
`--lesion-report KNOBS.npy ...` prints a record's cost, its lesion, pitch and slow terms and
the lesioned and slow variants' fall times.
`--pitch-weight W` (session 5) adds W x `pitch_term`: the nominal rollout's max |trunk pitch|
past 9 deg [rad], a margin below point 8's 10 deg bound (`fit_walk`'s own `pitch_over` hinge,
weight 5 past 9.7 deg, is small against a 30 s `humanlike` cost).
From gk_COM x4 (records/...-lesion-gk1x4-start.npy) two runs (20 s, then 30 s: the commands
below, the second `--refine`s the first's best with `--seconds 30 --stage3 12 --sigma3 0.02
--seed3 12`) gave records/...-lesion-30s-w5.npy: a candidate (17 of 28), not shipped, because
initiation and the trunk regress (docs/notes/2026-12-12-calibration.md, session 4); its
`--pitch-weight 50` refinement (the command above) was shipped in session 5.
`--slow-weight W` (session 6, point 3) adds W x `slow_term`: the fraction of `VARIANT_SECONDS`
the slow variant (f_PG 0.8, eta_PG 0.9, from its own start) is down, in the same vmapped
batch. Stage 7 (not kept; notebook) ran `--refine` stage 6 with `humanlike`, 20 s, seed 7,
sigma 0.03 and W 10 (then the flag `--slow`); session 6's refinements of the shipped knobs with
it (W 5 and 10) were not kept either (notebook).
`--orbit-weight W` (session 7, issue 4's acceptance 3) adds W x `orbit_term`: how far the
nominal rollout's last strides are from repeating (log scale); two 25-generation refinements of
the shipped knobs with W 2 and 5 (`--n-free 36`) found no set closer to a periodic orbit
(docs/notes/2026-12-12-floquet.md, session 7).
`--lyapunov-weight W` (session 9, issue 4's acceptance 3) adds W x `lyapunov_term`: the walk's
tangent growth a stride (`floquet.tangent_growth`, its largest Lyapunov multiplier) past 0.9;
with it the knob `f2_com` (the COM channel's F2), appended at the printed 0.6. Two refinements
with W 20 (one also `--orbit-weight 2`) brought the growth to 0.83-0.99 and F1 to 0.88 but lost
stride regularity and P2: 15 of 28 each, not shipped (docs/notes/2026-12-12-floquet.md, session 9).
`--regularity-weight W` (session 10) adds W x `regularity_term`: the nominal rollout's
joint-angle change over one period in its last 5 periods past 0.5 deg [deg]. With W 10 and
`--lyapunov-weight 20` from run C's knobs it found a stable period-1 orbit (float64 multipliers
0.91-0.97 at sections 12-40, stride RMS 0.40 deg) that meets 16 of 28: not shipped, P2's start
not yet searched for it (records/2026-12-18-regularity-c-notshipped.npy; floquet notebook).
`--keep-weight W` (session 11) adds W x `keep_term`: stage 8's hinges (`fit_walk.keep_terms`
weighted by `KEEP_WEIGHTS`: speed, trunk pitch past 9.7 deg, hip torque past 147 N m, swing
knee flexion) of the nominal rollout; `--lyapunov-strides N` sets the growth term's window
(default 20 strides from section 8). With W 2 from regularity-c's knobs it met 18 of 28 with
F1 0.967 but multipliers wandering 0.94-1.06 over sections 12-50: not shipped
(records/2026-12-18-keep-b-notshipped.npy; floquet notebook, session 11).
`--radius-weight W` (session 12, issue 4's acceptance 3) adds W x `radius_term`: the stride
map's largest |multiplier| at F1's sections 12, 20, 30 and 40 past 0.97, each from 10 Arnoldi
steps on the section's stride JVP (`floquet.section_radii`, within 0.01 of F1's ARPACK radii
on four sets but one section of trunk-w50's, 0.04; floquet notebook, session 12). With the
weight raised to 100 from r5's knobs it found the set shipped since session 13 (session 13).
`--hold NAME,...` (session 8) keeps the named knobs at the start's values in a refinement, e.g.
`--hold swing_GM,swing_phase,swing_width` searches the printed structure's knobs, the last
appended `W_5_0` (SO's REG entry) included, without the FOW extension.

The search is chaotic: a rerun finds a gait of the same kind, not bit-identical knobs once the
core's floating-point order changes. `fitting/fit_walk.py` is the checkpointed, resumable
version of stages 1-2 on `sbbw_jax.fit.fit_cmaes`; `fitting/reproduce_walk.py` chains stages
1, 2, 3 and 6, the start-up searches and the refinements after stage 6 in one command. Each
stage writes its best knobs (`NAME.npy`) and its cost history (`NAME.history.json`: per
generation, wall time, best so far and the generation's best).

Usage:
  python fitting/search_walk.py --stage1 98 --stage2 110 --out fitting/out/search
  python fitting/search_walk.py --refine fitting/out/search/stage2.npy --cost quality \
      --stage3 120 --out fitting/out/refine
  python fitting/search_walk.py --refine fitting/out/refine/quality.npy --cost humanlike \
      --seconds 20 --stage3 100 --sigma3 0.03 --seed3 6 --out fitting/out/humanlike
  python fitting/search_walk.py --refine \
      fitting/records/2026-12-12-search-walk-stage6-humanlike.npy --cost humanlike_knee \
      --seconds 20 --stage3 N --sigma3 0.03 --seed3 8 [--robust 0.002] --out fitting/out/knee
  python fitting/search_walk.py --refine fitting/records/2026-12-12-lesion-gk1x4-start.npy \
      --cost humanlike --seconds 20 --stage3 15 --sigma3 0.04 --seed3 11 --robust 0.002 \
      --lesion-weight 5 --out fitting/out/lesion-gk1x4
  python fitting/search_walk.py --refine fitting/records/2026-12-12-lesion-30s-w5.npy \
      --cost humanlike --seconds 30 --stage3 25 --sigma3 0.02 --seed3 20 --robust 0.002 \
      --lesion-weight 5 --pitch-weight 50 --out fitting/out/trunk50
  python fitting/search_walk.py --refine fitting/records/2026-12-12-trunk-w50.npy \
      --cost humanlike --seconds 30 --stage3 40 --sigma3 0.02 --seed3 40 --robust 0.002 \
      --lesion-weight 5 --pitch-weight 50 --slow-weight 5 --out fitting/out/slow-w5  # session 6
  python fitting/search_walk.py --export KNOBS.npy [--start-from walk] --out DIR  # walk.json
"""

import argparse
import pathlib
import sys
import typing

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax import costs, fit, floquet, sweep
from sbbw_jax.constants import BFS, GC, GM, IP, LOA, REG, SO, TA, VA

sys.path.insert(0, str(pathlib.Path(__file__).parent))
import assess_walk  # noqa: E402
import cma_stage  # noqa: E402
import fit_walk  # noqa: E402
import shipping  # noqa: E402

# Every record of this search was fitted with the force-matched slip anchor (the model's default
# before session 27); `--slip-anchor follow_point` searches and exports with Eq. 13's.
START = sbbw_jax.with_config(fit_walk.starting_params(), slip_anchor="force_matched")
LOG_SCALE = {"gk1", "gk2", "f2_trunk", "ia_com"}


def _knob(path, index=None):
    def set_value(p, v):
        return eqx.tree_at(path, p, v if index is None else path(p).at[index].set(v))
    return set_value


def knobs():
    """(name, lower, upper, start, setter) of every searched value."""
    w = np.asarray(START.pattern.synergy)
    phase, width = np.asarray(START.pattern.phase), np.asarray(START.pattern.width)
    rows = [(f"W_{m}_{u}", 0.0, 3 * float(w[m, u]) + 0.05, float(w[m, u]),
             _knob(lambda p: p.pattern.synergy, (m, u)))
            for m, u in zip(*np.nonzero(w)) if (m, u) != (GC, 3)]
    rows += [(f"phase_{k}", float(phase[k]) - 0.08, float(phase[k]) + 0.08, float(phase[k]),
              _knob(lambda p: p.pattern.phase, k)) for k in range(4)]
    rows += [(f"width_{k}", 0.05, 0.35, float(width[k]), _knob(lambda p: p.pattern.width, k))
             for k in range(4)]
    rows += [(f"tonic_{name}", 0.0, 0.3, 0.02, _knob(lambda p: p.motor.tonic, i))
             for name, i in (("IP", IP), ("GM", GM), ("VA", VA), ("TA", TA), ("SO", SO))]
    rows += [
        ("gk1", 0.3, 30.0, 3.0, _knob(lambda p: p.cerebellum.gk, 0)),
        ("gk2", 3.0, 300.0, 30.0, _knob(lambda p: p.cerebellum.gk, 1)),
        ("f2_trunk", 0.03, 1.0, 0.3, _knob(lambda p: p.cerebellum.f2, 1)),
        ("ia_com", 0.05, 5.0, 0.2, _knob(lambda p: p.cerebellum.i_a, 0)),
        ("x_com_ref", 0.0, 0.4, 0.25, _knob(lambda p: p.cerebellum.reference, 0)),
        ("hip_speed", 0.6, 1.5, 1.2, _knob(lambda p: p.initial.planted_hip_speed)),
        ("gc_thr", 0.0, 0.4, 0.0, _knob(lambda p: p.pattern.synergy, (GC, 3))),
        ("th_knee", 0.2, 1.2, 0.35, _knob(lambda p: p.reflex.threshold, 1)),
        ("th_hip", 0.2, 1.2, 0.55, _knob(lambda p: p.reflex.threshold, 2)),
        ("th_ankle", 0.0, 0.5, 0.35, _knob(lambda p: p.reflex.threshold, 0)),
    ]
    # Knee-flexor knobs (2026-12-12, docs/notes/2026-12-12-stance-knee.md), appended so that
    # a 32-knob record keeps its meaning (`load_knobs` pads it with these start values):
    # tonic BFS and GC, and the loading-response (LOA) pulse's VA and BFS entries, which
    # stage 0 leaves at 0 (only GM carries LOA).
    rows += [(f"tonic_{name}", 0.0, 0.3, 0.0, _knob(lambda p: p.motor.tonic, i))
             for name, i in (("BFS", BFS), ("GC", GC))]
    rows += [(f"W_{m}_{LOA}", 0.0, 0.4, 0.0, _knob(lambda p: p.pattern.synergy, (m, LOA)))
             for m in (VA, BFS)]
    # FOW swing-synergy knobs (docs/notes/2026-12-12-emg.md): the optional fifth pulse of
    # `params.ExtensionParams` (off as printed), GM's entry (terminal-swing hip extension),
    # its centre and width, appended at the printed values (weight 0: the printed model).
    rows += [("swing_GM", 0.0, 0.4, 0.0, _knob(lambda p: p.extensions.swing_synergy, GM)),
             ("swing_phase", 0.76, 1.16, 0.96, _knob(lambda p: p.extensions.swing_phase)),
             ("swing_width", 0.06, 0.34, 0.2, _knob(lambda p: p.extensions.swing_width))]
    # SO's entry in the regulation (REG) pulse (session 8, docs/notes/2026-12-12-emg.md): the
    # printed W_PG drives SO in THR only, a narrow late-stance burst, where people's soleus
    # rises through mid-stance; appended at the printed 0.
    rows += [(f"W_{SO}_{REG}", 0.0, 0.2, 0.0, _knob(lambda p: p.pattern.synergy, (SO, REG)))]
    # The COM channel's F2 (session 9, docs/notes/2026-12-12-floquet.md): with gk1 it moves the
    # leading multiplier across 1 (session 7, hypothesis E); appended at the printed 0.6, the
    # middle of its range, so old records export unchanged.
    rows += [("f2_com", 0.2, 1.0, 0.6, _knob(lambda p: p.cerebellum.f2, 0))]
    return rows


KNOBS = knobs()
ORIGINAL_KNOBS = 32  # the knobs of stages 1-6 and of their records
IS_LOG = np.array([k[0] in LOG_SCALE for k in KNOBS])
LOWER = np.array([k[1] for k in KNOBS])
UPPER = np.array([k[2] for k in KNOBS])


def _scaled(x):
    return np.where(IS_LOG, np.log(np.maximum(x, 1e-12)), x)


def to_unit(values):
    """Knob values -> unit cube."""
    lo, hi = _scaled(LOWER), _scaled(UPPER)
    return (_scaled(np.asarray(values)) - lo) / (hi - lo)


def load_knobs(path):
    """A knob record as a unit-cube point of `len(KNOBS)`: a shorter record (one saved before
    knobs were appended to `knobs()`) is padded with the unit-cube start values of the knobs
    it lacks, which leave the model as the record's own search saw it."""
    u = np.asarray(np.load(path), dtype=float)
    if u.shape[0] > len(KNOBS):
        raise ValueError(f"{path}: {u.shape[0]} knobs, more than the {len(KNOBS)} of knobs()")
    return padded(u)


def padded(u):
    """Unit-cube point `u` with the start values of the knobs after its last appended."""
    u = np.asarray(u, dtype=float)
    return np.concatenate([u, to_unit([k[3] for k in KNOBS])[u.shape[0]:]])


def use_slip_anchor(rule: str):
    """Search and export with `Config.slip_anchor` `rule` (every knob's base, `START`)."""
    global START
    START = sbbw_jax.with_config(START, slip_anchor=rule)


def params_at(u):
    """The model parameters at unit-cube point u (`len(KNOBS)`,)."""
    lo, hi = jnp.asarray(_scaled(LOWER)), jnp.asarray(_scaled(UPPER))
    v = lo + jnp.clip(u, 0, 1) * (hi - lo)
    v = jnp.where(IS_LOG, jnp.exp(v), v)
    p = START
    for i, knob in enumerate(KNOBS):
        p = knob[4](p, v[i])
    return p


LESIONED = ("no_com_loop", "weak_trunk_loop")  # issue 3 point 9: these must trip or fall
SLOW = {"pattern.frequency": 0.8, "pattern.intensity": 0.9}  # issue 3 point 3: must walk


def slow_params(params):
    """`params` with the `SLOW` pattern-generator values set exactly (a scale factor would
    round: 1.2 x (0.9 / 1.2) is 0.90000004 in float32)."""
    return eqx.tree_at(lambda p: (p.pattern.frequency, p.pattern.intensity), params,
                       tuple(jnp.asarray(SLOW[k], params.pattern.frequency.dtype)
                             for k in ("pattern.frequency", "pattern.intensity")))


VARIANT_SECONDS = 10.0  # s: the horizon of every variant's rollout
VARIANT_WEIGHT = 10.0  # `--lesions`' weight on each lesioned variant's survival fraction


def distance_and_up(traj):
    """(distance [m] walked before the fall, fraction of the samples up) of each rollout of the
    batch `traj` (leading axis: the rollouts), each (n,)."""
    alive = traj.status == 0
    last = jnp.maximum(jnp.sum(alive, axis=1) - 1, 0)
    x = traj.com[:, :, 0]
    return jnp.take_along_axis(x, last[:, None], axis=1)[:, 0] - x[:, 0], jnp.mean(alive, axis=1)


def _outcome(members, state=None):
    """`distance_and_up` over `VARIANT_SECONDS` of each member from `state`, or (None) each
    from its own walking start, one vmapped batch."""
    def run(q):
        return sbbw_jax.simulate(q, sbbw_jax.initial_state(q) if state is None else state,
                                 VARIANT_SECONDS)

    return distance_and_up(jax.vmap(run)(members.params))


def lesion_outcome(p):
    """`_outcome` of the `LESIONED` variants of `p` from `p`'s start (a lesion leaves the
    start as it is), each (2,)."""
    return _outcome(sweep.grid_members(p, [sweep.lesion_axis(LESIONED)]),
                    sbbw_jax.initial_state(p))


def lesion_survival(p):
    """Fraction of `VARIANT_SECONDS` each `LESIONED` variant of `p` stays up, (2,)."""
    return lesion_outcome(p)[1]


def slow_outcome(p):
    """`_outcome` of the `SLOW` (f_PG 0.8, eta_PG 0.9) variant of `p` from its own start
    (Appendix B's speeds at f_PG 0.8): (distance [m], fraction of `VARIANT_SECONDS` up),
    scalars."""
    axes = [sweep.param_axis(path, [value]) for path, value in SLOW.items()]
    distance, up = _outcome(sweep.grid_members(p, axes))
    return distance[0], up[0]


def slow_term(up):
    """`--slow-weight`'s term: the fraction of `VARIANT_SECONDS` the slow variant is down
    (1 - `up`, its survival fraction): 0 when it walks throughout, near 1 when it falls at
    once. Survival, not distance: point 3 asks that the slow variant walk (and reports its
    speed, paper 0.72 m/s), and a distance would pay the slow gait for walking fast."""
    return 1.0 - up


def nominal_distance(traj, seconds=VARIANT_SECONDS):
    """Distance [m] the nominal rollout `traj` walks in its first `seconds` (up to its fall)."""
    n = jnp.sum((traj.status == 0) & (traj.t < seconds))
    return traj.com[jnp.maximum(n - 1, 0), 0] - traj.com[0, 0]


LESION_FLOOR_M = 1.0  # the nominal distance in the ratio is at least this (a nominal that
#                       falls early cannot make the ratio large)


def lesion_term(lesioned_distance, nominal):
    """Mean over the lesioned variants of (distance walked before the fall in
    `VARIANT_SECONDS`) / (the nominal's distance in the same time), clipped to [0, 1.5]: about 1
    for a lesion the gait does not notice, 0 for one that falls at once (point 9 asks that each
    lesioned variant trips or falls within 10 s)."""
    ratio = jnp.asarray(lesioned_distance) / jnp.maximum(nominal, LESION_FLOOR_M)
    return jnp.mean(jnp.clip(ratio, 0.0, 1.5))


PITCH_MARGIN = float(np.deg2rad(9.0))  # rad: `pitch_term`'s hinge, below point 8's 10 deg


def pitch_term(traj):
    """relu(max |trunk pitch| before the fall - `PITCH_MARGIN`) [rad] of the rollout `traj`
    (`--pitch-weight`; point 8 bounds the pitch by 10 deg)."""
    return jax.nn.relu(fit_walk.max_trunk_pitch(traj) - PITCH_MARGIN)


ORBIT_STRIDES = 10  # `orbit_term` averages the last this many stride-to-stride differences
ORBIT_FLOOR = 1e-3  # `orbit_term`'s hinge: a difference below this counts as converged
ORBIT_FALLEN = 3.0  # `orbit_term` of a rollout that is down at its end (log10(1 / floor))


def stride_differences(traj, params):
    """|x(t_{k+1}) - x(t_k)| at the pattern generator's period T = 1 / f_PG, t_k = k T, of the
    rollout `traj` (one sample per step), x = (q without the hip's x [m, rad], qd [m/s,
    rad/s]), each x(t_k) interpolated linearly between the two samples around t_k (a stride
    is not a whole number of steps); shape (floor(t_end / T) - 2,)."""
    x = jnp.concatenate([traj.q[:, 1:], traj.qd], axis=1)
    period_steps = 1.0 / (params.pattern.frequency * params.config.dt)
    n_strides = int(traj.t.shape[0] * float(params.config.dt) * float(params.pattern.frequency))
    f = jnp.arange(1, n_strides) * period_steps
    i = jnp.clip(jnp.floor(f).astype(int), 0, x.shape[0] - 2)
    w = (f - i)[:, None]
    sections = (1 - w) * x[i] + w * x[i + 1]
    return jnp.linalg.norm(jnp.diff(sections, axis=0), axis=1)


def orbit_term(traj, params):
    """`--orbit-weight`'s term: relu(log10(mean of the last `ORBIT_STRIDES`
    `stride_differences` / `ORBIT_FLOOR`)), `ORBIT_FALLEN` if the rollout is down at its end. A
    gait on a stable periodic orbit (every Floquet multiplier inside the unit circle, issue 4)
    has stride differences that decay geometrically to the rounding floor; trunk-w50's (shipped
    in sessions 5-12) stay at 0.1-0.4 (a bounded, weakly expanding attractor:
    docs/notes/2026-12-12-floquet.md)."""
    late = jnp.mean(stride_differences(traj, params)[-ORBIT_STRIDES:])
    term = jax.nn.relu(jnp.log10(late / ORBIT_FLOOR))
    return jnp.where(traj.status[-1] == 0, term, ORBIT_FALLEN)


REGULARITY_STRIDES = 5  # `regularity_term` measures the last this many periods, as point 1 does
REGULARITY_MARGIN_DEG = 0.5  # `regularity_term`'s hinge, half point 1's 1 deg bound
REGULARITY_FALLEN_DEG = 5.0  # `regularity_term` of a rollout that is down at its end


def regularity_term(traj, params):
    """`--regularity-weight`'s term [deg]: relu(the joint angles' RMS change over one period in
    the last `REGULARITY_STRIDES` periods - `REGULARITY_MARGIN_DEG`), `REGULARITY_FALLEN_DEG` if
    the rollout is down at its end. Unlike `humanlike`'s squared regularity (0.002 at 1.9 deg)
    it is not small against the cost's other terms at the stride changes that matter (1 deg)."""
    t_start = traj.t[-1] - REGULARITY_STRIDES / params.pattern.frequency
    rms = jnp.rad2deg(jnp.sqrt(costs.stride_change_squared(traj, params, t_start)))
    term = jax.nn.relu(rms - REGULARITY_MARGIN_DEG)
    return jnp.where(traj.status[-1] == 0, term, REGULARITY_FALLEN_DEG)


# `--keep-weight`'s term: stage 8's hinges on the speed, trunk pitch past 9.7 deg, hip torque
# past 147 N m and swing knee flexion below 51 deg, 0 inside those margins of issue 3's bands.
keep_term = fit_walk.weighted_keep_terms


LYAPUNOV_START, LYAPUNOV_STRIDES, LYAPUNOV_DISCARD = 8, 20, 4  # `floquet.tangent_growth`'s
LYAPUNOV_TARGET = 0.9  # `lyapunov_term`'s hinge: a tangent growth a stride below this is enough
LYAPUNOV_FALLEN = 2.0  # `lyapunov_term` of a walk that is down by the end of its tangent strides


def lyapunov_term(params, strides=LYAPUNOV_STRIDES):
    """`--lyapunov-weight`'s term: relu(log(`floquet.tangent_growth` / `LYAPUNOV_TARGET`)) of the
    walk from its walking start (sections `LYAPUNOV_START` to `LYAPUNOV_START` + `strides`),
    `LYAPUNOV_FALLEN` if it falls. trunk-w50's (shipped in sessions 5-12) is about 1.1 (float32:
    log(1.1 / 0.9) = 0.2); issue 4's acceptance 3 asks for every multiplier inside 1."""
    growth, status = floquet.tangent_growth(params, floquet.stride_steps(START), LYAPUNOV_START,
                                            strides, LYAPUNOV_DISCARD)
    term = jax.nn.relu(jnp.log(growth / LYAPUNOV_TARGET))
    return jnp.where(status == 0, jnp.nan_to_num(term, nan=LYAPUNOV_FALLEN), LYAPUNOV_FALLEN)


RADIUS_SECTIONS = (12, 20, 30, 40)  # F1's sections (experiments/p16_floquet.py)
RADIUS_KRYLOV = 10  # Arnoldi steps a section: F1's ARPACK radii to 0.01 on four sets (session 12)
RADIUS_TARGET = 0.97  # `radius_term`'s hinge: a margin inside the unit circle
RADIUS_FALLEN = 1.0  # `radius_term` a section of a walk that is down by its last section


SLOW_RADIUS_SECTIONS = assess_walk.SLOW_SECTIONS  # those point 3's row reports: t = 15, 25 s
SLOW_STRIDE_STEPS = floquet.stride_steps(slow_params(START))
SLOW_RADIUS_FALLEN = 3.0  # `slow_radius_term` a section if down, and its cap: log(19.5 / 0.97)


def _hinged_radii(radii, status, sections, fallen, cap=jnp.inf):
    """Sum over `sections` of min(relu(log(radius / `RADIUS_TARGET`)), cap); `fallen` a
    section where the walk is down by its last section or the radius is not finite."""
    per_section = jnp.minimum(jax.nn.relu(jnp.log(radii / RADIUS_TARGET)), cap)
    term = jnp.sum(jnp.nan_to_num(per_section, nan=fallen))
    return jnp.where(status == 0, term, fallen * len(sections))


def radius_term(params):
    """`--radius-weight`'s term: the sum over `RADIUS_SECTIONS` of relu(log(radius /
    `RADIUS_TARGET`)), each the stride map's largest |multiplier| there (`floquet.section_radii`,
    what F1 computes); `RADIUS_FALLEN` a section if the walk falls. trunk-w50's radii (shipped
    in sessions 5-12) are 1.13 / 1.18 / 1.10 / 1.06 (float32): a term of 0.49; the set shipped
    in sessions 13-26 has 0.944 / 0.949 / 0.943 / 0.926: 0."""
    radii, status = floquet.section_radii(params, floquet.stride_steps(START), RADIUS_SECTIONS,
                                          RADIUS_KRYLOV)
    return _hinged_radii(radii, status, RADIUS_SECTIONS, RADIUS_FALLEN)


def slow_radius_term(params):
    """`radius_term` of the slow variant (`slow_params`) at `SLOW_RADIUS_SECTIONS`, each section
    capped at `SLOW_RADIUS_FALLEN`, which a fall also costs: a slow walk can survive 30 s on an
    unstable orbit (session 34: `walk_fow`'s slow radii 4.4 / 5.2, and it falls under 1-2 %
    changes of a gain), which a survival term does not see; a fall must cost more than any
    unstable walk."""
    radii, status = floquet.section_radii(slow_params(params), SLOW_STRIDE_STEPS,
                                          SLOW_RADIUS_SECTIONS, RADIUS_KRYLOV)
    return _hinged_radii(radii, status, SLOW_RADIUS_SECTIONS, SLOW_RADIUS_FALLEN,
                         SLOW_RADIUS_FALLEN)


def lesion_report(paths, seconds=20.0, cost=fit_walk.humanlike, lesion_weight=0.0,
                  pitch_weight=0.0, slow_weight=0.0, orbit_weight=0.0, lyapunov_weight=0.0,
                  regularity_weight=0.0, keep_weight=0.0, lyapunov_strides=LYAPUNOV_STRIDES,
                  radius_weight=0.0):
    """Per knob record: the nominal cost, its 10 s distance, its max trunk pitch and
    `pitch_term`, and each `LESIONED` variant's and the `SLOW` variant's distance and fall time
    in `VARIANT_SECONDS` (None: up to the end), as printed rows."""
    rows = []
    for path in paths:
        p = params_at(jnp.asarray(load_knobs(path)))
        traj = sbbw_jax.simulate(p, sbbw_jax.initial_state(p), seconds)
        nominal = float(nominal_distance(traj))
        distance, up = (np.asarray(x) for x in lesion_outcome(p))
        slow_m, slow_up = (float(x) for x in slow_outcome(p))
        base = float(cost(traj, p, None))
        term = float(lesion_term(distance, nominal))
        pitch = float(pitch_term(traj))
        slow = float(slow_term(slow_up))
        orbit = float(orbit_term(traj, p))
        regularity = float(regularity_term(traj, p))
        keep = float(keep_term(traj, p))
        lyapunov = (float(jax.jit(lyapunov_term, static_argnums=1)(p, lyapunov_strides))
                    if lyapunov_weight else None)
        radius = float(jax.jit(radius_term)(p)) if radius_weight else None
        rows.append({"knobs": str(path), "cost": base, "lesion_term": term,
                     "pitch_term": pitch, "orbit_term": orbit, "lyapunov_term": lyapunov,
                     "radius_term": radius,
                     "regularity_term": regularity, "keep_term": keep,
                     "max_pitch_deg": float(np.rad2deg(fit_walk.max_trunk_pitch(traj))),
                     "slow_term": slow,
                     "total": base + lesion_weight * term + pitch_weight * pitch
                     + slow_weight * slow + orbit_weight * orbit
                     + regularity_weight * regularity + keep_weight * keep
                     + (lyapunov_weight * lyapunov if lyapunov_weight else 0.0)
                     + (radius_weight * radius if radius_weight else 0.0),
                     "nominal_up_s": float(jnp.mean(traj.status == 0)) * seconds,
                     "nominal_10s_m": nominal,
                     **{f"{name}_m": float(d) for name, d in zip(LESIONED, distance)},
                     **{f"{name}_fall_s": None if u == 1 else float(u) * VARIANT_SECONDS
                        for name, u in zip(LESIONED, up)},
                     "slow_m": slow_m,
                     "slow_fall_s": None if slow_up == 1 else slow_up * VARIANT_SECONDS})
        print(rows[-1], flush=True)
    return rows


def evaluator(seconds, cost, lesions=False, robust=0.0, lesion_weight=0.0, pitch_weight=0.0,
              slow_weight=0.0, orbit_weight=0.0, lyapunov_weight=0.0, regularity_weight=0.0,
              keep_weight=0.0, lyapunov_strides=LYAPUNOV_STRIDES, radius_weight=0.0):
    """Batched cost of unit-cube points; with `lesions`, plus `VARIANT_WEIGHT` x the survival
    fraction of each lesioned variant (a gait its long loops do not carry is penalized). With
    `robust` > 0 the cost is the worse of the point and a copy whose planted start hip speed is
    scaled by 1 + `robust`: a gait that only walks on one rounding of its rollout (the search
    is chaotic; a vmapped batch and a single rollout differ in their last bits) is not kept.
    With `lesion_weight` W > 0, plus W x `lesion_term`: the lesioned variants' distance walked
    in `VARIANT_SECONDS` relative to the nominal rollout's (the same vmapped batch). With
    `pitch_weight` W > 0, plus W x `pitch_term` of the nominal rollout (max trunk pitch past
    9 deg). With `slow_weight` W > 0, plus W x `slow_term`: the fraction of `VARIANT_SECONDS`
    the slow (f_PG 0.8, eta_PG 0.9) variant is down (stage 7's `--slow` was W 10). With
    `orbit_weight` W > 0, plus W x `orbit_term` of the nominal rollout (how far its late
    strides are from repeating). With `regularity_weight` W > 0, plus W x `regularity_term` of
    the nominal rollout (its joint angles' stride change past 0.5 deg). With `keep_weight` W > 0,
    plus W x `keep_term` of the nominal rollout. With `lyapunov_weight` W > 0, plus W x
    `lyapunov_term` (the walk's tangent growth a stride past 0.9, over `lyapunov_strides`
    strides), and with `radius_weight` W > 0, plus W x `radius_term` (the stride map's largest
    |multiplier| at F1's sections past 0.97), members one after another (`jax.lax.map`: the
    tangent loop is compiled as one function only outside `vmap`)."""
    def rollout_cost(p):
        traj = sbbw_jax.simulate(p, sbbw_jax.initial_state(p), seconds)
        return cost(traj, p, None), traj

    def one(u):
        p = params_at(u)
        total, traj = rollout_cost(p)
        if lesion_weight:
            total = total + lesion_weight * lesion_term(lesion_outcome(p)[0],
                                                        nominal_distance(traj))
        if pitch_weight:
            total = total + pitch_weight * pitch_term(traj)
        if robust:
            nudged = eqx.tree_at(lambda q: q.initial.planted_hip_speed, p,
                                 p.initial.planted_hip_speed * (1.0 + robust))
            total = jnp.maximum(total, rollout_cost(nudged)[0])
        if lesions:
            total = total + VARIANT_WEIGHT * jnp.sum(lesion_survival(p))
        if slow_weight:
            total = total + slow_weight * slow_term(slow_outcome(p)[1])
        if orbit_weight:
            total = total + orbit_weight * orbit_term(traj, p)
        if regularity_weight:
            total = total + regularity_weight * regularity_term(traj, p)
        if keep_weight:
            total = total + keep_weight * keep_term(traj, p)
        return total
    def tangent_terms(u):
        p = params_at(u)
        return ((lyapunov_weight * lyapunov_term(p, lyapunov_strides) if lyapunov_weight else 0.0)
                + (radius_weight * radius_term(p) if radius_weight else 0.0))
    if not (lyapunov_weight or radius_weight):
        return jax.jit(jax.vmap(one))
    return jax.jit(lambda us: jax.vmap(one)(us) + jax.lax.map(tangent_terms, us))


def search(seconds, cost, generations, mean, sigma, seed, out, lesions=False, n_free=None,
           robust=0.0, lesion_weight=0.0, pitch_weight=0.0, slow_weight=0.0, orbit_weight=0.0,
           lyapunov_weight=0.0, regularity_weight=0.0, keep_weight=0.0, hold=(),
           lyapunov_strides=LYAPUNOV_STRIDES, radius_weight=0.0):
    """CMA-ES from unit-cube point `mean` (padded by `load_knobs`' rule if short); saves the best
    point (all `len(KNOBS)` knobs) to `out`. With `n_free`, only the first `n_free` knobs are
    searched (`ORIGINAL_KNOBS`: the search space of stages 1-6); the knobs named in `hold` are
    not searched either; those not searched stay at `mean`'s values. Also saves the final
    CMA-ES mean (`out` with suffix `.mean.npy`)."""
    unknown = set(hold) - {k[0] for k in KNOBS}
    if unknown:
        raise ValueError(f"hold: unknown knob(s) {sorted(unknown)}")
    free = [i for i, k in enumerate(KNOBS[:n_free]) if k[0] not in hold]
    return cma_stage.run(evaluator(seconds, cost, lesions, robust, lesion_weight, pitch_weight,
                                   slow_weight, orbit_weight, lyapunov_weight,
                                   regularity_weight, keep_weight, lyapunov_strides,
                                   radius_weight),
                         padded(mean), sigma, seed, generations, out, population=24,
                         free=free, start_competes=False, save_mean=True)


EXPORT_EPS = 0.3  # smoothing.eps of an exported set: smooth and hard speeds agree within 1 %
#                  there on the calibrated gaits (notebook, session 2); at 1 they differ by 13 %


SWING_TRAINABLES = [fit.Trainable(f"extensions.{name}")  # listed in changes.txt where moved
                    for name in ("swing_synergy", "swing_phase", "swing_width")]


def exported_params(u):
    """The walking set `export` writes for unit-cube point `u`: `params_at` with `EXPORT_EPS`."""
    return eqx.tree_at(lambda p: p.smoothing.eps, params_at(jnp.asarray(u)),
                       jnp.asarray(EXPORT_EPS))


def export(u, out: pathlib.Path, start_from=None):
    """Write the set at unit-cube point `u` as `OUT/walk.json` and its `OUT/changes.txt`; with
    `start_from` (a set name or file), its standing schedule and initiation pulse
    (`shipping.START_PATHS`, found by the start-up searches after the walking knobs) are
    kept."""
    params = shipping.with_start_up(exported_params(u), start_from)
    sbbw_jax.save_params(params, out / "walk.json")
    changes = fit.changes_between(sbbw_jax.paper_params(), params,
                                  fit_walk.trainables(START) + SWING_TRAINABLES)
    slip = ("" if params.config.slip_anchor == sbbw_jax.Config().slip_anchor
            else f" slip_anchor={params.config.slip_anchor!r};")
    (out / "changes.txt").write_text(
        "Values moved from paper_params() by fitting/search_walk.py (stage 0 rescaling of\n"
        "W_PG, tonic drive, then the CMA-ES stages of its docstring); config:\n"
        f"speed_mode='planted';{slip} smoothing.eps {EXPORT_EPS:g} (paper_params: 1).\n\n"
        + fit.format_changes(changes) + "\n")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="fitting/out/search")
    parser.add_argument("--stage1", type=int, default=98)
    parser.add_argument("--stage2", type=int, default=110)
    parser.add_argument("--export", metavar="KNOBS.npy", help="only write walk.json from knobs")
    parser.add_argument("--refine", metavar="KNOBS.npy",
                        help="skip stages 1-2: refine from KNOBS with --cost over --seconds")
    parser.add_argument("--cost", choices=["quality", "steady", "humanlike", "humanlike_knee",
                                         "humanlike_emg", "humanlike_unlock"],
                        default="quality")
    parser.add_argument("--seconds", type=float, default=10.0, help="refinement horizon [s]")
    parser.add_argument("--stage3", type=int, default=100, help="refinement generations")
    parser.add_argument("--sigma3", type=float, default=0.04)
    parser.add_argument("--seed3", type=int, default=2)
    parser.add_argument("--lesions", action="store_true",
                        help="refinement also penalizes lesioned variants that keep walking")
    parser.add_argument("--robust", type=float, default=0.0, metavar="EPS",
                        help="refinement cost: the worse of each point and a copy with the "
                             "planted hip speed x (1 + EPS)")
    parser.add_argument("--lesion-weight", type=float, default=0.0, metavar="W",
                        help="refinement cost + W x the lesioned (no COM loop, weak trunk loop) "
                             "variants' mean distance in 10 s over the nominal's")
    parser.add_argument("--pitch-weight", type=float, default=0.0, metavar="W",
                        help="refinement cost + W x relu(max |trunk pitch| - 9 deg) [rad] of "
                             "the nominal rollout")
    parser.add_argument("--slow-weight", type=float, default=0.0, metavar="W",
                        help="refinement cost + W x the fraction of 10 s the slow (f_PG 0.8, "
                             "eta_PG 0.9) variant is down")
    parser.add_argument("--orbit-weight", type=float, default=0.0, metavar="W",
                        help="refinement cost + W x relu(log10(the last 10 stride-to-stride "
                             "state differences' mean / 1e-3)) of the nominal rollout")
    parser.add_argument("--lyapunov-weight", type=float, default=0.0, metavar="W",
                        help="refinement cost + W x relu(log(the walk's tangent growth a "
                             "stride / 0.9)), floquet.tangent_growth over 20 strides")
    parser.add_argument("--lyapunov-strides", type=int, default=LYAPUNOV_STRIDES, metavar="N",
                        help="strides of --lyapunov-weight's tangent growth, from section "
                             f"{LYAPUNOV_START} (default {LYAPUNOV_STRIDES})")
    parser.add_argument("--radius-weight", type=float, default=0.0, metavar="W",
                        help="refinement cost + W x the sum over sections 12, 20, 30, 40 of "
                             "relu(log(the stride map's largest |multiplier| / 0.97))")
    parser.add_argument("--regularity-weight", type=float, default=0.0, metavar="W",
                        help="refinement cost + W x relu(the joint angles' RMS change a period "
                             "over the last 5 periods - 0.5 deg) [deg] of the nominal rollout")
    parser.add_argument("--keep-weight", type=float, default=0.0, metavar="W",
                        help="refinement cost + W x fit_walk.keep_terms weighted by KEEP_WEIGHTS "
                             "(speed, trunk pitch past 9.7 deg, hip torque past 147 N m, swing "
                             "knee) of the nominal rollout")
    parser.add_argument("--n-free", type=int, metavar="N",
                        help="refinement searches only the first N knobs (36: the refinements "
                             "of the shipped set, without the FOW swing knobs)")
    parser.add_argument("--hold", default="", metavar="NAME,...",
                        help="refinement keeps these knobs at the start's values (e.g. "
                             "swing_GM,swing_phase,swing_width: the printed structure)")
    parser.add_argument("--start-from", metavar="SET",
                        help="with --export: keep SET's standing schedule and initiation pulse")
    parser.add_argument("--lesion-report", nargs="+", metavar="KNOBS.npy",
                        help="only print each record's --cost over --seconds, lesion, pitch and "
                             "slow terms, the lesioned and slow variants' distances / fall "
                             "times")
    rules = typing.get_args(sbbw_jax.Config.__dataclass_fields__["slip_anchor"].type)
    parser.add_argument("--slip-anchor", choices=rules,
                        default=START.config.slip_anchor,
                        help="Config.slip_anchor of every searched and exported set (every "
                             "record before session 27: force_matched)")
    args = parser.parse_args(argv)
    use_slip_anchor(args.slip_anchor)
    if args.lesion_report:
        lesion_report(args.lesion_report, args.seconds, getattr(fit_walk, args.cost),
                      args.lesion_weight, args.pitch_weight, args.slow_weight, args.orbit_weight,
                      args.lyapunov_weight, args.regularity_weight, args.keep_weight,
                      args.lyapunov_strides, args.radius_weight)
        return
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.export:
        export(load_knobs(args.export), out, args.start_from)
        return
    if args.refine:
        third = search(args.seconds, getattr(fit_walk, args.cost), args.stage3,
                       load_knobs(args.refine), args.sigma3, args.seed3, out / f"{args.cost}.npy",
                       lesions=args.lesions, n_free=args.n_free, robust=args.robust,
                       lesion_weight=args.lesion_weight, pitch_weight=args.pitch_weight,
                       slow_weight=args.slow_weight, orbit_weight=args.orbit_weight,
                       lyapunov_weight=args.lyapunov_weight,
                       regularity_weight=args.regularity_weight, keep_weight=args.keep_weight,
                       lyapunov_strides=args.lyapunov_strides, radius_weight=args.radius_weight,
                       hold=tuple(filter(None, args.hold.split(","))))
        export(third, out)
        return
    start = to_unit([k[3] for k in KNOBS])
    first = search(5.0, fit_walk.stepping, args.stage1, start, 0.15, 0, out / "stage1.npy")
    second = search(10.0, fit_walk.gait, args.stage2, first, 0.05, 1, out / "stage2.npy")
    export(second, out)


if __name__ == "__main__":
    main()
