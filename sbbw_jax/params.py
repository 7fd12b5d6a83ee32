"""Model parameters as `equinox.Module` trees, grouped as the paper is.

`paper_params()` builds the paper's values. Every number carries its source: a table or
equation of Jo & Massaquoi (2006) ("paper"), the design spec (`SPEC`), Winter (1990) body
ratios, or "choice" where both are silent (each choice is listed in `docs/parameters.md`).
Every numeric field is an array leaf (trainable, vmappable); sizes and switches live in the
static `Config`.

Shapes use L = 2 legs (right, left), J = 3 joints (ankle, knee, hip), M = 9 muscles
(IP, GM, VA, BFS, TA, SO, RF, BFL, GC), P = 4 pulses (u_PG,1..4).
"""

import dataclasses
from typing import Literal

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

Scalar = Float[Array, ""]


def _a(x) -> Array:
    return jnp.asarray(x, dtype=float)


class Config(eqx.Module):
    """Static settings: changing one recompiles.

    - `dt`: control and integration step [s].
    - `max_delay`: longest delay any delay line must hold [s] (sets the ring-buffer length).
    - `hard`: exact thresholds (True) or smooth ones of width `Smoothing.eps` (False).
    - `trunk_source`: trunk-pitch input of the cerebellar trunk channel: "vestibular" (delayed
      true trunk pitch, default) or "leg_estimate" (the paper's p2 . theta from each leg, Eq. 20).
    - `speed_mode`: initial joint speeds of the "walking" start: "printed" (Appendix B) or
      "planted" (stance-leg speeds solved so the stance foot stays planted, see `initial_state`).
    - `muscles`, `contact`, `joint_limits`, `neural`: switch whole subsystems off (for passive
      checks).
    - `checkpoint_every`: steps per `jax.checkpoint` chunk of a rollout; a rollout of at most
      this many steps is not checkpointed. Reverse mode stores about 11 kB (float32) or 21 kB
      (float64) of intermediates a step for one chunk, so the default (10 s at the default dt)
      holds 0.2-0.4 GB, whatever the horizon. Up to a chunk, the gradient runs faster and
      compiles in two thirds of the time that 200-step chunks take; over several chunks, 200-step
      chunks run about 7 % faster (docs/notes/performance.md, session 16).
    - `contact_mode_gradient`: derivatives of the contact's per-step mode (each point's touching
      and slipping weights, `contact.update_anchors`): "held" (default) differentiates the step
      with the mode held at its (smoothed) value, as hard mode does; "exact" differentiates
      through it, the exact derivative of the smoothed model, whose tangent grows up to 10x a
      step while a point is between sticking and slipping (the `contact` module says why).
    - `slip_anchor`: where a slipping contact point's anchor x_o goes (`contact` module):
      "follow_point" (default) with the point, so that x_o is where the point touched down
      (Eq. 13), or "force_matched" where the spring-damper gives the kinetic force (the sets
      shipped before session 28 and the records before session 27 were fitted with it; their
      files say so).
    """

    dt: float = eqx.field(static=True, default=5e-4)
    max_delay: float = eqx.field(static=True, default=0.1)
    hard: bool = eqx.field(static=True, default=True)
    trunk_source: Literal["vestibular", "leg_estimate"] = eqx.field(static=True,
                                                                   default="vestibular")
    speed_mode: Literal["printed", "planted"] = eqx.field(static=True, default="printed")
    muscles: bool = eqx.field(static=True, default=True)
    contact: bool = eqx.field(static=True, default=True)
    joint_limits: bool = eqx.field(static=True, default=True)
    neural: bool = eqx.field(static=True, default=True)
    checkpoint_every: int = eqx.field(static=True, default=20_000)
    contact_mode_gradient: Literal["held", "exact"] = eqx.field(static=True, default="held")
    slip_anchor: Literal["follow_point", "force_matched"] = eqx.field(static=True,
                                                                      default="follow_point")

    @property
    def n_taps(self) -> int:
        """Ring-buffer length: max delay in steps plus two taps for interpolation."""
        return int(np.ceil(self.max_delay / self.dt)) + 2


