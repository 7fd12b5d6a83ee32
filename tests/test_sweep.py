"""Batched sweeps: grid construction, in-JAX summaries against `gait_metrics`, config files,
output tables, invalid members, checkpoint/resume (in-process interruption, SIGKILL of a
subprocess, damaged and foreign checkpoints), and sharding over two forced host devices
(equal to the unsharded run up to roundoff)."""

import io
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import equinox as eqx
import numpy as np
import pytest

import sbbw_jax as sj
from helpers import sigkill_after_checkpoint
from sbbw_jax import sweep
from sbbw_jax.checkpoint import CheckpointManager
from sbbw_jax.cli import push_drive
from sbbw_jax.metrics import gait_metrics

# Same grid, length and window as tests/test_cli.py's sweep run, so one compile serves both.
SECONDS, WINDOW = 0.6, 0.2
LESIONED = ["none", "weak_i2"]


@pytest.fixture(scope="module")
def lesion_result(params):
    stream = io.StringIO()
    result = sweep.run_sweep(params, [sweep.lesion_axis(LESIONED)], SECONDS, window_s=WINDOW,
                             stream=stream)
    return result, stream.getvalue()


def test_grid_members_set_and_scale_the_named_leaves(params):
    axes = [*sweep.speed_axes((1.0, 1.3), (0.9, 1.2)), sweep.lesion_axis(["none", "weak_i2"])]
    members = sweep.grid_members(params, axes)
    assert sweep.grid_size(axes) == 8 and members.push_newtons.shape == (8,)
    rows = sweep.grid_rows(axes)
    assert rows[0] == {"f_pg": "1", "eta_pg": "0.9", "lesion": "none"}
    assert rows[-1] == {"f_pg": "1.3", "eta_pg": "1.2", "lesion": "weak_i2"}
    np.testing.assert_array_equal(members.params.pattern.frequency, [1.0] * 4 + [1.3] * 4)
    np.testing.assert_array_equal(members.params.pattern.intensity, [0.9, 0.9, 1.2, 1.2] * 2)
    np.testing.assert_array_equal(members.params.cerebellum.i2[:, 0], [100.0, 30.0] * 4)
    # Untouched leaves are the base's in every member.
    np.testing.assert_array_equal(members.params.cerebellum.gk, np.tile(params.cerebellum.gk,
                                                                        (8, 1)))


def test_grid_members_without_axes_is_the_base_alone(params):
    members = sweep.grid_members(params, [])
    assert members.push_newtons.shape == (1,)
    np.testing.assert_array_equal(members.params.cerebellum.gk, params.cerebellum.gk[None])


def test_only_the_swept_leaves_are_batched_and_a_grid_of_one_runs(params, lesion_result):
    """`_split_fixed` batches the swept leaves and keeps one copy of the rest, which
    `_chunk_function` compiles in as constants; a grid of one member (whose push size stays
    batched, so that the batch has a batched leaf) then runs and equals the lesion grid's
    unlesioned member up to roundoff (the two loops are compiled with other constants)."""
    members = sweep.grid_members(params, [sweep.lesion_axis(LESIONED)])
    varying, fixed = sweep._split_fixed(members)
    assert varying.params.cerebellum.i2.shape == (2, 2) and varying.push_newtons is None
    assert varying.params.body.mass is None and varying.params.cerebellum.gk is None
    assert sweep._split_fixed(sweep.grid_members(params, []))[0].push_newtons.shape == (1,)
    np.testing.assert_array_equal(fixed.params.body.mass, params.body.mass)
    assert fixed.params.cerebellum.i2 is None
    alone = sweep.run_sweep(params, [], SECONDS, window_s=WINDOW, progress=False)
    grid, _ = lesion_result
    for name in sweep.SUMMARY_FIELDS:
        ours, theirs = alone.summary[name], grid.summary[name][:1]
        if ours.dtype.kind == "f":
            np.testing.assert_allclose(ours, theirs, rtol=1e-9, equal_nan=True, err_msg=name)
        else:
            assert np.array_equal(ours, theirs), name


