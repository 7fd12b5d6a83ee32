"""Command line: `sbbw <verb> ...` (also `python -m sbbw_jax <verb> ...`).

Verbs: `walk` runs one rollout and writes its metrics, figures and trajectory; `fit` runs a
fitting config; `sweep` runs a
batched grid (speed, push, sensitivity, lesion or any parameters) into a table and a map;
`reproduce` runs the paper's experiments (`experiments/run_all.py`); `bench` runs
`experiments/benchmark.py`. Each verb runs with no arguments on the shipped parameters.
"""

import argparse
import json
import subprocess
import sys
from pathlib import Path

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from . import __version__, _xla_cpu, compile_cache, plotting, sweep
from .metrics import gait_metrics, trajectory_to_numpy
from .param_io import default_params, load_params
from .params import ModelParams, with_config
from .provenance import provenance
from .simulate import n_steps_for, simulate
from .state import initial_state
from .step import Drive

WALK_EPILOG = """\
example:
  sbbw walk --seconds 5 --f-pg 1.2 --out sbbw_out
  sbbw walk --seconds 8 --push-newtons 50 --push-phase 0.25 --out push50

writes to OUT:
  metrics.json       gait metrics (SPEC section 5) and these settings
  stick_figure.png   the body every 50 ms until any fall
  stick_figure.gif   animation in real time with ground forces (--no-animation skips it)
  joint_angles.png   hip, knee, ankle [deg] vs Winter (1991) mean +- SD
  ground_forces.png  vertical and horizontal GRF [BW] vs Winter (1991) mean +- SD
  activations.png    muscle activations vs Santuz et al. (2020) EMG and Perry (1992) timing
  trajectory.npz     one array per StepOutput field, time first
The human comparisons average the model over its complete gait cycles (right heel strike to
right heel strike); without one they show the human data and the time traces only.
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


SWEEP_EPILOG = """\
examples:
  sbbw sweep
  sbbw sweep --grid speed --f-pg 0.8,1.0,1.3 --eta-pg 0.9,1.2 --seconds 5 --out speed
  sbbw sweep --grid push --push-newtons=-75,0,70 --push-phase 0,0.5 --seconds 5 --out push
  sbbw sweep --grid lesion --seconds 3 --out lesions
  sbbw sweep --grid sensitivity --scales 0.7,1.3 --seconds 3 --out sensitivity
  sbbw sweep --set "cerebellum.gk[1]=20,30,40" --scale pattern.intensity=0.9,1.1
  sbbw sweep --config sweep.json --devices 2
  sbbw sweep --grid lesion --seconds 5 --out lesions --checkpoint-dir lesions/ckpt
  sbbw sweep --grid lesion --seconds 5 --out lesions --checkpoint-dir lesions/ckpt --resume

grids (--grid; default speed, or custom when only --set/--scale are given):
  speed        f_PG x eta_PG (--f-pg, --eta-pg; default 1.1,1.3 x 1.0,1.2), paper Fig. 15
  push         push size [N] x onset phase (--push-newtons, --push-phase), Fig. 16: a 0.2 s
               push at the trunk COM from t = (3 + phase) / f_PG (as sbbw walk)
  sensitivity  each of gk1, gk2, F2, I2 (--sensitivity) times each --scales (default
               0.7,1.3), plus the nominal model, Fig. 18
  lesion       none, no_com_loop (gk1 = 0), weak_trunk_loop (gk2 x 0.3), weak_i2 (I2 x 0.3),
               no_reflex (W_SR = 0) (--lesions), Fig. 19
  custom       only the --set / --scale axes
--set PATH=V1,V2 and --scale PATH=S1,S2 add an axis setting or multiplying a parameter
(PATH like pattern.frequency, cerebellum.gk[1], reflex.weights; see docs/parameters.md);
with a preset grid they are added to it. A config file (JSON, or TOML on Python >= 3.11)
holds the same: {"grid": "lesion", "seconds": 3} or {"axes": [{"param": "pattern.frequency",
"values": [1.1, 1.3]}, {"lesion": ["none", "weak_i2"]}], "seconds": 3}; flags override it.

