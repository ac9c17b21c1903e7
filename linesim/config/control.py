"""Parameters of one positioning action: table and panel dynamics, friction, actuators,
slip, camera, controllers (thesis 4.1, 4.2, 5.2.1, chapter 6, Symbols and Parameters).

Every default carries its source.  Where the thesis gives no number (the shape of the
friction curve of Figure 6.1 beyond its two quoted points, the slip law, the controller
gains, which were "heuristically tuned directly at the plant", 4.1) the default is a
stated assumption, chosen so that the measured behaviour of chapter 6 holds, and is
configurable here.
"""

from __future__ import annotations

from typing import Annotated, Literal, get_args

from pydantic import Field, model_validator

from linesim.config._base import Model, Param, PathValueError
from linesim.config.motion import BELT_RADIUS, TRANSMISSION_X, RobotLimits

#: How a positioning action is simulated: ``"kinematic"`` (the time-optimal trajectory time
#: plus the settling time, no dynamics) or ``"dynamic"`` (the 1 ms sub-simulation of the
#: tables, the panel and their control).
Fidelity = Literal["kinematic", "dynamic"]
#: The fidelities by name (command-line choices, checks of a plain string).
FIDELITIES: tuple[str, ...] = get_args(Fidelity)

#: An edge of a camera's field of view [m, robot coordinates]: within the robot (its light
#: barriers lie within 1.575 m of the drill).
ViewEdge = Annotated[float, Field(ge=-10, le=10)]

#: Which table(s) carry a panel through a positioning action (5.2.1): XY-Table 1 alone, both
#: coupled through the panel, XY-Table 2 alone.
PanelMode = Literal["table1", "coupled", "table2"]

#: A positioning mode: a panel mode, or the lateral move of an empty table (``"empty1"``,
#: ``"empty2"``: the first mode of 5.2.1).
Mode = Literal[PanelMode, "empty1", "empty2"]


class TableParams(Model):
    """Geometry and inertia of one xy-table (Symbols chapter, "Geometry and mass").

    ``transmission_x`` (i_x = 3) is the gearbox between servo motor and sprocket.  The
    model of 5.2.1 refers every longitudinal quantity to the sprocket (footnote 5:
    "i_x is not considered, i.e. i_x = 1"): the torque M_n = 8.7 N m is already the
    sprocket torque (2.9 N m motor torque times i_x, chapter 6), J = 0.015 kg m^2 is the
    inertia of the drive shaft at the sprocket ((6.1)), and the chapter-6 limits
    27.778 1/s = 1 m/s / r_r show phi = x / r_r at the sprocket.  i_x only enters the
    encoder resolution rho_xr = 4096 i_x / (2 pi r_r) (chapter 6), see
    :attr:`ControllerParams.encoder_resolution_x`.
    """

    belt_radius: float = Param(
        BELT_RADIUS, gt=0, unit="m", source="thesis Symbols chapter",
        doc="effective radius of the rubber belts r_r")
    inertia_x: float = Param(
        0.015, gt=0, unit="kg m^2", source="thesis Symbols chapter, (6.1)",
        doc="inertia of the belt drive at the sprocket J_r")
    slide_mass: float = Param(
        125.375, gt=0, unit="kg", source="thesis Symbols chapter", doc="mass of a slide m_r")
    transmission_x: float = Param(
        TRANSMISSION_X, gt=0, unit="1", source="thesis Symbols chapter",
        doc="gear ratio i_x between servo motor and sprocket")