def test_lesions_and_sensitivity_match_the_paper(params):
    members = sweep.grid_members(params, [sweep.lesion_axis()])
    p = members.params
    np.testing.assert_array_equal(p.cerebellum.gk, [[3, 30], [0, 30], [3, 9], [3, 30], [3, 30]])
    np.testing.assert_allclose(p.cerebellum.i2[:, 1], [100, 100, 100, 30, 100])
    assert np.all(np.asarray(p.reflex.weights[4]) == 0)
    assert np.array_equal(p.reflex.weights[0], params.reflex.weights)
    axis = sweep.sensitivity_axis()
    assert axis.labels[:3] == ("nominal", "gk1 x0.7", "gk1 x1.3") and len(axis) == 9
    f2 = sweep.grid_members(params, [axis]).params.cerebellum.f2
    np.testing.assert_allclose(f2[5], 0.7 * np.asarray(params.cerebellum.f2))  # "F2 x0.7"
    np.testing.assert_allclose(f2[1], params.cerebellum.f2)


def test_push_schedule_equals_the_walk_push(params):
    drive = push_drive(params, 3.0, 70.0, (3 + 0.25) / 1.3)
    schedule = sweep.push_schedule(params, 6000, 70.0, 0.25)
    np.testing.assert_array_equal(schedule, drive.push_force)


def test_summaries_match_gait_metrics_of_single_rollouts(params, lesion_result):
    result, progress = lesion_result
    assert "chunk 1/1, 2/2 runs" in progress
    assert [r["lesion"] for r in result.rows] == LESIONED
    weak = eqx.tree_at(lambda p: p.cerebellum.i2, params, 0.3 * params.cerebellum.i2)
    for row, p in zip(result.rows, (params, weak), strict=True):
        trajectory = sj.simulate(p, sj.initial_state(p), SECONDS)
        m = gait_metrics(trajectory, p)
        assert row["fell"] == m["fell"]
        assert row["distance_m"] == pytest.approx(m["distance_m"], abs=1e-9)
        assert row["max_abs_trunk_pitch_deg"] == pytest.approx(m["max_abs_trunk_pitch_deg"],
                                                               abs=1e-9)
        if m["fell"]:
            assert row["fall_time_s"] == pytest.approx(m["fall_time_s"])
            assert row["speed_mps"] is None
        else:
            com = np.asarray(trajectory.com[:, 0])
            n = len(com) - int(round(WINDOW / p.config.dt))
            assert row["speed_mps"] == pytest.approx((com[-1] - com[n]) / WINDOW)
    assert result.rows[0]["status"] == "ok" and result.rows[1]["status"] == "fell"


def test_table_and_json_outputs(lesion_result, tmp_path):
    result, _ = lesion_result
    sweep.write_table(result, tmp_path / "s.csv")
    lines = (tmp_path / "s.csv").read_text().splitlines()
    assert lines[0] == "lesion," + ",".join(sweep.SUMMARY_FIELDS)
    assert lines[1].startswith("none,") and len(lines) == 3
    sweep.write_json(result, tmp_path / "s.json", note="x")
    data = json.loads((tmp_path / "s.json").read_text())
    assert data["settings"]["note"] == "x" and data["axes"][0]["mode"] == "scale"
    assert data["rows"] == result.rows
    assert result.grid("fell").shape == (2,)


def test_config_files_build_axes(tmp_path):
    path = tmp_path / "sweep.json"
    path.write_text(json.dumps({"seconds": 3, "params": "p.json", "axes": [
        {"param": "pattern.frequency", "values": [1.1, 1.3], "name": "f"},
        {"param": "cerebellum.gk[1]", "scale": [0.7, 1.3]},
        {"push_newtons": [-75, 70]}, {"push_phase": [0, 0.5]},
        {"lesion": ["none", "no_reflex"]}, {"sensitivity": ["gk2", "I2"], "scales": [0.5]}]}))
    config = sweep.load_config(path)
    assert config["seconds"] == 3 and config["params"] == str(tmp_path / "p.json")
    assert [a.name for a in config["axes"]] == ["f", "cerebellum.gk[1]_scale", "push_newtons",
                                                "push_phase", "lesion", "sensitivity"]
    assert config["axes"][5].labels == ("nominal", "gk2 x0.5", "I2 x0.5")
    path.write_text(json.dumps({"grid": "lesion"}))
    assert sweep.load_config(path)["axes"][0].labels == tuple(sweep.LESIONS)


