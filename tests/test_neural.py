"""Neural parts: pulse generator, delay lines, presynaptic inhibition, cerebellar channels."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import sbbw_jax
from sbbw_jax import cerebellum, muscles, pattern_generator, reflex
from sbbw_jax.constants import BFS, GM, IP, LOA, REG, RET, TA, THR
from sbbw_jax.delays import DelayLine, delay_line, push, push_if, read

PHASES = jnp.linspace(0.0, 1.0, 20_000, endpoint=False)


def _on(params, hard=True, phase=PHASES):
    u = jax.vmap(lambda x: pattern_generator.pulses(params.pattern, params.smoothing, hard,
                                                    jnp.stack([x, x + 0.5])))(phase)
    return np.asarray(u) / float(params.pattern.intensity)


def test_pulses_on_for_their_duty_fraction(params):
    on = _on(params)
    np.testing.assert_allclose(on[:, 0].mean(axis=0), params.pattern.width, atol=1e-4)
    assert set(np.unique(on)) == {0.0, 1.0}


def test_pulse_order_and_no_overlap(params):
    on = _on(params)[:, 0]
    assert np.all(on.sum(axis=1) <= 1)  # at most one pulse at a time (Sect. 3.2.1)
    centres = {i: np.angle(np.exp(2j * np.pi * PHASES[on[:, i] > 0]).mean()) / (2 * np.pi) % 1
               for i in range(4)}
    order = sorted(centres, key=centres.get)
    assert order == [LOA, REG, THR, RET]
    np.testing.assert_allclose([centres[i] for i in order], [0.2, 0.38, 0.5275, 0.705],
                               atol=1e-4)
    # FOW (0.82-1.10) is silent.
    fow = (PHASES > 0.83) | (PHASES < 0.095)
    assert not on[fow].any()


def test_legs_half_a_cycle_apart(params):
    on = _on(params)
    shift = len(PHASES) // 2
    mismatch = on[:, 1] != np.roll(on[:, 0], -shift, axis=0)
    assert mismatch.mean() < 1e-3  # only round-off at pulse edges
    np.testing.assert_allclose(abs(float(params.pattern.phase0[0] - params.pattern.phase0[1])),
                               0.5)


def test_smooth_pulses_converge_to_hard(params):
    hard = _on(params)
    errors = []
    for eps in (1.0, 0.1, 0.01):
        p = eqx.tree_at(lambda p: p.smoothing.eps, params, jnp.asarray(eps))
        errors.append(np.abs(_on(p, hard=False) - hard).mean())
    assert errors[0] > errors[1] > errors[2] and errors[2] < 1e-3


@pytest.mark.parametrize("delay", [0.0, 7.0, 7.25, 30.5])
def test_delay_line_returns_the_signal_delay_steps_later(delay):
    signal = jnp.sin(0.3 * jnp.arange(100.0)) + 0.01 * jnp.arange(100.0)
    line = delay_line(40, signal[:1])
    out = []
    for k in range(100):
        line = push(line, signal[k:k + 1])
        out.append(read(line, jnp.asarray([delay]))[0])
    out = np.asarray(out)
    k = np.arange(40, 100)
    past = np.interp(k - delay, np.arange(100), np.asarray(signal))
    np.testing.assert_allclose(out[k], past, rtol=1e-12, atol=1e-12)


def test_delay_is_differentiable():
    line = delay_line(10, jnp.zeros(1))
    for k in range(10):
        line = push(line, jnp.asarray([float(k)]))
    slope = jax.grad(lambda d: read(line, d)[0])(jnp.asarray([2.5]))
    np.testing.assert_allclose(slope, [-1.0])  # the signal rises by 1 per step


@pytest.mark.parametrize("joint, muscle", [(0, TA), (1, BFS), (2, IP)])
def test_presynaptic_inhibition_cuts_its_muscle_past_threshold(params, joint, muscle):
    th = float(params.reflex.threshold[joint])
    below = jnp.zeros((2, 3)).at[0, joint].set(th - 1e-3)
    above = jnp.zeros((2, 3)).at[0, joint].set(th + 1e-3)
    cut = lambda t: reflex.presynaptic_inhibition(params.reflex, params.smoothing, True, t)  # noqa
    np.testing.assert_array_equal(cut(below), 0.0)
    expected = np.zeros((2, 9))
    expected[0, muscle] = -float(params.reflex.weights[muscle, joint])
    np.testing.assert_array_equal(cut(above), expected)
    assert -expected[0, muscle] > float(params.pattern.intensity)  # rho > eta_PG


def _static_command(params, y, stance):
    """u_desc after the cerebellar filter has settled on a constant input y (2, 2)."""
    cb = params.cerebellum
    z = cb.f2 * y + cb.i_a * (cb.reference - y) / cb.i2  # zdot = 0
    np.testing.assert_allclose(cerebellum.filter_derivative(cb, z, y), 0.0, atol=1e-12)
    return cerebellum.descending(cb, cerebellum.command(cb, z, y, jnp.zeros_like(y), stance))


def _isometric_torque(params, command):
    """Joint torques (2, 3) of muscles activated by `command` at their rest lengths."""
    m = params.muscles
    force = muscles.tension(m, params.smoothing, True, command,
                            muscles.lengths(m, jnp.zeros((2, 3))), jnp.zeros((2, 9)))
    return muscles.joint_torques(m, force)


def test_com_behind_reference_tilts_the_stance_leg_forward(params):
    y = jnp.asarray([[0.0, 0.0], [0.0, 0.0]])  # COM over the ankle: 0.25 m behind x_com_ref
    u = _static_command(params, y, stance=jnp.asarray([1.0, 0.0]))
    np.testing.assert_array_equal(u[1], 0.0)  # swing leg: the COM channel is gated off
    torque = _isometric_torque(params, u)
    # Dorsiflexion at the stance ankle rotates the shank, and the body on it, forward.
    assert torque[0, 0] > 0
    # And the mirror image: COM ahead of the reference plantarflexes.
    ahead = _static_command(params, jnp.asarray([[0.5, 0.0], [0.5, 0.0]]), jnp.ones(2))
    assert _isometric_torque(params, ahead)[0, 0] < 0


def test_trunk_pitched_forward_raises_hip_extensor_command(params):
    upright = _static_command(params, jnp.asarray([[0.25, 0.0]] * 2), jnp.zeros(2))
    forward = _static_command(params, jnp.asarray([[0.25, 0.1]] * 2), jnp.zeros(2))
    assert np.all(forward[:, GM] > upright[:, GM])
    assert np.all(forward[:, IP] < upright[:, IP])
    assert np.all(_isometric_torque(params, forward)[:, 2] < 0)  # net hip extension


def test_trunk_source_vestibular_uses_true_pitch(params):
    theta = jnp.asarray([[0.1, 0.2, 0.3], [0.0, 0.0, 0.0]])
    vest = cerebellum.estimates(params.cerebellum, theta, 0.07, "vestibular")
    legs = cerebellum.estimates(params.cerebellum, theta, 0.07, "leg_estimate")
    np.testing.assert_allclose(vest[:, 1], 0.07)
    np.testing.assert_allclose(legs[:, 1], [0.1 - 0.2 + 0.3, 0.0])  # p2 = (1, -1, 1)
    np.testing.assert_allclose(vest[:, 0], legs[:, 0])
    with pytest.raises(ValueError, match="trunk_source"):
        cerebellum.estimates(params.cerebellum, theta, 0.07, "eyes")


def test_com_estimate_matches_linearized_geometry(params):
    """p1 equals the gradient of the stance leg's true COM x w.r.t. its joint angles."""
    body = params.body
    def com_x(theta):
        q = jnp.zeros(9).at[3:6].set(theta).at[2].set(theta[0] - theta[1] + theta[2])
        sk = sbbw_jax.body.skeleton(body, q)
        m = jnp.asarray([body.mass[2], body.mass[1], body.mass[0]])
        x = jnp.stack([sk.segment_com[2, 0], sk.segment_com[1, 0], sk.segment_com[0, 0]])
        return m @ (x - sk.ankle[0, 0]) / jnp.sum(m)
    np.testing.assert_allclose(jax.grad(com_x)(jnp.zeros(3)), params.cerebellum.estimate[:, 0],
                               rtol=1e-9)


