"""Rerun the chain from `reproduce_walk.py`'s end to the shipped `walk` and `walk_fow`, every step.

`fitting/reproduce_walk.py` reruns the search from `paper_params()` to the set shipped in
sessions 13-26 (`radius-r6`). `CHAIN` goes on from there, in the order the steps were run
(notebooks: calibration, sessions 27-28; emg, sessions 28-35; floquet, sessions 34-35):

- `walk`: the refits on Eq. 13's contact anchor (`follow_point`: r501, r511, r532), the standing
  schedule and pulse of r501, the launch of r511, and the export (`walk`);
- `walk_fow`: the FOW swing synergy's entries put on r532, its refinements (f1-f5, then GM's and
  IP's EMG weighted 4x: f8, f9), the landing searches on f8 and f9 (`fitting/search_landing.py`:
  land2 ... sr8, with the hand edits between them: a tonic level taken from the base, IP's and
  BFS's knobs appended at the base's values, the trunk PD's gains set from a grid), the
  midpoint of sr6 and sr8, the standing schedule of land6, the launches of bfs6, bfs11 and the
  midpoint, and the export of session 35's set (`walk_fow-s35`); then P10's segment
  (calibration notebook, sessions 41-43): push9's record (given: searched from `walk_fow-s35`
  in sessions 41-42, not rerun here), the screen's draw about it, the polish search pol1, its
  launch and the export (`walk_fow`).

Each step is the command that was run, with its seed, and writes `OUT/NAME.npy` (knobs) or
`OUT/NAME/walk.json` (a set) and, when it finishes, a marker `OUT/done/NAME.json` (its wall
time); a step with a marker is skipped, so a rerun after an interruption goes on from the last
finished step (an output file alone does not mean a finished step: searches write their
best point as they go). An interrupted step runs again, and its CMA-ES searches resume from
their checkpoints (`cma_stage.run`), losing at most the generation in flight; its marker then
holds the wall time of the run that finished it. `summary.json`, rewritten after
each step, gives each finished step's wall time, final cost and distance from the record it
reruns (`Step.record`); `cost_curves.png` plots every search's cost against wall time. A
rerun on another software stack finds a gait of the same kind, not the same bits (the
searches are chaotic; calibration notebook, session 8).
The steps' records are in `fitting/records`; `check_edits()` (a test) applies every hand edit to
its recorded inputs and compares with its recorded output.

Two steps are not quite what was run: r501 ran on a `search_walk.py` patched by hand with the
anchor rule before `--slip-anchor` existed (the same arithmetic), and sr8 was stopped after 21
generations (its `--generations 21`). The exports of r501 and r511 before their start-up searches
are inferred (the notebook gives only the searches), and r501's pulse search ran on a standing
schedule that no record holds (calibration notebook, session 35), so from there on the start-up
searches start elsewhere than their records did.

Usage: python fitting/reproduce_sets.py --out fitting/out/reproduce-sets [--scale 1.0]
  [--start KNOBS.npy] [--until NAME]
  (`--scale` multiplies every search's generations, 0.01 is a smoke run: 40 min; `--start` the
  radius-r6 knobs to start from, default its record, e.g. `reproduce_walk.py`'s
  OUT/radius-r6.npy; `--until walk` stops after `walk`'s export.) About 6 h on one core: the
  run of sessions 35-38 took 21986 s of steps (`fitting/records/2026-12-25-reproduce-sets-*`).
"""

import argparse
import dataclasses
import json
import os
import pathlib
import shutil
import subprocess
import sys
import time
from collections.abc import Callable

import jax
import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).parent))
import reproduce_walk  # noqa: E402
import sbbw_jax  # noqa: E402
import search_landing  # noqa: E402
import search_walk  # noqa: E402
from sbbw_jax import compile_cache  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent
RECORDS = "fitting/records/"
HELD = ("swing_phase", "swing_width")  # the FOW pulse's timing, held in every landing search


