"""Fitting API: transforms, trainable subsets, gradient and CMA-ES fits, checkpoint/resume.

The fits run on the rigid-body model (muscles, contact, stops and neural control off) over
0.05 s: it compiles in seconds, and the fitting machinery does not depend on the physics. The
same problem text is run in a subprocess for the SIGKILL test.
"""

import shutil
import textwrap

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
import numpy as np
import pytest

import sbbw_jax
from helpers import sigkill_after_checkpoint
from sbbw_jax import fit, transforms
from sbbw_jax.checkpoint import CheckpointError, CheckpointManager
from sbbw_jax.params import NEURAL_GROUPS, neural_filter

PROBLEM = textwrap.dedent("""
    import jax
    jax.config.update("jax_enable_x64", True)
    import sbbw_jax
    from sbbw_jax import fit
    params = sbbw_jax.with_config(sbbw_jax.paper_params(), hard=False, neural=False,
                                  contact=False, muscles=False, joint_limits=False)
    TRAINABLES = [
        fit.Trainable("initial.walking_speeds", lower=-5.0, upper=5.0,
                      mask=[[True, True, False], [True, True, True]]),
        fit.Trainable("pattern.intensity", lower=0.5, upper=2.0),
    ]
    WEIGHTS = {"speed": 1.0, "upright": 10.0, "staying_up": 0.1, "regularity": 1.0}
    problem = fit.make_problem(params, TRAINABLES, WEIGHTS)
    OPTIONS = dict(learning_rate=0.05, clip_norm=1.0, seed=0, progress=False)
""")
CURRICULUM = [(0.05, 6)]


def _exec_problem():
    namespace = {}
    exec(PROBLEM, namespace)
    return namespace


@pytest.fixture(scope="module")
def setup():
    return _exec_problem()


@pytest.fixture(scope="module")
def uninterrupted(setup, tmp_path_factory):
    """The reference: 6 iterations in one call (compiles the gradient step once)."""
    folder = tmp_path_factory.mktemp("uninterrupted")
    return fit.fit_gradient(setup["problem"], CURRICULUM, checkpoint_dir=str(folder),
                            checkpoint_every=3, **setup["OPTIONS"])


def _same_run(a: fit.FitResult, b: fit.FitResult):
    np.testing.assert_array_equal(a.z, b.z)  # bit-identical
    np.testing.assert_array_equal(a.best_z, b.best_z)
    assert [e["cost"] for e in a.history] == [e["cost"] for e in b.history]
    assert [e["terms"] for e in a.history] == [e["terms"] for e in b.history]
    for x, y in zip(jtu.tree_leaves(a.params), jtu.tree_leaves(b.params), strict=True):
        np.testing.assert_array_equal(x, y)


# ---------------------------------------------------------------------------------------
# Transforms and trainable subsets