class BodyParams(eqx.Module):
    """Seven-segment body (paper Table 1, Fig. 2; lengths from Winter 1990 ratios).

    Segment order of `mass` and `inertia`: trunk (head-arms-trunk), thigh, shank, foot.
    Foot points are in the foot frame: origin at the ankle, x toward the toe along the sole,
    y up from the sole, with the foot flat when the ankle angle is 0 and the shank vertical.
    """

    mass: Float[Array, "4"]  # kg
    inertia: Float[Array, "4"]  # kg m^2, about the segment COM
    thigh_length: Scalar  # m
    shank_length: Scalar  # m
    thigh_com_ratio: Scalar  # COM distance from the hip / thigh length
    shank_com_ratio: Scalar  # COM distance from the knee / shank length
    trunk_com_height: Scalar  # m above the hip
    trunk_length: Scalar  # m, hip to head top (drawing only)
    heel: Float[Array, "2"]  # m, foot frame
    toe: Float[Array, "2"]  # m, foot frame
    foot_com: Float[Array, "2"]  # m, foot frame
    gravity: Scalar  # m/s^2


class JointLimitParams(eqx.Module):
    """Knee lock (Eq. 1) and range-of-motion stops of the same form at ankle and hip.

    Arrays are per joint (ankle, knee, hip) in the anatomical convention [rad].
    """

    lower: Float[Array, "3"]  # rad
    upper: Float[Array, "3"]  # rad
    stiffness: Float[Array, "3"]  # N m/rad
    damping: Float[Array, "3"]  # N m s/rad


class MuscleParams(eqx.Module):
    """Impedance muscles (Eqs. 3-11, Table 2, Appendix B); per muscle arrays of shape (9,).

    Length l = l_eq - A^T (theta - theta_eq); torque tau = A F; A rows (ankle, knee, hip),
    flexor and dorsiflexor arms positive.
    """

    l_eq: Float[Array, "9"]  # m
    moment_arms: Float[Array, "3 9"]  # m
    theta_eq: Float[Array, "3"]  # rad, joint angles at which l = l_eq
    k_pass: Float[Array, "9"]  # N/m
    b_pass: Float[Array, "9"]  # N s/m
    active_ratio: Scalar  # K_a / K_pass = B_a / B_pass
    alpha: Scalar
    beta: Scalar
    gamma: Scalar  # 1/m (act is a length)
    rho: Scalar  # rad/s, activation filter pole (Eq. 10)


class ContactParams(eqx.Module):
    """Heel/toe ground contact (Eqs. 12-15, Appendix B) and tactile receptor (Appendix A).

    The ground height y_g(x) is piecewise linear through (`ground_x`, `ground_y`), constant
    beyond the end knots: flat ground, slopes and steps are all profiles of this form.
    """

    k_y: Scalar  # N/m
    b_y: Scalar  # N s/m
    k_x: Scalar  # N/m
    b_x: Scalar  # N s/m
    mu_s: Scalar
    mu_k: Scalar
    tactile_threshold: Scalar  # N, delta_F
    heel_pad: Float[Array, "2"]  # heel's (K_gy, B_gy) relative to the toe's: 1 = printed
    ground_x: Float[Array, " K"]  # m, increasing
    ground_y: Float[Array, " K"]  # m


class PatternGeneratorParams(eqx.Module):
    """Pulse pattern generator and synergies (Eqs. 16-17, Table 3, Fig. 4, Sect. 4.2).

    u_PG,i = eta 1[cos(2 pi (phase - phase_i)) - cos(pi width_i)]_+, phase in cycles.
    u_SP = command_gain * muscle_gain * (W_PG u_PG); the gains are calibration handles that
    leave the feedback loops' gains alone (both 1 for the paper's model).
    """

    frequency: Scalar  # Hz, f_PG
    intensity: Scalar  # eta_PG
    phase: Float[Array, "4"]  # cycles, phi_i
    width: Float[Array, "4"]  # duty fraction w_i (h_i = cos(pi w_i))
    synergy: Float[Array, "9 4"]  # W_PG, muscles x pulses
    command_gain: Scalar
    muscle_gain: Float[Array, "9"]
    phase0: Float[Array, "2"]  # cycles, each leg's phase at t = 0, half a cycle apart (IA-3)
    initiation_amplitude: Scalar  # extra pulse to IP (standing start, Sect. 4.2)
    initiation_onset: Scalar  # s
    initiation_duration: Scalar  # s
    initiation_leg: Float[Array, "2"]  # weight per leg (1 for the leading leg)


