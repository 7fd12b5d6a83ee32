"""Analysis functions used by the experiments: PCA, planarity, cycle averaging, batched
bisection and Floquet multipliers (fast)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from sbbw_jax import analysis, floquet


def test_pca_of_a_rank_two_signal():
    rng = np.random.default_rng(0)
    t = np.linspace(0, 10, 500)
    basis = rng.normal(size=(2, 6))
    x = np.stack([3 * np.sin(t), np.cos(2 * t)], axis=1) @ basis + 5.0
    res = analysis.pca(x)
    assert res["explained"][:2].sum() == pytest.approx(1.0, abs=1e-9)
    assert np.all(res["explained"][2:] < 1e-12)
    assert np.all(np.diff(res["explained"]) <= 1e-15)
    # the components span the basis
    proj = basis @ res["components"][:2].T @ res["components"][:2]
    np.testing.assert_allclose(proj, basis, atol=1e-9)


def test_planarity_of_planar_and_non_planar_sets():
    rng = np.random.default_rng(1)
    u, v = rng.normal(size=(2, 300))
    normal = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    e1 = np.cross(normal, [0, 0, 1.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    planar = np.outer(u, e1) + np.outer(v, e2) + 7.0
    res = analysis.planarity(planar)
    assert res["variance_explained"] == pytest.approx(1.0, abs=1e-12)
    assert abs(abs(res["normal"] @ normal) - 1) < 1e-9
    iso = rng.normal(size=(3000, 3))
    assert analysis.planarity(iso)["variance_explained"] < 0.75


def test_cycle_average_of_a_periodic_signal():
    t = np.arange(0, 4, 0.001)
    x = np.sin(2 * np.pi * t)[:, None] * np.array([1.0, 2.0])
    avg = analysis.cycle_average(t, x, [0.0, 1.0, 2.0, 3.0], n_points=51)
    assert avg["cycles"] == 3 and avg["mean"].shape == (51, 2)
    np.testing.assert_allclose(avg["mean"][:, 1], 2 * np.sin(2 * np.pi * avg["percent"] / 100),
                               atol=1e-3)
    assert np.all(avg["sd"] < 1e-3)
    assert analysis.cycle_average(t, x, [1.0]) is None


def test_bisection_finds_known_thresholds_in_one_batch_per_round():
    thresholds = np.array([70.0, 75.0, 12.5, 299.0])
    calls = []

    def survives(values):
        calls.append(values.shape)
        return values <= thresholds[:, None]

    res = analysis.bisect_batched(survives, np.zeros(4), np.full(4, 300.0), rounds=12)
    np.testing.assert_allclose(res["best"], thresholds, atol=300 / 2**12)
    assert np.all(res["best"] <= thresholds)
    assert len(calls) == 13 and calls[0] == (4, 2) and calls[1] == (4, 1)
    # k-section with 7 points per round converges faster
    res7 = analysis.bisect_batched(survives, np.zeros(4), np.full(4, 300.0), rounds=3, points=7)
    np.testing.assert_allclose(res7["best"], thresholds, atol=300 / 8**3)
    # brackets that do not bracket
    res = analysis.bisect_batched(lambda v: v <= np.array([-1.0, 500.0])[:, None],
                                  np.zeros(2), np.full(2, 300.0), rounds=3)
    assert res["status"] == ["lo fails", "hi survives"]
    assert np.isnan(res["best"][0]) and res["best"][1] == 300.0


def test_floquet_multipliers_of_a_linear_map():
    a = jnp.array([[0.5, 0.2, 0.0], [0.0, -0.8, 0.1], [0.0, 0.0, 0.3]])
    lam = floquet.multipliers(lambda x: a @ x + 1.0, jnp.zeros(3))
    np.testing.assert_allclose(np.abs(lam), [0.8, 0.5, 0.3], atol=1e-6)


def test_floquet_multipliers_of_a_damped_oscillator_stride_map():
    # x'' + 2 zeta w x' + w^2 x = 0 over one period T = 2 pi / w: |lambda| = exp(-zeta w T)
    w, zeta, dt = 2 * np.pi, 0.05, 1e-4
    n = int(round(1.0 / dt))

    def stride(x):
        def body(s, _):
            pos, vel = s
            vel = vel + dt * (-2 * zeta * w * vel - w**2 * pos)  # symplectic Euler
            return (pos + dt * vel, vel), None
        return jnp.stack(jax.lax.scan(body, (x[0], x[1]), None, length=n)[0])

    lam = floquet.multipliers(stride, jnp.array([1.0, 0.0]))
    expected = np.exp(-zeta * w * 1.0)
    np.testing.assert_allclose(np.abs(lam), [expected, expected], rtol=2e-3)


def test_plant_vector_round_trip():
    import sbbw_jax
    p = sbbw_jax.paper_params()
    plant = sbbw_jax.initial_state(p).plant
    x = floquet.plant_vector(plant)
    assert x.shape == (floquet.PLANT_SIZE,)
    back = floquet.plant_from_vector(plant, x)
    for a, b in zip(jax.tree.leaves(back), jax.tree.leaves(plant), strict=True):
        np.testing.assert_array_equal(a, b)


def test_section_vector_round_trip_and_tap_order():
    import equinox as eqx

    import sbbw_jax
    from sbbw_jax import delays
    p = sbbw_jax.paper_params()
    s = sbbw_jax.initial_state(p)
    for k in range(3):  # a head away from 0, distinct rows
        s = eqx.tree_at(lambda t: t.sensory, s, delays.push(s.sensory, jnp.full(9, k + 1.0)))
    z = floquet.section_vector(s)
    n_taps = p.config.n_taps
    assert z.shape == (floquet.PLANT_SIZE + 8 + 31 * n_taps,)
    sensory = z[floquet.PLANT_SIZE + 8:floquet.PLANT_SIZE + 8 + 9 * n_taps].reshape(n_taps, 9)
    np.testing.assert_array_equal(sensory[:3, 0], [3.0, 2.0, 1.0])  # newest first
    back = floquet.state_from_section(s, z)
    for a, b in zip(jax.tree.leaves(back), jax.tree.leaves(s), strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    # anchors are relative to the hip: shifting the hip and the anchors leaves z unchanged
    moved = eqx.tree_at(lambda t: (t.plant.q, t.contact.anchor), s,
                        (s.plant.q.at[0].add(0.7), s.contact.anchor + 0.7))
    np.testing.assert_allclose(floquet.section_vector(moved), z, atol=1e-6)


def test_arnoldi_multipliers_match_the_dense_ones():
    rng = np.random.default_rng(3)
    size = floquet.DENSE_MAX + 36
    a = rng.normal(size=(size, size)) / np.sqrt(size) * 0.5
    a[0, 0], a[1, 1] = 3.0, -2.0  # two outliers far from the bulk (radius about 0.5)
    a = jnp.asarray(a)
    lam = floquet.multipliers(lambda x: a @ x, jnp.zeros(size))
    dense = floquet.sort_eigenvalues(np.linalg.eigvals(np.asarray(a)))
    assert len(lam) == floquet.N_MULTIPLIERS
    np.testing.assert_allclose(np.abs(lam[:3]), np.abs(dense[:3]), rtol=1e-4)


def test_mean_growth_of_a_linear_stride_map_is_its_spectral_radius():
    """The power iteration behind `floquet.tangent_growth`: a map z -> A z whose leading
    eigenvalue 0.7 is real and separated (the next 0.3), a carry counting strides."""
    rng = np.random.default_rng(4)
    basis = np.linalg.qr(rng.normal(size=(6, 6)))[0]
    a = jnp.asarray(basis @ np.diag([0.7, -0.3, 0.2, 0.1, 0.05, 0.0]) @ basis.T)
    growth, count = floquet.mean_growth(lambda c, z: (a @ z, c + 1), 0, jnp.ones(6),
                                        jnp.asarray(rng.normal(size=6)), 30, 10)
    assert count == 30
    np.testing.assert_allclose(float(growth), 0.7, rtol=1e-6)
    # an expanding leading direction grows past 1
    b = a + 0.5 * jnp.asarray(np.outer(basis[:, 0], basis[:, 0]))
    assert np.isclose(float(floquet.mean_growth(lambda c, z: (b @ z, c), 0, jnp.ones(6),
                                                jnp.ones(6), 30, 10)[0]), 1.2, rtol=1e-6)


def test_leading_ritz_radius_is_the_spectral_radius_once_the_krylov_space_is_whole():
    """`floquet.section_radii`'s estimate: a non-normal map whose leading multipliers are a
    complex pair of modulus 0.9 (then 0.5, 0.3, ...). 6 Arnoldi steps on 6 coordinates are
    exact; on 60 coordinates whose other 56 multipliers are below 0.05, 6 steps (the 4 leading
    ones and two of the bulk) are within 0.1 % (4 steps give 0.68-0.90 by the start vector)."""
    rng = np.random.default_rng(5)

    def rotation_pair(r, angle):
        return r * np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    for size, steps, rtol in ((6, 6, 1e-6), (60, 6, 1e-3)):
        d = np.diag(np.r_[0.0, 0.0, 0.5, 0.3, rng.uniform(-0.05, 0.05, size - 4)])
        d[:2, :2] = rotation_pair(0.9, 1.1)
        d[2, 3] = 0.4  # non-normal
        t = rng.normal(size=(size, size))
        a = jnp.asarray(t @ d @ np.linalg.inv(t))
        radius = floquet.leading_ritz_radius(lambda v, a=a: a @ v,
                                             jnp.asarray(rng.normal(size=size)), steps)
        np.testing.assert_allclose(float(radius), 0.9, rtol=rtol)


def test_plausible_cycles_discards_bounces():
    import sbbw_jax
    p = sbbw_jax.paper_params()
    m = {"cycle_times_s": [0.0, 0.36, 0.52], "cycles_analyzed": 2, "cycles": 2,
         "speed_mps": 1.0, "pathological_features": {"a": True},
         "pathological_measures": {"a": 1.0}}
    out = analysis.plausible_cycles(m, p)
    assert out["cycles_analyzed"] == 0 and out["speed_mps"] is None
    assert out["pathological_features"] == {"a": None}
    period = 1 / float(p.pattern.frequency)
    ok = dict(m, cycle_times_s=[0.0, period, 2 * period])
    assert analysis.plausible_cycles(ok, p) is ok
    # a re-landing 0.15 T after a strike is merged into it
    bounce = dict(m, cycle_times_s=[0.0, 0.15 * period, period, 1.15 * period, 2 * period],
                  cycles=4)
    out = analysis.plausible_cycles(bounce, p)
    assert out["cycle_times_s"] == [0.0, period, 2 * period] and out["cycles_analyzed"] == 2
    assert out["speed_mps"] == 1.0


def test_write_result_cleans_non_finite(tmp_path):
    data = analysis.write_result(tmp_path, {"id": "X", "a": float("nan"),
                                            "b": np.array([1.0, np.inf]), "c": np.float32(2)})
    assert data["a"] is None and data["b"] == [1.0, None] and data["c"] == 2.0
    assert (tmp_path / "result.json").exists()