@dataclasses.dataclass(frozen=True)
class Step:
    """One step of `CHAIN`. `kind`: "given" (a record the chain starts from), "edit"
    (`edit(*inputs)`, knobs or sets of earlier steps, returns knobs), "refine"
    (`search_walk.py --refine`, or `script` with `args` before search_walk's), "landing"
    (`search_landing.py search`), "export_walk", "export_landing", "standing", "initiation"
    or "launch" (`docs/notes/launch_criterion_probes.py search`, then its pulse exported by
    `search_initiation.py`). In `args`, "@NAME" is step NAME's output."""

    name: str
    kind: str
    record: str  # the record this step reruns (fitting/records/...)
    args: tuple = ()
    inputs: tuple = ()
    edit: Callable | None = None
    script: tuple = ()

    @property
    def makes_set(self) -> bool:
        """Whether the step writes a set (`OUT/NAME/walk.json`) rather than knobs."""
        return self.kind in ("export_walk", "export_landing", "standing", "initiation", "launch")


def _walk_knob(name):
    return [k[0] for k in search_walk.KNOBS].index(name)


def _walk_unit(name, value):
    """`search_walk`'s unit-cube coordinate of knob `name` at `value`."""
    return float(search_walk.to_unit(np.full(len(search_walk.KNOBS), value))[_walk_knob(name)])


def _landing(knobs):
    return search_landing.Probe(knobs, hold=HELD)


def _landing_index(knobs, name):
    return [k[0] for k in _landing(knobs).knobs].index(name)


def _landing_unit(knobs, name, value):
    """`search_landing`'s unit-cube coordinate of knob `name` of knob set `knobs` at `value`."""
    probe, i = _landing(knobs), _landing_index(knobs, name)
    return (value - probe.lower[i]) / (probe.upper[i] - probe.lower[i])


# The hand edits between searches (emg notebook, sessions 28-33; floquet notebook, session 35).
def fow_entries(r532, fow_w5):
    """The FOW pulse's GM entry, centre and width of session 8's run 1 on r532's knobs."""
    u = search_walk.padded(r532)
    for name in ("swing_GM", *HELD):
        u[_walk_knob(name)] = search_walk.padded(fow_w5)[_walk_knob(name)]
    return u


def gm_013(f3):
    """GM's FOW entry 0.13 at centre 1.06 (a probe of f3: GM r 0.67-0.74 there)."""
    u = search_walk.padded(f3)
    u[_walk_knob("swing_GM")] = _walk_unit("swing_GM", 0.13)
    u[_walk_knob("swing_phase")] = _walk_unit("swing_phase", 1.06)
    return u


def base_tonic_ta(land2, f8):
    """land2 with the base's (f8's) tonic TA."""
    u = np.array(land2, dtype=float)
    i = _landing_index("heel", "tonic_TA")
    u[i] = _landing("heel").unit(f8)[i]
    return u


def _appended(u, knobs, base, **values):
    """`u` with the knobs of knob set `knobs` beyond its length appended at `base`'s values,
    or at `values` (name: value) for those named."""
    full = _landing(knobs).unit(base)
    for name, value in values.items():
        full[_landing_index(knobs, name)] = _landing_unit(knobs, name, value)
    return np.concatenate([u, full[len(u):]])


def ip_at_base(land7, f9):
    """land7 with IP's four knobs appended at f9's values."""
    return _appended(land7, "heel_ip", f9)


def bfs_start(land8, f9):
    """land8 with BFS's knee inhibition appended at 0.3 (printed 2) and its COM weight at f9's."""
    return _appended(land8, "heel_bfs", f9, rho_BFS=0.3)


def trunk_start(bfs11):
    """bfs11 with the trunk PD's gains appended at kp 0.006 m/rad, kd 0.003 m s/rad."""
    return np.concatenate([bfs11, [_landing_unit("heel_trunk", "trunk_kp", 0.006),
                                   _landing_unit("heel_trunk", "trunk_kd", 0.003)]])