class ReflexParams(eqx.Module):
    """Presynaptic inhibition (Eq. 18, Appendix B): u_reflex = -W_SR 1[theta - theta_th]_+."""

    weights: Float[Array, "9 3"]  # W_SR, muscles x joints, including rho
    threshold: Float[Array, "3"]  # rad, theta_th (anatomical convention)


class CerebellumParams(eqx.Module):
    """Cerebrocerebellar long loop (Eqs. 19-23, Fig. 6, Appendix B), two channels (COM, trunk)."""

    estimate: Float[Array, "3 2"]  # P = [p1 p2]: x_com [m/rad], trunk pitch [1] per joint
    i_a: Float[Array, "2"]  # 1/s
    f2: Float[Array, "2"]
    i2: Float[Array, "2"]  # 1/s
    gk: Float[Array, "2"]
    gb: Float[Array, "2"]  # s
    reference: Float[Array, "2"]  # (x_com_ref [m], trunk pitch ref [rad])
    distribution: Float[Array, "9 2"]  # W_C, muscles x channels


class DelayParams(eqx.Module):
    """Neural transmission delays [s] (Appendix A: closed loop 60/70/80 ms hip/knee/ankle).

    Per joint (ankle, knee, hip): `afferent` T_spr, `efferent` T_pr; `cortical` T_sp. The loop
    total is T_spr + T_sp + T_pr. `muscle_joint` assigns each muscle the joint whose efferent
    delay it uses.
    """

    afferent: Float[Array, "3"]
    efferent: Float[Array, "3"]
    cortical: Scalar
    vestibular: Scalar
    tactile: Scalar
    muscle_joint: Float[Array, "9 3"]  # one-hot routing muscle -> joint (ankle, knee, hip)


class MotorParams(eqx.Module):
    """Tonic descending drive added to every alpha-motoneuron command."""

    tonic: Float[Array, "9"]  # m of activation, per muscle (both legs)


class StandingParams(eqx.Module):
    """The standing schedule (Sect. 4.2; the abstract's "scheduled cerebrocerebellar
    interaction", `sbbw_jax.standing`): the values a standing start uses until its trigger
    (`pattern.initiation_onset`) in place of `motor.tonic` and the cerebellar `gk`, `f2` and
    `reference`; the pattern generator is off and its phase held meanwhile. Then the launch
    into walking (`standing.launch`): a forward lean before the trigger, a decaying trunk lean
    and eta_PG boost after it."""

    tonic: Float[Array, "9"]  # m of activation, per muscle (both legs)
    gk: Float[Array, "2"]  # (COM, trunk) channel gains, as `cerebellum.gk`
    f2: Float[Array, "2"]  # s, as `cerebellum.f2`
    reference: Float[Array, "2"]  # (x_com_ref [m], trunk pitch [rad]), as `cerebellum.reference`
    phase: Float[Array, "2"]  # cycles, each leg's PG phase until the trigger, half a cycle apart
    # The launch (`sbbw_jax.standing.launch`; all sizes 0: none).
    lean: Scalar  # m, forward offset of the standing x_com_ref reached at the trigger
    lean_time: Scalar  # s, > 0: the lean ramps in linearly over this time before the trigger
    launch_pitch: Scalar  # rad, forward offset of the trunk-pitch reference at the trigger
    launch_intensity: Scalar  # relative boost of eta_PG at the trigger (> -1)
    launch_time: Scalar  # s, > 0: both decay as exp(-(t - onset) / launch_time)


class InitialParams(eqx.Module):
    """Initial conditions (Appendix B, Sect. 4.2), converted to the anatomical convention.

    Joint arrays are (2 legs, 3 joints: ankle, knee, hip). Appendix B's joint speeds are
    +-(f_PG + 1) / 2: `walking_speeds` and `planted_hip_speed` are the start's speeds at f_PG
    = `speeds_frequency`, and the walking start scales both by (f_PG + 1) / (speeds_frequency
    + 1) at the set's `pattern.frequency` (for the planted hip speed, a choice: every speed of
    the start follows the printed rule).
    """

    walking_angles: Float[Array, "2 3"]  # rad
    walking_speeds: Float[Array, "2 3"]  # rad/s at f_PG = speeds_frequency
    standing_ankle: Scalar  # rad
    planted_hip_speed: Scalar  # m/s, forward hip speed of speed_mode="planted" (as above)
    speeds_frequency: Scalar  # Hz, f_PG at which walking_speeds and planted_hip_speed hold


