"""Human walking reference data shipped in `sbbw_jax/data/` (see `data/README.md`).

Joint angles: Winter DA (1991) *The biomechanics and motor control of human gait: normal,
elderly and pathological*, Waterloo Biomechanics; normative adult gait at 1.325 m/s, stride
1.14 s, as redistributed in the BioMAC-Sim-Toolbox (mad-lab-fau, `Winter_normal.mat`,
Apache-2.0). Cite Winter (1991) wherever a figure or a cost uses these values.
"""

import csv
from importlib import resources

import numpy as np

from .constants import JOINTS

WINTER_1991 = "data/winter1991/winter_normal_gait2d.csv"


def read_table(resource: str) -> dict[str, np.ndarray]:
    """A numeric CSV file shipped in the package as column name -> float array."""
    with resources.files("sbbw_jax").joinpath(resource).open(newline="") as f:
        rows = list(csv.DictReader(f))
    return {name: np.array([float(row[name]) for row in rows]) for name in rows[0]}


def winter_joint_angles() -> dict[str, np.ndarray]:
    """Winter (1991) right-leg sagittal joint angles over one stride, in this package's convention.

    **Returns:** `percent` (50,) [% of the gait cycle from right heel strike, 0-98] and, per
    joint (`ankle`, `knee`, `hip`), `<joint>_deg` (mean) and `<joint>_sd_deg` (SD) [deg], with
    ankle dorsiflexion, knee flexion and hip flexion positive (Winter's knee is negated).
    """
    table = read_table(WINTER_1991)
    columns = {"ankle": "ankle_angle_r", "knee": "knee_angle_r", "hip": "hip_flexion_r"}
    sign = {"ankle": 1.0, "knee": -1.0, "hip": 1.0}
    out = {"percent": table["gait_cycle_percent"]}
    for joint in JOINTS:
        out[f"{joint}_deg"] = sign[joint] * table[f"{columns[joint]}_deg"]
        out[f"{joint}_sd_deg"] = table[f"{columns[joint]}_sd_deg"]
    return out