class BeltFriction(Model):
    """Friction in the drivetrain of the rubber belts, at the sprocket (6.1, Figure 6.1).

    ``"measured"`` (default): Stribeck curve with stiction,
    ``M_f(w) = sign(w) (M_c + (M_s - M_c) exp(-(v/v_s)^2)) + d_m w`` with ``v = r_r w``.
    Breakaway ``M_s`` = 40 % of M_n, "sometimes 60 %" (6.1; also 0.57 M_n held at rest in
    6.3); 100 % of M_n at the steady 1 m/s (6.1, 6.2: "approximately 9 N m or 100 %").
    ``d_m`` follows from the last point.  ``"viscous"``: the plain ``d_phi w`` of (5.1).
    """

    model: Literal["measured", "viscous"] = Param(
        "measured", source="thesis 6.1",
        doc="friction of the belts: measured (Stribeck with stiction, Figure 6.1) or viscous (5.1)")
    viscous: float = Param(
        0.1, ge=0, unit="N m s", source="thesis Symbols chapter",
        doc="viscous coefficient d_phi (viscous model)")
    breakaway_ratio: float = Param(
        0.40, ge=0, le=2, unit="1", source="thesis 6.1: 40 %",
        doc="breakaway torque M_s relative to M_n")
    breakaway_ratio_high: float = Param(
        0.60, ge=0, le=2, unit="1", source="thesis 6.1: sometimes 60 %",
        doc="the high breakaway torque relative to M_n")
    high_breakaway_probability: float = Param(
        0.1, ge=0, le=1, unit="1", source="assumption",
        doc="share of actions with the high breakaway")
    coulomb_ratio: float = Param(
        0.35, ge=0, le=2, unit="1", source="assumption",
        doc="Coulomb torque M_c relative to M_n (below M_s)")
    stribeck_velocity: float = Param(
        0.02, gt=0, unit="m/s", source="assumption", doc="Stribeck velocity v_s")
    reference_velocity: float = Param(
        1.0, gt=0, unit="m/s", source="thesis 6.1, 6.2: 1 m/s",
        doc="velocity at which ratio_at_reference holds")
    ratio_at_reference: float = Param(
        1.0, gt=0, unit="1", source="thesis 6.1, 6.2: about 100 %",
        doc="friction torque at reference_velocity relative to M_n")
    table2_scale: float = Param(
        1.0, gt=0, unit="1", source="assumption; 6.2: not identical",
        doc="friction of table 2 relative to table 1")

    @model_validator(mode="after")
    def _check(self) -> BeltFriction:
        if self.coulomb_ratio > self.breakaway_ratio:
            raise PathValueError("coulomb_ratio", f"coulomb_ratio ({self.coulomb_ratio}) must "
                                 f"not exceed breakaway_ratio ({self.breakaway_ratio})")
        if self.coulomb_ratio > self.ratio_at_reference:
            raise PathValueError("coulomb_ratio", f"coulomb_ratio ({self.coulomb_ratio}) must "
                                 f"not exceed ratio_at_reference ({self.ratio_at_reference})")
        return self


class SlideFriction(Model):
    """Friction in the rails of the slides (lateral), "much smaller" than in x (6.2).

    ``"measured"``: viscous ``d_y`` (Symbols chapter) plus a small Coulomb/stiction force
    (assumption, 2 % of F_n); ``"viscous"``: ``d_y`` only, as in (5.1).
    """

    model: Literal["measured", "viscous"] = Param(
        "measured", source="thesis 6.2: much smaller than in x",
        doc="friction of the slides: measured (viscous plus a small stiction) or viscous (5.1)")
    viscous: float = Param(
        112.0, ge=0, unit="N s/m", source="thesis Symbols chapter", doc="viscous coefficient d_y")
    coulomb_force: float = Param(
        11.2, ge=0, unit="N", source="assumption", doc="Coulomb force (2 % of F_n)")
    breakaway_force: float = Param(
        14.0, ge=0, unit="N", source="assumption", doc="breakaway force (2.5 % of F_n)")
    stribeck_velocity: float = Param(
        0.01, gt=0, unit="m/s", source="assumption", doc="Stribeck velocity")

    @model_validator(mode="after")
    def _check(self) -> SlideFriction:
        if self.coulomb_force > self.breakaway_force:
            raise PathValueError("coulomb_force", f"coulomb_force ({self.coulomb_force}) must "
                                 f"not exceed breakaway_force ({self.breakaway_force})")
        return self