def trunk_grid_point(tr2):
    """tr2 with the trunk PD at kp 0.007 m/rad, kd 0.0029 m s/rad (a grid where the slow
    variant walks at 16 of 18 neighbours; emg notebook, session 33)."""
    u = np.array(tr2, dtype=float)
    for name, value in (("trunk_kp", 0.007), ("trunk_kd", 0.0029)):
        u[_landing_index("heel_trunk", name)] = _landing_unit("heel_trunk", name, value)
    return u


def midpoint(a, b):
    """The unit-cube midpoint (floquet notebook, session 35)."""
    return 0.5 * np.asarray(a) + 0.5 * np.asarray(b)


def screen_draw(push9):
    """The 28th point of the screen about push9 (calibration notebook, session 43:
    `docs/notes/push_line_probe.py random push9 0.01 96 2 DIR`, `search_landing.screen_points`)."""
    return search_landing.screen_points(push9, 0.01, 96, 2)[28]


def _r(name):
    return RECORDS + name


AW = ("--slip-anchor", "follow_point", "--cost", "humanlike", "--seconds", "20",
      "--lesion-weight", "5", "--pitch-weight", "50", "--hold",
      "swing_GM,swing_phase,swing_width,W_5_0")
FW = ("--slip-anchor", "follow_point", "--cost", "humanlike_emg", "--seconds", "20",
      "--robust", "0.002", "--lesion-weight", "5", "--pitch-weight", "50", "--slow-weight", "5")
EMG_PROBE = ("docs/notes/emg_weight_probe.py", "10")
L6 = ("--knobs", "heel", "--hold", ",".join(HELD), "--seconds", "16", "--flat-weight", "5",
      "--biphasic-weight", "5", "--smooth-weight", "5", "--lesion-weight", "10", "--robust",
      "0.002", "--grf-limit", "1.35", "--torque-weight", "5")
BFS = (*L6, "--knobs", "heel_bfs", "--emg-weight", "10", "--emg-muscles", "GM,SO,IP,BFS",
       "--params", "@f9-set", "--slow-weight", "10", "--generations", "30")
BFS20 = (*BFS, "--seconds", "20", "--grf-limit", "1.3", "--sigma", "0.015")
LS = ("--knobs", "heel_trunk", "--hold", ",".join(HELD), "--seconds", "20", "--flat-weight", "5",
      "--biphasic-weight", "5", "--smooth-weight", "5", "--lesion-weight", "10",
      "--slow-weight", "10", "--robust", "0.002", "--grf-limit", "1.3", "--torque-weight", "5",
      "--emg-weight", "10", "--emg-muscles", "GM,SO,IP,BFS", "--radius-weight", "100",
      "--params", "@f9-set", "--sigma", "0.015", "--generations", "30")
SR6 = (*LS, "--slow-radius-weight", "10", "--grf-limit", "1.42", "--grf-weight", "200",
       "--sigma", "0.01")
SLOW_GAINS = ",".join(f"cerebellum.{path}*{scale}" for path in ("gk[0]", "reference[0]", "gk[1]")
                      for scale in ("0.99", "1.01"))
POLISH = ("--knobs", "heel_loops", "--hold", ",".join(HELD), "--seconds", "20",
          "--flat-weight", "5", "--biphasic-weight", "5", "--smooth-weight", "5",
          "--lesion-weight", "10", "--slow-weight", "40", "--slow-seconds", "20", "--robust",
          "0.002", "--robust-slow-gains", SLOW_GAINS, "--torque-weight", "10", "--emg-weight",
          "10", "--emg-muscles", "GM,SO,IP,BFS", "--radius-weight", "100",
          "--slow-radius-weight", "10", "--grf-limit", "1.42", "--grf-weight", "200",
          "--push-weight", "30", "--sigma", "0.002", "--seed", "4321", "--generations", "20")


