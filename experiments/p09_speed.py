"""P9: walking speed over f_PG x eta_PG (paper Fig. 15) and against x_com_ref (paper: 0.65 and
0.72 m/s at x_com_ref 0.18 and 0.25 m, f_PG 0.8, eta_PG 0.9).

Both grids are batched `sweep.run_sweep` calls (one vmapped rollout per chunk); speed is the
mean COM speed over the last `--window` seconds, NaN (marked F) where the member fell. The
x_com_ref grid runs the paper's values and offsets of +-0.07 m around the set's own x_com_ref
(calibration moves it from the paper's 0.25 m), at the paper's f_PG 0.8, eta_PG 0.9 and at the
set's nominal setting, and compares the speed's slope there with the paper's.

Usage: python experiments/p09_speed.py [--seconds 10] [--n 12] [--params FILE_OR_NAME] [--quick]
"""

import numpy as np

from sbbw_jax import plotting, report, sweep

XREF = (0.0, 0.1, 0.18, 0.25, 0.3)
PAPER_XREF = {0.18: 0.65, 0.25: 0.72}
PAPER_SLOPE = (0.72 - 0.65) / (0.25 - 0.18)  # the paper's speed gain per x_com_ref [1/s]
SLOW = (0.8, 0.9)  # the paper's f_PG, eta_PG of its x_com_ref result
# Offsets [m] from the set's own x_com_ref: a calibrated set's reference moved from the paper's
# 0.25 m, so the paper's absolute values probe another loop; the offsets ask its trend there.
XREF_OFFSETS = (-0.07, -0.035, 0.0, 0.035, 0.07)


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
    x_own = float(run.params.cerebellum.reference[0])
    around = (0.0,) if run.quick else XREF_OFFSETS
    xref = XREF[1:4:2] if run.quick else XREF
    x_values = sorted({*xref, *(round(x_own + d, 4) for d in around)})
    nominal = (float(run.params.pattern.frequency), float(run.params.pattern.intensity))
    settings = sweep.Axis(name="setting", labels=("slow", "nominal"),
                          targets=("pattern.frequency", "pattern.intensity"),
                          values=np.array([SLOW, nominal]))
    ref = sweep.run_sweep(run.params, [settings, sweep.param_axis(
        "cerebellum.reference[0]", x_values, name="x_com_ref")], run.seconds, window_s=window)
    speed_x = ref.grid("speed_mps")  # (setting, x_com_ref); NaN where the member fell
    fell_x, fall_t = ref.grid("fell"), ref.grid("fall_time_s")
    _plot_xref(run.figure_path("speed_vs_xcomref.png"), x_values, x_own, speed_x, fell_x,
               nominal)
    at = {x: i for i, x in enumerate(x_values)}
    paper_cols = [at[x] for x in xref]  # the paper's values at the slow setting
    sp, fell, ft = speed_x[0, paper_cols], fell_x[0, paper_cols], fall_t[0, paper_cols]
    near = [at[round(x_own + d, 4)] for d in around]
    slopes = [_slope(np.asarray(x_values)[near], speed_x[k, near]) for k in range(2)]
    walked = ~grid.summary["fell"]
    speeds = grid.summary["speed_mps"][walked]
    ref_rows = {float(x): (None if fl else float(s)) for x, s, fl in zip(xref, sp, fell,
                                                                         strict=True)}
    mono = np.nan
    trend_ok = slopes[0] is not None and PAPER_SLOPE / 2 <= slopes[0] <= 2 * PAPER_SLOPE
    notes = [_xref_note(x_own, around, x_values, speed_x, fall_t, slopes, nominal)]
    if not walked.any():
        verdict = (f"not reproduced: all {walked.size} grid members fell (latest at "
                   f"{np.nanmax(grid.summary['fall_time_s']):.2f} s)")
    else:
        ok = [abs(ref_rows[x] - v) <= 0.1 for x, v in PAPER_XREF.items()
              if ref_rows.get(x) is not None]
        drive = (np.repeat(f, n) + np.tile(eta, n))[walked]
        mono = np.corrcoef(speeds, drive)[0, 1] if walked.sum() > 2 else np.nan
        xref_ok = (len(ok) == len(PAPER_XREF) and all(ok)) or trend_ok
        verdict = "reproduced" if xref_ok and mono > 0.5 else "partly"
        fs, etas = np.repeat(f, n)[walked], np.tile(eta, n)[walked]
        notes.insert(0,
            f"Where it walks: f_PG {fs.min():g}-{fs.max():g} and eta_PG {etas.min():g}-"
            f"{etas.max():g} ({int(walked.sum())} of {walked.size} members); among them speed "
            f"correlates with f_PG + eta_PG at r {mono:.2f}. The set was calibrated at f_PG "
            f"{nominal[0]:g}, eta_PG {nominal[1]:g}"
            + (f"; at f_PG 0.8, eta_PG 0.9 the paper's x_com_ref values fall (at "
               f"{', '.join(f'{t:.2f}' for t in ft[fell])} s)." if fell.any() else "."))
    return report.finish(run, {
        "id": "P9", "result": "speed by f_PG, eta_PG (Fig. 15); by x_com_ref",
        "paper": "faster with f_PG and eta_PG; 0.65 (x_com_ref 0.18) and 0.72 m/s (0.25) at "
                 "f 0.8, eta 0.9",
        "ours": (f"{int(walked.sum())} of {walked.size} members walk"
                 + (f", speeds {speeds.min():.2f}-{speeds.max():.2f} m/s" if walked.any() else "")
                 + "; x_com_ref: " + ", ".join(f"{x:g} m -> {'fell' if v is None else f'{v:.2f}'}"
                                               for x, v in ref_rows.items())),
        "verdict": verdict,
        "criterion": f"members that do not fall in {run.seconds:g} s; speed increasing with "
                     f"f_PG + eta_PG (r > 0.5), and at f 0.8, eta 0.9 either the paper's "
                     f"x_com_ref speeds within 0.1 m/s or, within +-0.07 m of the set's own "
                     f"x_com_ref, a speed slope within 2x of the paper's {PAPER_SLOPE:.1f} /s",
        "grid": {"f_pg": f, "eta_pg": eta, "speed_mps": grid.grid("speed_mps"),
                 "fell": grid.grid("fell"), "fall_time_s": grid.grid("fall_time_s")},
        "x_com_ref": ref_rows, "settings": {"window_s": window, "n": n},
        "x_com_ref_around_own": {
            "own_m": x_own, "offsets_m": list(around),
            "speed_mps": {name: [None if np.isnan(v) else float(v) for v in speed_x[k, near]]
                          for k, name in enumerate(("slow", "nominal"))},
            "slope_per_s": {"slow": slopes[0], "nominal": slopes[1], "paper": PAPER_SLOPE}},
        "speed_drive_correlation": None if np.isnan(mono) else float(mono),
        "notes": notes,
    })


