"""Checkpoint files: bit-exact round trip, atomic replace, corruption and truncation refused."""

import os

import numpy as np
import pytest

from sbbw_jax.checkpoint import CheckpointError, CheckpointManager, load_checkpoint, save_checkpoint


def _arrays(seed=0):
    rng = np.random.default_rng(seed)
    return {"z": rng.normal(size=7), "count": np.asarray(3, np.int32),
            "keys": rng.integers(0, 2**32, size=624, dtype=np.uint32)}


def test_round_trip_is_bit_exact(tmp_path):
    arrays = _arrays()
    meta = {"iteration": 3, "history": [{"cost": 0.1 + 0.2, "terms": {"a": 1e-300}}],
            "nan": float("nan"), "tuple": (1, 2)}
    path = tmp_path / "a.ckpt"
    save_checkpoint(path, arrays, meta)
    ckpt = load_checkpoint(path)
    for k, v in arrays.items():
        assert ckpt.arrays[k].dtype == v.dtype
        np.testing.assert_array_equal(ckpt.arrays[k], v)
    assert ckpt.meta["history"][0]["cost"] == 0.1 + 0.2  # floats exact through JSON
    assert ckpt.meta["nan"] is None  # non-finite floats become null
    assert ckpt.meta["tuple"] == [1, 2]
    assert not [n for n in os.listdir(tmp_path) if ".tmp." in n]  # temporary file renamed


@pytest.mark.parametrize("damage", ["flip", "truncate", "append", "magic", "empty"])
def test_damaged_checkpoint_is_refused(tmp_path, damage):
    path = tmp_path / "a.ckpt"
    save_checkpoint(path, _arrays(), {"iteration": 1})
    data = bytearray(path.read_bytes())
    if damage == "flip":
        data[len(data) // 2] ^= 0x01
    elif damage == "truncate":
        data = data[: len(data) - 10]
    elif damage == "append":
        data += b"x"
    elif damage == "magic":
        data[0:4] = b"NOPE"
    else:
        data = bytearray()
    path.write_bytes(bytes(data))
    expected = {"flip": "checksum mismatch", "truncate": "truncated", "append": "truncated or "
                "padded", "magic": "not an sbbw_jax checkpoint", "empty": "not an sbbw_jax"}
    with pytest.raises(CheckpointError, match=expected[damage]):
        load_checkpoint(path)


def test_manager_falls_back_to_the_previous_checkpoint(tmp_path):
    manager = CheckpointManager(tmp_path, keep=3)
    for step in (2, 4, 6, 8):
        manager.save(step, _arrays(step), {"iteration": step})
    assert manager.steps() == [4, 6, 8]  # keeps the newest 3
    ckpt, refused = manager.latest()
    assert ckpt.meta["iteration"] == 8 and refused == []
    newest = manager.path(8)
    with open(newest, "r+b") as f:  # corrupt the newest in place
        f.seek(-5, os.SEEK_END)
        f.write(b"\0\0\0\0\0")
    ckpt, refused = manager.latest()
    assert ckpt.meta["iteration"] == 6
    np.testing.assert_array_equal(ckpt.arrays["z"], _arrays(6)["z"])
    assert len(refused) == 1 and "checksum mismatch" in refused[0] and "000000008" in refused[0]
    with open(manager.path(6), "wb") as f:  # truncated mid-write, as by a crash
        f.write(b"SBBWCKPT1\n\0\0")
    ckpt, refused = manager.latest()
    assert ckpt.meta["iteration"] == 4 and len(refused) == 2


def test_manager_refuses_when_every_checkpoint_is_damaged(tmp_path):
    manager = CheckpointManager(tmp_path)
    manager.save(1, _arrays(), {"iteration": 1})
    with open(manager.path(1), "ab") as f:
        f.write(b"junk")
    with pytest.raises(CheckpointError, match="no valid checkpoint"):
        manager.latest()


def test_empty_folder_and_stale_temporary_files(tmp_path):
    manager = CheckpointManager(tmp_path / "new")
    assert manager.latest() == (None, [])
    stale = os.path.join(manager.directory, ".ckpt-000000001.ckpt.tmp.999999999")
    with open(stale, "wb") as f:
        f.write(b"partial")  # what a writer killed before its rename leaves
    assert manager.latest() == (None, [])  # ignored
    manager.save(1, _arrays(), {"iteration": 1})
    assert not os.path.exists(stale)  # cleaned up
