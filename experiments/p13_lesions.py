"""P13: simulated lesions (paper Fig. 19): no COM loop, weak trunk loop, weak I2 -> forward
trip; no segmental reflex -> toe scuff, then forward trip.

One vmapped rollout of `sweep.lesion_axis()` (nominal + 4 lesions) with full trajectories; the
failure mode of each is classified by `analysis.failure_mode` (fall direction, trip = COM ahead
of both feet, toe scuff = a swing-foot toe strike in the last 0.3 s).

Usage: python experiments/p13_lesions.py [--seconds 10] [--params FILE_OR_NAME] [--quick]
"""


from sbbw_jax import analysis, plotting, report, sweep

PAPER = {"no_com_loop": "forward trip", "weak_trunk_loop": "forward trip",
         "weak_i2": "forward trip", "no_reflex": "toe scuff, forward trip"}


def main(argv=None):
    run = report.experiment_args(__doc__, "P13", seconds=10.0, argv=argv)  # issue 3 point 9: 10 s
    p = run.params
    axis = sweep.lesion_axis()
    members = sweep.grid_members(p, [axis])
    trs = analysis.simulate_members(members, run.seconds)
    rows = []
    fig = report.new_figure(figsize=(8, 4))
    ax = fig.add_subplot()
    for name, tr in zip(axis.labels, trs, strict=True):
        n = analysis.valid_length(tr)
        mode = analysis.failure_mode(tr, p)
        rows.append({"lesion": name, "fell": n < len(tr["t"]),
                     "fall_time_s": float(tr["t"][n]) if n < len(tr["t"]) else None,
                     "distance_m": float(tr["com"][n - 1, 0] - tr["com"][0, 0]),
                     "failure_mode": mode, "paper": PAPER.get(name, "walks")})
        ax.plot(tr["t"][:n], tr["com"][:n, 0], label=f"{name}: {mode}")
        if name != "none":
            sub = {k: v for k, v in tr.items()}
            plotting.stick_figure(sub, p, run.figure_path(f"stick_{name}.png"), every_s=0.1)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("COM x [m] (until the fall)")
    ax.legend(fontsize="x-small")
    ax.set_title("P13 lesions", fontsize="small")
    fig.savefig(run.out / "lesions_com.png", dpi=100)
    run.figures.insert(0, "lesions_com.png")
    nominal = rows[0]
    matches = [r for r in rows[1:] if r["fell"] and "forward" in r["failure_mode"]
               and ("toe scuff" in r["failure_mode"]) == ("toe scuff" in r["paper"])]
    if nominal["fell"]:
        verdict = (f"not reproduced: the nominal (no lesion) also falls at "
                   f"{nominal['fall_time_s']:.2f} s ({nominal['failure_mode']})")
    else:
        verdict = ("reproduced" if len(matches) == 4 else
                   f"partly: {len(matches)}/4 modes match" if matches else
                   "differs: no lesion fails as in the paper")
    return report.finish(run, {
        "id": "P13", "result": "lesions (Fig. 19): no COM loop, weak trunk loop, weak I2, no "
                               "segmental reflex",
        "paper": "forward trip; toe scuff",
        "ours": "; ".join(f"{r['lesion']}: {r['failure_mode']}"
                          + (f" at {r['fall_time_s']:.2f} s" if r["fell"] else "")
                          for r in rows),
        "verdict": verdict,
        "criterion": "nominal walks; each lesion falls forward, with a toe scuff exactly for "
                     "no_reflex (analysis.failure_mode)",
        "lesions": rows, "scales": {k: v for k, v in sweep.LESIONS.items()},
    })


if __name__ == "__main__":
    main()
