"""Can the walk be driven to a slower pattern by continuation: f_PG, eta_PG ramped, then held?

Every target (f_PG, eta_PG[, x_com_ref]) is one member of a vmapped batch: each walks the set's
own walk for `--settle` seconds from its walking start, then `--ramp` seconds in segments of
`SEGMENT_S` over which its values move linearly from the set's to the target's (the pattern
generator's phase is integrated, so a change of f_PG does not jump it), then `--hold` seconds at
the target. Prints per target where it fell (during the ramp, at which fraction of it; or in
the hold) or its speed over the hold's last 10 s and its largest |trunk pitch| in the hold.
Issue 3 point 3 asks for the slow variant (0.8, 0.9) from the walking start, without refitting;
this asks whether that gait exists next to the set's (docs/notes/2026-12-12-calibration.md,
session 9).

Usage: python fitting/probe_slow_ramp.py [--params walk] F,ETA[,X_COM_REF] ...
         [--settle 6] [--ramp 8] [--hold 20]
"""

import argparse

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import sbbw_jax
from sbbw_jax.constants import STATUS_OK
from sbbw_jax.simulate import drive_sequence, rollout
from sbbw_jax.validate import mark_invalid

SEGMENT_S = 0.5  # s, the ramp's step: the values are constant within a segment
SPEED_WINDOW_S = 10.0  # s, the hold's last stretch over which the speed is measured


def at(params, values):
    """`params` with (f_PG, eta_PG, x_com_ref) = `values`, each (,)."""
    f, eta, x = values
    return eqx.tree_at(lambda p: (p.pattern.frequency, p.pattern.intensity,
                                  p.cerebellum.reference), params,
                       (f, eta, params.cerebellum.reference.at[0].set(x)))


def probe(params, targets: np.ndarray, settle: float, ramp: float, hold: float) -> list[dict]:
    """One row per target (rows of `targets`, (n, 3)): `fell` (None, 'ramp' or 'hold'),
    `ramp_fraction` or `hold_s` where it fell, `speed_mps` and `max_pitch_deg` of the hold."""
    dt = float(params.config.dt)
    n_seg = int(round(SEGMENT_S / dt))
    dtype = params.pattern.frequency.dtype
    start = jnp.asarray([params.pattern.frequency, params.pattern.intensity,
                         params.cerebellum.reference[0]], dtype)
    targets = jnp.asarray(targets, dtype)
    drive = drive_sequence(None, n_seg, dtype)

    @jax.jit
    def segment(states, values):
        def one(s, v):
            s, out = rollout(at(params, v), s, drive, n_seg)
            return s, (out.com[-1, 0], out.t[-1], jnp.abs(out.q[:, 2]).max())
        return jax.vmap(one)(states, values)

    state = mark_invalid(params, sbbw_jax.initial_state(params, "walking"))
    states = jax.tree.map(lambda x: jnp.broadcast_to(x, (len(targets),) + x.shape), state)
    ramp_k, hold_k = int(round(ramp / SEGMENT_S)), int(round(hold / SEGMENT_S))
    schedule = ([jnp.broadcast_to(start, targets.shape)] * int(round(settle / SEGMENT_S))
                + [start + a * (targets - start) for a in np.arange(1, ramp_k + 1) / ramp_k]
                + [targets] * hold_k)
    status, x, t, pitch = [], [], [], []
    for values in schedule:
        states, (xk, tk, pk) = segment(states, values)
        status.append(np.asarray(states.status)), x.append(np.asarray(xk))
        t.append(np.asarray(tk)), pitch.append(np.asarray(pk))
    status, x, t, pitch = (np.stack(a) for a in (status, x, t, pitch))
    first_hold = len(schedule) - hold_k
    window = int(round(SPEED_WINDOW_S / SEGMENT_S))
    rows = []
    for i in range(len(targets)):
        down = np.nonzero(status[:, i] != STATUS_OK)[0]
        row = {"target": [float(v) for v in targets[i]], "fell": None}
        if down.size and down[0] < first_hold:
            k = down[0] - (first_hold - ramp_k)
            row.update(fell="settle" if k < 0 else "ramp", ramp_fraction=max(k + 1, 0) / ramp_k)
        elif down.size:
            row.update(fell="hold", hold_s=(down[0] - first_hold + 1) * SEGMENT_S)
        else:
            row.update(speed_mps=float((x[-1, i] - x[-1 - window, i])
                                       / (t[-1, i] - t[-1 - window, i])),
                       max_pitch_deg=float(np.rad2deg(pitch[first_hold:, i].max())))
        rows.append(row)
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("targets", nargs="+", help="F,ETA[,X_COM_REF] (default x_com_ref: "
                                                   "the set's)")
    parser.add_argument("--params", default="walk")
    parser.add_argument("--settle", type=float, default=6.0, help="s at the set's values")
    parser.add_argument("--ramp", type=float, default=8.0, help="s of linear change")
    parser.add_argument("--hold", type=float, default=20.0, help="s at the target")
    args = parser.parse_args(argv)
    params = sbbw_jax.load_params(args.params)
    if args.hold < SPEED_WINDOW_S + SEGMENT_S:
        parser.error(f"--hold must be at least {SPEED_WINDOW_S + SEGMENT_S:g} s")
    x_ref = float(params.cerebellum.reference[0])
    targets = np.array([[float(v) for v in (spec.split(",") + [x_ref])[:3]]
                        for spec in args.targets])
    for row in probe(params, targets, args.settle, args.ramp, args.hold):
        f, eta, x = row["target"]
        head = f"f_PG {f:.3f} eta_PG {eta:.3f} x_com_ref {x:.3f}:"
        if row["fell"] == "hold":
            print(head, f"falls {row['hold_s']:.1f} s into the hold")
        elif row["fell"]:
            print(head, f"falls in the {row['fell']} (at {row['ramp_fraction']:.2f} of it)")
        else:
            print(head, f"walks the hold at {row['speed_mps']:.3f} m/s, max |trunk pitch| "
                        f"{row['max_pitch_deg']:.1f} deg")


if __name__ == "__main__":
    main()
