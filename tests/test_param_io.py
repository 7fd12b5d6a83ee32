"""Parameter files: bit-exact round trip and a ValueError naming the field for each bad file."""

import json

import equinox as eqx
import jax.numpy as jnp
import jax.tree_util as jtu
import numpy as np
import pytest

import sbbw_jax as sj
from sbbw_jax.param_io import load_params, save_params


def assert_identical(a, b):
    assert jtu.tree_structure(a) == jtu.tree_structure(b)
    assert a.config == b.config
    for x, y in zip(jtu.tree_leaves(a), jtu.tree_leaves(b), strict=True):
        assert x.dtype == y.dtype and x.shape == y.shape
        assert np.array_equal(np.asarray(x), np.asarray(y))


def awkward(params):
    """Every leaf changed to values whose short decimal forms do not round-trip (the legs'
    phases kept half a cycle apart, as validation asks: IA-3)."""
    p = jtu.tree_map(lambda x: x * (1 + 1 / 3) + jnp.asarray(1e-7, x.dtype) * jnp.pi, params)
    return eqx.tree_at(lambda q: (q.pattern.phase0, q.standing.phase), p,
                       (p.pattern.phase0[0] + jnp.asarray([0.0, -0.5]),
                        p.standing.phase[0] + jnp.asarray([0.0, -0.5])))


def test_round_trip_is_bit_exact(tmp_path):
    params = sj.with_config(awkward(sj.paper_params()), dt=1e-3, hard=False,
                            trunk_source="leg_estimate", checkpoint_every=50)
    params = eqx.tree_at(lambda p: (p.contact.ground_x, p.contact.ground_y), params,
                         (jnp.asarray([-5.0, 1.0, 2.0, 50.0]), jnp.asarray([0.0, 0.0, 0.1, 0.1])))
    path = tmp_path / "p.json"
    save_params(params, path)
    loaded = load_params(path)
    assert_identical(params, loaded)
    again = tmp_path / "again.json"
    save_params(loaded, again)
    assert again.read_text() == path.read_text()


def test_config_argument_replaces_the_file_section(tmp_path):
    path = tmp_path / "p.json"
    save_params(sj.paper_params(), path)
    data = json.loads(path.read_text())
    del data["config"]
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=r"config: missing"):
        load_params(path)
    config = sj.Config(dt=2e-4, hard=False)
    assert load_params(path, config=config).config == config


def _set(data, dotted, value):
    *groups, leaf = dotted.split(".")
    for g in groups:
        data = data[g]
    data[leaf] = value


def _delete(data, dotted):
    *groups, leaf = dotted.split(".")
    for g in groups:
        data = data[g]
    del data[leaf]


BAD = [
    (lambda d: _set(d, "body.mass", [80.0, 8.0, 3.0]), r"body\.mass: expected shape \(4,\)"),
    (lambda d: _set(d, "body.mass", [54.0, -8.0, 3.7, 1.2]), r"body\.mass must be > 0"),
    (lambda d: _set(d, "body.inertia", [8.0, 0.16, 0.0, 0.001]), r"body\.inertia must be > 0"),
    (lambda d: _set(d, "joint_limits.stiffness", [3000.0, 0.0, 3000.0]),
     r"joint_limits\.stiffness must be > 0"),
    (lambda d: _set(d, "contact.b_y", -1.0), r"contact\.b_y must be >= 0"),
    (lambda d: _set(d, "muscles.moment_arms", [[0.0] * 9] * 2),
     r"muscles\.moment_arms: expected shape \(3, 9\)"),
    (lambda d: _set(d, "contact.k_y", float("nan")), r"contact\.k_y: values must be finite"),
    (lambda d: _set(d, "body.gravity", "down"), r"body\.gravity: must be a number"),
    (lambda d: _set(d, "body.foo", 1.0), r"body\.foo: unknown field"),
    (lambda d: _set(d, "extra", {}), r"extra: unknown field"),
    (lambda d: _delete(d, "muscles.k_pass"), r"muscles\.k_pass: missing; expected shape \(9,\)"),
    (lambda d: _delete(d, "reflex"), r"reflex: missing; expected an object"),
    (lambda d: _set(d, "contact.ground_y", [0.0, 0.0, 0.0]),
     r"contact\.ground_y: expected shape \(K,\) with K = 2"),
    (lambda d: _set(d, "contact.ground_x", [1.0, -1.0]),
     r"contact\.ground_x must be strictly increasing"),
    (lambda d: _set(d, "delays.cortical", 0.5), r"delays\.cortical must be <= config\.max_delay"),
    (lambda d: _set(d, "config.dt", 0.0), r"config\.dt: must be a finite number > 0"),
    (lambda d: _set(d, "config.dt", 0.01), r"config\.dt = 0\.01 s is too large"),
    (lambda d: _set(d, "config.hard", 1), r"config\.hard: must be true or false"),
    (lambda d: _set(d, "config.trunk_source", "eyes"), r"config\.trunk_source: must be one of"),
    (lambda d: _delete(d, "config.max_delay"), r"config\.max_delay: missing"),
    (lambda d: _set(d, "format", "other/2"), r"format: must be"),
]


@pytest.mark.parametrize("corrupt, message", BAD, ids=[m for _, m in BAD])
def test_bad_file_names_the_field(tmp_path, corrupt, message):
    path = tmp_path / "p.json"
    save_params(sj.paper_params(), path)
    data = json.loads(path.read_text())
    corrupt(data)
    path.write_text(json.dumps(data))  # NaN is written as the (non-standard) token NaN
    with pytest.raises(ValueError, match=message):
        load_params(path)


def test_not_json(tmp_path):
    path = tmp_path / "p.json"
    path.write_text("{body: 1")
    with pytest.raises(ValueError, match="not valid JSON"):
        load_params(path)