def _export_landing(name, knobs, probe, base, start_up, record):
    return Step(name, "export_landing", record,
                (f"@{knobs}", "--knobs", probe, "--hold", ",".join(HELD), "--params", f"@{base}",
                 *(("--start-from", f"@{start_up}") if start_up else ())))


CHAIN = (
    # walk: calibration notebook, sessions 27-28
    Step("radius-r6", "given", _r("2026-12-20-radius-r6.npy")),
    Step("r501", "refine", _r("2026-12-23-follow-point-r501-notshipped.npy"),
         (*AW, "--refine", "@radius-r6", "--sigma3", "0.04", "--seed3", "501", "--stage3", "150")),
    Step("r501-set", "export_walk", "", ("@r501",)),
    Step("r501-standing", "standing", _r("2026-12-23-follow-point-r501-standing-stageB.npy"),
         ("@r501-set",)),
    Step("r501-init", "initiation", _r("2026-12-23-follow-point-r501-init-notshipped.json"),
         ("@r501-standing",)),
    Step("r511", "refine", _r("2026-12-23-follow-point-r511.npy"),
         (*AW, "--keep-weight", "3", "--refine", "@r501", "--sigma3", "0.02", "--seed3", "511",
          "--stage3", "60")),
    Step("r511-set", "export_walk", "", ("@r511", "--start-from", "@r501-init")),
    Step("r511-launch", "launch", _r("2026-12-23-follow-point-r511-launch.json"),
         ("@r511-set", "100", "10", "5", "11")),
    Step("r532", "refine", _r("2026-12-24-follow-point-r532.npy"),
         (*AW, "--keep-weight", "3", "--radius-weight", "100", "--regularity-weight", "10",
          "--refine", "@r511", "--sigma3", "0.005", "--seed3", "532", "--stage3", "15")),
    Step("walk", "export_walk", "sbbw_jax/data/params/walk.json",
         ("@r532", "--start-from", "@r511-launch")),
    # walk_fow: emg notebook, sessions 28-33
    Step("fow-w5", "given", _r("2026-12-12-emg-fow-w5.npy")),
    Step("fow-start", "edit", _r("2026-12-24-fow-follow-point-start.npy"),
         inputs=("r532", "fow-w5"), edit=fow_entries),
    Step("f1", "refine", _r("2026-12-24-fow-follow-point-r1-notshipped.npy"),
         ("--refine", "@fow-start", *FW[:-2], "--stage3", "45", "--sigma3", "0.03",
          "--seed3", "281")),
    Step("f2", "refine", _r("2026-12-24-fow-follow-point-r2-notshipped.npy"),
         ("--refine", "@f1", *FW[:-2], "--stage3", "70", "--sigma3", "0.03", "--seed3", "282")),
    Step("f3", "refine", _r("2026-12-24-fow-follow-point-r3-notshipped.npy"),
         ("--refine", "@f2", *FW, "--stage3", "60", "--sigma3", "0.03", "--seed3", "283")),
    Step("f3-gm13", "edit", _r("2026-12-24-fow-follow-point-r3-gm13-start.npy"),
         inputs=("f3",), edit=gm_013),
    Step("f5", "refine", _r("2026-12-24-fow-follow-point-r5.npy"),
         ("--refine", "@f3-gm13", *FW, "--stage3", "50", "--sigma3", "0.02", "--seed3", "285")),
    Step("f5-set", "export_walk", "", ("@f5", "--start-from", "@r511-launch")),
    Step("f5-standing", "standing", _r("2026-12-24-fow-follow-point-standing.json"),
         ("@f5-set",)),
    Step("f8", "refine", _r("2026-12-24-fow-gm4-f8.npy"),
         ("--refine", "@f5", *FW, "--stage3", "45", "--sigma3", "0.02", "--seed3", "291"),
         script=(*EMG_PROBE, "muscles=GM,GM,GM,GM,SO,BFS,IP")),
    Step("f8-set", "export_walk", _r("2026-12-24-fow-gm4-f8.json"),
         ("@f8", "--start-from", "@f5-standing")),
    Step("f9", "refine", _r("2026-12-24-fow-gm4-ip4-f9.npy"),
         ("--refine", "@f8", *FW, "--stage3", "45", "--sigma3", "0.02", "--seed3", "297"),
         script=(*EMG_PROBE, "muscles=GM,GM,GM,GM,IP,IP,IP,IP,SO")),
    Step("f9-set", "export_walk", _r("2026-12-24-fow-gm4-ip4-f9.json"),
         ("@f9", "--start-from", "@f5-standing")),
    Step("land2", "landing", _r("2026-12-24-fow-landing-land2-notshipped.npy"),
         (*L6, "--params", "@f8-set", "--generations", "40", "--sigma", "0.1", "--seed", "292")),
    Step("land6-start", "edit", _r("2026-12-24-fow-landing-land6-start.npy"),
         inputs=("land2", "f8-set"), edit=base_tonic_ta),
    Step("land6", "landing", _r("2026-12-24-fow-landing-land6-notshipped.npy"),
         (*L6, "--params", "@f8-set", "--slow-weight", "10", "--start", "@land6-start",
          "--generations", "30", "--sigma", "0.03", "--seed", "296")),
    _export_landing("land6-set", "land6", "heel", "f8-set", None, ""),
    Step("land6-standing", "standing", _r("2026-12-24-fow-landing-standing.json"),
         ("@land6-set",)),
    Step("land7", "landing", _r("2026-12-24-fow-landing-land7-notshipped.npy"),
         (*L6, "--params", "@f9-set", "--slow-weight", "10", "--start", "@land6",
          "--generations", "30", "--sigma", "0.03", "--seed", "297")),
    Step("land8-start", "edit", _r("2026-12-24-fow-landing-land8-start.npy"),
         inputs=("land7", "f9-set"), edit=ip_at_base),
    Step("land8", "landing", _r("2026-12-24-fow-landing-land8-notshipped.npy"),
         (*L6, "--knobs", "heel_ip", "--emg-weight", "10", "--params", "@f9-set",
          "--slow-weight", "10", "--start", "@land8-start", "--generations", "30", "--sigma",
          "0.015", "--seed", "304")),
    Step("bfs-start", "edit", _r("2026-12-24-fow-landing-bfs-start.npy"),
         inputs=("land8", "f9-set"), edit=bfs_start),
    Step("bfs2", "landing", _r("2026-12-24-fow-landing-bfs2.npy"),
         (*BFS, "--start", "@bfs-start", "--sigma", "0.03", "--seed", "312")),
    Step("bfs3", "landing", _r("2026-12-24-fow-landing-bfs3.npy"),
         (*BFS, "--seconds", "20", "--start", "@bfs2", "--sigma", "0.015", "--seed", "313")),
    Step("bfs6", "landing", _r("2026-12-24-fow-landing-bfs6-notshipped.npy"),
         (*BFS20, "--start", "@bfs3", "--seed", "316")),
    _export_landing("bfs6-set", "bfs6", "heel_bfs", "f9-set", "land6-standing", ""),
    Step("bfs6-launch", "launch", _r("2026-12-24-fow-bfs6-launch-standing.json"),
         ("@bfs6-set", "100", "20", "5", "41")),
    Step("bfs11", "landing", _r("2026-12-24-fow-landing-bfs11.npy"),
         (*BFS20, "--radius-weight", "100", "--start", "@bfs6", "--seed", "311")),
    _export_landing("bfs11-set", "bfs11", "heel_bfs", "f9-set", "bfs6-launch", ""),
    Step("bfs11-launch", "launch", _r("2026-12-24-fow-bfs11-launch-standing.json"),
         ("@bfs11-set", "100", "40", "5", "53")),
    Step("tr2-start", "edit", _r("2026-12-24-fow-landing-tr2-start.npy"),
         inputs=("bfs11",), edit=trunk_start),
    Step("tr2", "landing", _r("2026-12-24-fow-landing-tr2.npy"),
         (*LS, "--start", "@tr2-start", "--seed", "402")),
    Step("tr2g1", "edit", _r("2026-12-24-fow-landing-tr2g1.npy"),
         inputs=("tr2",), edit=trunk_grid_point),
    # floquet notebook, sessions 34-35
    Step("sr2", "landing", _r("2026-12-24-fow-landing-sr2-notshipped.npy"),
         (*LS, "--start", "@tr2g1", "--slow-radius-weight", "10", "--seed", "412")),
    Step("sr3", "landing", _r("2026-12-24-fow-landing-sr3-notshipped.npy"),
         (*LS, "--start", "@sr2", "--slow-radius-weight", "10", "--grf-weight", "60",
          "--sigma", "0.01", "--seed", "421")),
    Step("sr6", "landing", _r("2026-12-24-fow-landing-sr6-notshipped.npy"),
         (*SR6, "--start", "@sr3", "--seed", "432")),
    Step("sr8", "landing", _r("2026-12-24-fow-landing-sr8-notshipped.npy"),
         (*SR6, "--speed-weight", "30", "--speed-tolerance", "0.03", "--start", "@sr6",
          "--seed", "442", "--generations", "21")),
    Step("mid", "edit", _r("2026-12-24-fow-landing-sr6-sr8-mid.npy"), inputs=("sr6", "sr8"),
         edit=midpoint),
    _export_landing("mid-set", "mid", "heel_trunk", "f9-set", "bfs11-launch", ""),
    Step("mid-launch", "launch", _r("2026-12-24-fow-mid-launch-standing.json"),
         ("@mid-set", "100", "40", "5", "58")),
    _export_landing("walk_fow-s35", "mid", "heel_trunk", "f9-set", "mid-launch",
                    _r("2026-12-25-walk-fow-s35.json")),
    # calibration notebook, sessions 41-43: P10's pushes. push9 came from walk_fow-s35 through
    # push3, push4, push6 and push7 (sessions 41-42, their objectives in the notebook); the
    # chain takes its record as given.
    Step("push9", "given", _r("2026-12-25-fow-push9-notshipped.npy")),
    Step("screen28", "edit", _r("2026-12-25-fow-screen28.npy"), inputs=("push9",),
         edit=screen_draw),
    Step("pol1", "landing", _r("2026-12-25-fow-pol1.npy"),
         (*POLISH, "--params", "@walk_fow-s35", "--start", "@screen28")),
    _export_landing("pol1-set", "pol1", "heel_loops", "walk_fow-s35", "mid-launch", ""),
    Step("pol1-launch", "launch", _r("2026-12-25-fow-pol1-launch-standing.json"),
         ("@pol1-set", "100", "40", "5", "58")),
    _export_landing("walk_fow", "pol1", "heel_loops", "walk_fow-s35", "pol1-launch",
                    "sbbw_jax/data/params/walk_fow.json"),
)
STEPS = {step.name: step for step in CHAIN}


