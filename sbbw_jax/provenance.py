"""Provenance of a result file: package versions, precision and platform.

`provenance()` is written into every result file (`sbbw walk`'s metrics.json, `sbbw sweep`'s
sweep.json, fit checkpoints and logs, experiment outputs), so a number can be traced to the
code and numerics that produced it.
"""

import platform
import sys
from importlib.metadata import PackageNotFoundError, version


def _version(name: str) -> str | None:
    try:
        return version(name)
    except PackageNotFoundError:
        return None


def provenance() -> dict:
    """Versions and numerics settings of this process, as a JSON-ready dict.

    **Returns:** `sbbw_jax`, `jax`, `jaxlib`, `equinox`, `numpy` (versions; None if not
    installed), `python`, `x64` (whether `jax_enable_x64` is on, i.e. float64 results),
    `backend` (JAX's default platform, e.g. "cpu", "gpu"), `device` (its device kind) and
    `platform` (OS and machine).
    """
    import jax

    device = jax.devices()[0]
    return {
        "sbbw_jax": _version("sbbw_jax"),
        "jax": jax.__version__,
        "jaxlib": _version("jaxlib"),
        "equinox": _version("equinox"),
        "numpy": _version("numpy"),
        "python": sys.version.split()[0],
        "x64": bool(jax.config.jax_enable_x64),
        "backend": jax.default_backend(),
        "device": getattr(device, "device_kind", str(device)),
        "platform": f"{platform.system()} {platform.machine()}",
    }
