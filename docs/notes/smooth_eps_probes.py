"""Session 22's probes of point 7: which smoothing width the shipped gait tolerates (calibration
notebook, session 22).

- `scan SET`: 10 s walks of SET (default `walk`) in hard mode and in smooth mode at eps 0.3 to
  10 (`analysis.smooth`), with the smooth speed's difference from the hard one.
- `where KIND MODULE EPS [SET]`: one kind of width (`length`, `angle`, `force`, `pulse`,
  `velocity`, `time`; `params.Smoothing`) at EPS inside one module of `sbbw_jax` only (the
  `_numerics` thresholds that module calls with that width), every other width at eps 0.3; a
  10 s smooth walk. A probe, not an API: it replaces the module's `nx` with a shim.

Usage: python docs/notes/smooth_eps_probes.py scan walk | where angle reflex 10
"""

import importlib
import sys
import types

from sbbw_jax import _numerics, analysis
from sbbw_jax import params as params_module

SCALES = {"length": 1e-3, "angle": 1e-2, "force": 1.0, "pulse": 1e-2, "velocity": 1e-2,
          "time": 1e-3}
BASE_EPS = 0.3


def _walk(params):
    _, m = analysis.walk(params, 10.0)
    return m


def scan(set_name="walk"):
    params, _ = analysis.resolve_params(set_name)
    hard = _walk(params)
    print(f"{set_name} hard: {hard['speed_mps']:.4f} m/s, fell {hard['fell']}")
    for eps in (0.3, 0.5, 1.0, 1.5, 2.0, 3.0, 5.0, 7.0, 10.0):
        m = _walk(analysis.smooth(params, eps))
        rel = "" if m["fell"] else f", {m['speed_mps'] / hard['speed_mps'] - 1:+.2%}"
        print(f"eps {eps:4.1f}: fell {m['fell']} at {m['fall_time_s']}, speed {m['speed_mps']}"
              f"{rel}", flush=True)


def where(kind, module, eps, set_name="walk"):
    eps = float(eps)
    scale = SCALES[kind]
    marks = []  # every width of this kind handed out: each use's own object

    def width(self):
        marks.append(BASE_EPS * scale * (self.eps / self.eps))
        return marks[-1]

    setattr(params_module.Smoothing, kind, property(width))

    def scaled(w):
        return w * (eps / BASE_EPS) if any(w is m for m in marks) else w

    shim = types.SimpleNamespace(**{k: getattr(_numerics, k) for k in dir(_numerics)
                                    if not k.startswith("__")})
    shim.step = lambda x, w, hard: _numerics.step(x, scaled(w), hard)
    shim.relu = lambda x, w, hard: _numerics.relu(x, scaled(w), hard)
    shim.sign = lambda x, w, hard: _numerics.sign(x, scaled(w), hard)
    shim.minimum = lambda x, b, w, hard: _numerics.minimum(x, b, scaled(w), hard)
    importlib.import_module(f"sbbw_jax.{module}").nx = shim
    params, _ = analysis.resolve_params(set_name)
    m = _walk(analysis.smooth(params, BASE_EPS))
    print(f"{set_name}: {kind} at eps {eps:g} in {module} only: fell {m['fell']} at "
          f"{m['fall_time_s']}, speed {m['speed_mps']}")


if __name__ == "__main__":
    {"scan": scan, "where": where}[sys.argv[1]](*sys.argv[2:])
