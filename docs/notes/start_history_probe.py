"""Probe for the calibration notebook (session 41): the walking start with the cortical and
motor delay lines filled with the controller's own t = 0 command (as the sensory line is filled
with the t = 0 sample), instead of zeros, optionally with the body lowered by SINK [mm] as in
`start_sink_probe.py`; 30 s hard walks: the whole run's peak vertical GRF, when and where, the
GRF after 2 s, and each landing's peak in the first 4 s.

Usage: python docs/notes/start_history_probe.py SET zeros|held SINK_MM [SINK_MM ...]
"""
import importlib
import pathlib
import sys

import equinox as eqx

import sbbw_jax
from sbbw_jax import state as st
from sbbw_jax.delays import delay_line

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import start_sink_probe as sink_probe  # noqa: E402

step = importlib.import_module("sbbw_jax.step")  # the module (sbbw_jax.step is the function)


def held_start(params, start: st.ModelState) -> st.ModelState:
    """`start` with the cortical and motor lines holding the t = 0 command for all past taps."""
    q, qd = start.plant.q, start.plant.qd
    _, _, tactile = step._sense(params, q, qd, start.contact.anchor)
    (_, cortical, motor), *_ = step._neural(sbbw_jax.standing.at(params, start.t, start.initiation),
                                            start, q, tactile)
    n = params.config.n_taps
    return eqx.tree_at(lambda s: (s.cortical, s.motor), start,
                       (delay_line(n, cortical), delay_line(n, motor)))


def main(name: str, history: str, sinks_mm: list[float]) -> None:
    st._place_on_ground = sink_probe._lowered
    params = sbbw_jax.load_params(name)
    for sink in sinks_mm:
        sink_probe.SINK[0] = sink * 1e-3
        start = st._initial_state.__wrapped__(params, "walking")  # uncompiled: traced afresh
        if history == "held":
            start = held_start(params, start)
        sink_probe.report(f"{history} sink {sink:5.1f} mm", params, start)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], [float(x) for x in sys.argv[3:]])