def output(out: pathlib.Path, name: str) -> pathlib.Path:
    """Where step `name` writes: `OUT/NAME.npy` (knobs) or `OUT/NAME/walk.json` (a set)."""
    return out / name / "walk.json" if STEPS[name].makes_set else out / f"{name}.npy"


def _load(path: pathlib.Path):
    return sbbw_jax.load_params(str(path)) if path.suffix == ".json" else np.load(path)


def check_edits():
    """Each hand edit applied to its inputs' records, against its own record: {name: max abs
    unit-cube difference}."""
    out = {}
    for step in CHAIN:
        if step.kind == "edit":
            inputs = [_load(ROOT / STEPS[name].record) for name in step.inputs]
            out[step.name] = float(np.max(np.abs(step.edit(*inputs)
                                                 - np.load(ROOT / step.record))))
    return out


def _input(out: pathlib.Path, name: str, start: pathlib.Path) -> pathlib.Path:
    """Step `name`'s output in this run; a "given" step's is its record (`start` for
    radius-r6)."""
    if STEPS[name].kind != "given":
        return output(out, name)
    return start if name == "radius-r6" else ROOT / STEPS[name].record


def _scaled_generations(step: Step, scale: float) -> tuple:
    """`step.args` with its generation count multiplied by `scale` (at least 1)."""
    args = list(step.args)
    flag = {"refine": "--stage3", "landing": "--generations"}.get(step.kind)
    if step.kind == "launch":
        args[1] = str(max(1, round(int(args[1]) * scale)))
    elif flag:
        i = len(args) - 1 - args[::-1].index(flag)  # the last one counts (argparse)
        args[i + 1] = str(max(1, round(int(args[i + 1]) * scale)))
    return tuple(args)