class ActuatorParams(Model):
    """Servo motors of the belts and linear motors of the slides (Symbols chapter, ch. 6)."""

    nominal_torque: float = Param(
        8.7, gt=0, unit="N m", source="thesis chapter 6", doc="nominal torque M_n at the sprocket")
    nominal_force: float = Param(
        560.0, gt=0, unit="N", source="thesis chapter 6", doc="nominal force F_n of a linear motor")
    time_constant_x: float = Param(
        20e-3, gt=0, le=10, unit="s", source="thesis Symbols chapter",
        doc="time constant T_phi of the belt drives")
    time_constant_y: float = Param(
        20e-3, gt=0, le=10, unit="s", source="thesis Symbols chapter",
        doc="time constant T_y of the linear motors")
    torque_limit_ratio: float = Param(
        2.0, gt=0, unit="1", source="thesis 6.3, chapter 7: 2 M_n",
        doc="torque limit relative to M_n")
    force_limit_ratio: float = Param(
        1.5, gt=0, unit="1", source="thesis 6.3: 1.5 F_n", doc="force limit relative to F_n")


class SlipParams(Model):
    """Slip between rubber belt and panel in x: the C2 disturbance eps_x of (5.3).

    Assumed law (the thesis measures, 6.4, but gives no model): the slip rate follows
    the transmitted acceleration, so the panel lags while accelerating and runs ahead
    while braking (6.4, Figures 6.6-6.8), scaled by the load per belt and inversely by
    the clamping pressure:

    ``u = -c(a v) a_t (m_p / m_ref) / (p n_belts) + noise``,  ``T_f s_ddot = u - s_dot``,
    ``eps = eps_cap tanh(s / eps_cap)`` with ``eps_cap = max_slip / p``,

    where ``c`` blends smoothly from ``gain_accel`` (|v| rising) to ``gain_brake`` (|v|
    falling).  ``s`` is C2, hence eps is C2 as (5.3) demands.  The defaults give about
    1 mm lag in the acceleration and 2 mm lead after braking a 10 kg panel over 0.2 m at
    full pressure (Figure 6.8) and about 4 mm net lead for 20 kg at half pressure
    (Figure 6.7: the last update "stops 4 mm short"); the cap is eps_x = 3 mm of the
    Symbols chapter at nominal pressure.  Per action and table the gains are multiplied
    by a lognormal factor (``variation``) drawn from the caller's generator.
    """

    enabled: bool = Param(
        True, source="thesis 5.3, 6.4",
        doc="slip between belt and panel (the disturbance eps_x of (5.3))")
    max_slip: float = Param(
        0.003, ge=0, unit="m", source="thesis Symbols chapter: 3 mm",
        doc="largest slip eps_x at nominal clamping pressure")
    clamping_pressure: float = Param(
        1.0, gt=0, le=2, unit="1", source="thesis 6.4",
        doc="clamping pressure relative to the nominal")
    gain_accel: float = Param(
        1.0e-3, ge=0, unit="s", source="assumption: Figures 6.6-6.8",
        doc="slip per velocity gained")
    gain_brake: float = Param(
        2.0e-3, ge=0, unit="s", source="assumption: Figures 6.6-6.8", doc="slip per velocity lost")
    reference_mass: float = Param(
        10.0, gt=0, unit="kg", source="thesis chapter 6: 10 kg",
        doc="panel mass at which the gains hold")
    filter_time: float = Param(
        0.02, gt=0, le=10, unit="s", source="assumption",
        doc="time constant T_f that smooths the slip to C2")
    blend_power: float = Param(
        0.05, gt=0, unit="m^2/s^3", source="assumption",
        doc="a v scale of the blend between gain_accel and gain_brake")
    variation: float = Param(
        0.3, ge=0, unit="1", source="assumption",
        doc="lognormal sigma of the gains, drawn per action and table")
    noise_ratio: float = Param(
        0.2, ge=0, unit="1", source="assumption",
        doc="band-limited slip-rate noise relative to the mean law")


