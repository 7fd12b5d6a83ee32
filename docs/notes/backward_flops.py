"""Where one step's reverse pass does its arithmetic, by the model's source line.

Counts the floating-point operations of the jaxpr of `jax.vjp(step)`'s backward pass (or of the
forward, `--forward`) per equation, attributes each to the model line that produced it (for an
einsum or a delay-line read, with the two calling lines), and prints the largest, beside XLA's
cost analysis of the compiled forward, backward and forward-plus-backward of one step.
Counting: a dot 2 x output x contracted size, a reduction its input size, an elementwise op
its output size, data movement 0. Paper set, smooth mode, walking start, package dtype.

Usage: python docs/notes/backward_flops.py [--forward] [--top 25]
(docs/notes/performance.md, session 8.)
"""

import argparse
import collections
import math

import equinox as eqx
import jax
import jax.numpy as jnp
from jax._src import source_info_util

import sbbw_jax
from sbbw_jax.simulate import drive_sequence

MOVES = {"broadcast_in_dim", "reshape", "transpose", "squeeze", "convert_element_type", "slice",
         "dynamic_slice", "concatenate", "pad", "select_n", "gather", "copy", "iota",
         "dynamic_update_slice", "scatter", "scatter-add", "expand_dims"}
TRACED = ("_numerics.py", "delays.py")  # lines whose callers say more than the line itself


def one_step():
    """(f, diff, state_diff): one step as a function of the inexact leaves of the parameters
    and of the state, returning the next state's inexact leaves and the step's outputs."""
    params = sbbw_jax.with_config(sbbw_jax.paper_params(), hard=False)
    state = sbbw_jax.initial_state(params, "walking")
    drive = jax.tree_util.tree_map(lambda x: x[0], drive_sequence(None, 1, state.t.dtype))
    diff, static = eqx.partition(params, eqx.is_inexact_array)
    state_diff, state_static = eqx.partition(state, eqx.is_inexact_array)

    def f(diff, state_diff):
        new, out = sbbw_jax.step(eqx.combine(diff, static),
                                 eqx.combine(state_diff, state_static), drive)
        return eqx.partition(new, eqx.is_inexact_array)[0], out
    return f, diff, state_diff


def _size(var):
    return math.prod(getattr(var.aval, "shape", ()))


def _flops(eqn) -> int:
    name = eqn.primitive.name
    if name == "dot_general":
        (contracted, _), _ = eqn.params["dimension_numbers"]
        shape = eqn.invars[0].aval.shape
        return 2 * _size(eqn.outvars[0]) * math.prod(shape[i] for i in contracted)
    if name.startswith("reduce_"):
        return _size(eqn.invars[0])
    return 0 if name in MOVES or not eqn.outvars else _size(eqn.outvars[0])


def _where(eqn) -> str:
    frames = list(source_info_util.user_frames(eqn.source_info.traceback)) \
        if eqn.source_info.traceback else []
    if not frames:
        return "?"
    names = [f"{f.file_name.split('/')[-1]}:{f.start_line}" for f in frames[:3]]
    return " <- ".join(names) if names[0].startswith(TRACED) else names[0]


def attribute(jaxpr, counts):
    for eqn in jaxpr.eqns:
        inner = [v for v in eqn.params.values() if hasattr(v, "eqns") or hasattr(v, "jaxpr")]
        for sub in inner:
            attribute(getattr(sub, "jaxpr", sub), counts)
        if not inner:
            counts[_where(eqn)] += _flops(eqn)


def _xla(fn, *args):
    cost = jax.jit(fn).lower(*args).compile().cost_analysis()
    cost = cost[0] if isinstance(cost, list) else cost
    return int(cost.get("flops", 0)), int(cost.get("bytes accessed", 0))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--forward", action="store_true")
    parser.add_argument("--top", type=int, default=25)
    args = parser.parse_args(argv)
    f, diff, state_diff = one_step()
    primal, vjp = jax.vjp(f, diff, state_diff)
    cotangent = jax.tree_util.tree_map(jnp.ones_like, primal)

    def both(d, s, c):
        return jax.vjp(f, d, s)[1](c)
    for label, fn, fargs in (("forward", f, (diff, state_diff)), ("backward", vjp, (cotangent,)),
                             ("forward + backward", both, (diff, state_diff, cotangent))):
        print(f"XLA {label}: {_xla(fn, *fargs)[0]} FLOPs, {_xla(fn, *fargs)[1]} bytes accessed")
    jaxpr = jax.make_jaxpr(f)(diff, state_diff) if args.forward else \
        jax.make_jaxpr(vjp)(cotangent)
    counts = collections.Counter()
    attribute(jaxpr.jaxpr, counts)
    total = sum(counts.values())
    print(f"jaxpr {'forward' if args.forward else 'backward'}: {total} FLOPs")
    for where, n in counts.most_common(args.top):
        print(f"{n:8d} {100 * n / total:5.1f} %  {where}")


if __name__ == "__main__":
    main()
