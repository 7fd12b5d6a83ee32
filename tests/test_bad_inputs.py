"""Every bad input the boundary refuses: each error names the field and its allowed range.

One parametrized table (`BAD`) of distinct bad inputs: parameter values, shapes and dtypes,
`Config` fields, initial states, drives, horizons and files. Each goes through the public entry
point (`simulate`, `load_params`, `sweep.load_config`) and must raise `ValueError` whose text
names the field and what it allows. Nothing here compiles a rollout: the checks run before jit.
The last tests cover traced (vmapped) bad members, which are flagged per member.
"""

import dataclasses
import json
import operator

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import sbbw_jax as sj
from sbbw_jax import sweep, validate
from sbbw_jax.constants import STATUS_OK


def at(path, value):
    """A corruption: `params` with the dotted field set to `value` (or `value(old)`)."""
    def corrupt(p):
        get = operator.attrgetter(path)
        old = get(p)
        new = value(old) if callable(value) else value
        return eqx.tree_at(get, p, jnp.asarray(new, dtype=getattr(new, "dtype", old.dtype)))
    return corrupt


def config(**changes):
    # dataclasses.replace skips Config's own checks, as a hand-built Config would.
    return lambda p: dataclasses.replace(p, config=dataclasses.replace(p.config, **changes))


def _simulate_params(corrupt, seconds=0.01):
    def run(p, state, tmp_path):
        sj.simulate(corrupt(p), state, seconds)
    return run


def _simulate_state(change):
    def run(p, state, tmp_path):
        sj.simulate(p, change(p, state), 0.01)
    return run


def _simulate_drive(drive):
    def run(p, state, tmp_path):
        sj.simulate(p, state, 0.01, drive)
    return run


def _simulate_seconds(seconds):
    def run(p, state, tmp_path):
        sj.simulate(p, state, seconds)
    return run


def _plant(field, value):
    def change(p, state):
        get = lambda s: getattr(s.plant, field)  # noqa: E731
        return eqx.tree_at(get, state, value(get(state)))
    return change


def _file(edit):
    def run(p, state, tmp_path):
        path = tmp_path / "p.json"
        sj.save_params(p, path)
        data = json.loads(path.read_text())
        edit(data)
        path.write_text(json.dumps(data))
        sj.load_params(path)
    return run


def _sweep_config(data):
    def run(p, state, tmp_path):
        path = tmp_path / "sweep.json"
        path.write_text(json.dumps(data))
        sweep.load_config(path)
    return run


DT_BOUND = r"the explicit stability bound is dt < [0-9.e-]+ s"
JOINT_RANGE = r"within the joint range \[joint_limits\.lower, joint_limits\.upper\]: ankle \["