@pytest.mark.parametrize("data, message", [
    ({"grid": "speed", "axes": []}, "exactly one of grid"),
    ({"grid": "fast"}, "grid: must be one of"),
    ({"axes": [{"param": "pattern.frequency"}]}, "exactly one of values or scale"),
    ({"axes": [{"param": "x", "values": [1], "step": 2}]}, "axes[0].step: unknown field"),
    ({"axes": [{"push_phase": [1.5]}]}, "push phases must be in [0, 1)"),
    ({"axes": [{"lesion": ["none"]}, {"param": "a", "values": ["b"]}]},
     "axes[1].values: expected a non-empty list of numbers"),
    ({"seconds": 1, "axes": [{"param": "a.b[", "values": [1]}]}, "target 'a.b['"),
    ({"grid": "speed", "speed": 1}, "speed: unknown field"),
])
def test_bad_config_files_name_the_field(tmp_path, data, message):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError) as error:
        sweep.load_config(path)
    assert message in str(error.value)


def test_bad_targets_are_reported(params):
    with pytest.raises(ValueError, match="'cerebellum' is a group"):
        sweep.check_targets(params, [sweep.param_axis("cerebellum", [1.0])])
    with pytest.raises(ValueError, match=r"index \[2\] of 'cerebellum.gk\[2\]' out of range"):
        sweep.check_targets(params, [sweep.param_axis("cerebellum.gk[2]", [1.0])])
    with pytest.raises(ValueError, match="between 1 and"):
        sweep.run_sweep(params, [sweep.lesion_axis()], 0.1, devices=99)


# ---------------------------------------------------------------------------------------
# Invalid members and checkpoint/resume. Chunks of 2 members over SECONDS with WINDOW, the
# shapes of `lesion_result`, so its compile serves every in-process run below. The grid is
# 3 lesions x (the trunk mass, its negative): 3 chunks, each with one invalid member.

GRID = textwrap.dedent("""
    import jax
    jax.config.update("jax_enable_x64", True)
    import sbbw_jax as sj
    from sbbw_jax import sweep
    params = sj.paper_params()
    TRUNK = float(params.body.mass[0])
    AXES = [sweep.lesion_axis(["none", "weak_i2", "no_reflex"]),
            sweep.param_axis("body.mass[0]", [TRUNK, -TRUNK])]
    OPTIONS = dict(window_s=0.2, chunk_size=2)
    SECONDS = 0.6
""")


@pytest.fixture(scope="module")
def grid():
    namespace = {}
    exec(GRID, namespace)
    assert namespace["SECONDS"] == SECONDS and namespace["OPTIONS"]["window_s"] == WINDOW
    return namespace


def _run(grid, **kw):
    return sweep.run_sweep(grid["params"], grid["AXES"], SECONDS,
                           **{**grid["OPTIONS"], "progress": False, **kw})


@pytest.fixture(scope="module")
def uninterrupted(grid):
    return _run(grid)


@pytest.fixture(scope="module")
def checkpointed(grid, tmp_path_factory):
    """The same sweep with a checkpoint after each chunk: (result, folder)."""
    folder = tmp_path_factory.mktemp("sweep_ckpt")
    return _run(grid, checkpoint_dir=folder), folder


def _same_sweep(a: sweep.SweepResult, b: sweep.SweepResult):
    for name in sweep.SUMMARY_FIELDS:  # bit-identical
        assert a.summary[name].dtype == b.summary[name].dtype, name
        assert np.array_equal(a.summary[name], b.summary[name], equal_nan=True), name
    assert a.rows == b.rows and a.settings == b.settings