def _slope(x, speed):
    """Least-squares d speed / d x_com_ref [1/s] over the members that walk; None under 3."""
    walks = ~np.isnan(speed)
    return float(np.polyfit(x[walks], speed[walks], 1)[0]) if walks.sum() >= 3 else None


def _xref_note(x_own, around, x_values, speed_x, fall_t, slopes, nominal) -> str:
    def row(k):
        cells = []
        for d in around:
            i = x_values.index(round(x_own + d, 4))
            v = speed_x[k, i]
            cells.append(f"{d:+g}: " + (f"F {fall_t[k, i]:.2f} s" if np.isnan(v) else f"{v:.2f}"))
        return ", ".join(cells)

    def slope(v):
        return "no slope: fewer than 3 members walk" if v is None else f"slope {v:.2f} /s"

    return (f"Around the set's own x_com_ref ({x_own:.3f} m; the paper's 0.25): speed [m/s] by "
            f"offset [m] at f_PG 0.8, eta_PG 0.9: {row(0)} ({slope(slopes[0])}); at the "
            f"nominal f_PG {nominal[0]:g}, eta_PG {nominal[1]:g}: {row(1)} "
            f"({slope(slopes[1])}); the paper's 0.65 -> 0.72 m/s over 0.18 -> 0.25 m is "
            f"{PAPER_SLOPE:.2f} /s.")


def _plot_xref(path, x_values, x_own, speed_x, fell_x, nominal):
    fig = report.new_figure(figsize=(5.5, 3.5))
    ax = fig.add_subplot()
    for k, label in enumerate(("f_PG 0.8, eta_PG 0.9", f"f_PG {nominal[0]:g}, eta_PG "
                                                        f"{nominal[1]:g} (nominal)")):
        line, = ax.plot(x_values, speed_x[k], "o-", label=label)
        down = np.asarray(x_values)[fell_x[k]]
        ax.plot(down, np.zeros_like(down), "x", color=line.get_color())
    ax.plot(list(PAPER_XREF), list(PAPER_XREF.values()), "ks", label="paper (f 0.8, eta 0.9)")
    ax.axvline(x_own, color="0.6", ls=":", lw=1, label="the set's own x_com_ref")
    ax.set_xlabel("x_com_ref [m]")
    ax.set_ylabel("speed [m/s] (x at 0: fell)")
    ax.legend(fontsize="x-small")
    ax.set_title("P9 speed vs x_com_ref", fontsize="small")
    fig.savefig(path, dpi=100)


if __name__ == "__main__":
    main()