class FallParams(eqx.Module):
    """Fall detection: hip below `min_hip_height` or |trunk pitch| above `max_trunk_pitch`."""

    min_hip_height: Scalar  # m above the ground under the hip
    max_trunk_pitch: Scalar  # rad


class Smoothing(eqx.Module):
    """One sharpness parameter for every threshold (used when `Config.hard` is False).

    Widths are `eps` times a fixed scale per kind of signal: 1 mm (lengths), 0.01 rad
    (angles), 1 N (forces), 0.01 (pulse-generator cosine), 1 cm/s (slip velocity), 1 ms (time).
    """

    eps: Scalar

    @property
    def length(self):
        return self.eps * 1e-3

    @property
    def angle(self):
        return self.eps * 1e-2

    @property
    def force(self):
        return self.eps * 1.0

    @property
    def pulse(self):
        return self.eps * 1e-2

    @property
    def velocity(self):
        return self.eps * 1e-2

    @property
    def time(self):
        return self.eps * 1e-3


class ExtensionParams(eqx.Module):
    """Optional pathways the paper's discussion names (Sect. 5); zero gains (off) as printed.

    - Trunk-to-stance-hip pathway: a short-latency PD on trunk pitch, gated by each leg's
      tactile signal, u = stance (k_p (pitch - reference) + k_d pitch_rate) `trunk_weights`
      (FRIPID-like balance, Jo & Massaquoi 2004; Geyer & Herr 2010's stance hip).
    - Swing synergy: a fifth PG pulse in the FOW window (the "missing" synergy), shaped as the
      other pulses (Eq. 16) and distributed by `swing_synergy`.
    """

    trunk_gain: Scalar  # m/rad, k_p
    trunk_rate_gain: Scalar  # m s/rad, k_d
    trunk_reference: Scalar  # rad, pitch held by the pathway
    trunk_delay: Scalar  # s, sensory latency of the pathway
    trunk_weights: Float[Array, "9"]  # per muscle (+ activates, - relaxes on forward lean)
    swing_phase: Scalar  # cycles, centre of the swing pulse
    swing_width: Scalar  # duty fraction
    swing_synergy: Float[Array, "9"]  # per muscle, per unit pulse


class ModelParams(eqx.Module):
    """All parameters of the SBBW model plus its static `Config`."""

    body: BodyParams
    joint_limits: JointLimitParams
    muscles: MuscleParams
    contact: ContactParams
    pattern: PatternGeneratorParams
    reflex: ReflexParams
    cerebellum: CerebellumParams
    delays: DelayParams
    motor: MotorParams
    standing: StandingParams
    initial: InitialParams
    fall: FallParams
    smoothing: Smoothing
    extensions: ExtensionParams
    config: Config = eqx.field(static=True)


NEURAL_GROUPS = ("pattern", "reflex", "cerebellum", "delays", "motor")
"""The groups of `ModelParams` that are the controller's (pattern generator and synergies,
segmental reflexes, cerebellar loops, delays, descending and tonic drive): the parameters of
P12's local sensitivities and of the benchmark's gradient; the rest is the plant's
(anthropometry, muscles, contact, joint stops) or the rollout's set-up."""


def neural_filter(params: ModelParams) -> ModelParams:
    """Filter pytree for `eqx.partition`: True at each inexact array of the `NEURAL_GROUPS`."""
    spec = jax.tree.map(lambda _: False, params)
    return eqx.tree_at(lambda p: tuple(getattr(p, g) for g in NEURAL_GROUPS), spec,
                       tuple(jax.tree.map(eqx.is_inexact_array, getattr(params, g))
                             for g in NEURAL_GROUPS))


# ---------------------------------------------------------------------------------------
# The paper's values

