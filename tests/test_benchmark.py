"""The benchmark's table arithmetic (experiments/benchmark.py; no timing is asserted)."""

import argparse
import importlib.util
import pathlib

import pytest

SCRIPT = pathlib.Path(__file__).parents[1] / "experiments" / "benchmark.py"


@pytest.fixture(scope="module")
def benchmark():
    spec = importlib.util.spec_from_file_location("benchmark_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


ARGS = argparse.Namespace(seconds=10.0, batch_seconds=1.0, batches=[16, 1024],
                          dtypes=["float32"])


def test_point_2_is_read_from_the_alternated_timing_and_the_separate_one(benchmark):
    results = {
        "forward_float32": {"rollout_steps_per_s": 300e3, "batch16_env_steps_per_s": 100e3,
                            "batch1024_env_steps_per_s": 500e3},
        "sharded_float32": {"devices": 2, "batch1024_env_steps_per_s": 900e3,
                            "alternated": {"batch": 1024, "env_steps_per_s": 1.0e6,
                                           "mujoco_env_steps_per_s_2threads": 250e3}},
        "gradient_float32": {},
        "mujoco": {"version": "x", "steps_per_s_1thread": 150e3,
                   "env_steps_per_s_2threads": 300e3},
        "mjx": {"skipped": "skipped"},
    }
    lines = benchmark._table(results, ARGS).splitlines()
    alternated = [ln for ln in lines if "timed in turn" in ln]
    assert len(alternated) == 1
    assert "250,000 env-steps/s" in alternated[0] and "4.00x MuJoCo-C 2 thr" in alternated[0]
    split = [ln for ln in lines if "vmap batch 1024, split over 2 CPU devices" in ln]
    assert len(split) == 1 and "3.00x MuJoCo-C 2 thr" in split[0]  # 900k / the worker's 300k


def test_no_alternated_row_without_the_alternated_timing(benchmark):
    results = {"forward_float32": {}, "sharded_float32": {"devices": 2},
               "gradient_float32": {}, "mujoco": {"skipped": "skipped"},
               "mjx": {"skipped": "skipped"}}
    assert "timed in turn" not in benchmark._table(results, ARGS)