@pytest.mark.parametrize("heads_batched", [True, False])
def test_vmapped_push_writes_each_lines_row(heads_batched):
    """Under vmap the push is a loop of row writes (no scatter): the same lines, and the same
    derivatives, as pushing each line on its own."""
    buffers = jnp.arange(4 * 5 * 3.0).reshape(4, 5, 3)
    heads = jnp.asarray([0, 4, 2, 2]) if heads_batched else jnp.full(4, 3)
    samples = -jnp.arange(12.0).reshape(4, 3)
    advance = jnp.asarray([True, True, False, True])

    def pushed(buffer, head, sample, go):
        return push_if(DelayLine(buffer, head), sample, go).buffer

    in_axes = (0, 0 if heads_batched else None, 0, 0)
    batched = jax.vmap(pushed, in_axes)(buffers, heads if heads_batched else heads[0],
                                        samples, advance)
    for i in range(4):
        np.testing.assert_array_equal(batched[i], pushed(buffers[i], heads[i], samples[i],
                                                         advance[i]))

    def total(buffers, samples):  # weights each entry, so every derivative is distinct
        out = jax.vmap(pushed, in_axes)(buffers, heads if heads_batched else heads[0],
                                        samples, advance)
        return jnp.sum(out * jnp.arange(out.size).reshape(out.shape))

    def total_looped(buffers, samples):
        out = jnp.stack([pushed(buffers[i], heads[i], samples[i], advance[i])
                         for i in range(4)])
        return jnp.sum(out * jnp.arange(out.size).reshape(out.shape))

    for got, want in zip(jax.grad(total, (0, 1))(buffers, samples),
                         jax.grad(total_looped, (0, 1))(buffers, samples)):
        np.testing.assert_array_equal(got, want)
