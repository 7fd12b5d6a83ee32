"""P9: walking speed over f_PG x eta_PG (paper Fig. 15) and against x_com_ref (paper: 0.65 and
0.72 m/s at x_com_ref 0.18 and 0.25 m, f_PG 0.8, eta_PG 0.9).

Both grids are batched `sweep.run_sweep` calls (one vmapped rollout per chunk); speed is the
mean COM speed over the last `--window` seconds, NaN (marked F) where the member fell.

Usage: python experiments/p09_speed.py [--seconds 10] [--n 12] [--params FILE_OR_NAME] [--quick]
"""

import numpy as np

from sbbw_jax import plotting, report, sweep

XREF = (0.0, 0.1, 0.18, 0.25, 0.3)
PAPER_XREF = {0.18: 0.65, 0.25: 0.72}


def _extra(parser):
    parser.add_argument("--n", type=int, default=None, help="grid points per axis (12; quick 3)")
    parser.add_argument("--window", type=float, default=None, help="speed window [s] (2)")


def main(argv=None):
    run = report.experiment_args(__doc__, "P9", seconds=10.0, argv=argv, extra=_extra)
    n = run.args.n or (3 if run.quick else 12)
    window = run.args.window or min(2.0, run.seconds / 2)
    f = np.round(np.linspace(0.8, 1.5, n), 3)
    eta = np.round(np.linspace(0.8, 1.5, n), 3)
    grid = sweep.run_sweep(run.params, sweep.speed_axes(f, eta), run.seconds, window_s=window)
    plotting.sweep_map(grid, run.figure_path("speed_map.png"), metric="speed_mps")
    sweep.write_table(grid, run.out / "speed_grid.csv")
    xref = XREF[1:4:2] if run.quick else XREF
    axes = [sweep.param_axis("pattern.frequency", [0.8], name="f_pg"),
            sweep.param_axis("pattern.intensity", [0.9], name="eta_pg"),
            sweep.param_axis("cerebellum.reference[0]", xref, name="x_com_ref")]
    ref = sweep.run_sweep(run.params, axes, run.seconds, window_s=window)
    fig = report.new_figure(figsize=(5, 3.5))
    ax = fig.add_subplot()
    sp, fell, ft = ref.summary["speed_mps"], ref.summary["fell"], ref.summary["fall_time_s"]
    ax.plot(xref, sp, "o-", label="ours (walking members)")
    for x, fl, t in zip(xref, fell, ft, strict=True):
        if fl:
            ax.plot([x], [0], "rx")
            ax.annotate(f"F {t:.2f} s", (x, 0), fontsize="x-small")
    ax.plot(list(PAPER_XREF), list(PAPER_XREF.values()), "ks", label="paper")
    ax.set_xlabel("x_com_ref [m]")
    ax.set_ylabel("speed [m/s]")
    ax.legend(fontsize="small")
    ax.set_title("P9 speed vs x_com_ref at f_PG 0.8, eta_PG 0.9 (x: fell)", fontsize="small")
    fig.savefig(run.figure_path("speed_vs_xcomref.png"), dpi=100)
    walked = ~grid.summary["fell"]
    speeds = grid.summary["speed_mps"][walked]
    ref_rows = {float(x): (None if fl else float(s)) for x, s, fl in zip(xref, sp, fell,
                                                                         strict=True)}
    mono = np.nan
    notes = []
    if not walked.any():
        verdict = (f"not reproduced: all {walked.size} grid members fell (latest at "
                   f"{np.nanmax(grid.summary['fall_time_s']):.2f} s)")
    else:
        ok = [abs(ref_rows[x] - v) <= 0.1 for x, v in PAPER_XREF.items()
              if ref_rows.get(x) is not None]
        drive = (np.repeat(f, n) + np.tile(eta, n))[walked]
        mono = np.corrcoef(speeds, drive)[0, 1] if walked.sum() > 2 else np.nan
        verdict = ("reproduced" if len(ok) == len(PAPER_XREF) and all(ok) and mono > 0.5
                   else "partly" if walked.any() else "differs")
        fs, etas = np.repeat(f, n)[walked], np.tile(eta, n)[walked]
        notes.append(
            f"Where it walks: f_PG {fs.min():g}-{fs.max():g} and eta_PG {etas.min():g}-"
            f"{etas.max():g} ({int(walked.sum())} of {walked.size} members); among them speed "
            f"correlates with f_PG + eta_PG at r {mono:.2f}. The set was calibrated at f_PG "
            f"{float(run.params.pattern.frequency):g}, eta_PG "
            f"{float(run.params.pattern.intensity):g} only"
            + (f", and at f_PG 0.8, eta_PG 0.9 {int(fell.sum())} of {fell.size} x_com_ref "
               f"values fall (at {', '.join(f'{t:.2f}' for t in ft[fell])} s): the slow gait "
               f"the paper reports needs its own calibration term (issue 3 point 3; "
               f"docs/notes/2026-12-12-calibration.md, session 6)." if fell.any() else "."))
    return report.finish(run, {
        "id": "P9", "result": "speed by f_PG, eta_PG (Fig. 15); by x_com_ref",
        "paper": "faster with f_PG and eta_PG; 0.65 (x_com_ref 0.18) and 0.72 m/s (0.25) at "
                 "f 0.8, eta 0.9",
        "ours": (f"{int(walked.sum())} of {walked.size} members walk"
                 + (f", speeds {speeds.min():.2f}-{speeds.max():.2f} m/s" if walked.any() else "")
                 + "; x_com_ref: " + ", ".join(f"{x:g} m -> {'fell' if v is None else f'{v:.2f}'}"
                                               for x, v in ref_rows.items())),
        "verdict": verdict,
        "criterion": f"members that do not fall in {run.seconds:g} s; x_com_ref speeds within "
                     f"0.1 m/s of the paper's and speed increasing with f_PG + eta_PG",
        "grid": {"f_pg": f, "eta_pg": eta, "speed_mps": grid.grid("speed_mps"),
                 "fell": grid.grid("fell"), "fall_time_s": grid.grid("fall_time_s")},
        "x_com_ref": ref_rows, "settings": {"window_s": window, "n": n},
        "speed_drive_correlation": None if np.isnan(mono) else float(mono),
        "notes": notes,
    })


if __name__ == "__main__":
    main()
