"""Command line: `sbbw <verb> ...` (also `python -m sbbw_jax <verb> ...`).

Verbs: `walk` runs one rollout and writes its metrics, figures and trajectory.
"""

import argparse
import json
import sys
from pathlib import Path

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from . import __version__, plotting
from .metrics import gait_metrics, trajectory_to_numpy
from .param_io import load_params
from .params import ModelParams, paper_params, with_config
from .simulate import n_steps_for, simulate
from .state import initial_state
from .step import Drive

PUSH_DURATION_S = 0.2  # paper Sect. 4.4 (Fig. 16): 200 ms pushes
PUSH_CYCLE = 3  # the push starts in the 4th pattern-generator cycle

WALK_EPILOG = """\
example:
  sbbw walk --seconds 5 --f-pg 1.2 --out sbbw_out
  sbbw walk --seconds 8 --push-newtons 50 --push-phase 0.25 --out push50

writes OUT/metrics.json (gait metrics and these settings), OUT/stick_figure.png,
OUT/joint_angles.png and OUT/trajectory.npz (one array per StepOutput field, time first).
A push of --push-newtons (forward +) at the trunk COM lasts 0.2 s from
t = (3 + push_phase) / f_PG.
"""


def _fraction(text: str) -> float:
    value = float(text)
    if not 0 <= value < 1:
        raise argparse.ArgumentTypeError(f"must be in [0, 1), got {value}")
    return value


def _positive(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="sbbw", description="The SBBW walking model (Jo and Massaquoi 2006) in JAX.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    verbs = parser.add_subparsers(dest="verb", required=True, metavar="VERB")
    walk = verbs.add_parser(
        "walk", help="run one rollout and write metrics, figures and the trajectory",
        description="Run the model for --seconds and write its gait metrics, a stick figure, "
                    "joint-angle plots and the raw trajectory.",
        epilog=WALK_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    walk.add_argument("--seconds", type=_positive, default=10.0,
                      help="simulated time [s] (default 10)")
    walk.add_argument("--kind", choices=("walking", "standing"), default="walking",
                      help="initial condition (default walking)")
    walk.add_argument("--f-pg", type=_positive, help="pattern-generator frequency f_PG [Hz]")
    walk.add_argument("--eta-pg", type=float, help="pattern-generator intensity eta_PG")
    walk.add_argument("--params", type=Path, metavar="FILE",
                      help="parameter file (sbbw_jax.param_io format; default: paper values)")
    walk.add_argument("--push-newtons", type=float, default=0.0,
                      help="horizontal push at the trunk COM [N], forward positive (default 0)")
    walk.add_argument("--push-phase", type=_fraction, default=0.0,
                      help="push onset as a fraction of the gait cycle, in [0, 1) (default 0)")
    walk.add_argument("--smooth", action="store_true",
                      help="smooth thresholds (Config hard=False) instead of exact ones")
    walk.add_argument("--out", type=Path, default=Path("sbbw_out"),
                      help="output directory (default sbbw_out)")
    walk.set_defaults(run=lambda args: _walk(args, walk))
    return parser


def push_drive(params: ModelParams, seconds: float, newtons: float, start: float) -> Drive:
    """A `Drive` over a `seconds` rollout: a `newtons` push from `start` for 0.2 s [s]."""
    n = n_steps_for(params, seconds)
    dtype = params.pattern.frequency.dtype
    t = np.arange(n) * params.config.dt
    on = (t >= start) & (t < start + PUSH_DURATION_S)
    return Drive(push_force=jnp.asarray(np.where(on, newtons, 0.0), dtype),
                 muscle_command=jnp.zeros((n, 2, 9), dtype))


def _walk(args, parser: argparse.ArgumentParser) -> int:
    try:
        params = load_params(args.params) if args.params else paper_params()
    except (OSError, ValueError) as e:
        parser.error(f"--params {args.params}: {e}")
    if args.smooth:
        params = with_config(params, hard=False)
    dtype = params.pattern.frequency.dtype
    if args.f_pg is not None:
        params = eqx.tree_at(lambda p: p.pattern.frequency, params, jnp.asarray(args.f_pg, dtype))
    if args.eta_pg is not None:
        params = eqx.tree_at(lambda p: p.pattern.intensity, params,
                             jnp.asarray(args.eta_pg, dtype))
    f_pg = float(params.pattern.frequency)
    push_start = (PUSH_CYCLE + args.push_phase) / f_pg if args.push_newtons else None
    if push_start is not None and push_start >= args.seconds:
        parser.error(f"the push starts at t = {push_start:.3f} s, after --seconds "
                     f"{args.seconds:g}")
    drive = (None if push_start is None
             else push_drive(params, args.seconds, args.push_newtons, push_start))

    trajectory = simulate(params, initial_state(params, args.kind), args.seconds, drive)
    metrics = gait_metrics(trajectory, params)
    settings = {
        "seconds": args.seconds, "kind": args.kind, "f_pg": f_pg,
        "eta_pg": float(params.pattern.intensity),
        "params": str(args.params) if args.params else None,
        "push_newtons": args.push_newtons, "push_phase": args.push_phase,
        "push_start_s": push_start,
        "push_duration_s": None if push_start is None else PUSH_DURATION_S,
        "smooth": args.smooth, "dt": params.config.dt, "sbbw_jax_version": __version__,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "metrics.json", "w") as f:
        json.dump({**metrics, "settings": settings}, f, indent=1, allow_nan=False)
        f.write("\n")
    np.savez(args.out / "trajectory.npz", **trajectory_to_numpy(trajectory))
    plotting.stick_figure(trajectory, params, args.out / "stick_figure.png")
    plotting.joint_angles(trajectory, metrics, args.out / "joint_angles.png")

    outcome = (f"fell at t = {metrics['fall_time_s']:.2f} s ({metrics['status']})"
               if metrics["fell"] else "did not fall")
    print(f"sbbw walk: {args.seconds:g} s simulated, COM travelled {metrics['distance_m']:.2f} m, "
          f"{outcome}.")
    if metrics["speed_mps"] is not None:
        print(f"  {metrics['cycles']} complete cycle(s); last {metrics['cycles_analyzed']}: "
              f"{metrics['speed_mps']:.2f} m/s, stance {metrics['stance_fraction']:.2f}, "
              f"{metrics['cadence_steps_per_min']:.0f} steps/min")
    else:
        print(f"  {metrics['cycles']} complete gait cycles (no steady-gait metrics)")
    print(f"  wrote {args.out}/metrics.json, stick_figure.png, joint_angles.png, trajectory.npz")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run the command line with `argv` (default `sys.argv[1:]`); returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    return args.run(args)
