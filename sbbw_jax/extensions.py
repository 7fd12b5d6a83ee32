"""Optional pathways named by the paper's discussion (Sect. 5), off in `paper_params()`.

Both add to the alpha-motoneuron command u_alpha (2 legs, 9 muscles) [m]; with the printed
(zero) gains they add exactly zero. See `params.ExtensionParams` and docs/model.md.
"""

from jaxtyping import Array, Float

from .params import ExtensionParams, PatternGeneratorParams, Smoothing
from .pattern_generator import pulse


def trunk_to_stance_hip(ext: ExtensionParams, pitch, pitch_rate,
                        stance: Float[Array, "2"]) -> Float[Array, "2 9"]:
    """Short-latency trunk-pitch PD to the stance leg: stance * (k_p (pitch - ref) + k_d
    pitch_rate) * trunk_weights, from the delayed pitch [rad] and its rate [rad/s]."""
    drive = ext.trunk_gain * (pitch - ext.trunk_reference) + ext.trunk_rate_gain * pitch_rate
    return (stance * drive)[:, None] * ext.trunk_weights


def swing_synergy(ext: ExtensionParams, pattern: PatternGeneratorParams, smoothing: Smoothing,
                  hard: bool, phase: Float[Array, "2"]) -> Float[Array, "2 9"]:
    """The fifth (FOW) pulse of each leg's generator times its synergy column."""
    on = pulse(pattern.intensity, smoothing, hard, phase, ext.swing_phase, ext.swing_width)
    return on[:, None] * ext.swing_synergy