def command_lines(step: Step, out: pathlib.Path, scale: float, start: pathlib.Path):
    """The command lines (argv lists, from the repository root) that run `step`."""
    args = [str(_input(out, a[1:], start)) if a.startswith("@") else a
            for a in _scaled_generations(step, scale)]
    target, py = out / step.name, sys.executable
    if step.kind == "refine":
        script = list(step.script) or ["fitting/search_walk.py"]
        return [[py, *script, *args, "--out", str(target)]]
    if step.kind == "landing":
        return [[py, "fitting/search_landing.py", "search", str(output(out, step.name)), *args]]
    if step.kind == "export_walk":
        return [[py, "fitting/search_walk.py", "--export", args[0], "--slip-anchor",
                 "follow_point", *args[1:], "--out", str(target)]]
    if step.kind == "export_landing":
        return [[py, "fitting/search_landing.py", "export", *args, "--out", str(target)]]
    if step.kind in ("standing", "initiation"):
        return [[py, f"fitting/search_{step.kind}.py", "--params", args[0], "--out", str(target),
                 "--scale", str(scale)]]
    if step.kind == "launch":
        searched = out / f"{step.name}-search"
        return [[py, "docs/notes/launch_criterion_probes.py", "search", args[0], str(searched),
                 *args[1:]],
                [py, "fitting/search_initiation.py", "--params", args[0], "--export",
                 str(searched / "stageD.npy"), "--out", str(target)]]
    raise ValueError(f"step {step.name}: no command for kind {step.kind!r}")