# (id, call(params, state, tmp_path), regex naming the field and the allowed range)
BAD = [
    # ---- parameter values
    ("negative mass", _simulate_params(at("body.mass", lambda m: m.at[2].set(-1.0))),
     r"body\.mass must be > 0, got .* \(first bad element \[2\]\)"),
    ("zero inertia", _simulate_params(at("body.inertia", lambda m: m.at[0].set(0.0))),
     r"body\.inertia must be > 0"),
    ("negative contact stiffness", _simulate_params(at("contact.k_y", -5.0)),
     r"contact\.k_y must be > 0"),
    ("zero joint-stop stiffness",
     _simulate_params(at("joint_limits.stiffness", lambda k: k.at[1].set(0.0))),
     r"joint_limits\.stiffness must be > 0"),
    ("zero muscle stiffness", _simulate_params(at("muscles.k_pass", lambda k: k.at[4].set(0.0))),
     r"muscles\.k_pass must be > 0"),
    ("negative muscle damping",
     _simulate_params(at("muscles.b_pass", lambda b: b.at[0].set(-1.0))),
     r"muscles\.b_pass must be >= 0"),
    ("kinetic above static friction", _simulate_params(at("contact.mu_k", 2.0)),
     r"contact\.mu_k must be <= contact\.mu_s = 1\.2"),
    ("delay longer than the buffer", _simulate_params(at("delays.cortical", 0.5)),
     r"delays\.cortical must be <= config\.max_delay = 0\.1 s and >= 0"),
    ("negative delay", _simulate_params(at("delays.afferent", lambda d: d.at[0].set(-0.01))),
     r"delays\.afferent must be <= config\.max_delay = 0\.1 s and >= 0"),
    ("muscle routing beyond the buffer",
     _simulate_params(at("delays.muscle_joint", lambda m: m.at[0].set(4.0))),
     r"delays\.muscle_joint must be >= 0, with each muscle's efferent delay .* <= "
     r"config\.max_delay = 0\.1 s"),
    ("dt too large: ankle stop limits it", _simulate_params(config(dt=0.02)),
     r"config\.dt = 0\.02 s is too large for joint_limits\.stiffness: " + DT_BOUND),
    ("dt too large: contact limits it",
     _simulate_params(lambda p: config(dt=1e-3)(at("contact.k_y", 3e6)(p))),
     r"config\.dt = 0\.001 s is too large for contact\.k_y: " + DT_BOUND),
    ("dt too large: activation filter limits it", _simulate_params(at("muscles.rho", 5000.0)),
     r"config\.dt = 0\.0005 s is too large for muscles\.rho: " + DT_BOUND),
    ("reflex threshold beyond the joint range",
     _simulate_params(at("reflex.threshold", lambda t: t.at[1].set(3.0))),
     r"reflex\.threshold must be " + JOINT_RANGE),
    ("pattern width above 1", _simulate_params(at("pattern.width", lambda w: w.at[0].set(1.2))),
     r"pattern\.width must be in \(0, 1\)"),
    ("heel pad of zero stiffness",
     _simulate_params(at("contact.heel_pad", lambda h: h.at[0].set(0.0))),
     r"contact\.heel_pad must be > 0"),
    ("swing pulse width of 1", _simulate_params(at("extensions.swing_width", 1.0)),
     r"extensions\.swing_width must be in \(0, 1\)"),
    ("trunk pathway delay beyond the buffer", _simulate_params(at("extensions.trunk_delay", 0.2)),
     r"extensions\.trunk_delay must be <= config\.max_delay = 0\.1 s and >= 0"),
    ("pattern width 0", _simulate_params(at("pattern.width", lambda w: w.at[3].set(0.0))),
     r"pattern\.width must be in \(0, 1\)"),
    ("launch lean past the toe", _simulate_params(at("standing.lean", 0.5)),
     r"standing\.lean must be within the foot, \[body\.heel\[0\], body\.toe\[0\]\]"),
    ("zero launch decay time", _simulate_params(at("standing.launch_time", 0.0)),
     r"standing\.launch_time must be > 0"),
    ("zero lean ramp", _simulate_params(at("standing.lean_time", 0.0)),
     r"standing\.lean_time must be > 0"),
    ("launch pitch beyond a fall", _simulate_params(at("standing.launch_pitch", 2.0)),
     r"standing\.launch_pitch must be \|launch_pitch\| < fall\.max_trunk_pitch"),
    ("launch intensity of -1", _simulate_params(at("standing.launch_intensity", -1.0)),
     r"standing\.launch_intensity must be > -1"),
    ("legs' pattern generators not half a cycle apart",
     _simulate_params(at("pattern.phase0", [0.5, 0.03])),
     r"pattern\.phase0 must be half a cycle apart: .*\(the paper runs the legs' pulse "
     r"generators 180 degrees apart, assumption IA-3\)"),
    ("standing start's legs in phase", _simulate_params(at("standing.phase", [0.56, 0.56])),
     r"standing\.phase must be half a cycle apart"),
    ("zero smoothing eps", _simulate_params(at("smoothing.eps", 0.0)),
     r"smoothing\.eps must be > 0"),
    ("COM ratio above 1", _simulate_params(at("body.shank_com_ratio", 1.5)),
     r"body\.shank_com_ratio must be in \[0, 1\]"),
    ("joint range inverted",
     _simulate_params(at("joint_limits.lower", lambda x: x.at[0].set(1.0))),
     r"joint_limits\.lower must be <= joint_limits\.upper \(per joint: ankle 0\.5236"),
    ("trunk-pitch fall limit above pi", _simulate_params(at("fall.max_trunk_pitch", 4.0)),
     r"fall\.max_trunk_pitch must be in \(0, pi\] rad"),

    ("non-finite stiffness",
     _simulate_params(at("muscles.k_pass", lambda k: k.at[3].set(jnp.nan))),
     r"muscles\.k_pass must be finite"),
    ("ground knots decreasing", _simulate_params(at("contact.ground_x", [1.0, 0.0])),
     r"contact\.ground_x must be strictly increasing"),
    # ---- parameter structure
    ("wrong shape", _simulate_params(at("body.mass", jnp.ones(3))),
     r"body\.mass: expected shape \(4,\)"),
    ("transposed matrix", _simulate_params(at("muscles.moment_arms", lambda a: a.T)),
     r"muscles\.moment_arms: expected shape \(3, 9\)"),
    ("ground profile lengths differ", _simulate_params(at("contact.ground_y", jnp.zeros(3))),
     r"contact\.ground_y: expected shape \(K,\) with K = 2"),
    ("mixed float dtypes",
     _simulate_params(at("contact.k_y", lambda k: k.astype(jnp.float32))),
     r"params: float leaves must share one dtype \(float32 or float64"),
    # ---- Config
    ("negative dt", _simulate_params(config(dt=-1e-3)),
     r"config\.dt: must be a finite number > 0, got -0\.001"),
    ("NaN dt", _simulate_params(config(dt=float("nan"))),
     r"config\.dt: must be a finite number > 0"),
    ("zero max_delay", _simulate_params(config(max_delay=0.0)),
     r"config\.max_delay: must be a finite number > 0"),
    ("zero checkpoint_every", _simulate_params(config(checkpoint_every=0)),
     r"config\.checkpoint_every: must be an integer >= 1"),
    ("unknown trunk source", _simulate_params(config(trunk_source="eyes")),
     r"config\.trunk_source: must be one of 'vestibular', 'leg_estimate'"),
    ("non-bool switch", _simulate_params(config(hard=1)),
     r"config\.hard: must be true or false"),
    # ---- initial states
    ("foot 5 cm below the ground", _simulate_state(_plant("q", lambda q: q.at[1].add(-0.05))),
     r"state\.plant\.q: the (heel|toe)_right point is 0\.05\d* m below the ground; allowed: "
     r"at most 0\.02 m"),
    ("initial angle beyond the joint range",
     _simulate_state(lambda p, s: sj.initial_state(
         at("initial.walking_angles", lambda a: a.at[1, 2].set(2.5))(p))),
     r"state\.plant\.q: the left hip angle 2\.5 rad is outside the joint range "
     r"\[joint_limits\.lower, joint_limits\.upper\] = \[-0\.5236, 2\.094\] rad by more "
     r"than 0\.05 rad"),
    ("non-finite speed", _simulate_state(_plant("qd", lambda v: v.at[4].set(jnp.inf))),
     r"state\.plant\.qd must be finite"),
    ("state shape", _simulate_state(_plant("q", lambda q: q[:8])),
     r"state\.plant\.q: expected shape \(9,\)"),
    ("state of another Config",
     _simulate_state(lambda p, s: sj.initial_state(sj.with_config(p, dt=1e-3))),
     r"state\.sensory\.buffer: expected shape \(n_taps, 9\) with n_taps = config\.n_taps = "
     r"202"),
    ("unknown status",
     _simulate_state(lambda p, s: eqx.tree_at(lambda s: s.status, s, jnp.asarray(7, jnp.int32))),
     r"state\.status must be one of \[0, 1, 2, 3\] \(ok, fell, non-finite, invalid\)"),
    ("state in another precision",
     _simulate_state(_plant("activation", lambda a: a.astype(jnp.float32))),
     r"state: float leaves must share one dtype .*; the parameters are float64"),
    ("not a state", _simulate_state(lambda p, s: s.plant),
     r"state: expected sbbw_jax\.ModelState"),
    # ---- drives and horizons
    ("push of the wrong length",
     _simulate_drive(sj.Drive(push_force=jnp.zeros(7), muscle_command=jnp.zeros((7, 2, 9)))),
     r"drive\.push_force: expected shape \(\) \(constant\) or \(n_steps,\) = \(20,\), got "
     r"\(7,\)"),
    ("command of the wrong shape", _simulate_drive(sj.Drive(muscle_command=jnp.zeros(3))),
     r"drive\.muscle_command: expected a shape that broadcasts to \(2, 9\) \(constant\) or "
     r"\(n_steps, 2, 9\) = \(20, 2, 9\)"),
    ("infinite push", _simulate_drive(sj.Drive(push_force=jnp.asarray(jnp.inf))),
     r"drive\.push_force must be finite"),
    ("NaN command",
     _simulate_drive(sj.Drive(muscle_command=jnp.zeros((2, 9)).at[0, 0].set(jnp.nan))),
     r"drive\.muscle_command must be finite"),
    ("zero seconds", _simulate_seconds(0.0),
     r"seconds must be a finite number >= config\.dt = 0\.0005 s"),
    ("less than one step", _simulate_seconds(1e-4),
     r"seconds must be a finite number >= config\.dt = 0\.0005 s"),
    ("NaN seconds", _simulate_seconds(float("nan")),
     r"seconds must be a finite number >= config\.dt"),
    # ---- files
    ("file: unknown field", _file(lambda d: d["body"].update(foo=1.0)),
     r"body\.foo: unknown field; allowed here: mass, inertia"),
    ("file: negative mass", _file(lambda d: d["body"].update(mass=[54.0, -8.0, 3.7, 1.2])),
     r"body\.mass must be > 0"),
    ("file: width out of range",
     _file(lambda d: d["pattern"].update(width=[0.16, 0.2, 1.5, 0.125])),
     r"pattern\.width must be in \(0, 1\)"),
    ("file: dt not a number", _file(lambda d: d["config"].update(dt="fast")),
     r"config\.dt: must be a finite number > 0"),
    ("sweep config: unknown field", _sweep_config({"grid": "speed", "color": "red"}),
     r"color: unknown field; allowed: grid, axes"),
]


