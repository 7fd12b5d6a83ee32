"""Figures: a rollout's stick figure, animation, joint angles, ground reaction forces and
muscle activations beside human data, and sweep maps.

Human references (cite them with any figure): joint angles and GRF from Winter (1991); EMG
envelopes from Santuz et al. (2020); IP and BFS on/off timing from Perry (1992). See
`sbbw_jax/data/README.md`.

matplotlib is imported here only (`import sbbw_jax` does not load it). Figures are drawn on
`matplotlib.figure.Figure` objects, which render with the Agg backend and leave pyplot's global
state alone.
"""

import itertools

import jax
import numpy as np
from matplotlib.figure import Figure

from . import body as body_
from .constants import JOINTS, LEGS, MUSCLES, STATUS_INVALID
from .human_data import SANTUZ_MUSCLES, perry_bursts, santuz_emg, winter_grf, winter_joint_angles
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
    ax.set_title(f"every {every_s * 1e3:g} ms, t = {tr['t'][0]:.2f} to {tr['t'][n - 1]:.2f} s")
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


def _skeletons(params: ModelParams, q: np.ndarray):
    return jax.device_get(jax.jit(jax.vmap(body_.skeleton, (None, 0)))(params.body, q))


def stick_animation(trajectory, params: ModelParams, path, fps: float = 25.0,
                    hold_s: float = 0.5, dpi: int = 100) -> int:
    """Save an animated stick figure (real time, `fps` frames per second) with ground forces.

    The view follows the hip; ground ticks every 0.5 m show progress; arrows are each contact
    point's ground reaction force (0.5 m per body weight). After a fall the last pose is held
    for `hold_s` and the title says when it fell.

    **Arguments:**
    - `path`: `.gif` (matplotlib's PillowWriter) or `.mp4` (FFMpegWriter; needs ffmpeg).

    **Returns:** the number of frames written.
    """
    from matplotlib.animation import FFMpegWriter, PillowWriter
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    tr = trajectory_to_numpy(trajectory)
    n = _valid(tr)
    dt = params.config.dt
    stride = max(1, int(round(1 / (fps * dt))))
    frames = np.arange(0, max(n, 1), stride)
    fell_at = tr["t"][n] if n < len(tr["t"]) else None
    if fell_at is not None:
        frames = np.concatenate([frames, np.full(int(round(hold_s * fps)), n)])
    sk = _skeletons(params, tr["q"][frames])
    weight = float(body_.total_mass(params.body) * params.body.gravity)
    force = tr["ground_force"][frames] / weight * 0.5  # m per body weight
    points = tr["contact_position"][frames]

    fig = Figure(figsize=(6.4, 4.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_aspect("equal")
    ax.set_ylim(-0.15, 2.0)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ground_x = np.linspace(float(sk.toe[..., 0].min()) - 2, float(sk.toe[..., 0].max()) + 2, 400)
    ax.plot(ground_x, np.interp(ground_x, np.asarray(params.contact.ground_x),
                                np.asarray(params.contact.ground_y)), color="0.3", lw=2)
    for x in np.arange(np.floor(ground_x[0] * 2) / 2, ground_x[-1], 0.5):
        ax.plot([x, x], [-0.06, 0.0], color="0.5", lw=1)
    trunk, = ax.plot([], [], color="k", lw=3)
    legs = [ax.plot([], [], color=LEG_COLORS[name], lw=2, marker="o", ms=3,
                    label=f"{name} leg")[0] for name in LEGS]
    arrows = ax.quiver(points[0, :, 0], points[0, :, 1], force[0, :, 0], force[0, :, 1],
                       angles="xy", scale_units="xy", scale=1, color="tab:green", width=0.004,
                       label="ground force (0.5 m = 1 BW)")
    title = ax.set_title("")
    ax.legend(loc="upper right", fontsize="x-small")
    writer = (FFMpegWriter if str(path).lower().endswith(".mp4") else PillowWriter)(fps=fps)
    with writer.saving(fig, str(path), dpi):
        for i, k in enumerate(frames):
            hip_x = float(sk.hip[i, 0])
            ax.set_xlim(hip_x - 1.3, hip_x + 1.3)
            trunk.set_data(*np.stack([sk.hip[i], sk.head[i]]).T)
            for leg, line in enumerate(legs):
                line.set_data(*np.stack([sk.hip[i], sk.knee[i, leg], sk.ankle[i, leg],
                                         sk.heel[i, leg], sk.toe[i, leg],
                                         sk.ankle[i, leg]]).T)
            arrows.set_offsets(points[i])
            arrows.set_UVC(force[i, :, 0], force[i, :, 1])
            fallen = fell_at is not None and k == n
            title.set_text(f"fell at t = {fell_at:.2f} s" if fallen
                           else f"t = {tr['t'][min(k, len(tr['t']) - 1)]:.2f} s")
            writer.grab_frame()
    return len(frames)


def _cycle_panel(ax, percent, mean, sd, label, color="0.8"):
    ax.fill_between(percent, mean - sd, mean + sd, color=color, label=label)
    ax.plot(percent, mean, color="0.4", lw=1)


def ground_forces(trajectory, params: ModelParams, metrics: dict, path) -> None:
    """Save vertical and horizontal ground reaction forces [body weights] per foot.

    Left column: both feet over time until the fall. Right column: the right foot averaged over
    the cycles in `metrics["cycle_times_s"]` against Winter's (1991) adults, mean +- SD.
    """
    tr = trajectory_to_numpy(trajectory)
    n = _valid(tr)
    t = tr["t"][:n]
    weight = float(body_.total_mass(params.body) * params.body.gravity)
    foot = tr["ground_force"][:n].reshape(n, 2, 2, 2).sum(axis=2) / weight  # time, leg, (x, y)
    winter = winter_grf()
    percent = np.append(winter["percent"], 100.0)
    cycle_times = metrics.get("cycle_times_s") or []
    fig = Figure(figsize=(11, 6), layout="constrained")
    axes = fig.subplots(2, 2, sharex="col")
    for row, (name, comp) in enumerate((("vertical", 1), ("horizontal", 0))):
        ax_time, ax_cycle = axes[row]
        for leg, leg_name in enumerate(LEGS):
            ax_time.plot(t, foot[:, leg, comp], color=LEG_COLORS[leg_name], lw=1,
                         label=f"{leg_name} foot")
        label = f"{name} GRF [BW]" + (" (forward +)" if comp == 0 else " (up +)")
        ax_time.set_ylabel(label)
        mean = np.append(winter[name], winter[name][0])
        sd = np.append(winter[f"{name}_sd"], winter[f"{name}_sd"][0])
        _cycle_panel(ax_cycle, percent, mean, sd, "Winter 1991, mean $\\pm$ SD")
        if len(cycle_times) >= 2:
            model, spread = _cycle_average(t, foot[:, 0, comp], np.asarray(cycle_times),
                                           percent)
            ax_cycle.fill_between(percent, model - spread, model + spread,
                                  color=LEG_COLORS["right"], alpha=0.2)
            ax_cycle.plot(percent, model, color=LEG_COLORS["right"],
                          label=f"model, right foot, {len(cycle_times) - 1} cycle(s)")
        elif row == 0:
            ax_cycle.set_title("no complete model gait cycle", fontsize="small")
        ax_cycle.set_ylabel(label)
    axes[0, 0].legend(fontsize="small")
    axes[0, 1].legend(fontsize="small")
    axes[-1, 0].set_xlabel("time [s]")
    axes[-1, 1].set_xlabel("gait cycle [% from right heel strike]")
    fig.savefig(path, dpi=100)


def muscle_activations(trajectory, metrics: dict, path) -> None:
    """Save each muscle's activation against human EMG.

    Left column: activation [act]+ [m] of both legs over time until the fall. Right column:
    the right leg averaged over `metrics["cycle_times_s"]`, each muscle scaled to its peak (as
    the human envelopes are), against Santuz et al. (2020) envelopes mean +- SD, re-mapped to
    the model's own `stance_fraction` (0.637, the data's, without one), and Perry's (1992)
    on/off bursts for IP and BFS (shaded).
    """
    tr = trajectory_to_numpy(trajectory)
    n = _valid(tr)
    t = tr["t"][:n]
    act = np.maximum(tr["activation"][:n], 0.0)  # m
    stance = metrics.get("stance_fraction")
    stance = stance if stance is not None and 0 < stance < 1 else None
    human = santuz_emg(0.637 if stance is None else stance)
    santuz_label = (f"Santuz 2020 EMG, mean $\\pm$ SD (stance "
                    f"{0.637 if stance is None else stance:.2f})")
    bursts = perry_bursts()
    percent = np.linspace(0, 100, 201)
    cycle_times = metrics.get("cycle_times_s") or []
    fig = Figure(figsize=(11, 16), layout="constrained")
    axes = fig.subplots(len(MUSCLES), 2, sharex="col")
    for row, muscle in enumerate(MUSCLES):
        ax_time, ax_cycle = axes[row]
        for leg, name in enumerate(LEGS):
            ax_time.plot(t, act[:, leg, row], color=LEG_COLORS[name], lw=1, label=f"{name} leg")
        ax_time.set_ylabel(f"{muscle} act [m]")
        if muscle in SANTUZ_MUSCLES:
            _cycle_panel(ax_cycle, human["percent"], human[muscle], human[f"{muscle}_sd"],
                         santuz_label)
        else:
            for i, (on, off) in enumerate(bursts[muscle]):
                ax_cycle.axvspan(on, off, color="0.8",
                                 label="Perry 1992 EMG on" if i == 0 else None)
        if len(cycle_times) >= 2:
            model, _ = _cycle_average(t, act[:, 0, row], np.asarray(cycle_times), percent)
            peak = model.max()
            ax_cycle.plot(percent, model / peak if peak > 0 else model,
                          color=LEG_COLORS["right"], label="model, right leg")
        elif row == 0:
            ax_cycle.set_title("no complete model gait cycle", fontsize="small")
        ax_cycle.set_ylim(0, 1.05)
        ax_cycle.set_ylabel(f"{muscle} [1 = peak]")
        ax_cycle.legend(fontsize="x-small", loc="upper right")
    axes[0, 0].legend(fontsize="small")
    axes[-1, 0].set_xlabel("time [s]")
    axes[-1, 1].set_xlabel("gait cycle [% from right heel strike]")
    fig.savefig(path, dpi=100)


AXIS_LABELS = {"f_pg": "f_PG [Hz]", "eta_pg": "eta_PG", "push_newtons": "push [N], forward +",
               "push_phase": "push onset [fraction of the cycle]"}
SUMMARY_UNITS = {"distance_m": "distance before the fall [m]", "speed_mps": "speed [m/s]",
                 "fall_time_s": "fall time [s]", "landings": "landings",
                 "max_abs_trunk_pitch_deg": "max |trunk pitch| [deg]",
                 "min_hip_height_m": "min hip height [m]"}


def sweep_map(result, path, metric: str = "distance_m") -> None:
    """Save a map of one summary field of a `sweep.SweepResult` over its grid.

    One axis: the metric per entry (bars; fallen members hatched). Two or more: a heat map
    over the first two axes, one panel per combination of the others (at most 12 panels);
    each cell is annotated with its value and, if it fell, `F` and the fall time. Members with
    status invalid (never run) are labelled "invalid" (a grey empty bar, a blank cell).
    """
    axes = result.axes
    if metric not in result.summary:
        raise ValueError(f"metric must be one of {', '.join(result.summary)}, got {metric!r}")
    label = SUMMARY_UNITS.get(metric, metric)
    values = result.grid(metric).astype(float)
    fell = result.grid("fell")
    fall = result.grid("fall_time_s")
    invalid = result.grid("status") == STATUS_INVALID
    title = (f"{result.settings.get('seconds', 0):g} s rollouts, "
             f"{result.settings.get('members', values.size)} members")
    if len(axes) == 1:
        fig = Figure(figsize=(max(5, 0.8 * len(axes[0]) + 2), 4), layout="constrained")
        ax = fig.add_subplot()
        x = np.arange(len(axes[0]))
        colors = ["0.6" if bad else "tab:red" if f else "tab:blue"
                  for f, bad in zip(fell, invalid, strict=True)]
        bars = ax.bar(x, np.nan_to_num(values), color=colors)
        for bar, f, ft, bad in zip(bars, fell, fall, invalid, strict=True):
            if bad:
                ax.annotate("invalid", (bar.get_x() + bar.get_width() / 2, 0), ha="center",
                            va="bottom", fontsize="x-small")
            if f:
                bar.set_hatch("//")
                ax.annotate(f"fell {ft:.2f} s", (bar.get_x() + bar.get_width() / 2,
                                                  bar.get_height()),
                            ha="center", va="bottom" if bar.get_height() >= 0 else "top",
                            fontsize="x-small")
        ax.set_xticks(x, axes[0].labels, rotation=30, ha="right")
        ax.set_xlabel(AXIS_LABELS.get(axes[0].name, axes[0].name))
        ax.set_ylabel(label)
        ax.axhline(0, color="0.3", lw=0.8)
        ax.set_title(f"{title}; red hatched: fell", fontsize="small")
        fig.savefig(path, dpi=100)
        return
    rest = [range(len(a)) for a in axes[2:]]
    panels = list(itertools.product(*rest))[:12]
    cols = min(3, len(panels))
    rows = -(-len(panels) // cols)
    a0, a1 = axes[0], axes[1]
    fig = Figure(figsize=(cols * max(4, 0.9 * len(a1) + 2), rows * max(3.2, 0.5 * len(a0) + 2)),
                 layout="constrained")
    grid_axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    finite = values[np.isfinite(values)]
    vmin, vmax = (finite.min(), finite.max()) if finite.size else (0.0, 1.0)
    image = None
    for ax, idx in zip(grid_axes, panels):
        at = (slice(None), slice(None), *idx)
        v, f, ft, bad = values[at], fell[at], fall[at], invalid[at]
        image = ax.imshow(v, origin="lower", aspect="auto", cmap="viridis", vmin=vmin,
                          vmax=vmax)
        for i in range(v.shape[0]):
            for j in range(v.shape[1]):
                text = ("invalid" if bad[i, j] else "nan" if not np.isfinite(v[i, j])
                        else f"{v[i, j]:.2f}")
                if f[i, j]:
                    text += f"\nF {ft[i, j]:.2f} s"
                ax.text(j, i, text, ha="center", va="center", fontsize="x-small",
                        color="w" if not np.isfinite(v[i, j]) or v[i, j] < (vmin + vmax) / 2
                        else "k")
        ax.set_xticks(range(len(a1)), a1.labels, rotation=30, ha="right")
        ax.set_yticks(range(len(a0)), a0.labels)
        ax.set_xlabel(AXIS_LABELS.get(a1.name, a1.name))
        ax.set_ylabel(AXIS_LABELS.get(a0.name, a0.name))
        if idx:
            ax.set_title(", ".join(f"{a.name} = {a.labels[i]}" for a, i in
                                   zip(axes[2:], idx, strict=True)), fontsize="small")
    for ax in grid_axes[len(panels):]:
        ax.set_visible(False)
    fig.colorbar(image, ax=grid_axes[:len(panels)].tolist(), label=label)
    fig.suptitle(f"{title}; F: fell at the time shown", fontsize="small")
    fig.savefig(path, dpi=100)