def test_invalid_members_are_reported_invalid_and_leave_the_others_exact(uninterrupted,
                                                                          lesion_result):
    """A traced negative trunk mass: status invalid, NaN speed (None in the rows) and no
    value reported as if measured; the valid members equal the plain lesion sweep's up to
    roundoff (the mass is a batched leaf here and a compile-time constant there,
    `sweep._chunk_function`, so the two loops are compiled differently)."""
    result = uninterrupted
    assert result.settings["chunk_size"] == 2 and result.settings["members"] == 6
    invalid = [r for r in result.rows if r["body.mass[0]"].startswith("-")]
    assert len(invalid) == 3 and all(r["status"] == "invalid" for r in invalid)
    for row in invalid:
        assert all(row[name] is None for name in sweep.SUMMARY_FIELDS if name != "status")
    status = result.summary["status"]
    assert list(status) == [0, 3, 1, 3, 0, 3]  # none ok, weak_i2 fell, no_reflex ok
    assert np.all(np.isnan(result.summary["speed_mps"][1::2]))
    assert not result.summary["fell"][1::2].any()
    valid = [r for r in result.rows if r["status"] != "invalid"]
    assert all(r["distance_m"] is not None for r in valid)
    plain, _ = lesion_result
    for name in sweep.SUMMARY_FIELDS:
        ours, theirs = result.summary[name][[0, 2]], plain.summary[name]
        if ours.dtype.kind == "f":
            np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-14, equal_nan=True,
                                       err_msg=name)
        else:
            assert np.array_equal(ours, theirs), name


class _Interrupted(Exception):
    pass


class _InterruptAfter(io.StringIO):
    """A progress stream that raises (as Ctrl-C would) when the bar reaches chunk `n`."""

    def __init__(self, n: int):
        super().__init__()
        self.n = n

    def write(self, text):
        super().write(text)
        if f"chunk {self.n}/" in text:
            raise _Interrupted


def test_interrupted_sweep_resumes_to_the_identical_result(grid, uninterrupted, tmp_path):
    with pytest.raises(_Interrupted):
        _run(grid, checkpoint_dir=tmp_path, progress=True, stream=_InterruptAfter(2))
    assert CheckpointManager(tmp_path).steps() == [1, 2]
    stream = io.StringIO()
    resumed = _run(grid, checkpoint_dir=tmp_path, resume=True, progress=True, stream=stream)
    assert "resumed from" in stream.getvalue() and "(2/3 chunks done)" in stream.getvalue()
    assert "chunk 3/3" in stream.getvalue() and "chunk 2/3" not in stream.getvalue()
    _same_sweep(uninterrupted, resumed)


def test_checkpointing_leaves_the_result_unchanged_and_a_finished_sweep_resumes(
        grid, uninterrupted, checkpointed):
    result, folder = checkpointed
    _same_sweep(uninterrupted, result)
    manager = CheckpointManager(folder)
    assert manager.steps() == [1, 2, 3]
    ckpt, _ = manager.latest()
    assert ckpt.meta["chunks_done"] == 3 and ckpt.meta["n_chunks"] == 3
    assert ckpt.meta["sweep"]["settings"] == uninterrupted.settings
    assert "jax" in ckpt.meta["provenance"]
    assert len(ckpt.arrays["status"]) == 6
    with pytest.raises(ValueError, match="already holds checkpoints; pass resume=True"):
        _run(grid, checkpoint_dir=folder)
    _same_sweep(uninterrupted, _run(grid, checkpoint_dir=folder, resume=True))  # no chunk run


