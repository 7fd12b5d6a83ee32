"""Screen search candidates before the slow checks (notebook 2026-12-12-floquet.md, session
12): each knob file's set as `search_walk.export` writes it (or a parameter file as it is), one
30 s hard-mode walk (`assess_walk.walk_points`: issue 3's point 1 and 8 bounds), one line per
file; with `--radii`, also `floquet.section_radii` at `search_walk.RADIUS_SECTIONS` (F1's 12,
20, 30, 40; float32, the search's precision), a short Arnoldi run's stand-in for F1's ARPACK
multipliers.

  python docs/notes/screen_walks.py [--radii] KNOBS.npy|SET.json|NAME [...]
"""

import argparse
import pathlib
import sys

import jax

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "fitting"))
import assess_walk  # noqa: E402
import sbbw_jax  # noqa: E402
import search_walk  # noqa: E402


def loaded(path: str):
    """A shipped set's name or a parameter file as it is; a knob file's set as
    `search_walk.export` writes it (walking fields only)."""
    if not path.endswith(".npy"):
        return sbbw_jax.load_params(path)
    return search_walk.exported_params(search_walk.load_knobs(path))


@jax.jit
def _radii(params):
    return search_walk.floquet.section_radii(
        params, search_walk.floquet.stride_steps(search_walk.START), search_walk.RADIUS_SECTIONS,
        search_walk.RADIUS_KRYLOV)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--radii", action="store_true")
    parser.add_argument("paths", nargs="+")
    args = parser.parse_args(argv)
    print("file | fell | speed [m/s] | max pitch [deg] | hip [N m] | stride RMS [deg]"
          + (" | radii at " + "/".join(map(str, search_walk.RADIUS_SECTIONS))
             if args.radii else ""))
    for path in args.paths:
        params = loaded(path)
        w = assess_walk.walk_points(params)
        rms = w["stride_rms_change_deg"]
        line = (f"{path} | {w['fell']} | {w['speed_mps'] or 0:.3f} | "
                f"{w['max_abs_trunk_pitch_deg']:.2f} | {w['peak_joint_torque_nm']['hip']:.1f} | "
                f"{rms if rms is None else round(rms, 3)}")
        if args.radii:
            radii, status = jax.device_get(_radii(params))
            line += " | " + "/".join(f"{r:.3f}" for r in radii) + ("" if status == 0 else " (down)")
        print(line, flush=True)


if __name__ == "__main__":
    main()
