"""fitting/reproduce_sets.py: the chain from radius-r6 to the shipped `walk` and `walk_fow`."""

import json
import pathlib
import sys
import time

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fitting"))
import reproduce_sets  # noqa: E402


def test_every_hand_edit_of_the_chain_gives_its_record_from_its_inputs_records():
    """The nine hand edits (FOW entries on r532, GM 0.13 at 1.06, the base's tonic TA, IP's
    and BFS's knobs appended, the trunk PD's start and grid point, the sr6-sr8 midpoint, the
    screen's draw about push9) give their recorded knobs from their inputs' records to
    rounding."""
    found = reproduce_sets.check_edits()
    assert sorted(found) == sorted(["fow-start", "f3-gm13", "land6-start", "land8-start",
                                    "bfs-start", "tr2-start", "tr2g1", "mid", "screen28"])
    assert max(found.values()) < 1e-9, found


def test_each_step_reads_only_earlier_steps_and_names_a_record_that_exists():
    """Steps are unique, every "@NAME" argument and edit input is an earlier step, every record
    named exists, and the chain ends at the two shipped sets."""
    seen = set()
    for step in reproduce_sets.CHAIN:
        used = [a[1:] for a in step.args if a.startswith("@")] + list(step.inputs)
        assert set(used) <= seen, (step.name, set(used) - seen)
        assert step.name not in seen
        seen.add(step.name)
        if step.record:
            assert (ROOT / step.record).exists(), step.record
    steps = reproduce_sets.STEPS
    assert steps["walk"].record == "sbbw_jax/data/params/walk.json"
    assert reproduce_sets.CHAIN[-1].record == "sbbw_jax/data/params/walk_fow.json"


def test_scale_multiplies_the_generation_count_that_the_command_reads():
    """The last `--generations` counts (argparse), as in sr8's 21 after sr6's 30; a launch's is
    its second positional argument; never fewer than one."""
    sr8 = reproduce_sets.STEPS["sr8"]
    assert sr8.args.count("--generations") == 2
    args = reproduce_sets._scaled_generations(sr8, 0.5)
    last = len(args) - 1 - args[::-1].index("--generations")
    assert args[last + 1] == "10" and args[args.index("--generations") + 1] == "30"
    launch = reproduce_sets._scaled_generations(reproduce_sets.STEPS["mid-launch"], 0.001)
    assert launch[1:] == ("1", "40", "5", "58")
    r501 = reproduce_sets._scaled_generations(reproduce_sets.STEPS["r501"], 0.1)
    assert r501[r501.index("--stage3") + 1] == "15"


def test_a_scale_outside_0_1_is_refused(capsys):
    with pytest.raises(SystemExit):
        reproduce_sets.main(["--scale", "1.5", "--out", "unused"])
    assert "--scale must be in (0, 1], got 1.5" in capsys.readouterr().err


def test_an_interrupted_step_runs_again_and_a_finished_one_keeps_its_wall_time(tmp_path,
                                                                               monkeypatch):
    """A step whose search was cut off (its best point already on disk, no marker) runs again
    on the rerun; once finished it is skipped, and the summary keeps the wall time of the run
    that did it."""
    record = np.load(ROOT / reproduce_sets.STEPS["r501"].record)
    calls = []

    def interrupted(step, out, scale, start):
        calls.append(step.name)
        np.save(reproduce_sets.output(out, step.name), record * 0.5)  # a search's best so far
        raise KeyboardInterrupt

    def finished(step, out, scale, start):
        calls.append(step.name)
        time.sleep(0.2)
        np.save(reproduce_sets.output(out, step.name), record)

    def forbidden(step, out, scale, start):
        raise AssertionError(f"{step.name} ran again")

    argv = ["--out", str(tmp_path), "--until", "r501"]
    monkeypatch.setattr(reproduce_sets, "run_step", interrupted)
    with pytest.raises(KeyboardInterrupt):
        reproduce_sets.main(argv)
    for run_step in (finished, forbidden):
        monkeypatch.setattr(reproduce_sets, "run_step", run_step)
        reproduce_sets.main(argv)
        summary = json.loads((tmp_path / "summary.json").read_text())
        (entry,) = summary["steps"]
        assert summary["finished"] and summary["total_wall_s"] == entry["wall_s"]
        assert 0.2 <= entry["wall_s"] < 5 and entry["max_abs_unit"] == 0.0
    assert calls == ["r501", "r501"]


def test_a_standing_search_is_compared_by_the_stage_knobs_its_record_holds(tmp_path):
    """r501's standing search is recorded as its stage-B knobs, not as a set: the distance reads
    the run's `r501-standing/stageB.npy`."""
    step = reproduce_sets.STEPS["r501-standing"]
    record = np.load(ROOT / step.record)
    (tmp_path / step.name).mkdir()
    np.save(tmp_path / step.name / "stageB.npy", record)
    assert reproduce_sets.distance(step, tmp_path)["max_abs_unit"] == 0.0
    np.save(tmp_path / step.name / "stageB.npy", record + 0.25)
    assert reproduce_sets.distance(step, tmp_path)["max_abs_unit"] == pytest.approx(0.25)