HEIGHT = 1.8  # m, H_B (Table 1)
MASS = 80.0  # kg, M_B (Table 1)
PCA = np.array([17.0, 30.4, 30.0, 6.8, 9.1, 58.0, 12.5, 15.8, 30.0])  # cm^2, Table 2
NOMINAL_F_PG = 1.3  # Hz, the paper's f_PG of Figs. 8-9 (Sect. 4.1)
PASSIVE_ANKLE_STIFFNESS = 90.0  # N m/rad per ankle (Sect. 3.1.2, Fujita and Sato 1998)


def _body() -> BodyParams:
    foot_length = 0.152 * HEIGHT  # Winter 1990
    ankle_height = 0.039 * HEIGHT  # Winter 1990
    heel = (-0.2 * foot_length, -ankle_height)  # choice: ankle 20 % of foot length from heel
    toe = (0.8 * foot_length, -ankle_height)
    return BodyParams(
        mass=_a([0.678, 0.1, 0.047, 0.015]) * MASS,  # Table 1
        inertia=_a([0.031, 6.262e-4, 2.566e-4, 4.976e-6]) * MASS * HEIGHT**2,  # Table 1
        thigh_length=_a(0.245 * HEIGHT),  # Winter 1990
        shank_length=_a(0.246 * HEIGHT),  # Winter 1990
        thigh_com_ratio=_a(0.433),  # Winter 1990
        shank_com_ratio=_a(0.433),  # Winter 1990
        trunk_com_height=_a(0.18 * HEIGHT),  # SPEC (Winter's HAT COM)
        trunk_length=_a(HEIGHT * (1 - 0.245 - 0.246 - 0.039)),  # rest of the height
        heel=_a(heel),
        toe=_a(toe),
        foot_com=_a((0.5 * (heel[0] + toe[0]), -0.5 * ankle_height)),  # Winter: mid-foot
        gravity=_a(9.81),
    )


def _muscles() -> MuscleParams:
    # Appendix B's A, rows (ankle, knee, hip), columns IP GM VA BFS TA SO RF BFL GC,
    # flexor/dorsiflexor arms positive (the knee row is already flexion-positive).
    moment_arms = np.array([
        [0, 0, 0, 0, 0.023, -0.036, 0, 0, -0.040],
        [0, 0, -0.040, 0.049, 0, 0, -0.025, 0.049, 0.050],
        [0.132, -0.092, 0, 0, 0, 0, 0.049, -0.054, 0],
    ])
    # K_pass proportional to PCA, scaled so that sum_i a_i^2 K_pass,i at the ankle = 90 N m/rad.
    scale = PASSIVE_ANKLE_STIFFNESS / np.sum(moment_arms[0] ** 2 * PCA)
    k_pass = scale * PCA
    return MuscleParams(
        l_eq=_a([0.35, 0.30, 0.26, 0.29, 0.30, 0.35, 0.48, 0.46, 0.56]),  # Table 2
        moment_arms=_a(moment_arms),
        theta_eq=_a([0.0, 0.0, 0.0]),  # choice: upright stance
        k_pass=_a(k_pass),
        b_pass=_a(0.1 * k_pass),  # Sect. 3.1.2: viscosity one tenth of stiffness [s]
        active_ratio=_a(2.5),  # Sect. 3.1.2
        alpha=_a(0.11),  # Appendix B
        beta=_a(0.4),
        gamma=_a(0.6),
        rho=_a(30.0),  # Eq. 10
    )


def _pattern() -> PatternGeneratorParams:
    # W_PG (Appendix B, SPEC reading: printed columns are IP, GM, BFS, VA, TA, SO).
    synergy = np.zeros((9, 4))
    synergy[[0, 2, 4], 0] = (0.3, 0.8, 0.76)  # REG (u1): IP-1, VA-1, TA-1
    synergy[1, 1] = 0.38  # LOA (u2): GM-1
    synergy[[0, 3, 4], 2] = (0.4, 0.64, 0.1)  # RET (u3): IP-2, BFS-1, TA-2 (lost; choice 0.1)
    synergy[[2, 4, 5], 3] = (0.8, 0.9, 0.4)  # THR (u4): VA, TA, SO as printed
    return PatternGeneratorParams(
        frequency=_a(NOMINAL_F_PG),
        intensity=_a(1.2),
        phase=_a([0.38, 1.2, 0.705, 0.5275]),  # Table 3
        width=_a([0.16, 0.20, 0.23, 0.125]),  # Table 3 (h_i = cos(w_i pi))
        synergy=_a(synergy),
        command_gain=_a(1.0),
        muscle_gain=jnp.ones(9),
        phase0=_a([0.5, 0.0]),  # choice: right leg in push-off, left about to land
        initiation_amplitude=_a(1.0),  # choice (Sect. 4.2 gives no size)
        initiation_onset=_a(0.0),
        initiation_duration=_a(0.15),
        initiation_leg=_a([0.0, 1.0]),  # choice: left leg leads
    )