def run_step(step: Step, out: pathlib.Path, scale: float, start: pathlib.Path):
    """Run one step (its log in `OUT/logs/NAME.log`)."""
    if step.kind == "edit":
        inputs = [_load(_input(out, name, start)) for name in step.inputs]
        np.save(output(out, step.name), step.edit(*inputs))
        return
    env = {**os.environ, "JAX_ENABLE_X64": "0"}  # the package's float32, as the records
    with open(out / "logs" / f"{step.name}.log", "w") as log:
        for argv in command_lines(step, out, scale, start):
            print(" ".join(argv), file=log, flush=True)
            subprocess.run(argv, check=True, cwd=ROOT, env=env, stdout=log,
                           stderr=subprocess.STDOUT)
    if step.kind == "refine":  # search_walk --refine writes OUT/NAME/COST.npy
        cost = step.args[step.args.index("--cost") + 1]
        for suffix in (".npy", ".history.json"):
            shutil.copy(out / step.name / f"{cost}{suffix}", out / f"{step.name}{suffix}")


def distance(step: Step, out: pathlib.Path) -> dict:
    """The step's output against its record: unit-cube distance (knobs; a standing search's
    stage knobs where its record is those), or for a set the number of its parameter arrays
    that differ, the largest relative difference of a value and whether the files are the
    same bytes."""
    if not step.record:
        return {}
    mine, theirs = output(out, step.name), ROOT / step.record
    if step.makes_set and theirs.suffix == ".json":
        a, b = (jax.tree_util.tree_leaves(sbbw_jax.load_params(str(p))) for p in (mine, theirs))
        rel = [np.max(np.abs(np.asarray(x, float) - np.asarray(y, float))
                      / np.maximum(np.abs(np.asarray(y, float)), 1e-12)) for x, y in zip(a, b)]
        return {"record": step.record, "same_bytes": mine.read_bytes() == theirs.read_bytes(),
                "arrays_differing": int(np.sum(np.asarray(rel) > 0)),
                "max_rel_difference": float(max(rel))}
    if step.kind == "standing" and theirs.suffix == ".npy":  # the record is a stage's knobs
        mine = out / step.name / f"{theirs.stem.rsplit('-', 1)[1]}.npy"
    elif theirs.suffix != ".npy" or step.makes_set:
        return {"record": step.record}
    a, b = np.load(mine), np.load(theirs)
    return {"record": step.record, "max_abs_unit": float(np.max(np.abs(a - b))),
            "rms_unit": float(np.sqrt(np.mean((a - b) ** 2)))}


