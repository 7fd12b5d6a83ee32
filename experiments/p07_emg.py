"""P7: muscle activations against human EMG (paper Fig. 13: GM, BFS, SO, IP best matched).

Right-leg activations averaged over the analysed cycles, correlated (Pearson r over the cycle)
with the human envelopes of `costs.human_emg_reference` (Santuz et al. 2020 mapped to the
model's stance fraction; Perry 1992 on/off boxes for IP and BFS).

Usage: python experiments/p07_emg.py [--seconds 10] [--params FILE_OR_NAME] [--quick]
"""

import numpy as np

from sbbw_jax import analysis, costs, plotting, report
from sbbw_jax.constants import MUSCLES

PAPER_BEST = ("GM", "BFS", "SO", "IP")
MATCH_R = 0.6  # a muscle matches the human envelope at this cycle correlation (issue 3)


def main(argv=None):
    run = report.experiment_args(__doc__, "P7", seconds=10.0, argv=argv)
    tr, m = analysis.walk(run.params, run.seconds)
    plotting.muscle_activations(tr, m, run.figure_path("activations.png"))
    r, lags = None, {}
    verdict = analysis.no_cycles_verdict(m)
    profiles = cycle_profiles(tr, m)
    if profiles is not None:
        model, human = profiles
        r = {name: pearson(model[i], human[i]) for i, name in enumerate(MUSCLES)}
        for name in PAPER_BEST:
            i = MUSCLES.index(name)
            if r[name] is not None:
                lags[name] = (*best_lag(model[i], human[i]), r[name])
        ranked = sorted((k for k in r if r[k] is not None), key=lambda k: -r[k])
        matched = [k for k in PAPER_BEST if r.get(k) is not None and r[k] >= MATCH_R]
        if len(matched) == 4 and set(ranked[:4]) == set(PAPER_BEST):
            verdict = "reproduced"
        elif len(matched) >= 2:
            verdict = f"partly: {', '.join(matched)} match (r >= {MATCH_R:g})"
        else:
            verdict = (f"differs: {len(matched)} of {', '.join(PAPER_BEST)} reach r >= "
                       f"{MATCH_R:g}; best {', '.join(ranked[:4])}")
    return report.finish(run, {
        "id": "P7", "result": "muscle activations vs human EMG (Fig. 13)",
        "paper": "GM, BFS, SO, IP best matched",
        "ours": (", ".join(f"{k} {v:.2f}" for k, v in sorted(r.items(), key=lambda kv: -(
            kv[1] if kv[1] is not None else -9))) if r else
                 analysis.fell_text(m) or "no complete cycle"),
        "verdict": verdict,
        "criterion": (f"GM, BFS, SO and IP each match (cycle correlation r >= {MATCH_R:g}) and "
                      f"are the 4 best matched muscles"),
        "correlations": r,
        "best_lags": lags,
        "notes": [lag_note(lags, run.params)] if lags else [],
    })


def cycle_profiles(tr: dict, m: dict) -> tuple[np.ndarray, np.ndarray] | None:
    """(model, human), each (9, 100): the right leg's cycle-averaged activations of a walk
    (`tr`, its `m = gait_metrics`) and the human envelopes at its stance fraction; None
    without a complete cycle."""
    n = analysis.valid_length(tr)
    avg = analysis.cycle_average(tr["t"][:n], tr["activation"][:n, 0], m["cycle_times_s"] or [],
                                 n_points=100)
    if avg is None:
        return None
    return avg["mean"].T, costs.human_emg_reference(m["stance_fraction"] or 0.6, 100)


def pearson(model: np.ndarray, human: np.ndarray) -> float | None:
    """Pearson r of two curves over the cycle, None if either is constant."""
    a, b = model - model.mean(), human - human.mean()
    den = np.sqrt((a**2).sum() * (b**2).sum())
    return float((a * b).sum() / den) if den > 0 else None


def best_lag(model: np.ndarray, human: np.ndarray) -> tuple[int, float]:
    """(shift in % of the cycle, r) of the circular shift of `model` (100,) that correlates
    best with `human` (100,); a positive shift means the model is late. Called only where
    `pearson(model, human)` is not None."""
    rs = [pearson(np.roll(model, -k), human) for k in range(-50, 50)]
    k = int(np.argmax(rs))
    return k - 50, rs[k]


def lag_note(lags: dict, params) -> str:
    """The paper's best-matched muscles: timing (a shift fixes r) or shape; and the lag the
    activation filter rho^2 / (s + rho)^2 itself puts between command and activation (its
    group delay 2 / rho, in % of the pattern generator's cycle)."""
    parts = []
    for name, (shift, r_shifted, r) in lags.items():
        kind = ("timing" if r_shifted >= MATCH_R > r else "shape" if r_shifted < MATCH_R else
                "matched")
        parts.append(f"{name} r {r:.2f}, best at a shift of {shift:+d} % of the cycle "
                     f"(r {r_shifted:.2f}: {kind})")
    return ("Why they differ (a positive shift: the model's activation is late): "
            + "; ".join(parts) + ". 'timing': shifting the model's activation in time would "
            f"match; 'shape': no shift reaches r {MATCH_R:g}. The activation filter alone delays "
            f"the activation {2 / float(params.muscles.rho) * 1e3:.0f} ms behind its command "
            f"({200 * float(params.pattern.frequency) / float(params.muscles.rho):.0f} % of "
            "the cycle; the paper, like P7, compares the activation act).")


if __name__ == "__main__":
    main()
