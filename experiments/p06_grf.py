"""P6: ground reaction forces over stance (paper Fig. 12: biphasic, peaks > body weight),
with the heel and toe contributions, against Winter (1991).

Usage: python experiments/p06_grf.py [--seconds 10] [--params FILE_OR_NAME] [--quick]
"""

import numpy as np

from sbbw_jax import analysis, plotting, report
from sbbw_jax import body as body_
from sbbw_jax.human_data import winter_grf


def biphasic(vertical: np.ndarray) -> dict:
    """Two peaks > 1 BW with a dip < 1 BW between them, in a stance-phase curve [BW].

    The stance is the first contiguous run above 0.05 BW: a cycle-averaged curve between heel
    strikes also carries the next strike's loading in its last samples (100 % is the next
    cycle's 0 %), which must not stretch the stance over the whole cycle and move its middle
    into swing."""
    above = np.asarray(vertical) > 0.05
    on = np.flatnonzero(above)
    if on.size:
        off = np.flatnonzero(~above[on[0]:])
        on = on[on < on[0] + off[0]] if off.size else on
    if on.size < 5:
        return {"first_peak_bw": None, "second_peak_bw": None, "dip_bw": None,
                "biphasic": False}
    v = vertical[on[0]:on[-1] + 1]
    mid = len(v) // 2
    i1, i2 = int(np.argmax(v[:mid])), mid + int(np.argmax(v[mid:]))
    dip = float(v[i1:i2 + 1].min())
    p1, p2 = float(v[i1]), float(v[i2])
    return {"first_peak_bw": p1, "second_peak_bw": p2, "dip_bw": dip,
            "biphasic": bool(p1 > 1 and p2 > 1 and dip < 1 and dip < min(p1, p2) - 0.05)}


def main(argv=None):
    run = report.experiment_args(__doc__, "P6", seconds=10.0, argv=argv)
    p = run.params
    tr, m = analysis.walk(p, run.seconds)
    plotting.ground_forces(tr, p, m, run.figure_path("ground_forces.png"))
    weight = float(body_.total_mass(p.body) * p.body.gravity)
    n = analysis.valid_length(tr)
    forces = tr["ground_force"] / weight  # (T, 4 points, 2) heel R, toe R, heel L, toe L
    avg = analysis.cycle_average(tr["t"][:n], forces[:n, :2], m["cycle_times_s"] or [])
    fig = report.new_figure(figsize=(10, 4))
    axes = fig.subplots(1, 2)
    w = winter_grf()
    for k, comp in enumerate(("horizontal", "vertical")):
        ax = axes[k]
        ax.fill_between(w["percent"], w[comp] - w[f"{comp}_sd"], w[comp] + w[f"{comp}_sd"],
                        color="0.85", label="Winter 1991 (whole foot)")
        if avg is not None:
            x = avg["percent"]
            heel, toe = avg["mean"][:, 0, k], avg["mean"][:, 1, k]
            ax.plot(x, heel, label="model heel")
            ax.plot(x, toe, label="model toe")
            ax.plot(x, heel + toe, "k", label="model heel + toe")
        else:
            t = tr["t"][:n]
            ax.plot(100 * t / max(t[-1], 1e-9), forces[:n, 0, k], label="heel (pre-fall, time)")
            ax.plot(100 * t / max(t[-1], 1e-9), forces[:n, 1, k], label="toe (pre-fall, time)")
        ax.set_xlabel("% of the gait cycle" if avg is not None else "% of the time before the fall")
        ax.set_ylabel(f"right foot {comp} GRF [BW]")
        ax.legend(fontsize="x-small")
    fig.suptitle("P6 heel and toe ground reaction forces" +
                 ("" if avg is not None else ": no complete cycle"), fontsize="small")
    fig.savefig(run.figure_path("heel_toe_grf.png"), dpi=100)
    verdict = analysis.no_cycles_verdict(m)
    shape = None
    if avg is not None:
        vertical = avg["mean"][:, 0, 1] + avg["mean"][:, 1, 1]
        horizontal = avg["mean"][:, 0, 0] + avg["mean"][:, 1, 0]
        shape = biphasic(vertical)
        on = vertical > 0.05
        shape["horizontal_braking_then_propulsive"] = bool(
            on.any() and horizontal[on][: on.sum() // 3].min() < 0
            and horizontal[on][-(on.sum() // 3):].max() > 0)
        verdict = "reproduced" if shape["biphasic"] and shape[
            "horizontal_braking_then_propulsive"] else "differs"
    return report.finish(run, {
        "id": "P6", "result": "ground reaction forces (Fig. 12)",
        "paper": "biphasic, peaks > body weight",
        "ours": (f"vertical peaks {analysis.fmt(shape['first_peak_bw'])} / "
                 f"{analysis.fmt(shape['second_peak_bw'])} BW, dip {analysis.fmt(shape['dip_bw'])}"
                 if shape else f"{analysis.fell_text(m) or 'no cycle'}; peak vertical "
                 f"{analysis.fmt(m['peak_vertical_grf_bw'])} BW before the fall"),
        "verdict": verdict,
        "criterion": "cycle-averaged right-foot vertical GRF has a peak > 1 BW in each half of "
                     "stance with a dip < 1 BW between; horizontal GRF negative (braking) in the "
                     "first third of stance and positive (propulsive) in the last third",
        "shape": shape, "peak_vertical_grf_bw": m["peak_vertical_grf_bw"],
    })


if __name__ == "__main__":
    main()
