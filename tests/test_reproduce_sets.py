"""fitting/reproduce_sets.py: the chain from radius-r6 to the shipped `walk` and `walk_fow`."""

import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fitting"))
import reproduce_sets  # noqa: E402


def test_every_hand_edit_of_the_chain_gives_its_record_from_its_inputs_records():
    """The eight hand edits (FOW entries on r532, GM 0.13 at 1.06, the base's tonic TA, IP's
    and BFS's knobs appended, the trunk PD's start and grid point, the sr6-sr8 midpoint) give
    their recorded knobs from their inputs' records to rounding."""
    found = reproduce_sets.check_edits()
    assert sorted(found) == sorted(["fow-start", "f3-gm13", "land6-start", "land8-start",
                                    "bfs-start", "tr2-start", "tr2g1", "mid"])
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
