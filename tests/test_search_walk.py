"""fitting/search_walk.py: knobs appended after the 32 of stages 1-6 keep old records' meaning."""

import pathlib
import sys

import jax
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fitting"))
import search_walk  # noqa: E402

STAGE6 = ROOT / "fitting" / "records" / "2026-12-12-search-walk-stage6-humanlike.npy"


def test_old_record_is_padded_with_start_values():
    old = np.load(STAGE6)
    assert old.shape == (search_walk.ORIGINAL_KNOBS,)
    u = search_walk.load_knobs(STAGE6)
    assert u.shape == (len(search_walk.KNOBS),)
    np.testing.assert_array_equal(u[:old.size], old)
    start = search_walk.to_unit([k[3] for k in search_walk.KNOBS])
    np.testing.assert_array_equal(u[old.size:], start[old.size:])


def test_padded_record_sets_what_the_old_knobs_set():
    """The padded point's parameters equal those of the old 32 knobs applied alone."""
    old = np.load(STAGE6)
    padded = search_walk.params_at(search_walk.load_knobs(STAGE6))
    lo, hi = search_walk._scaled(search_walk.LOWER), search_walk._scaled(search_walk.UPPER)
    v = lo[:old.size] + np.clip(old, 0, 1) * (hi - lo)[:old.size]
    v = np.where(search_walk.IS_LOG[:old.size], np.exp(v), v)
    p = search_walk.START
    for i, knob in enumerate(search_walk.KNOBS[:old.size]):
        p = knob[4](p, np.float32(v[i]))
    for a, b in zip(jax.tree_util.tree_leaves(padded), jax.tree_util.tree_leaves(p), strict=True):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-6, atol=0)