@pytest.mark.parametrize("transform", [
    transforms.Identity(), transforms.Sigmoid(-2.0, 3.0), transforms.Softplus(0.5),
    transforms.NegSoftplus(1.0), transforms.Sigmoid(jnp.array([0.0, 10.0]),
                                                    jnp.array([1.0, 1000.0])),
])
def test_transform_round_trip(transform):
    theta = jnp.linspace(-8.0, 8.0, 33)[:, None] * jnp.ones(2)
    x = transform.forward(theta)
    assert bool(jnp.all(transforms.inside(transform, x)))
    np.testing.assert_allclose(transform.inverse(x), theta, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(transform.forward(transform.inverse(x)), x, rtol=1e-13)
    extreme = transform.forward(jnp.array([[-60.0, -60.0], [60.0, 60.0]]))
    if isinstance(transform, transforms.Sigmoid):
        assert bool(jnp.all((extreme >= transform.lower) & (extreme <= transform.upper)))
    grad = jax.grad(lambda t: jnp.sum(transform.forward(t)))(theta)
    assert bool(jnp.all(grad > 0) | jnp.all(grad < 0))  # strictly monotone: a bijection


def test_make_transform_kinds():
    assert isinstance(transforms.make_transform(), transforms.Identity)
    assert isinstance(transforms.make_transform(0.0, 1.0), transforms.Sigmoid)
    assert isinstance(transforms.make_transform(lower=0.0), transforms.Softplus)
    assert isinstance(transforms.make_transform(upper=0.0), transforms.NegSoftplus)
    with pytest.raises(ValueError, match="lower < upper"):
        transforms.make_transform(1.0, 1.0)


def test_trainable_filter_partitions_exactly_the_listed_fields(params):
    specs = [fit.Trainable("pattern.synergy"), fit.Trainable("cerebellum.gk"),
             fit.Trainable("motor.tonic")]
    diff, static = eqx.partition(params, fit.trainable_filter(params, specs))
    chosen = jtu.tree_leaves(diff)
    assert len(chosen) == 3
    assert {id(x) for x in chosen} == {id(params.pattern.synergy), id(params.cerebellum.gk),
                                       id(params.motor.tonic)}
    assert static.pattern.synergy is None and static.body.mass is params.body.mass
    with pytest.raises(ValueError, match="anthropometry"):
        fit.trainable_filter(params, [fit.Trainable("body.mass")])
    with pytest.raises(ValueError, match="cerebellum has no field 'gain'"):
        fit.trainable_filter(params, [fit.Trainable("cerebellum.gain")])
    with pytest.raises(ValueError, match="not an array field"):
        fit.trainable_filter(params, [fit.Trainable("cerebellum")])
    with pytest.raises(ValueError, match=r"cerebellum.gk\[1\]: starting value 30.0 is not "
                                         r"strictly inside"):
        fit.make_parametrization(params, [fit.Trainable("cerebellum.gk", lower=0.0,
                                                        upper=10.0)])


def test_neural_filter_selects_every_controller_array_and_nothing_else(params):
    diff, static = eqx.partition(params, neural_filter(params))
    paths = [jtu.keystr(k) for k, _ in jtu.tree_leaves_with_path(diff)]
    assert {p.split(".")[1].split("[")[0] for p in paths} == set(NEURAL_GROUPS)
    expected = sum(len([x for x in jtu.tree_leaves(getattr(params, g))
                        if eqx.is_inexact_array(x)]) for g in NEURAL_GROUPS)
    assert len(paths) == expected > 20
    assert static.body.mass is params.body.mass and static.muscles.k_pass is not None
    assert static.cerebellum.gk is None and diff.cerebellum.gk is params.cerebellum.gk


def test_parametrization_round_trip_masks_and_bounds(params):
    mask = np.asarray(params.pattern.synergy) > 0
    specs = [fit.Trainable("pattern.synergy", lower=0.0, upper=2.0, mask=mask),
             fit.Trainable("cerebellum.gk", lower=0.0),
             fit.Trainable("pattern.phase"),
             fit.Trainable("motor.tonic", upper=0.5, scale=0.01)]
    par = fit.make_parametrization(params, specs)
    assert par.dim == mask.sum() + 2 + 4 + 9
    at = eqx.filter_jit(lambda z: par.params(params, z))
    for start in (at(jnp.zeros(par.dim)), par.params(params, jnp.zeros(par.dim), True),
                  eqx.filter_jit(par.params)(params, jnp.zeros(par.dim), True)):
        np.testing.assert_allclose(start.pattern.synergy, params.pattern.synergy, atol=1e-15)
    for x, y in zip(jtu.tree_leaves(start), jtu.tree_leaves(params), strict=True):
        np.testing.assert_array_equal(x, y)  # with exact_start, z = 0 is exactly the start
    z = np.random.default_rng(0).normal(size=par.dim)
    moved = at(jnp.asarray(z))
    np.testing.assert_allclose(par.z_of(moved), z, rtol=1e-9, atol=1e-9)
    syn = np.asarray(moved.pattern.synergy)
    np.testing.assert_array_equal(syn[~mask], 0.0)  # masked-out elements exactly kept
    huge = at(jnp.full(par.dim, 80.0))
    assert np.all(np.asarray(huge.pattern.synergy)[mask] <= 2.0)
    assert np.all(np.asarray(huge.cerebellum.gk) > 0)
    assert np.all(np.asarray(huge.motor.tonic) < 0.5)
    changes = fit.changes_between(params, moved, specs)
    assert {c["path"] for c in changes} == {s.path for s in specs}
    assert len([c for c in changes if c["path"] == "pattern.synergy"]) == mask.sum()
    gk = [c for c in changes if c["path"] == "cerebellum.gk"][1]
    assert gk["index"] == [1] and gk["start"] == 30.0
    assert gk["change"] == pytest.approx(float(moved.cerebellum.gk[1]) - 30.0)
    assert "cerebellum.gk[1]" in fit.format_changes(changes)


# ---------------------------------------------------------------------------------------
# Gradient fit


def test_gradient_fit_moves_only_trained_values_and_lowers_the_cost(setup, uninterrupted):
    r = uninterrupted
    assert r.complete and len(r.history) == 6 and all(e["finite"] for e in r.history)
    assert r.history[-1]["cost"] < r.history[0]["cost"]
    start, final = setup["params"], r.params
    np.testing.assert_array_equal(final.initial.walking_speeds[0, 2],
                                  start.initial.walking_speeds[0, 2])  # masked
    paths = {(c["path"], tuple(c["index"])) for c in r.changes}
    assert ("initial.walking_speeds", (0, 0)) in paths
    assert ("initial.walking_speeds", (0, 2)) not in paths
    assert not any(c["path"] == "pattern.intensity" for c in r.changes)  # no effect: no move
    for c in r.changes:
        assert c["final"] == float(np.asarray(fit.resolve(r.best_params, c["path"]))[
            tuple(c["index"])])
    for x, y in zip(jtu.tree_leaves(start.body), jtu.tree_leaves(final.body), strict=True):
        np.testing.assert_array_equal(x, y)


def test_resume_is_bit_identical(setup, uninterrupted, tmp_path):
    first = fit.fit_gradient(setup["problem"], CURRICULUM, checkpoint_dir=str(tmp_path),
                             checkpoint_every=3, stop_after=3, **setup["OPTIONS"])
    assert not first.complete and len(first.history) == 3
    second = fit.fit_gradient(setup["problem"], CURRICULUM, checkpoint_dir=str(tmp_path),
                              checkpoint_every=3, resume=True, **setup["OPTIONS"])
    assert second.complete
    _same_run(uninterrupted, second)


def test_resume_falls_back_past_a_corrupted_checkpoint(setup, uninterrupted, tmp_path):
    fit.fit_gradient(setup["problem"], CURRICULUM, checkpoint_dir=str(tmp_path),
                     checkpoint_every=1, stop_after=4, **setup["OPTIONS"])
    manager = CheckpointManager(tmp_path)
    assert manager.steps() == [2, 3, 4]
    with open(manager.path(4), "r+b") as f:
        f.seek(100)
        f.write(b"\xff" * 8)
    resumed = fit.fit_gradient(setup["problem"], CURRICULUM, checkpoint_dir=str(tmp_path),
                               checkpoint_every=1, resume=True, **setup["OPTIONS"])
    _same_run(uninterrupted, resumed)
    log = (tmp_path / "log.jsonl").read_text()
    assert '"event": "refused_checkpoint"' in log and "checksum mismatch" in log
    assert '"event": "resume"' in log and '"iteration": 3' in log


def test_resume_refuses_another_fit_and_overwriting(setup, uninterrupted):
    folder = uninterrupted.checkpoint_dir
    options = {**setup["OPTIONS"], "learning_rate": 0.01}
    with pytest.raises(CheckpointError, match="different fit"):
        fit.fit_gradient(setup["problem"], CURRICULUM, checkpoint_dir=folder, resume=True,
                         **options)
    with pytest.raises(ValueError, match="already holds checkpoints"):
        fit.fit_gradient(setup["problem"], CURRICULUM, checkpoint_dir=folder,
                         **setup["OPTIONS"])


def test_nonfinite_cost_skips_updates(setup, uninterrupted, tmp_path):
    """A NaN weight makes cost and gradient NaN: every update is skipped, nothing moves."""
    problem = setup["problem"]
    weights = {**problem.weights, "speed": jnp.asarray(np.nan, jnp.float64)}  # no recompile
    poisoned = eqx.tree_at(lambda p: p.weights, problem, weights)
    r = fit.fit_gradient(poisoned, [(0.05, 3)], checkpoint_dir=str(tmp_path),
                         **setup["OPTIONS"])
    assert [e["finite"] for e in r.history] == [False] * 3
    np.testing.assert_array_equal(r.z, np.zeros(problem.dim))
    assert r.changes == []
    log = (tmp_path / "log.jsonl").read_text()
    assert log.count('"event": "skipped"') == 3


def test_progress_bar_and_log(setup, uninterrupted, tmp_path, capfd):
    log_path = tmp_path / "fit.jsonl"
    options = {**setup["OPTIONS"], "progress": True}
    fit.fit_gradient(setup["problem"], [(0.05, 2)], log_path=str(log_path), **options)
    err = capfd.readouterr().err
    assert "2/2" in err and "cost=" in err and "speed=" in err and "T=0.05s" in err
    import json

    records = [json.loads(line) for line in log_path.read_text().splitlines()]
    assert records[0]["event"] == "start" and records[-1]["event"] == "done"
    iterations = [r for r in records if r["event"] == "iteration"]
    assert len(iterations) == 2 and set(iterations[0]["terms"]) == set(setup["WEIGHTS"])


def test_sigkill_mid_run_then_resume(setup, uninterrupted, tmp_path):
    """Kill a fit subprocess with SIGKILL after its 2nd checkpoint; resume here; same result."""
    folder = tmp_path / "ckpt"
    script = PROBLEM + textwrap.dedent(f"""
        import time
        fit.fit_gradient(problem, {CURRICULUM!r}, checkpoint_dir={str(folder)!r},
                         checkpoint_every=1, callback=lambda entry: time.sleep(0.4), **OPTIONS)
    """)
    steps = sigkill_after_checkpoint(script, folder, 2)
    assert 2 <= max(steps) < CURRICULUM[0][1]  # killed mid-run
    resumed = fit.fit_gradient(setup["problem"], CURRICULUM, checkpoint_dir=str(folder),
                               checkpoint_every=1, resume=True, **setup["OPTIONS"])
    assert len(resumed.history) == CURRICULUM[0][1] and resumed.complete
    # The first iterations ran in another process, which compiled the step itself: identical
    # when both processes compile the same program (as run alone); ulp-level differences were
    # seen once in the full suite, so compare to 1e-12 here (in-process resume is exact above).
    np.testing.assert_allclose(resumed.z, uninterrupted.z, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose([e["cost"] for e in resumed.history],
                               [e["cost"] for e in uninterrupted.history], rtol=1e-12)


def test_truncated_gradients_leave_the_forward_pass_unchanged(setup, uninterrupted):
    """The truncated problem's cost at the start equals the plain one's (first history entry)."""
    truncated = fit.make_problem(setup["params"], setup["TRAINABLES"], setup["WEIGHTS"],
                                 truncate_s=0.01)
    cost, _ = eqx.filter_jit(lambda p, z: p.evaluate(z, 100))(truncated,
                                                            jnp.zeros(truncated.dim))
    assert float(cost) == pytest.approx(uninterrupted.history[0]["cost"], rel=1e-12)


def test_gradient_fit_needs_smooth_params(setup):
    hard = fit.make_problem(sbbw_jax.with_config(setup["params"], hard=True),
                            setup["TRAINABLES"], setup["WEIGHTS"])
    with pytest.raises(ValueError, match="hard=False"):
        fit.fit_gradient(hard, CURRICULUM, progress=False)


# ---------------------------------------------------------------------------------------
# CMA-ES and the comparison


CMA_CURRICULUM = [(0.05, 2), (0.05, 2)]  # two stages (one compile: same horizon)
CMA_OPTIONS = dict(population_size=6, sigma0=0.3, seed=3, progress=False)


@pytest.fixture(scope="module")
def cma_uninterrupted(setup, tmp_path_factory):
    folder = tmp_path_factory.mktemp("cma")
    return fit.fit_cmaes(setup["problem"], CMA_CURRICULUM, checkpoint_dir=str(folder),
                         checkpoint_every=1, **CMA_OPTIONS)


def test_cmaes_fit_and_curriculum(setup, cma_uninterrupted):
    r = cma_uninterrupted
    assert r.complete and [e["seconds"] for e in r.history] == [0.05] * 4
    assert [e["stage"] for e in r.history] == [0, 0, 1, 1]
    assert [e["evaluations"] for e in r.history] == [6, 12, 18, 24]
    assert r.best_cost == min(e["cost"] for e in r.history[2:])
    assert all(e["nonfinite"] == 0 for e in r.history)
    assert r.changes and not any(c["index"] == [0, 2] and c["path"] == "initial.walking_speeds"
                                 for c in r.changes)


def test_cmaes_resume_is_bit_identical(setup, cma_uninterrupted, tmp_path):
    first = fit.fit_cmaes(setup["problem"], CMA_CURRICULUM, checkpoint_dir=str(tmp_path),
                          checkpoint_every=1, stop_after=2, **CMA_OPTIONS)
    assert not first.complete
    second = fit.fit_cmaes(setup["problem"], CMA_CURRICULUM, checkpoint_dir=str(tmp_path),
                           checkpoint_every=1, resume=True, **CMA_OPTIONS)
    _same_run(cma_uninterrupted, second)
    assert [e["sigma"] for e in cma_uninterrupted.history] == [e["sigma"]
                                                               for e in second.history]


def test_invalid_parameters_cost_inf_so_fits_skip_them(setup, uninterrupted, cma_uninterrupted,
                                                         tmp_path):
    """A negative trunk mass (a traced leaf of the problem: no recompile) makes every rollout
    invalid: cost inf and NaN terms, so the gradient fit skips every update and CMA-ES ranks
    every member as non-finite (worse than any finite cost)."""
    problem = setup["problem"]
    poisoned = eqx.tree_at(lambda p: p.params.body.mass, problem,
                           problem.params.body.mass.at[0].multiply(-1.0))
    g = fit.fit_gradient(poisoned, [(0.05, 2)], **setup["OPTIONS"])
    assert [e["finite"] for e in g.history] == [False] * 2
    assert [e["cost"] for e in g.history] == [None] * 2
    assert all(set(e["terms"].values()) == {None} for e in g.history)
    np.testing.assert_array_equal(g.z, np.zeros(problem.dim))
    c = fit.fit_cmaes(poisoned, [(0.05, 1)], **CMA_OPTIONS)
    assert c.history[0]["nonfinite"] == 6 and c.history[0]["cost"] is None
    assert c.best_cost == float("inf")


def test_compare_methods(setup, uninterrupted, cma_uninterrupted):
    out = fit.compare_methods(setup["problem"], 0.05, iterations=3, generations=2,
                              gradient_options=setup["OPTIONS"],
                              cmaes_options=CMA_OPTIONS)
    g, c = out["gradient"], out["cmaes"]
    np.testing.assert_array_equal(g["evaluations"], [1, 2, 3])
    np.testing.assert_array_equal(c["evaluations"], [6, 12])
    for curve in (g, c):
        assert np.all(np.diff(curve["wall_s"]) >= 0) and np.all(np.isfinite(curve["cost"]))
        assert np.all(np.diff(curve["best_so_far"]) <= 0)
    assert out["results"]["gradient"].method == "gradient"


def test_checkpoint_folder_copy_resumes_elsewhere(setup, uninterrupted, tmp_path):
    """Checkpoints hold everything needed: a copied folder resumes (here: nothing left)."""
    copy = tmp_path / "copy"
    shutil.copytree(uninterrupted.checkpoint_dir, copy)
    again = fit.fit_gradient(setup["problem"], CURRICULUM, checkpoint_dir=str(copy),
                             resume=True, **setup["OPTIONS"])
    _same_run(uninterrupted, again)
