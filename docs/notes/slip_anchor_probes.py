"""Probe for the calibration notebook, session 27: where a foot point's anchor x_o sits when it
touches down, and how far the point then moves while it stays down, under each
`Config.slip_anchor`.

A hard-mode rollout of SET from its KIND start; for every touch-down after 2 s (a point below
the ground that was not a step before) of each of the four points (heel R, toe R, heel L,
toe L): the anchor decided on that step minus the point's position there, and the point's
horizontal travel until it leaves the ground. Eq. 13's x_o is "a location where either heel or
toe touches the ground initially", so the first is 0 there.

Usage: python docs/notes/slip_anchor_probes.py SET RULE [KIND] [SECONDS]
       python docs/notes/slip_anchor_probes.py walk force_matched walking 12
"""

import sys

import jax
import numpy as np

import sbbw_jax
from sbbw_jax.simulate import drive_sequence, n_steps_for
from sbbw_jax.step import step

POINTS = ("heel R", "toe R", "heel L", "toe L")


def touch_downs(params, kind: str, seconds: float, after_s: float = 2.0):
    """Per point: (anchor - point at each touch-down [m], the point's travel while down [m])."""
    state = sbbw_jax.initial_state(params, kind)
    n = n_steps_for(params, seconds)

    def body(s, d):
        s, out = step(params, s, d)
        return s, (s.contact.anchor, out.contact_position, s.t)

    anchor, position, t = map(np.asarray, jax.jit(lambda s: jax.lax.scan(
        body, s, drive_sequence(None, n, s.t.dtype))[1])(state))
    x, down = position[..., 0], position[..., 1] < 0
    result = []
    for p in range(4):
        onsets = np.flatnonzero(~down[:-1, p] & down[1:, p] & (t[1:] > after_s)) + 1
        ends = [k + np.argmax(~down[k:, p]) - 1 if (~down[k:, p]).any() else len(t) - 1
                for k in onsets]
        result.append((anchor[onsets, p] - x[onsets - 1, p],
                       np.asarray([x[e, p] - x[k, p] for k, e in zip(onsets, ends)])))
    return result


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    name, rule = argv[0], argv[1]
    kind = argv[2] if len(argv) > 2 else "walking"
    seconds = float(argv[3]) if len(argv) > 3 else 12.0
    params = sbbw_jax.with_config(sbbw_jax.load_params(name), slip_anchor=rule)
    for label, (offset, travel) in zip(POINTS, touch_downs(params, kind, seconds)):
        print(f"{name} {rule} {label}: {len(offset)} touch-downs after 2 s; anchor - touch point "
              f"mean {100 * offset.mean():+.1f} cm (most negative {100 * offset.min():+.1f}); "
              f"travel while down mean {100 * travel.mean():+.1f} cm")


if __name__ == "__main__":
    main()