def test_the_table_is_large_and_distinct():
    assert len(BAD) >= 25
    assert len({name for name, _, _ in BAD}) == len(BAD)


@pytest.fixture(scope="module")
def state(params):
    return sj.initial_state(params)


@pytest.mark.parametrize("call, message", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_input_is_refused_naming_field_and_range(params, state, tmp_path, call, message):
    with pytest.raises(ValueError, match=message):
        call(params, state, tmp_path)


def test_valid_inputs_pass(params, state):
    validate.check_params(params)
    validate.check_state(params, state)
    validate.check_state(params, sj.initial_state(params, "standing"))
    validate.check_drive(params, sj.Drive(muscle_command=jnp.zeros(9)), 20)
    validate.check_drive(params, sj.Drive(push_force=jnp.zeros(20)), 20)
    smooth = sj.with_config(params, hard=False, dt=1e-3)
    validate.check_state(smooth, sj.initial_state(smooth))
    assert validate.params_valid(params)


def test_traced_bad_members_are_flagged_per_member(params):
    """Under vmap, values cannot raise: `params_valid` flags exactly the bad members."""
    batch = jax.vmap(lambda _: params)(jnp.arange(5))
    batch = eqx.tree_at(lambda p: p.body.mass, batch, batch.body.mass.at[1, 2].set(-1.0))
    batch = eqx.tree_at(lambda p: p.pattern.width, batch, batch.pattern.width.at[3, 0].set(1.5))
    batch = eqx.tree_at(lambda p: p.muscles.k_pass, batch,
                        batch.muscles.k_pass.at[4, 0].set(jnp.nan))
    np.testing.assert_array_equal(jax.vmap(validate.params_valid)(batch),
                                  [True, False, True, False, False])
    # both legs shifted by the same amount keep the half-cycle gap; one leg alone does not
    shifted = eqx.tree_at(lambda p: p.pattern.phase0, batch,
                          batch.pattern.phase0.at[0].add(0.3).at[2, 1].add(0.01))
    np.testing.assert_array_equal(jax.vmap(validate.violations)(shifted)["pattern.phase0"],
                                  [True, True, False, True, True])
    flags = jax.vmap(validate.violations)(batch)
    assert not flags["body.mass"][1] and not flags["pattern.width"][3]
    assert not flags["finite"][4] and flags["finite"][:4].all()
    # check_params skips traced values but still checks structure under vmap.
    jax.vmap(lambda p: validate.check_params(p) or 0)(batch)
    bad_shape = eqx.tree_at(lambda p: p.body.mass, batch, jnp.ones((5, 3)))
    with pytest.raises(ValueError, match=r"body\.mass: expected shape \(4,\)"):
        jax.vmap(lambda p: validate.check_params(p) or 0)(bad_shape)


def test_nan_results_are_never_reported_ok(params):
    """A vmapped batch of bad members: any member with a non-finite output has a non-ok
    status, and the good member's results are the single run's."""
    state = sj.initial_state(params)
    batch = jax.vmap(lambda _: params)(jnp.arange(4))
    batch = eqx.tree_at(lambda p: p.muscles.k_pass, batch,
                        batch.muscles.k_pass.at[1, 0].set(jnp.nan))
    batch = eqx.tree_at(lambda p: p.contact.k_y, batch, batch.contact.k_y.at[2].set(jnp.inf))
    batch = eqx.tree_at(lambda p: p.body.mass, batch, batch.body.mass.at[3, 3].set(0.0))
    traj = jax.vmap(lambda p: sj.simulate(p, state, 0.02))(batch)
    status = np.asarray(traj.status[:, -1])
    for member in range(4):
        leaves = jax.tree_util.tree_leaves(jax.tree_util.tree_map(lambda x: x[member], traj))
        finite = all(np.all(np.isfinite(np.asarray(x))) for x in leaves)
        assert finite or status[member] != STATUS_OK, member
    assert status[0] == STATUS_OK and status[1] != STATUS_OK and status[2] != STATUS_OK
    np.testing.assert_allclose(traj.q[0], sj.simulate(params, state, 0.02).q, rtol=1e-9,
                               atol=1e-9)
