"""Figures of a rollout: stick figure and joint angles against Winter (1991).

matplotlib is imported here only (`import sbbw_jax` does not load it). Figures are drawn on
`matplotlib.figure.Figure` objects, which render with the Agg backend and leave pyplot's global
state alone.
"""

import jax
import numpy as np
from matplotlib.figure import Figure

from . import body as body_
from .constants import JOINTS, LEGS
from .human_data import winter_joint_angles
from .metrics import trajectory_to_numpy
from .params import ModelParams

LEG_COLORS = {"right": "tab:red", "left": "tab:blue"}


def _valid(tr: dict) -> int:
    """Number of outputs before the fall (the whole trajectory if it did not fall)."""
    stopped = np.flatnonzero(tr["status"] != 0)
    return int(stopped[0]) if stopped.size else len(tr["t"])


def stick_figure(trajectory, params: ModelParams, path, every_s: float = 0.05) -> None:
    """Save the 7-segment body drawn every `every_s` seconds until the fall, over the ground.

    **Arguments:**
    - `trajectory`: `StepOutput` with a time axis, or its `trajectory_to_numpy` dict.
    - `path`: image file to write (format from its suffix, e.g. `.png`).
    """
    tr = trajectory_to_numpy(trajectory)
    n = max(_valid(tr), 1)
    stride = max(1, int(round(every_s / params.config.dt)))
    frames = np.arange(0, n, stride)
    sk = jax.device_get(jax.jit(jax.vmap(body_.skeleton, (None, 0)))(params.body,
                                                                   tr["q"][frames]))
    x_min = min(sk.toe[..., 0].min(), sk.heel[..., 0].min()) - 0.3
    x_max = max(sk.toe[..., 0].max(), sk.heel[..., 0].max()) + 0.3
    fig = Figure(figsize=(float(np.clip(2.5 * (x_max - x_min), 6, 40)), 4.5))
    ax = fig.add_subplot()
    for i in range(len(frames)):
        ax.plot(*np.stack([sk.hip[i], sk.head[i]]).T, color="k", lw=1.5, alpha=0.7)
        for leg, name in enumerate(LEGS):
            chain = np.stack([sk.hip[i], sk.knee[i, leg], sk.ankle[i, leg], sk.heel[i, leg],
                              sk.toe[i, leg], sk.ankle[i, leg]])
            ax.plot(*chain.T, color=LEG_COLORS[name], lw=1.0, alpha=0.7,
                    label=f"{name} leg" if i == 0 else None)
    ground_x = np.linspace(x_min, x_max, 200)
    ax.plot(ground_x, np.interp(ground_x, np.asarray(params.contact.ground_x),
                                np.asarray(params.contact.ground_y)), color="0.3", lw=2,
            label="ground")
    ax.set_xlim(x_min, x_max)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"every {every_s * 1e3:g} ms, t = 0 to {tr['t'][n - 1]:.2f} s")
    ax.legend(loc="upper right", fontsize="small")
    fig.savefig(path, dpi=100, bbox_inches="tight")


def _cycle_average(t, signal, cycle_times, percent):
    """Mean and SD over cycles of `signal` (time x ...) resampled at `percent` of each cycle."""
    cycles = []
    for start, end in zip(cycle_times[:-1], cycle_times[1:], strict=True):
        inside = (t >= start) & (t <= end)
        phase = 100 * (t[inside] - start) / (end - start)
        cycles.append(np.interp(percent, phase, signal[inside]))
    return np.mean(cycles, axis=0), np.std(cycles, axis=0)


def joint_angles(trajectory, metrics: dict, path) -> None:
    """Save hip, knee and ankle angles [deg] over time and averaged over the analysed cycles.

    Left column: both legs over time until the fall. Right column: the right leg averaged over
    the cycles in `metrics["cycle_times_s"]` (from `gait_metrics`), against Winter's (1991)
    normal adults, mean +- SD.
    """
    tr = trajectory_to_numpy(trajectory)
    n = _valid(tr)
    t = tr["t"][:n]
    angles = np.rad2deg(tr["q"][:n, 3:].reshape(n, 2, 3))
    winter = winter_joint_angles()
    percent = np.append(winter["percent"], 100.0)
    cycle_times = metrics.get("cycle_times_s") or []
    fig = Figure(figsize=(11, 8), layout="constrained")
    axes = fig.subplots(3, 2, sharex="col")
    for row, joint in enumerate(("hip", "knee", "ankle")):
        j = JOINTS.index(joint)
        ax_time, ax_cycle = axes[row]
        for leg, name in enumerate(LEGS):
            ax_time.plot(t, angles[:, leg, j], color=LEG_COLORS[name], lw=1, label=f"{name} leg")
        ax_time.set_ylabel(f"{joint} flexion [deg]" if joint != "ankle"
                           else "ankle dorsiflexion [deg]")
        mean = np.append(winter[f"{joint}_deg"], winter[f"{joint}_deg"][0])
        sd = np.append(winter[f"{joint}_sd_deg"], winter[f"{joint}_sd_deg"][0])
        ax_cycle.fill_between(percent, mean - sd, mean + sd, color="0.8",
                              label="Winter 1991, mean $\\pm$ SD")
        ax_cycle.plot(percent, mean, color="0.4", lw=1)
        if len(cycle_times) >= 2:
            model, spread = _cycle_average(t, angles[:, 0, j], np.asarray(cycle_times), percent)
            ax_cycle.fill_between(percent, model - spread, model + spread,
                                  color=LEG_COLORS["right"], alpha=0.2)
            ax_cycle.plot(percent, model, color=LEG_COLORS["right"],
                          label=f"model, right leg, mean $\\pm$ SD of {len(cycle_times) - 1} "
                                f"cycle(s)")
        else:
            ax_cycle.set_title("no complete gait cycle" if row == 0 else "", fontsize="small")
    axes[0, 0].legend(fontsize="small")
    axes[0, 1].legend(fontsize="small")
    axes[-1, 0].set_xlabel("time [s]")
    axes[-1, 1].set_xlabel("gait cycle [% from right heel strike]")
    fig.savefig(path, dpi=100)