writes to OUT: sweep.csv (one row per member: the axis labels, then distance_m, speed_mps
over the last --window seconds, fell, fall_time_s, landings, max_abs_trunk_pitch_deg,
min_hip_height_m, status), sweep.json (axes, settings, rows) and sweep_map.png (--metric over
the grid). The grid runs in chunks of --chunk-size members, each one compiled vmapped call,
sharded over --devices (a device mesh over the batch axis) when more than one; on CPU,
`sbbw sweep` asks JAX for one device per core (SBBW_JAX_XLA_CPU=0: one device). A member whose
values break a parameter rule (e.g. --set "body.mass[0]=-1,50") is not run: status invalid,
empty values. With --checkpoint-dir DIR the finished chunks are saved after each chunk; after
an interruption, the same command with --resume skips them (the result is identical to an
uninterrupted run; a checkpoint of a different grid, parameter set or setting is refused).
"""

REPRODUCE_EPILOG = """\
example:
  sbbw reproduce
  sbbw reproduce --experiments path/to/sbbw_jax/experiments -- --help

Runs experiments/run_all.py (the paper's results P1-P15, SPEC section 4; each experiment
writes experiments/out/<id>/result.json beside the paper's value) with the current Python,
from the folder above experiments/. Arguments after -- go to the script. The experiments live
in the source tree, not in the installed package: run this from a clone of the repository.
"""

BENCH_EPILOG = """\
example:
  sbbw bench
  sbbw bench --experiments path/to/sbbw_jax/experiments -- --help

Runs experiments/benchmark.py (step and rollout timings) with the current Python, from the
folder above experiments/. Arguments after -- go to the script.
"""

MAIN_EPILOG = """\
examples:
  sbbw walk --seconds 5 --out sbbw_out     one rollout: metrics, figures, animation
  sbbw sweep --grid lesion --seconds 3     a batched grid: table and map
  sbbw fit --smoke --out fit_check         a fitting config (shipped default)
  sbbw reproduce                           the paper's experiments (source tree)
  sbbw bench                               timings (source tree)
Run `sbbw VERB --help` for each verb's options and examples.
"""


def _floats(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}")
    if not values:
        raise argparse.ArgumentTypeError("expected at least one number")
    return values


def _names(text: str) -> list[str]:
    names = [v.strip() for v in text.split(",") if v.strip()]
    if not names:
        raise argparse.ArgumentTypeError("expected at least one name")
    return names


def _assignment(text: str) -> tuple[str, list[float]]:
    path, sep, values = text.partition("=")
    if not sep or not path.strip():
        raise argparse.ArgumentTypeError(f"expected PATH=V1,V2,..., got {text!r}")
    return path.strip(), _floats(values)


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def _add_script_verb(verbs, name: str, script: str, help_text: str, epilog: str):
    verb = verbs.add_parser(name, help=help_text, description=help_text + "; any other "
                            "arguments (or all after --) go to the script.", epilog=epilog,
                            formatter_class=argparse.RawDescriptionHelpFormatter)
    verb.add_argument("--experiments", type=Path, metavar="DIR",
                      help="the experiments folder (default: ./experiments, else the source "
                           "tree's beside this package)")
    verb.set_defaults(run=lambda args: _run_script(args, script, name), script_args=[])
    return verb


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="sbbw", description="The SBBW walking model (Jo and Massaquoi 2006) in JAX.",
        epilog=MAIN_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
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
                      help="parameter file or shipped set name (default: the shipped "
                           "\"walk\" set; \"paper\" for the printed values)")
    walk.add_argument("--push-newtons", type=float, default=0.0,
                      help="horizontal push at the trunk COM [N], forward positive (default 0)")
    walk.add_argument("--push-phase", type=_fraction, default=0.0,
                      help="push onset as a fraction of the gait cycle, in [0, 1) (default 0)")
    walk.add_argument("--smooth", action="store_true",
                      help="smooth thresholds (Config hard=False) instead of exact ones")
    walk.add_argument("--fps", type=_positive, default=25.0,
                      help="animation frames per second of simulated time (default 25)")
    walk.add_argument("--no-animation", action="store_true",
                      help="skip stick_figure.gif (the slowest figure)")
    walk.add_argument("--out", type=Path, default=Path("sbbw_out"),
                      help="output directory (default sbbw_out)")
    walk.set_defaults(run=lambda args: _walk(args, walk))

    sw = verbs.add_parser(
        "sweep", help="run a batched grid of rollouts and write a table and a map",
        description="Run every member of a grid (speed, push, sensitivity, lesion or any "
                    "parameters) as one batched, compiled call per chunk, and summarise each "
                    "rollout in JAX.",
        epilog=SWEEP_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    sw.add_argument("--grid", choices=(*sweep.PRESETS, "custom"),
                    help="preset grid (default speed; custom with only --set/--scale)")
    sw.add_argument("--config", type=Path, metavar="FILE", help="sweep config file (JSON/TOML)")
    sw.add_argument("--f-pg", type=_floats, metavar="LIST", help="speed grid f_PG values [Hz]")
    sw.add_argument("--eta-pg", type=_floats, metavar="LIST", help="speed grid eta_PG values")
    sw.add_argument("--push-newtons", type=_floats, metavar="LIST",
                    help="push grid sizes [N], forward + (default -75,0,70; write "
                         "--push-newtons=-75,0 when the list starts with a minus)")
    sw.add_argument("--push-phase", type=_floats, metavar="LIST",
                    help="push grid onset phases in [0, 1) (default 0,0.25,0.5,0.75)")
    sw.add_argument("--lesions", type=_names, metavar="LIST",
                    help=f"lesion grid entries (default all: {','.join(sweep.LESIONS)})")
    sw.add_argument("--sensitivity", type=_names, metavar="LIST",
                    help="sensitivity grid parameters: gk1, gk2, F2, I2 or paths "
                         "(default gk1,gk2,F2,I2)")
    sw.add_argument("--scales", type=_floats, metavar="LIST",
                    help="sensitivity grid scale factors (default 0.7,1.3)")
    sw.add_argument("--set", type=_assignment, action="append", default=[],
                    metavar="PATH=V1,V2", help="add an axis setting a parameter (repeatable)")
    sw.add_argument("--scale", type=_assignment, action="append", default=[],
                    metavar="PATH=S1,S2", help="add an axis scaling a parameter (repeatable)")
    sw.add_argument("--seconds", type=_positive,
                    help="simulated time per member [s] (default 2; push grid 5)")
    sw.add_argument("--window", type=_positive,
                    help="speed_mps averages the last WINDOW seconds (default 1)")
    sw.add_argument("--kind", choices=("walking", "standing"),
                    help="initial condition (default walking)")
    sw.add_argument("--params", type=Path, metavar="FILE",
                    help="base parameter file or set name (default: the shipped \"walk\" "
                         "set; \"paper\" for the printed values)")
    sw.add_argument("--smooth", action="store_true", help="smooth thresholds (hard=False)")
    sw.add_argument("--chunk-size", type=_positive_int,
                    help="members per compiled call (default: all, at most 64)")
    sw.add_argument("--devices", type=_positive_int,
                    help="shard each chunk over this many devices (default: all JAX sees)")
    sw.add_argument("--metric", choices=[f for f in sweep.SUMMARY_FIELDS
                                         if f not in ("fell", "status")],
                    help="summary field of the map (default distance_m)")
    sw.add_argument("--checkpoint-dir", type=Path, metavar="DIR",
                    help="save the finished chunks' summaries here after each chunk")
    sw.add_argument("--resume", action="store_true",
                    help="continue from the newest valid checkpoint in --checkpoint-dir")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")
    sw.add_argument("--out", type=Path, default=Path("sbbw_sweep"),
                    help="output directory (default sbbw_sweep)")
    sw.set_defaults(run=lambda args: _sweep(args, sw))

    fitting = verbs.add_parser(
        "fit", help="run a fitting config (JSON): gradient, CMA-ES or both",
        description="Fit the parameters a config names against its cost terms, with "
                    "checkpoints, a JSON-lines log and progress (sbbw_jax.fit_config).",
        epilog=FIT_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    fitting.add_argument("--config", type=Path, metavar="FILE",
                         help="fitting config (default: the shipped default, "
                              "sbbw_jax/data/fit_default.json)")
    fitting.add_argument("--out", type=Path, default=Path("sbbw_fit"),
                         help="output directory (default sbbw_fit)")
    fitting.add_argument("--resume", action="store_true",
                         help="continue from the last checkpoint in OUT")
    fitting.add_argument("--smoke", action="store_true",
                         help="2 iterations at a 0.1 s horizon: check that the config runs")
    fitting.set_defaults(run=_fit)

    _add_script_verb(verbs, "reproduce", "run_all.py",
                     "run the paper's experiments (experiments/run_all.py)", REPRODUCE_EPILOG)
    _add_script_verb(verbs, "bench", "benchmark.py",
                     "run the benchmark (experiments/benchmark.py)", BENCH_EPILOG)
    return parser


FIT_EPILOG = """\
example:
  sbbw fit --smoke --out fit_check
  sbbw fit --config my_fit.json --out my_fit
  sbbw fit --config my_fit.json --out my_fit --resume

writes to OUT, per method: <method>_best_params.json (use with --params), <method>_changes.txt
and .json (every value that moved), <method>_history.json, and checkpoints and a log in
<method>/. The config format is described in sbbw_jax/fit_config.py.
"""


def _fit(args) -> int:
    from . import fit_config

    path = args.config or fit_config.default_config_path()
    config = fit_config.load_config(path)
    results = fit_config.run_config(config, str(args.out), resume=args.resume,
                                    smoke=args.smoke)
    for name, result in results.items():
        print(f"{name}: best cost {result.best_cost:.6g}, {len(result.changes)} values "
              f"changed; wrote {args.out}/{name}_best_params.json")
    return 0


def push_drive(params: ModelParams, seconds: float, newtons: float, start: float) -> Drive:
    """A `Drive` over a `seconds` rollout: a `newtons` push from `start` for 0.2 s [s]."""
    n = n_steps_for(params, seconds)
    dtype = params.pattern.frequency.dtype
    t = np.arange(n) * params.config.dt
    on = (t >= start) & (t < start + sweep.PUSH_DURATION_S)
    return Drive(push_force=jnp.asarray(np.where(on, newtons, 0.0), dtype),
                 muscle_command=jnp.zeros((n, 2, 9), dtype))


def _load(path, smooth: bool, parser: argparse.ArgumentParser, flag: str = "--params"):
    try:
        params = load_params(path) if path else default_params()
    except (OSError, ValueError) as e:
        parser.error(f"{flag} {path}: {e}")
    return with_config(params, hard=False) if smooth else params


def _walk(args, parser: argparse.ArgumentParser) -> int:
    params = _load(args.params, args.smooth, parser)
    dtype = params.pattern.frequency.dtype
    if args.f_pg is not None:
        params = eqx.tree_at(lambda p: p.pattern.frequency, params, jnp.asarray(args.f_pg, dtype))
    if args.eta_pg is not None:
        params = eqx.tree_at(lambda p: p.pattern.intensity, params,
                             jnp.asarray(args.eta_pg, dtype))
    f_pg = float(params.pattern.frequency)
    push_start = (sweep.PUSH_CYCLE + args.push_phase) / f_pg if args.push_newtons else None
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
        "push_duration_s": None if push_start is None else sweep.PUSH_DURATION_S,
        "smooth": args.smooth, "dt": params.config.dt, "sbbw_jax_version": __version__,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "metrics.json", "w") as f:
        json.dump({**metrics, "settings": settings, "provenance": provenance()}, f, indent=1,
                  allow_nan=False)
        f.write("\n")
    np.savez(args.out / "trajectory.npz", **trajectory_to_numpy(trajectory))
    plotting.stick_figure(trajectory, params, args.out / "stick_figure.png")
    plotting.joint_angles(trajectory, metrics, args.out / "joint_angles.png")
    plotting.ground_forces(trajectory, params, metrics, args.out / "ground_forces.png")
    plotting.muscle_activations(trajectory, metrics, args.out / "activations.png")
    figures = ["stick_figure.png", "joint_angles.png", "ground_forces.png", "activations.png"]
    if not args.no_animation:
        plotting.stick_animation(trajectory, params, args.out / "stick_figure.gif",
                                 fps=args.fps)
        figures.insert(1, "stick_figure.gif")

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
    print(f"  wrote {args.out}/metrics.json, {', '.join(figures)}, trajectory.npz")
    return 0


def _sweep_axes(args, config: dict, parser: argparse.ArgumentParser) -> tuple[str, list]:
    """The grid name and its axes from the flags (over the config file's)."""
    extra = [sweep.param_axis(path, values) for path, values in args.set]
    extra += [sweep.param_axis(path, values, scale=True) for path, values in args.scale]
    grid = args.grid or (None if "axes" in config else ("custom" if extra else "speed"))
    if grid is None:
        return config.get("grid", "config"), config["axes"] + extra
    if grid == "custom":
        if not extra:
            parser.error("--grid custom needs at least one --set or --scale axis")
        return grid, extra
    if grid == "speed":
        axes = sweep.speed_axes(*[v for v in (args.f_pg or (1.1, 1.3),
                                              args.eta_pg or (1.0, 1.2))])
    elif grid == "push":
        axes = sweep.push_axes(args.push_newtons or (-75.0, 0.0, 70.0),
                               args.push_phase or (0.0, 0.25, 0.5, 0.75))
    elif grid == "lesion":
        axes = [sweep.lesion_axis(args.lesions or tuple(sweep.LESIONS))]
    else:
        axes = [sweep.sensitivity_axis(args.sensitivity or tuple(sweep.SENSITIVITY),
                                       args.scales or (0.7, 1.3))]
    return grid, axes + extra


def _check_pushes(params: ModelParams, axes, seconds: float, parser) -> None:
    """Exit with a message if a member's push would not end within the rollout."""
    members = sweep.grid_members(params, axes)
    newtons = np.asarray(members.push_newtons)
    starts = (sweep.PUSH_CYCLE + np.asarray(members.push_phase)) / np.asarray(
        members.params.pattern.frequency)
    late = (newtons != 0) & (starts + sweep.PUSH_DURATION_S > seconds)
    if late.any():
        parser.error(f"a push runs from t = {starts[late].max():.3f} s to "
                     f"{starts[late].max() + sweep.PUSH_DURATION_S:.3f} s, after --seconds "
                     f"{seconds:g}; pushes start at (3 + phase) / f_PG")


def _sweep(args, parser: argparse.ArgumentParser) -> int:
    config = {}
    if args.config:
        try:
            config = sweep.load_config(args.config)
        except (OSError, ValueError) as e:
            parser.error(f"--config {args.config}: {e}")
    params_file = args.params or config.get("params")
    params = _load(params_file, args.smooth, parser, "--params" if args.params else "params")
    try:
        grid, axes = _sweep_axes(args, config, parser)
        sweep.check_targets(params, axes)
    except ValueError as e:
        parser.error(str(e))
    seconds = args.seconds or config.get("seconds") or (5.0 if grid == "push" else 2.0)
    window = args.window or config.get("window_s") or 1.0
    kind = args.kind or config.get("kind", "walking")
    metric = args.metric or config.get("metric", "distance_m")
    _check_pushes(params, axes, seconds, parser)
    import jax  # the device count is only needed here

    devices = args.devices or (len(jax.devices()) if len(jax.devices()) > 1 else None)
    try:
        result = sweep.run_sweep(params, axes, seconds, kind=kind, window_s=window,
                                 chunk_size=args.chunk_size or config.get("chunk_size"),
                                 devices=devices, progress=not args.quiet,
                                 checkpoint_dir=args.checkpoint_dir, resume=args.resume)
    except ValueError as e:
        parser.error(str(e))
    args.out.mkdir(parents=True, exist_ok=True)
    sweep.write_table(result, args.out / "sweep.csv")
    sweep.write_json(result, args.out / "sweep.json", grid=grid,
                     params=str(params_file) if params_file else None, smooth=args.smooth,
                     sbbw_jax_version=__version__)
    plotting.sweep_map(result, args.out / "sweep_map.png", metric)
    fell = int(result.summary["fell"].sum())
    invalid = sum(row["status"] == "invalid" for row in result.rows)
    print(f"sbbw sweep: {grid} grid, {len(result.rows)} members x {seconds:g} s on "
          f"{result.settings['devices']} device(s); {fell} fell"
          + (f", {invalid} invalid (not run: a parameter rule fails)." if invalid else "."))
    names = [a.name for a in axes]
    for row in result.rows[:20]:
        print("  " + ", ".join(f"{n} {row[n]}" for n in names) + f": {_sweep_outcome(row)}")
    if len(result.rows) > 20:
        print(f"  ... {len(result.rows) - 20} more in sweep.csv")
    print(f"  wrote {args.out}/sweep.csv, sweep.json, sweep_map.png ({metric})")
    return 0


def _sweep_outcome(row: dict) -> str:
    """One sweep row's result in words."""
    if row["status"] == "invalid":
        return "invalid parameters, not run (see sbbw_jax.validate.params_valid)"
    outcome = (f"fell at {row['fall_time_s']:.2f} s" if row["fell"] else
               f"speed {row['speed_mps']:.2f} m/s" if row["speed_mps"] is not None else "ok")
    return f"distance {row['distance_m']:.2f} m, {outcome}"


def _experiments_dirs(explicit: Path | None) -> list[Path]:
    if explicit is not None:
        return [explicit]
    return [Path.cwd() / "experiments", Path(__file__).resolve().parents[1] / "experiments"]


def _run_script(args, script: str, verb: str) -> int:
    """Run experiments/`script` with this Python, or explain where it should be."""
    candidates = _experiments_dirs(args.experiments)
    for folder in candidates:
        if (folder / script).is_file():
            command = [sys.executable, str(folder / script), *args.script_args]
            print(f"sbbw {verb}: running {' '.join(command)} in {folder.parent}",
                  file=sys.stderr)
            return subprocess.run(command, cwd=folder.parent).returncode
    looked = ", ".join(str(c / script) for c in dict.fromkeys(candidates))
    found = next((c for c in candidates if c.is_dir()), None)
    scripts = sorted(p.name for p in found.glob("*.py")) if found else []
    lines = [f"sbbw {verb}: {script} not found (looked for {looked})."]
    if verb == "reproduce":
        lines.append("The paper's experiments (results P1-P15 of SPEC section 4) are scripts "
                     "in the experiments/ folder of the source tree, run together by "
                     "run_all.py; they are not part of the installed package.")
    else:
        lines.append("The benchmark is experiments/benchmark.py in the source tree; it is "
                     "not part of the installed package.")
    lines.append("Run this from a clone of the repository (its root holds experiments/), "
                 "or pass --experiments DIR.")
    if scripts:
        lines.append(f"Scripts present in {found}: {', '.join(scripts)}; run one with "
                     f"`python {found.name}/<script>` from {found.parent}.")
    print("\n".join(lines), file=sys.stderr)
    return 1


def main(argv: list[str] | None = None) -> int:
    """Run the command line with `argv` (default `sys.argv[1:]`); returns the exit status."""
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["sweep"]:  # before JAX starts: one CPU device per core for the batch
        _xla_cpu.use_every_core()
    if argv[:1] in (["reproduce"], ["bench"]):  # other arguments go to the script
        own, passed = (argv[:argv.index("--")], argv[argv.index("--") + 1:]) if "--" in argv \
            else (argv, [])
        args, unknown = parser.parse_known_args(own)
        args.script_args = unknown + passed
    else:
        args = parser.parse_args(argv)
    compile_cache.enable()  # the benchmark's workers measure compiles without it
    return args.run(args)
