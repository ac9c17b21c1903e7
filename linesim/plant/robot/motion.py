"""Panel motion on the robot's conveyors (5.2.1): velocity controlled with a maximum velocity
reached in the rise time, a trapezoidal profile (:mod:`linesim.plant.kinematics`), recorded
as one motion segment per move."""

from __future__ import annotations

from linesim.plant.kinematics import conveyor_duration
from linesim.plant.robot.context import RobotContext
from linesim.plant.robot.job import PanelOnLine

__all__ = ["conveyor_move"]


def conveyor_move(robot: RobotContext, panel: PanelOnLine, x_to: float, by: str) -> float:
    """Record a conveyor-speed move of ``panel`` to ``x_to``; return its duration [s]."""
    cfg = robot.cfg
    dur = conveyor_duration(x_to - panel.x, cfg.conveyor_velocity, cfg.conveyor_rise_time)
    now = robot.env.now
    robot.log.motion(robot.name, panel.id, now, now + dur, dur, panel.x, x_to, panel.y, panel.y,
                     "conveyor", by)
    panel.x = x_to
    return dur
