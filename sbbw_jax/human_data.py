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


SANTUZ_2020 = "data/santuz2020/santuz_15subj_emg_mean_sd_200pts.csv"
PERRY_1992 = "data/perry1992/perry1992_emg_onoff_percent_gait_cycle.csv"

# Model muscle -> Santuz et al. (2020) muscles averaged (data/README.md's suggested mapping).
SANTUZ_MUSCLES = {
    "GM": ("gluteus_maximus",),
    "VA": ("vastus_medialis", "vastus_lateralis"),
    "TA": ("tibialis_anterior",),
    "SO": ("soleus",),
    "RF": ("rectus_femoris",),
    "BFL": ("biceps_femoris",),
    "GC": ("gastrocnemius_medialis", "gastrocnemius_lateralis"),
}
# Model muscle -> Perry (1992) muscle, for the two that surface EMG cannot reach.
PERRY_MUSCLES = {"IP": "IL", "BFS": "BFSH"}


def winter_grf() -> dict[str, np.ndarray]:
    """Winter (1991) right-foot ground reaction force over one stride [body weights].

    **Returns:** `percent` (50,) [% of the cycle from right heel strike, 0-98], `horizontal`,
    `horizontal_sd`, `vertical`, `vertical_sd` (forward and up positive). The SDs have a floor
    of 0.05 BW in the source table (see `data/README.md`).
    """
    table = read_table(WINTER_1991)
    return {"percent": table["gait_cycle_percent"],
            "horizontal": table["GRF_x_r_BW"], "horizontal_sd": table["GRF_x_r_sd_BW"],
            "vertical": table["GRF_y_r_BW"], "vertical_sd": table["GRF_y_r_sd_BW"]}


def santuz_emg(stance_fraction: float = 0.637) -> dict[str, np.ndarray]:
    """Santuz et al. (2020) EMG envelopes of 15 adults mapped to % of the gait cycle.

    The table's points 1-100 are stance and 101-200 swing, each time-normalized separately;
    they are placed at `stance_fraction` (pass the model's own stance fraction to compare a
    model cycle). Each subject's envelope is scaled to its maximum.

    **Returns:** `percent` (200,) [% of the cycle from heel strike] and, for each model muscle
    of `SANTUZ_MUSCLES`, `<muscle>` (mean) and `<muscle>_sd` (the mean of the SDs where two
    human muscles are averaged).
    """
    if not 0 < stance_fraction < 1:
        raise ValueError(f"stance_fraction must be in (0, 1), got {stance_fraction}")
    with resources.files("sbbw_jax").joinpath(SANTUZ_2020).open(newline="") as f:
        rows = list(csv.DictReader(f))
    table = {name: np.array([float(row[name]) for row in rows]) for name in rows[0]
             if name != "phase"}
    point = table["point_1to200"]
    stance = point <= 100
    percent = np.where(stance, (point - 1) / 100 * stance_fraction,
                       stance_fraction + (point - 101) / 99 * (1 - stance_fraction)) * 100
    out = {"percent": percent}
    for muscle, names in SANTUZ_MUSCLES.items():
        out[muscle] = np.mean([table[f"{n}_mean"] for n in names], axis=0)
        out[f"{muscle}_sd"] = np.mean([table[f"{n}_sd"] for n in names], axis=0)
    return out


def perry_bursts(include_alternates: bool = False) -> dict[str, list[tuple[float, float]]]:
    """Perry (1992) EMG on/off bursts [% of the gait cycle from heel strike] per model muscle
    of `PERRY_MUSCLES` (IP <- iliacus, BFS <- biceps femoris short head)."""
    with resources.files("sbbw_jax").joinpath(PERRY_1992).open(newline="") as f:
        rows = list(csv.DictReader(f))
    return {muscle: [(float(r["on_pct"]), float(r["off_pct"])) for r in rows
                     if r["muscle"] == name and (include_alternates or r["is_alternate"] == "0")]
            for muscle, name in PERRY_MUSCLES.items()}
