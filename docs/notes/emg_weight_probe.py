"""Probe (sessions 28-29): `fitting/search_walk.py` with `fit_walk.EMG_WEIGHT` (the point-4 EMG
shortfall's weight in the `humanlike_emg` cost, 10) set to the first argument and, optionally,
`fit_walk.EMG_MUSCLES` (the muscles whose shortfalls it sums: GM, SO, BFS, IP) to the second,
`muscles=NAME,...`; a name given k times counts k times (session 29: `muscles=GM,GM,GM,GM,SO,BFS,IP`
weights GM's shortfall 4x the others').

Usage (from the repository root): python docs/notes/emg_weight_probe.py 40 [muscles=GM,SO]
    --refine KNOBS.npy --cost humanlike_emg ... (the rest as search_walk's own options)
"""

import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "fitting"))
import fit_walk  # noqa: E402
from sbbw_jax import constants  # noqa: E402

fit_walk.EMG_WEIGHT = float(sys.argv[1])
rest = sys.argv[2:]
if rest and rest[0].startswith("muscles="):
    fit_walk.EMG_MUSCLES = tuple(getattr(constants, name)
                                 for name in rest.pop(0).removeprefix("muscles=").split(","))
import search_walk  # noqa: E402

search_walk.main(rest)
