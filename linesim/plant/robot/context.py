"""What the parts of a robot share: the robot as its parts see it (a protocol, so that no
part imports the assembly, :class:`linesim.plant.robot.robot.Robot`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
import simpy

from linesim.config import ControlParams, RobotConfig, RobotLimits
from linesim.config.control import Fidelity
from linesim.plant.faults import Availability
from linesim.plant.robot.job import PanelOnLine, RobotJob
from linesim.plant.signal import Signal
from linesim.record import EventLog

__all__ = ["RobotContext"]


class RobotContext(Protocol):
    """The robot's name, parameters, clock, record, random streams and availability, the
    hooks to the plant, and the notices its parts give each other."""

    env: simpy.Environment
    name: str
    cfg: RobotConfig
    #: the control of its positioning actions (``control.limits`` is ``limits``)
    control: ControlParams
    limits: RobotLimits
    fidelity: Fidelity
    log: EventLog
    rng: np.random.Generator
    fault_rng: np.random.Generator
    avail: Availability
    on_feed_in: Callable[[RobotJob], Any] | None
    on_move_out: Callable[[RobotJob, list[int]], Any] | None
    on_leave: Callable[[RobotJob], Any] | None
    #: panels diverted to rework on this robot, and those that have left it
    diverted: list[str]
    finished: int
    #: the panels downstream of XY-Table 1 (XY-Table 2's, Conveyor 2's) moved on
    downstream: Signal
    #: a panel has left the robot
    left: Signal

    def flow(self, what: str) -> None:
        """The robot's flow state: ``working``, ``starved``, ``blocked``, ``unblocked``."""
        ...

    def panel_number(self, panel: PanelOnLine | None) -> int:
        """The panel's number on this robot (the tables' ``id`` signals; 0: none)."""
        ...
