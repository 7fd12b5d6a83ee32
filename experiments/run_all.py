"""Regenerate every result of the paper (P1-P15) and the Floquet analysis (F1), then REPORT.md.

Runs each `experiments/p*.py` script's `main` in this process (so compiled rollouts are shared),
with a progress bar on stderr; a script that raises is reported as an error, the others go on.

Usage: python experiments/run_all.py [--quick] [--params FILE_OR_NAME] [--out DIR]
                                     [--report FILE] [--only P3,P9]
"""

import argparse
import importlib.util
import json
import pathlib
import sys
import time
import traceback

HERE = pathlib.Path(__file__).resolve().parent
SCRIPTS = [
    ("P1", "p01_standing"), ("P2", "p02_initiation"), ("P3", "p03_steady_walking"),
    ("P4", "p04_stance"), ("P5", "p05_pathology"), ("P6", "p06_grf"), ("P7", "p07_emg"),
    ("P8", "p08_pca"), ("P9", "p09_speed"), ("P10", "p10_push"), ("P11", "p11_mass"),
    ("P12", "p12_sensitivity"), ("P13", "p13_lesions"), ("P14", "p14_cost_of_transport"),
    ("P15", "p15_stopping"), ("F1", "p16_floquet"),
]


def _load(name):
    spec = importlib.util.spec_from_file_location(name, HERE / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _relative(path) -> str:
    """`path` from the repository root where it lies inside it, else as given."""
    path = pathlib.Path(path).resolve()
    return str(path.relative_to(HERE.parent)) if path.is_relative_to(HERE.parent) else str(path)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small smoke configuration")
    parser.add_argument("--params", default=None)
    parser.add_argument("--out", default=str(HERE / "out"))
    parser.add_argument("--report", default=str(HERE / "REPORT.md"))
    parser.add_argument("--only", default=None, help="comma-separated ids")
    args = parser.parse_args(argv)
    from sbbw_jax import analysis, compile_cache, report

    compile_cache.enable()

    if args.params is None:  # resolve once: a set shipped mid-run must not mix sets
        args.params = analysis.DEFAULT_SET if analysis.DEFAULT_SET in \
            analysis.shipped_sets() else None
    chosen = [(i, n) for i, n in SCRIPTS
              if args.only is None or i in args.only.split(",")]
    bar = report.Progress(len(chosen))
    start = time.monotonic()
    results, timings = [], {}
    for k, (exp_id, name) in enumerate(chosen):
        bar.update(k, f"running {exp_id} ({name})")
        out = pathlib.Path(args.out) / exp_id
        sub = ["--out", str(out)] + (["--quick"] if args.quick else []) + (
            ["--params", args.params] if args.params else [])
        t0 = time.monotonic()
        try:
            _load(name).main(sub)
            data = json.loads((out / "result.json").read_text())  # its time, for --only runs
            analysis.write_result(out, {**data, "wall_s": round(time.monotonic() - t0, 1)})
            result = report.load_result(out)
        except Exception as e:  # report the failure, keep going
            traceback.print_exc()
            result = {"id": exp_id, "result": name, "paper": "", "ours": f"error: {e!r}",
                      "verdict": "error (script raised)", "_out": str(out),
                      "notes": [traceback.format_exc().splitlines()[-1]]}
        timings[exp_id] = time.monotonic() - t0
        results.append(result)
    bar.update(len(chosen), "done")
    if args.only is not None:  # keep the other results already on disk in the report
        done = {r["id"] for r in results}
        for exp_id, _ in SCRIPTS:
            old = pathlib.Path(args.out) / exp_id / "result.json"
            if exp_id not in done and old.exists():
                results.append(report.load_result(old.parent))
                if results[-1].get("wall_s") is not None:
                    timings[exp_id] = results[-1]["wall_s"]
        order = [i for i, _ in SCRIPTS]
        results.sort(key=lambda r: order.index(r["id"]) if r["id"] in order else 99)
    wall = time.monotonic() - start
    command = "python experiments/run_all.py" + (" --quick" if args.quick else "") + (
        f" --params {args.params}" if args.params else "") + (
        f" --only {args.only}" if args.only else "") + "".join(
        f" --{flag} {_relative(value)}" for flag, value, default in (
            ("out", args.out, HERE / "out"), ("report", args.report, HERE / "REPORT.md"))
        if pathlib.Path(value).resolve() != default)
    report.write_report(results, args.report, wall_s=wall, quick=args.quick, timings=timings,
                        command=command)
    print(f"wrote {args.report} in {wall:.0f} s", file=sys.stderr)
    return results


if __name__ == "__main__":
    main()
