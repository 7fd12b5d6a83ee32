"""The standing schedule (`sbbw_jax.standing`): a standing start holds its own tonic drive and
long-loop gains, with the pattern generator off, until the trigger; a walking start never
sees it."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax import standing
from sbbw_jax.constants import SO, TA

STEP = eqx.filter_jit(sbbw_jax.step)
ONSET_STEPS = 40  # the trigger at 20 ms, before any cortical command reaches a muscle


def _scheduled(params, gk_scale=3.0):
    """`params` with a distinct standing schedule and its trigger at `ONSET_STEPS`."""
    cb = params.cerebellum
    schedule = (jnp.zeros(9).at[TA].set(0.05).at[SO].set(0.08), gk_scale * cb.gk, 0.5 * cb.f2,
                cb.reference + jnp.asarray([-0.2, -0.1]), params.pattern.phase0 + 0.1)
    onset = jnp.asarray(ONSET_STEPS * params.config.dt)
    return eqx.tree_at(lambda p: (p.standing.tonic, p.standing.gk, p.standing.f2,
                                  p.standing.reference, p.standing.phase,
                                  p.pattern.initiation_onset), params, (*schedule, onset))


def _run(params, state, n):
    outputs = []
    for _ in range(n):
        state, out = STEP(params, state)
        outputs.append(out)
    return state, outputs


def test_paper_schedule_is_the_walking_values(params):
    np.testing.assert_array_equal(params.standing.tonic, params.motor.tonic)
    for name in ("gk", "f2", "reference"):
        np.testing.assert_array_equal(getattr(params.standing, name),
                                      getattr(params.cerebellum, name))
    np.testing.assert_array_equal(params.standing.phase, params.pattern.phase0)


def test_walking_start_ignores_the_schedule(params):
    state = sbbw_jax.initial_state(params)
    end, _ = _run(params, state, 60)
    end_scheduled, _ = _run(_scheduled(params), state, 60)
    np.testing.assert_array_equal(end.plant.q, end_scheduled.plant.q)
    np.testing.assert_array_equal(end.plant.activation, end_scheduled.plant.activation)


def test_standing_start_holds_the_schedule_until_its_trigger(params):
    p = _scheduled(params)
    state = sbbw_jax.initial_state(p, "standing")
    # the activation filters start at the schedule's tonic drive, not the walking one
    np.testing.assert_array_equal(state.plant.activation,
                                  jnp.broadcast_to(p.standing.tonic, (2, 2, 9)))
    end, outs = _run(p, state, ONSET_STEPS + 60)
    before, after = outs[:ONSET_STEPS], outs[ONSET_STEPS + 1:]
    np.testing.assert_array_equal(outs[0].command, jnp.broadcast_to(p.standing.tonic, (2, 9)))
    assert all(not np.any(np.asarray(o.pulses)) for o in before)  # pattern generator off
    # phase held until the trigger, then advancing at f_PG
    dt, f = p.config.dt, float(p.pattern.frequency)
    np.testing.assert_array_equal(state.plant.phase, p.standing.phase)
    np.testing.assert_allclose(end.plant.phase - p.standing.phase, 60 * dt * f, rtol=0.02)
    assert any(np.any(np.asarray(o.pulses)) for o in after)


def test_standing_gains_scale_the_cerebellar_command_before_the_trigger(params):
    state = sbbw_jax.initial_state(_scheduled(params), "standing")
    _, once = _run(_scheduled(params, gk_scale=1.0), state, ONSET_STEPS)
    _, twice = _run(_scheduled(params, gk_scale=2.0), state, ONSET_STEPS)
    u1 = np.stack([o.cerebellar_command for o in once[1:]])
    u2 = np.stack([o.cerebellar_command for o in twice[1:]])
    assert np.abs(u1).max() > 1e-6  # the trunk channel acts (pitch 0.05 rad off its reference)
    np.testing.assert_allclose(u2, 2 * u1, rtol=1e-5, atol=1e-12)


def test_smooth_switch_is_half_at_the_trigger(params):
    smooth = sbbw_jax.with_config(params, hard=False)
    onset = smooth.pattern.initiation_onset
    np.testing.assert_allclose(standing.weight(smooth, onset, 1.0), 0.5)
    assert float(standing.weight(smooth, onset - 1.0, 0.0)) == 0.0  # walking start
    assert float(standing.weight(params, onset - 1e-3, 1.0)) == 1.0  # hard, before the trigger


def _launched(params, onset=0.5, lean=0.1, lean_time=0.2, pitch=0.08, intensity=0.2,
              decay=0.5):
    """`params` with its trigger at `onset` [s] and a launch of the given sizes."""
    return eqx.tree_at(
        lambda p: (p.pattern.initiation_onset, p.standing.lean, p.standing.lean_time,
                   p.standing.launch_pitch, p.standing.launch_intensity, p.standing.launch_time),
        params, tuple(jnp.asarray(v) for v in (onset, lean, lean_time, pitch, intensity, decay)))


def test_launch_schedule_at_given_times(params):
    p = _launched(params)

    def values(t, initiation=1.0):
        w = standing.weight(p, jnp.asarray(t), initiation)
        return np.asarray(standing.launch(p, jnp.asarray(t), initiation, w))

    # the lean ramps in over the last 0.2 s before the trigger; nothing after it
    np.testing.assert_allclose(values(0.2), [0.0, 0.0, 0.0], atol=1e-7)
    np.testing.assert_allclose(values(0.4), [0.05, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(values(0.499), [0.0995, 0.0, 0.0], atol=1e-5)
    # after the trigger: trunk pitch and eta_PG boosts decay with the 0.5 s time constant
    np.testing.assert_allclose(values(0.5001), [0.0, 0.08, 0.2], rtol=1e-3, atol=1e-7)
    np.testing.assert_allclose(values(1.0), [0.0, 0.08 / np.e, 0.2 / np.e], rtol=1e-5,
                               atol=1e-7)
    # a walking start never launches
    for t in (0.2, 0.45, 0.6, 2.0):
        np.testing.assert_array_equal(values(t, 0.0), [0.0, 0.0, 0.0])
    # the values in force: the standing COM reference leans forward, then the walking trunk
    # reference and eta_PG are raised
    lean, after = standing.at(p, jnp.asarray(0.4), 1.0), standing.at(p, jnp.asarray(1.0), 1.0)
    np.testing.assert_allclose(lean.cerebellum.reference,
                               p.standing.reference + jnp.asarray([0.05, 0.0]), atol=1e-6)
    np.testing.assert_allclose(after.cerebellum.reference,
                               p.cerebellum.reference + jnp.asarray([0.0, 0.08 / np.e]),
                               atol=1e-6)
    np.testing.assert_allclose(after.pattern.intensity,
                               p.pattern.intensity * (1 + 0.2 / np.e), rtol=1e-6)


def test_default_launch_leaves_the_schedule_bit_identical(params):
    p = eqx.tree_at(lambda q: q.pattern.initiation_onset, params, jnp.asarray(0.5))
    assert float(p.standing.lean) == float(p.standing.launch_pitch) == 0.0
    assert float(p.standing.launch_intensity) == 0.0
    for t, initiation in ((0.1, 1.0), (0.45, 1.0), (0.6, 1.0), (3.0, 1.0), (0.6, 0.0)):
        w = standing.weight(p, jnp.asarray(t), initiation)
        with_launch = standing.at(p, jnp.asarray(t), initiation)
        without = standing.scheduled(p, w)
        for a, b in zip(jax.tree_util.tree_leaves(with_launch),
                        jax.tree_util.tree_leaves(without), strict=True):
            np.testing.assert_array_equal(a, b)


def test_launch_moves_a_standing_rollout_but_not_a_walking_one(params):
    p = _launched(_scheduled(params), onset=ONSET_STEPS * params.config.dt, lean_time=0.01)
    off = eqx.tree_at(lambda q: (q.standing.lean, q.standing.launch_pitch,
                                 q.standing.launch_intensity), p,
                      (jnp.asarray(0.0), jnp.asarray(0.0), jnp.asarray(0.0)))
    n = ONSET_STEPS + 40
    walk_on, _ = _run(p, sbbw_jax.initial_state(p), n)
    walk_off, _ = _run(off, sbbw_jax.initial_state(off), n)
    np.testing.assert_array_equal(walk_on.plant.q, walk_off.plant.q)
    np.testing.assert_array_equal(walk_on.plant.cerebellum, walk_off.plant.cerebellum)
    stand_on, _ = _run(p, sbbw_jax.initial_state(p, "standing"), n)
    stand_off, _ = _run(off, sbbw_jax.initial_state(off, "standing"), n)
    assert np.abs(np.asarray(stand_on.plant.cerebellum - stand_off.plant.cerebellum)).max() > 1e-6
