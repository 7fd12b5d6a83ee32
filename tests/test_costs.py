"""Cost terms on hand-built trajectories with known answers, and their gradients."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import sbbw_jax
from sbbw_jax import costs
from sbbw_jax.body import total_mass

DT = 5e-4


def make_trajectory(n=400, dt=DT, **fields):
    """A StepOutput-like trajectory of `n` samples: standing still (hip at 0.9 m, everything
    else 0) unless a field is given (numpy arrays with time first)."""
    t = np.arange(n) * dt
    q = np.zeros((n, 9))
    q[:, 1] = 0.9
    base = {
        "t": t, "q": q, "qd": np.zeros((n, 9)), "com": np.zeros((n, 2)),
        "com_velocity": np.zeros((n, 2)), "contact_position": np.zeros((n, 4, 2)),
        "ground_force": np.zeros((n, 4, 2)), "tactile": np.zeros((n, 2)),
        "pulses": np.zeros((n, 2, 4)), "cerebellar_command": np.zeros((n, 2, 2)),
        "command": np.zeros((n, 2, 9)), "activation": np.zeros((n, 2, 9)),
        "tension": np.zeros((n, 2, 9)), "muscle_torque": np.zeros((n, 2, 3)),
        "limit_torque": np.zeros((n, 2, 3)), "status": np.zeros(n, np.int32),
    }
    base.update(fields)
    return sbbw_jax.StepOutput(**{k: jnp.asarray(v) for k, v in base.items()})


@pytest.fixture(scope="module")
def targets():
    return costs.Targets()


@pytest.fixture(scope="module")
def weight(params):
    return float(total_mass(params.body) * params.body.gravity)


def cycle_of(traj, params, targets):
    x = np.asarray(params.pattern.phase0)[None] + float(params.pattern.frequency) * np.asarray(
        traj.t)[:, None] - float(targets.cycle_offset)
    return x - np.floor(x)


def lookup(curve, cycle):
    curve = np.asarray(curve)
    grid = np.arange(len(curve) + 1) / len(curve)
    return np.interp(cycle, grid, np.concatenate([curve, curve[:1]]))


def test_speed_uses_late_window(params, targets):
    v = np.zeros((400, 2))
    v[:200, 0], v[200:, 0] = 1.0, 2.0
    traj = make_trajectory(com_velocity=v)
    assert float(costs.speed_cost(traj, params, targets)) == pytest.approx(0.8**2)


def test_stance_and_double_support(params, targets):
    tactile = np.tile([0.7, 0.5], (400, 1))
    traj = make_trajectory(tactile=tactile)
    np.testing.assert_allclose(costs.stance_fraction(traj, params, targets), [0.7, 0.5])
    assert float(costs.stance_cost(traj, params, targets)) == pytest.approx(0.01)
    assert float(costs.double_support_fraction(traj, params, targets)) == pytest.approx(0.175)
    assert float(costs.double_support_cost(traj, params, targets)) == pytest.approx(0.085**2)


def test_symmetry(params, targets):
    position = np.zeros((400, 4, 2))
    position[:, 0:2, 0], position[:, 2:4, 0] = 0.3, 0.1  # right foot 0.3, left 0.1 ...
    com = np.zeros((400, 2))
    com[:, 0] = 0.2  # ... i.e. +0.1 and -0.1 from the COM
    tactile = np.ones((400, 2))
    traj = make_trajectory(contact_position=position, com=com, tactile=tactile)
    assert float(costs.symmetry_cost(traj, params, targets)) == pytest.approx(0.04)
    position[:, 2:4, 0] = 0.3
    traj = make_trajectory(contact_position=position, com=com, tactile=tactile)
    assert float(costs.symmetry_cost(traj, params, targets)) == pytest.approx(0.0, abs=1e-20)


def test_upright_lean_and_flight(params, targets):
    q = np.zeros((400, 9))
    q[:, 1], q[:, 2] = 0.9, 0.1
    traj = make_trajectory(q=q)
    assert float(costs.upright_cost(traj, params, targets)) == pytest.approx(0.01)
    assert float(costs.lean_cost(traj, params, targets)) < 1e-6  # 5.7 deg: inside +-10
    q[:, 2] = -(np.deg2rad(10) + 0.1)
    traj = make_trajectory(q=q)
    assert float(costs.lean_cost(traj, params, targets)) == pytest.approx(0.01, rel=1e-3)
    tactile = np.ones((400, 2))
    tactile[:100] = 0.0
    traj = make_trajectory(tactile=tactile)
    assert float(costs.flight_cost(traj, params, targets)) == pytest.approx(0.25)


def test_staying_up_rises_before_the_fall(params, targets):
    """Monotone in hip height and pitch while still above the fall thresholds."""
    values = []
    for hip in (0.9, 0.8, 0.7, 0.6):  # all above fall.min_hip_height = 0.55
        q = np.zeros((400, 9))
        q[:, 1] = hip
        values.append(float(costs.staying_up_cost(make_trajectory(q=q), params, targets)))
    assert values[0] < 0.02
    assert all(b > 2 * a for a, b in zip(values, values[1:], strict=False))
    expected = np.log1p(np.exp((0.75 - 0.7) / 0.03)) + 2 * np.log1p(np.exp(-6.0))
    assert values[2] == pytest.approx(expected)
    pitched = []
    for deg in (0, 20, 40, 55):  # fall at 60
        q = np.zeros((400, 9))
        q[:, 1], q[:, 2] = 0.9, np.deg2rad(deg)
        pitched.append(float(costs.staying_up_cost(make_trajectory(q=q), params, targets)))
    assert all(b > a for a, b in zip(pitched, pitched[1:], strict=False))
    assert pitched[2] > 1.0


def test_regularity(params, targets):
    fast = eqx.tree_at(lambda p: p.pattern.frequency, params, jnp.asarray(5.0))  # T = 0.2 s
    n = 1000  # 0.5 s
    t = np.arange(n) * DT
    q = np.zeros((n, 9))
    q[:, 1] = 0.9
    q[:, 3:] = 0.3 * np.sin(2 * np.pi * 5.0 * t)[:, None] + np.arange(6) * 0.01
    traj = make_trajectory(n, q=q)
    assert float(costs.regularity_cost(traj, fast, targets)) < 1e-6
    q[:, 3:] = 0.3 * np.sin(2 * np.pi * 4.0 * t)[:, None]
    traj = make_trajectory(n, q=q)
    # period 0.2 s at 4 Hz is 0.8 cycle: mean of (0.3 (sin(x + 1.6 pi) - sin x))^2 = 0.09 * 2
    # sin^2(0.8 pi) over whole cycles (here 1.25 cycles: approximately)
    expected = 0.09 * 2 * np.sin(0.8 * np.pi) ** 2
    assert float(costs.regularity_cost(traj, fast, targets)) == pytest.approx(expected, rel=0.15)
    short = make_trajectory(100)  # no (t, t + T) pair: zero, not NaN
    assert float(costs.regularity_cost(short, fast, targets)) == 0.0


def test_human_references():
    emg = costs.human_emg_reference()
    assert emg.shape == (9, costs.CYCLE_POINTS)
    ip = emg[sbbw_jax.constants.IP]
    percent = np.arange(costs.CYCLE_POINTS)
    np.testing.assert_array_equal(ip, ((percent >= 60) & (percent < 72)).astype(float))
    so = emg[sbbw_jax.constants.SO]
    assert 30 <= np.argmax(so) <= 55  # soleus peaks in late stance
    joints = costs.human_joint_reference()
    assert joints.shape == (3, costs.CYCLE_POINTS)
    assert np.rad2deg(joints[1]).max() == pytest.approx(64.9, abs=1.5)  # knee flexion in swing


def test_emg_similarity(params, targets):
    n = 3000  # 1.5 s, about two cycles
    traj = make_trajectory(n)
    cycle = cycle_of(traj, params, targets)
    reference = np.asarray(targets.emg_reference)
    matched = np.stack([np.stack([lookup(reference[m], cycle[:, leg]) for m in range(9)], -1)
                        for leg in (0, 1)], 1)
    good = make_trajectory(n, activation=0.02 * matched + 0.01)
    bad = make_trajectory(n, activation=-matched)
    flat = make_trajectory(n, activation=np.full((n, 2, 9), 0.05))
    r = np.asarray(costs.emg_correlations(good, params, targets))
    np.testing.assert_allclose(r, 1.0, atol=1e-9)
    assert float(costs.emg_cost(good, params, targets)) == pytest.approx(0.0, abs=1e-9)
    assert float(costs.emg_cost(bad, params, targets)) == pytest.approx(2.0, abs=1e-9)
    assert float(costs.emg_cost(flat, params, targets)) == pytest.approx(1.0, abs=1e-9)
    g = jax.grad(lambda a: costs.emg_cost(eqx.tree_at(lambda t: t.activation, flat, a), params,
                                          targets))(flat.activation)
    assert np.all(np.isfinite(g))
    # A shifted clock (cycle offset) lowers the match.
    shifted = costs.Targets(cycle_offset=0.35)
    assert float(costs.emg_cost(good, params, shifted)) > 0.3


def test_joint_angle_similarity(params, targets):
    n = 2000
    traj = make_trajectory(n)
    cycle = cycle_of(traj, params, targets)
    reference = np.asarray(targets.joint_reference)
    q = np.zeros((n, 9))
    q[:, 1] = 0.9
    for leg in (0, 1):
        for j in range(3):
            q[:, 3 + 3 * leg + j] = lookup(reference[j], cycle[:, leg])
    assert float(costs.joint_angle_cost(make_trajectory(n, q=q), params, targets)) < 1e-20
    q[:, 3:] += 0.1
    assert float(costs.joint_angle_cost(make_trajectory(n, q=q), params, targets)) == \
        pytest.approx(0.01)


def _landing(point, n=400, land=200, load=400.0):
    """Right foot airborne, then loaded at `point` (0 heel, 1 toe) from sample `land`."""
    force = np.zeros((n, 4, 2))
    force[land:, point, 1] = load
    tactile = np.zeros((n, 2))
    tactile[land:, 0] = 1.0
    tactile[:, 1] = 1.0  # left foot in stance throughout
    return make_trajectory(n, ground_force=force, tactile=tactile)


def test_heel_first_landing(params, targets, weight):
    toe_first = float(costs.heel_first_cost(_landing(1), params, targets))
    heel_first = float(costs.heel_first_cost(_landing(0), params, targets))
    # toe load 400 N while "recently airborne": the trace after landing decays with 50 ms over
    # the remaining 100 ms, sum about 0.05 s / dt samples -> (400 / W) * 0.05 * 0.865 / dt / n.
    assert toe_first == pytest.approx(400 / weight * 100 * (1 - np.exp(-2)) / 400, rel=0.05)
    assert heel_first < 1e-6 * toe_first
    # Push-off: toe loaded, heel unloaded, but the foot has been on the ground all along.
    force = np.zeros((400, 4, 2))
    force[:, 1, 1] = 400.0
    push_off = make_trajectory(ground_force=force, tactile=np.ones((400, 2)))
    assert float(costs.heel_first_cost(push_off, params, targets)) == 0.0


def test_grf_biphasic(params, targets, weight):
    n = 4000
    traj = make_trajectory(n)
    cycle = cycle_of(traj, params, targets)
    humps = np.where(np.abs(cycle - 0.3) < 0.1, 0.7, 1.2) * weight  # dip 0.5 BW at mid-stance
    force = np.zeros((n, 4, 2))
    force[:, 0, 1], force[:, 2, 1] = humps[:, 0], humps[:, 1]
    two = make_trajectory(n, ground_force=force)
    np.testing.assert_allclose(costs.grf_dip(two, params, targets), 0.5, atol=0.05)  # soft edges
    assert float(costs.grf_biphasic_cost(two, params, targets)) < 1e-4
    force[:, 0, 1] = force[:, 2, 1] = weight  # flat: no dip
    flat = make_trajectory(n, ground_force=force)
    np.testing.assert_allclose(costs.grf_dip(flat, params, targets), 0.0, atol=1e-9)
    assert float(costs.grf_biphasic_cost(flat, params, targets)) == pytest.approx(0.3, rel=1e-3)


def test_torque_and_stops(params, targets):
    torque = np.zeros((400, 2, 3))
    torque[:, 0, 0] = -300.0  # ankle 50 N m over its 250 limit
    torque[:, 1, 1] = 140.0  # knee under its 150
    traj = make_trajectory(muscle_torque=torque)
    assert float(costs.torque_cost(traj, params, targets)) == pytest.approx(0.04, rel=1e-3)
    limit = np.zeros((400, 2, 3))
    limit[:, 1, 2] = -12.0
    traj = make_trajectory(limit_torque=limit)
    assert float(costs.stop_cost(traj, params, targets)) == pytest.approx(2.0)


def test_transport_counts_positive_joint_work_over_the_late_window(params, targets, weight):
    """C_mt = the late window's positive joint work / (weight x its COM travel): a right hip
    doing 100 W counts, a knee absorbing 50 W does not, nor does the early window's work."""
    n = 400
    qd, torque, com = np.zeros((n, 9)), np.zeros((n, 2, 3)), np.zeros((n, 2))
    qd[:, 5], torque[:, 0, 2] = 1.0, 100.0  # right hip: +100 W
    qd[:, 4], torque[:, 0, 1] = 1.0, -50.0  # right knee: -50 W
    torque[: n // 2, 1, 0], qd[: n // 2, 6] = 500.0, 1.0  # left ankle, early window only
    com[:, 0] = np.arange(n) * DT  # 1 m/s
    traj = make_trajectory(n, qd=qd, muscle_torque=torque, com=com)
    late = n - n // 2
    expected = 100.0 * late * DT / (weight * (late - 1) * DT)
    assert float(costs.transport_cost(traj, params, targets)) == pytest.approx(expected, rel=1e-9)


def test_total_cost_weights_and_unknown_term(params, targets):
    v = np.zeros((400, 2))
    v[:, 0] = 1.0
    q = np.zeros((400, 9))
    q[:, 1], q[:, 2] = 0.9, 0.1
    traj = make_trajectory(com_velocity=v, q=q)
    total, terms = costs.total_cost(traj, params, {"speed": 2.0, "upright": 3.0}, targets)
    assert set(terms) == {"speed", "upright"}
    assert float(total) == pytest.approx(2.0 * 0.04 + 3.0 * 0.01)
    with pytest.raises(KeyError, match="unknown cost term 'sped'"):
        costs.total_cost(traj, params, {"sped": 1.0}, targets)


def _random_trajectory(n=600, seed=0):
    rng = np.random.default_rng(seed)
    base = make_trajectory(n)
    fields = {}
    for name in ("q", "com", "com_velocity", "contact_position", "activation",
                 "muscle_torque", "limit_torque"):
        fields[name] = rng.normal(size=getattr(base, name).shape) * 0.1
    fields["q"][:, 1] += 0.9
    fields["muscle_torque"] *= 3000
    fields["ground_force"] = np.abs(rng.normal(size=(n, 4, 2))) * 300
    fields["tactile"] = rng.uniform(size=(n, 2))
    return make_trajectory(n, **fields)


def test_every_term_has_finite_gradients(params, targets):
    """d(total)/d(trajectory) and d(total)/d(params) finite with every term on."""
    traj = _random_trajectory()
    weights = dict.fromkeys(costs.TERMS, 1.0)
    floats, static = eqx.partition(traj, eqx.is_inexact_array)

    def f(x, p):
        return costs.total_cost(eqx.combine(x, static), p, weights, targets)[0]

    value, (g_traj, g_params) = jax.jit(jax.value_and_grad(f, argnums=(0, 1)))(floats, params)
    assert np.isfinite(float(value))
    for leaf in jax.tree_util.tree_leaves((g_traj, g_params)):
        assert np.all(np.isfinite(leaf))
    assert float(jnp.abs(g_params.pattern.frequency)) > 0  # clock-based terms depend on f_PG
    assert float(jnp.max(jnp.abs(g_traj.tactile))) > 0


def test_terms_on_a_real_rollout(passive_params, targets):
    """Every term accepts `simulate`'s output and returns a finite scalar."""
    state = eqx.filter_jit(sbbw_jax.initial_state)(passive_params)  # (eager: slow)
    traj = sbbw_jax.simulate(passive_params, state, 0.05)
    weights = dict.fromkeys(costs.TERMS, 1.0)
    total, terms = jax.jit(lambda tr, p, tg: costs.total_cost(tr, p, weights, tg))(
        traj, passive_params, targets)
    assert set(terms) == set(costs.TERMS)
    assert all(np.shape(v) == () and np.isfinite(float(v)) for v in terms.values())
    assert np.isfinite(float(total))