class CameraParams(Model):
    """Absolute panel x-position tracking (4.2.2, 5.2.2, 6.4; Symbols chapter).

    A camera sees the panel while the panel's extent ``[x_p - L, x_p]`` (``x_p`` = the
    front end, 5.2.2: "its front end x_p enters ... x_p >= -0.350 ... until its rear end
    x_p - L leaves ... x_p - L >= -0.175") overlaps its x-range.  Both cameras sample at
    the same instants; a sample exists if at least one enabled camera sees the panel.
    """

    enabled: bool = Param(
        True, source="thesis 4.2.2, 5.2.2",
        doc="absolute position tracking of the panel by the cameras")
    sample_time: float = Param(
        0.2, ge=1e-3, le=10, unit="s", source="thesis Symbols chapter",
        doc="camera sample time T_sv")
    delay: float = Param(
        0.1, ge=0, le=10, unit="s", source="thesis Symbols chapter",
        doc="delay T_dv of a camera measurement (image processing)")
    resolution: float = Param(
        1e-4, ge=0, le=0.1, unit="m", source="thesis chapter 6: 0.1 mm",
        doc="quantisation of a measurement")
    view_1: tuple[ViewEdge, ViewEdge] = Param(
        (-0.350, -0.175), unit="m", strict=False, source="thesis 5.2.2",
        doc="x-range of camera 1 (robot coordinates)")
    view_2: tuple[ViewEdge, ViewEdge] = Param(
        (0.175, 0.350), unit="m", strict=False, source="thesis 5.2.2",
        doc="x-range of camera 2 (robot coordinates)")
    random_phase: bool = Param(
        True, source="assumption", doc="the sampling clock's phase drawn per action")
    # Fault: probability that a sample is lost (no image, failed image
    # processing); the thesis gives none, so 0 by default.  The draws come from the action's
    # rng; without an rng no sample is lost.
    dropout: float = Param(
        0.0, ge=0, le=1, unit="1", source="assumption: no fault by default",
        doc="probability that a camera sample is lost (dynamic fidelity)")

    @model_validator(mode="after")
    def _check(self) -> CameraParams:
        for name, (lo, hi) in (("view_1", self.view_1), ("view_2", self.view_2)):
            if not lo < hi:
                raise PathValueError(name, f"camera {name} must be an interval lo < hi, got "
                                     f"{(lo, hi)}")
        if self.delay > 7 * self.sample_time:
            raise PathValueError("delay", f"camera delay ({self.delay} s) must be at most 7 "
                                 f"sample times ({7 * self.sample_time:g} s)")
        return self


