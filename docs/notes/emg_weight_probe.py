"""Probe (session 28): `fitting/search_walk.py` with `fit_walk.EMG_WEIGHT` (the point-4 EMG
shortfall's weight in the `humanlike_emg` cost, 10) set to the first argument.

Usage (from the repository root): python docs/notes/emg_weight_probe.py 40 --refine KNOBS.npy
    --cost humanlike_emg ... (the rest as search_walk's own options)
"""

import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "fitting"))
import fit_walk  # noqa: E402

fit_walk.EMG_WEIGHT = float(sys.argv[1])
import search_walk  # noqa: E402

search_walk.main(sys.argv[2:])