def _reflex() -> ReflexParams:
    rho = 2.0  # Appendix B: "sufficiently large, rho > eta_PG"; choice 2
    weights = np.zeros((9, 3))
    weights[4, 0] = rho  # ankle -> TA
    weights[3, 1] = rho  # knee -> BFS
    weights[0, 2] = rho  # hip -> IP
    return ReflexParams(
        weights=_a(weights),
        threshold=_a([0.35, 0.35, 0.55]),  # Appendix B (knee -0.35 in the flexion-negative print)
    )


def com_estimate_gains(body: BodyParams) -> np.ndarray:
    """p1 of Eq. 19 by linearizing the stance leg's shank-thigh-trunk COM about upright.

    Appendix A's method in the flexion-positive convention; the knee term includes the trunk's
    `m3 r3` that the printed formula drops (the linearization of sin(theta_a - theta_k + theta_h)).
    Returns (3,) [m/rad] for (ankle, knee, hip).
    """
    m_shank, m_thigh, m_trunk = (float(body.mass[i]) for i in (2, 1, 0))
    l_shank, l_thigh = float(body.shank_length), float(body.thigh_length)
    r_shank = (1 - float(body.shank_com_ratio)) * l_shank  # from the distal (ankle) end
    r_thigh = (1 - float(body.thigh_com_ratio)) * l_thigh
    r_trunk = float(body.trunk_com_height)
    total = m_shank + m_thigh + m_trunk
    ankle = (m_shank * r_shank + m_thigh * (l_shank + r_thigh)
             + m_trunk * (l_shank + l_thigh + r_trunk)) / total
    knee = -(m_thigh * r_thigh + m_trunk * (l_thigh + r_trunk)) / total
    hip = m_trunk * r_trunk / total
    return np.array([ankle, knee, hip])


def _cerebellum(body: BodyParams) -> CerebellumParams:
    estimate = np.stack([com_estimate_gains(body), [1.0, -1.0, 1.0]], axis=1)  # Eqs. 19-20
    distribution = np.array([
        [0, 0, 2, -5, 6, -1, 3, -1, -3],  # COM channel (Appendix B)
        [4, -2.8, 0, 0, 0, 0, 1.5, -1.6, 0],  # trunk channel (SPEC reading of the print)
    ]).T
    return CerebellumParams(
        estimate=_a(estimate),
        i_a=_a([0.2, 1.0]),  # Appendix B
        f2=_a([0.6, 0.3]),
        i2=_a([100.0, 100.0]),
        gk=_a([3.0, 30.0]),
        gb=_a([0.0, 0.0]),
        reference=_a([0.25, 0.0]),  # x_com_ref 0.25 m, trunk upright
        distribution=_a(distribution),
    )


def _delays() -> DelayParams:
    # Choice: split of the closed-loop 80/70/60 ms (ankle/knee/hip, Appendix A) into
    # afferent + cortical + efferent = (30+30+20, 25+30+15, 20+30+10) ms.
    return DelayParams(
        afferent=_a([0.030, 0.025, 0.020]),
        efferent=_a([0.020, 0.015, 0.010]),
        cortical=_a(0.030),
        vestibular=_a(0.020),  # choice: as the hip afferent
        tactile=_a(0.030),  # choice: as the ankle afferent
        muscle_joint=_a(np.eye(3)[[2, 2, 1, 1, 0, 0, 1, 1, 0]]),  # choice: RF, BFL knee; GC ankle
    )