class ControllerParams(Model):
    """Cascaded control of 4.1 (Figure 4.1): high-gain P position, PI + feedforward velocity.

    The thesis tuned the gains heuristically at the plant (4.1) and gives no values; these
    are tuned on this model so that chapter 6 holds: stationary error < 1 mm in both
    axes, a lateral velocity lag of about 50 ms (6.2, 6.3), peak torques near 2 M_n and
    forces near 1.5 F_n, same-sign torques while coupled.  Velocity gains are per unit of
    nominal mass (``kp * m``, ``ki * m``) so they scale to the carried load; the
    feedforward is the numerically differentiated reference velocity times the nominal
    inertia (``feedforward_*`` = its share, 4.1).
    """

    sample_time: float = Param(
        1e-3, ge=1e-4, le=0.1, unit="s", source="thesis Symbols chapter: 1 ms",
        doc="controller sample time T_s")
    position_gain_x: float = Param(
        50.0, gt=0, unit="1/s", source="assumption: tuned so that chapter 6 holds (4.1)",
        doc="P gain K_x of the x position controller")
    velocity_kp_x: float = Param(
        100.0, ge=0, unit="1/s", source="assumption: tuned (4.1)",
        doc="P gain of the x velocity controller, per nominal mass")
    velocity_ki_x: float = Param(
        900.0, ge=0, unit="1/s^2", source="assumption: tuned (4.1)",
        doc="I gain of the x velocity controller, per nominal mass")
    feedforward_x: float = Param(
        1.0, ge=0, le=2, unit="1", source="assumption: tuned (4.1)",
        doc="share of the inertia feedforward in x")
    # Lateral lag (6.2, 6.3: "a lag error of approximately 0.05 s in tracking the velocity
    # trajectory", with "a maximum overshoot of 2 mm").  In the cascade of Figure 4.1,
    # v_ref = k_v v_t - K (y_r - y_t), the position response to the trajectory has the
    # low-frequency group delay (1 - k_v) / K whatever the velocity loop (it only shapes
    # the damping).  With the full v_t of Figure 4.1 (k_v = 1) the loop is type 2: it has
    # no lasting lag, and a velocity lag made by a slow velocity loop must be caught up,
    # which shows as 10-30 mm of overshoot at 50 ms.  A lag without overshoot needs
    # k_v < 1: k_v = 0 and K_y = 20 1/s give 1/K = 50 ms (46-49 ms measured on the move of
    # Figure 6.3, overshoot < 0.1 mm); the velocity loop (PI with the feedforward of the
    # differentiated reference) is made fast against the 20 ms actuator lag so that the
    # position loop stays well damped.  Assumption: the thesis names the lag, not the
    # structure behind it; k_v = 1, K_y = 40 restores Figure 4.1 verbatim (no lag).
    position_gain_y: float = Param(
        20.0, gt=0, unit="1/s", source="assumption: tuned to the 50 ms lag of 6.2, 6.3",
        doc="P gain K_y of the y position controller (lag 1/K_y)")
    velocity_kp_y: float = Param(
        70.0, ge=0, unit="1/s", source="assumption: tuned (4.1)",
        doc="P gain of the y velocity controller, per nominal mass")
    velocity_ki_y: float = Param(
        800.0, ge=0, unit="1/s^2", source="assumption: tuned (4.1)",
        doc="I gain of the y velocity controller, per nominal mass")
    feedforward_y: float = Param(
        0.5, ge=0, le=2, unit="1", source="assumption: tuned (4.1)",
        doc="share of the inertia feedforward in y")
    velocity_feedforward_x: float = Param(
        1.0, ge=0, le=1, unit="1", source="thesis Figure 4.1: 1",
        doc="share k_v,x of the trajectory velocity in the x velocity reference")
    velocity_feedforward_y: float = Param(
        0.0, ge=0, le=1, unit="1", source="assumption: 0 gives the lag of 6.2, 6.3",
        doc="share k_v,y of the trajectory velocity in the y velocity reference")
    # Master-slave in x (4.1, 6.2: the torques' "sign is always the same, meaning the rubber
    # belts cooperate").  The belts carry one panel, so their velocities differ only by the
    # slip-rate difference of the two belt contacts (5.3).  Two independent PI controllers
    # (Figure 4.1 verbatim, both shares 0) integrate that difference into a torque pair
    # acting against each other, k_i m r ~ 6 % of M_n per mm of slip difference, which
    # lasts at rest, and their P parts react to it with k_p m r ~ 7 % of M_n per cm/s:
    # opposite signs up to 4-6 % of M_n over 150 seeded moves (none with slip switched
    # off, so neither stiction nor the feedforward split causes them).  Torque sharing
    # (assumption, the thesis gives no detail beyond 4.1): the slave keeps the master's
    # reference and its own velocity feedback, but takes the master's integral part and
    # the given share of the master's velocity error in its P part, so the torques differ
    # by at most (1 - share_p) k_p m r |v_r,1 - v_r,2|; 0.75 leaves opposite signs only
    # within about 1 % of M_n at the zero crossings of braking.  Both 1: a torque copy.
    slave_integral_share: float = Param(
        1.0, ge=0, le=1, unit="1", source="assumption; 6.2: the belts cooperate",
        doc="share of the master's integral part in the slave's (coupled)")
    slave_proportional_share: float = Param(
        0.75, ge=0, le=1, unit="1", source="assumption; 6.2",
        doc="share of the master's velocity error in the slave's P part (coupled)")
    nominal_panel_mass: float = Param(
        10.0, gt=0, unit="kg", source="thesis chapter 6", doc="panel mass m_p of the feedforward")
    encoder_resolution_x: float = Param(
        5.4e4, gt=0, unit="1/m", source="thesis chapter 6",
        doc="encoder resolution rho_xr = 4096 i_x / (2 pi r_r)")
    encoder_resolution_y: float = Param(
        1.0e5, gt=0, unit="1/m", source="thesis chapter 6", doc="encoder resolution rho_yr")
    update_deadband: float = Param(
        1e-4, ge=0, unit="m", source="assumption: the camera resolution",
        doc="camera corrections below this are not re-planned")
    update_rule: Literal["correction", "refresh"] = Param(
        "refresh", source="thesis 4.2.2 (Algorithm 6, line 6), 6.4; correction: assumption",
        doc="when a camera sample re-plans: 'refresh' (Algorithm 6 as stated) at every new "
            "position of a moving panel unless it confirms the panel on target; "
            "'correction' only when it moves the end point by more than update_deadband")