def histories(step: Step, out: pathlib.Path) -> dict:
    """{label: cost history} of the searches the step ran."""
    if step.kind in ("refine", "landing"):
        paths = [out / f"{step.name}.history.json"]
    elif step.kind in ("standing", "initiation"):
        paths = sorted((out / step.name).glob("*.history.json"))
    elif step.kind == "launch":
        paths = sorted((out / f"{step.name}-search").glob("*.history.json"))
    else:
        paths = []
    return {f"{step.name}-{p.name.split('.')[0]}" if len(paths) > 1 else step.name:
            json.loads(p.read_text()) for p in paths if p.exists()}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="fitting/out/reproduce-sets")
    parser.add_argument("--scale", type=float, default=1.0,
                        help="multiplies every search's generations (0 < scale <= 1)")
    parser.add_argument("--start", default=str(ROOT / STEPS["radius-r6"].record),
                        metavar="KNOBS.npy", help="the radius-r6 knobs the chain starts from")
    parser.add_argument("--until", choices=[s.name for s in CHAIN], default=CHAIN[-1].name)
    args = parser.parse_args(argv)
    if not 0 < args.scale <= 1:
        parser.error(f"--scale must be in (0, 1], got {args.scale}")
    compile_cache.enable()
    out = pathlib.Path(args.out).resolve()
    (out / "logs").mkdir(parents=True, exist_ok=True)
    start, summary, curves, t0 = pathlib.Path(args.start).resolve(), [], {}, time.time()

    def write_summary(finished: bool) -> dict:
        """`summary.json`, rewritten after every step: a chain that spans sessions can be
        read while it runs."""
        result = {"finished": finished, "total_wall_s": round(sum(s["wall_s"] for s in summary), 1),
                  "this_run_wall_s": round(time.time() - t0, 1), "scale": args.scale,
                  "start": str(start), "steps": summary}
        (out / "summary.json").write_text(json.dumps(result, indent=1))
        return result

    for step in CHAIN[1:CHAIN.index(STEPS[args.until]) + 1]:
        if step.kind == "given":
            continue
        wall = reproduce_walk.once(out, step.name,
                                   lambda: run_step(step, out, args.scale, start))
        found = histories(step, out)
        curves.update(found)
        summary.append({"step": step.name, "kind": step.kind, "wall_s": wall,
                        **({"final_cost": [h[-1]["best"] for h in found.values()]}
                           if found else {}),
                        **distance(step, out)})
        print(f"{step.name}: {summary[-1]['wall_s']:.0f} s", file=sys.stderr, flush=True)
        write_summary(finished=False)
    if curves:
        reproduce_walk.plot_curves(out, curves)
    print(json.dumps(write_summary(finished=True), indent=1))


if __name__ == "__main__":
    main()
