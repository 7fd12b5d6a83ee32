"""End to end, the perturbation half of `experiments/run_all.py --quick`: pushes, added mass,
lesions, cost of transport and stopping (the walking half: `test_experiments.py`)."""

import pytest

from helpers import PERTURBATION_RESULTS, run_all_quick


@pytest.mark.slow
def test_run_all_quick_perturbation_results(tmp_path):
    run_all_quick(PERTURBATION_RESULTS, tmp_path)