class LateralCoupling(Model):
    """How the panel couples the slides laterally.

    Default ``stiffness = 0``: rigid, the fixed coupling of (5.3) with eps_y = 0 and the
    lumped mass (5.4c).  The thesis also calls the lateral coupling "rather loose" (4.1)
    and measures a 0.5 mm slide-to-slide difference that vanishes by the end of a coupled
    move (Figure 6.3); a positive stiffness models that as a spring-damper between each
    clamping slide and the panel, and ``initial_offset`` starts slide 2 that much beside
    slide 1 (values assumed; the thesis gives none).
    """

    stiffness: float = Param(
        0.0, ge=0, unit="N/m", source="thesis 5.3 (rigid); 4.1: rather loose",
        doc="lateral stiffness between each slide and the panel; 0: rigid")
    damping: float = Param(
        400.0, ge=0, unit="N s/m", source="assumption",
        doc="lateral damping per slide (stiffness > 0)")
    initial_offset: float = Param(
        0.0, unit="m", source="assumption; Figure 6.3: 0.5 mm",
        doc="y_r2 - y_r1 at the start of a coupled action")


class ActionParams(Model):
    """When a positioning action ends (4.2.2, 6.2, 6.3, 6.4)."""

    tolerance: float = Param(
        1e-3, gt=0, le=0.1, unit="m", source="thesis 4.2.2, 6.3: 1 mm",
        doc="positioning accuracy: an action is confirmed within it; light barriers count a panel "
            "within it as reached")
    settling_time: float = Param(
        0.5, ge=0, le=60, unit="s", source="thesis 6.2: 0.5 s",
        doc="wait after the panel is positioned before the controllers are switched off")
    rest_velocity: float = Param(
        0.01, gt=0, unit="m/s", source="assumption",
        doc="an axis counts as positioned below this speed")
    max_duration: float = Param(
        10.0, gt=0, le=600, unit="s", source="assumption",
        doc="an action not confirmed by then ends unconfirmed")
    substeps: int = Param(
        1, ge=1, le=50, source="linesim", doc="plant integration steps per controller sample time")


class ControlSettings(Model):
    """The control parameters a layout sets: its ``control`` section (and a line's overlay).

    Everything of :class:`ControlParams` except the axis limits, which a layout holds once, at
    its top level (``limits``), because the programs' predicted times use them too.
    """

    table: TableParams = Field(default_factory=TableParams)
    friction_x: BeltFriction = Field(default_factory=BeltFriction)
    friction_y: SlideFriction = Field(default_factory=SlideFriction)
    actuator: ActuatorParams = Field(default_factory=ActuatorParams)
    slip: SlipParams = Field(default_factory=SlipParams)
    camera: CameraParams = Field(default_factory=CameraParams)
    controller: ControllerParams = Field(default_factory=ControllerParams)
    action: ActionParams = Field(default_factory=ActionParams)
    lateral: LateralCoupling = Field(default_factory=LateralCoupling)


class ControlParams(ControlSettings):
    """Every model and controller parameter of one positioning action: the control settings
    and the axis limits of the trajectory generator (chapter 6)."""

    limits: RobotLimits = Field(default_factory=RobotLimits)
