"""Trajectory limits of the patching robot's axes (Symbols and Parameters chapter, chapter 6)."""

from __future__ import annotations

from pydantic import Field

from linesim.config._base import Model, Param

#: Effective radius of the rubber belts [m] and transmission ratio (Symbols chapter).
BELT_RADIUS = 0.036
TRANSMISSION_X = 3.0


class AxisLimits(Model):
    """Kinematic limits of one axis: velocity [m/s], acceleration [m/s^2], jerk [m/s^3]."""

    v_max: float = Param(
        gt=0, le=100, unit="m/s", source="thesis Symbols chapter, chapter 6",
        doc="maximum velocity")
    a_max: float = Param(
        gt=0, le=1000, unit="m/s^2", source="thesis Symbols chapter, chapter 6",
        doc="maximum acceleration")
    j_max: float = Param(
        gt=0, le=100_000, unit="m/s^3", source="thesis Symbols chapter, chapter 6",
        doc="maximum jerk")

    def as_tuple(self) -> tuple[float, float, float]:
        return (self.v_max, self.a_max, self.j_max)


def _x_default() -> AxisLimits:
    # Symbols chapter, "Trajectory generation": phi_M' = 27.778 1/s, phi_M'' = 219.380 1/s^2,
    # phi_M''' = 10969 1/s^3 at the sprocket, with phi = i_x x / r_r (r_r = 0.036 m, i_x = 3):
    # x_M' = 27.778 * 0.036 / 3 = 0.333 m/s ... but chapter 6 states the panel
    # limits as 1 m/s, 7.898 m/s^2, 394.9 m/s^3, i.e. phi * r_r without the gear ratio
    # (27.778 * 0.036 = 1.000, 219.380 * 0.036 = 7.898, 10969 * 0.036 = 394.9).  We take
    # the latter, which agrees with the 1 m/s of Figure 6.3.
    return AxisLimits(v_max=1.0, a_max=7.898, j_max=394.9)


def _y_default() -> AxisLimits:
    # Symbols chapter, "Trajectory generation": y_M' = 0.5 m/s, y_M'' = 2.896 m/s^2,
    # y_M''' = 144.8 m/s^3.
    return AxisLimits(v_max=0.5, a_max=2.896, j_max=144.8)


class RobotLimits(Model):
    """Trajectory limits of both axes of an xy-table."""

    x: AxisLimits = Field(default_factory=_x_default)
    y: AxisLimits = Field(default_factory=_y_default)


def _fig_3_10_limits() -> AxisLimits:
    # Figure 3.10 (and A.1): j_M = 10 m/s^3, a_M = 2 m/s^2, v_M = 1.5 m/s.
    return AxisLimits(v_max=1.5, a_max=2.0, j_max=10.0)


class SevenPhaseExample(Model):
    """The seven-phase example trajectory of Figure 3.10 / Figure A.1 (3.3.2, A.1)."""

    limits: AxisLimits = Field(default_factory=_fig_3_10_limits)
    # The thesis does not state the distance of Figure 3.10; 3 m shows all seven phases,
    # including a cruise (any distance above v_M (v_M / a_M + a_M / j_M) = 1.425 m does).
    distance: float = Field(3.0, gt=0, description="move distance [m] (assumption)")


def _fig_3_11_limits() -> AxisLimits:
    # Figure 3.11: j_M = 15 m/s^3, a_M = 4 m/s^2, v_M = 3 m/s.
    return AxisLimits(v_max=3.0, a_max=4.0, j_max=15.0)


class GeneratorComparison(Model):
    """Offline versus online bang-bang generator, Figure 3.11 (3.3.3)."""

    limits: AxisLimits = Field(default_factory=_fig_3_11_limits)
    t_s: float = Field(0.005, gt=0, description="sample time of the online generator [s]")
    # 3.3.3: at t = 0 the reference jumps to 5 m, at t_1 = 2.3 s to 6.5 m and "during the
    # final approach" to 1.5 m.
    targets: tuple[float, ...] = Field((5.0, 6.5, 1.5), strict=False)
    # The time of the last change is not stated; the text says the acceleration is then
    # already at -a_M, so by default it is placed a third into the -a_M phase of the
    # 6.5 m approach (None); a number [s] overrides it.
    change_times: tuple[float, float | None] = Field((2.3, None), strict=False)
    t_end: float = Field(7.0, gt=0, description="end of the plotted interval [s]")