def test_resume_falls_back_past_a_truncated_checkpoint(grid, uninterrupted, checkpointed,
                                                       tmp_path):
    folder = tmp_path / "copy"
    shutil.copytree(checkpointed[1], folder)
    newest = Path(CheckpointManager(folder).path(3))
    data = newest.read_bytes()
    newest.write_bytes(data[: len(data) // 2])  # cut short, as a torn write would leave it
    stream = io.StringIO()
    resumed = _run(grid, checkpoint_dir=folder, resume=True, progress=True, stream=stream)
    text = stream.getvalue()
    assert "refused checkpoint" in text and "truncated" in text and "000000003" in text
    assert "ckpt-000000002.ckpt (2/3 chunks done)" in text
    _same_sweep(uninterrupted, resumed)


def test_resume_refuses_a_checkpoint_of_another_sweep(grid, checkpointed):
    folder = checkpointed[1]
    params, axes = grid["params"], grid["AXES"]
    other_grid = [sweep.lesion_axis(["none", "weak_i2", "weak_trunk_loop"]), axes[1]]
    with pytest.raises(ValueError, match="different sweep: the grid differs"):
        sweep.run_sweep(params, other_grid, SECONDS, **grid["OPTIONS"], progress=False,
                        checkpoint_dir=folder, resume=True)
    with pytest.raises(ValueError, match=r"settings.seconds differs \(0.6 in the checkpoint, "
                                         r"0.3 now\)"):
        sweep.run_sweep(params, axes, 0.3, **grid["OPTIONS"], progress=False,
                        checkpoint_dir=folder, resume=True)
    heavier = eqx.tree_at(lambda p: p.body.mass, params, params.body.mass * 1.01)
    with pytest.raises(ValueError, match="the base parameters differ"):
        sweep.run_sweep(heavier, axes, SECONDS, **grid["OPTIONS"], progress=False,
                        checkpoint_dir=folder, resume=True)
    with pytest.raises(ValueError, match="resume=True needs checkpoint_dir"):
        _run(grid, resume=True)


def test_sigkilled_sweep_resumes_to_the_identical_result(grid, uninterrupted, tmp_path):
    """Kill a sweep subprocess with SIGKILL after its first checkpoint; resume here."""
    folder = tmp_path / "ckpt"
    script = GRID + textwrap.dedent(f"""
        import io, time

        class Slow(io.StringIO):  # a slow terminal: the sweep waits after each chunk
            def write(self, text):
                time.sleep(1.5)
                return super().write(text)

        sweep.run_sweep(params, AXES, SECONDS, **OPTIONS, checkpoint_dir={str(folder)!r},
                        stream=Slow())
    """)
    steps = sigkill_after_checkpoint(script, folder, 1)
    assert 1 <= max(steps) < 3  # killed mid-sweep
    resumed = _run(grid, checkpoint_dir=folder, resume=True)
    _same_sweep(uninterrupted, resumed)


SHARDED = textwrap.dedent("""
    import os
    flags = os.environ.get("XLA_FLAGS", "")  # the suite's (conftest.py), plus two devices
    os.environ["XLA_FLAGS"] = f"{flags} --xla_force_host_platform_device_count=2".strip()
    import jax
    jax.config.update("jax_enable_x64", True)
    import numpy as np
    import sbbw_jax as sj
    from sbbw_jax import sweep
    assert len(jax.devices()) == 2, jax.devices()
    params = sj.paper_params()
    axes = [sweep.lesion_axis(["none", "weak_trunk_loop", "weak_i2"])]
    kw = dict(window_s=0.05, chunk_size=3, progress=False)  # sharded: 4, one padded member
    plain = sweep.run_sweep(params, axes, 0.1, **kw)
    make, seen = sweep._chunk_function, []
    def spy(*args):  # records how each chunk's outputs are laid out
        summarize_chunk = make(*args)
        def run(chunk):
            out = summarize_chunk(chunk)
            seen.append(len(out.distance_m.sharding.device_set))
            return out
        return run
    sweep._chunk_function = spy
    sharded = sweep.run_sweep(params, axes, 0.1, devices=2, **kw)
    print("DEVICES", seen[0],
          sharded.settings["devices"], plain.settings["devices"],
          sharded.settings["chunk_size"])
    for name in sweep.SUMMARY_FIELDS:  # equal up to roundoff: the compiled batch loop's
        a, b = np.asarray(plain.summary[name]), np.asarray(sharded.summary[name])  # vector
        if a.dtype.kind == "f":  # and scalar paths may contract to FMAs differently
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-14, equal_nan=True, err_msg=name)
        else:
            assert np.array_equal(a, b), name
    print("EQUAL")
""")


@pytest.mark.slow
def test_sharded_sweep_equals_unsharded_on_two_host_devices():
    env = {**os.environ, "JAX_PLATFORMS": "cpu"}
    run = subprocess.run([sys.executable, "-c", SHARDED], capture_output=True, text=True,
                         env=env, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "DEVICES 2 2 1 4" in run.stdout and "EQUAL" in run.stdout