def _initial() -> InitialParams:
    # Appendix B in the paper's convention: right (ankle 0.2, knee 0, hip -0.2), left (ankle 0,
    # knee -0.1, hip 0.4), knee flexion negative; speeds +-(f_PG + 1)/2. Knee signs flipped here.
    s = (NOMINAL_F_PG + 1.0) / 2
    return InitialParams(
        walking_angles=_a([[0.2, 0.0, -0.2], [0.0, 0.1, 0.4]]),
        walking_speeds=_a([[s, s, s], [-s, -s, -s]]),
        standing_ankle=_a(0.05),  # Sect. 4.2
        planted_hip_speed=_a(1.2),  # choice (about the paper's steady speed)
        speeds_frequency=_a(NOMINAL_F_PG),  # equal to the pattern's: the start is exact
    )


def _extensions_off() -> ExtensionParams:
    hip = np.zeros(9)
    hip[[0, 1]] = (-1.0, 1.0)  # forward lean: IP relaxes, GM activates (hip extension)
    return ExtensionParams(
        trunk_gain=_a(0.0), trunk_rate_gain=_a(0.0), trunk_reference=_a(0.0),
        trunk_delay=_a(0.02),  # choice: a short spinal-vestibular latency (20 ms)
        trunk_weights=_a(hip),
        swing_phase=_a(0.96),  # choice: the FOW window, from RET's end (0.82) to LOA (1.10)
        swing_width=_a(0.2),
        swing_synergy=jnp.zeros(9),
    )


def _standing_as_walking(cerebellum: CerebellumParams,
                         pattern: PatternGeneratorParams) -> StandingParams:
    """No schedule: the paper gives none, so standing uses the walking values (tonic 0) and
    the pattern generator starts from the walking start's phases."""
    return StandingParams(tonic=jnp.zeros(9), gk=cerebellum.gk, f2=cerebellum.f2,
                          reference=cerebellum.reference, phase=pattern.phase0,
                          lean=_a(0.0), lean_time=_a(0.3), launch_pitch=_a(0.0),
                          launch_intensity=_a(0.0), launch_time=_a(1.0))  # no launch


def paper_params(config: Config | None = None) -> ModelParams:
    """The paper's parameters (Jo & Massaquoi 2006), with documented choices where it is silent.

    **Arguments:**
    - `config`: static settings (`Config()` by default: dt 0.5 ms, hard thresholds).
    """
    body = _body()
    cerebellum, pattern = _cerebellum(body), _pattern()
    params = ModelParams(
        body=body,
        joint_limits=JointLimitParams(
            lower=_a(np.deg2rad([-40.0, 0.0, -30.0])),  # choice; knee 0 (Eq. 1)
            upper=_a(np.deg2rad([30.0, 160.0, 120.0])),  # choice; knee 160 deg (Eq. 1)
            stiffness=_a([3000.0, 3000.0, 3000.0]),  # SPEC choice for K_k, reused for the stops
            damping=_a([30.0, 30.0, 30.0]),
        ),
        muscles=_muscles(),
        contact=ContactParams(
            k_y=_a(30000.0), b_y=_a(500.0), k_x=_a(10000.0), b_x=_a(1000.0),  # Appendix B
            mu_s=_a(1.2), mu_k=_a(0.6),
            tactile_threshold=_a(20.0),  # Appendix B, delta_F
            heel_pad=_a([1.0, 1.0]),  # printed: heel and toe alike (extension: a softer heel)
            ground_x=_a([-1e3, 1e3]), ground_y=_a([0.0, 0.0]),  # flat (Appendix B)
        ),
        pattern=pattern,
        reflex=_reflex(),
        cerebellum=cerebellum,
        delays=_delays(),
        motor=MotorParams(tonic=jnp.zeros(9)),
        standing=_standing_as_walking(cerebellum, pattern),
        initial=_initial(),
        fall=FallParams(min_hip_height=_a(0.55), max_trunk_pitch=_a(np.deg2rad(60.0))),
        smoothing=Smoothing(eps=_a(1.0)),
        extensions=_extensions_off(),
        config=Config() if config is None else config,
    )
    return params


def with_config(params: ModelParams, **changes) -> ModelParams:
    """A copy of `params` with `Config` fields replaced (e.g. `hard=False`, `dt=1e-3`)."""
    return dataclasses.replace(params, config=dataclasses.replace(params.config, **changes))
