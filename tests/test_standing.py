"""The standing schedule (`sbbw_jax.standing`): a standing start holds its own tonic drive and
long-loop gains, with the pattern generator off, until the trigger; a walking start never
sees it."""

import equinox as eqx
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax import standing
from sbbw_jax.constants import SO, TA
from sbbw_jax.params import StandingParams

STEP = eqx.filter_jit(sbbw_jax.step)
ONSET_STEPS = 40  # the trigger at 20 ms, before any cortical command reaches a muscle


def _scheduled(params, gk_scale=3.0):
    """`params` with a distinct standing schedule and its trigger at `ONSET_STEPS`."""
    cb = params.cerebellum
    schedule = StandingParams(tonic=jnp.zeros(9).at[TA].set(0.05).at[SO].set(0.08),
                              gk=gk_scale * cb.gk, f2=0.5 * cb.f2,
                              reference=cb.reference + jnp.asarray([-0.2, -0.1]),
                              phase=params.pattern.phase0 + 0.1)
    onset = jnp.asarray(ONSET_STEPS * params.config.dt)
    return eqx.tree_at(lambda p: (p.standing, p.pattern.initiation_onset), params,
                       (schedule, onset))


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
