"""Conveyor 2, the robot's move-out (Figure 2.2, 5.1).

In the Move-Out State XY-Table 2's belts and Conveyor 2 move the panel out until it is clear
of LB23; Conveyor 2 then carries it on (``outfeed_clearance`` past LB23) and hands it on to
the next station, which may make it wait there.  Conveyor 2 holds one panel: it is a
resource of one unit (:class:`~linesim.plant.exclusive.Exclusive`), requested at move-out
and released once the panel has been handed on, so that XY-Table 2 waits (the robot is
*blocked*) while the previous panel is still on it.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import Any

import simpy
from simpy.resources.resource import Request

from linesim.plant.exclusive import Exclusive
from linesim.plant.robot.context import RobotContext
from linesim.plant.robot.job import PanelOnLine
from linesim.plant.robot.motion import conveyor_move

__all__ = ["Conveyor2"]


class Conveyor2:
    """The move-out conveyor: one place, and the panel(s) on it."""

    def __init__(self, robot: RobotContext) -> None:
        self.robot = robot
        self.place = Exclusive(robot.env)
        #: panels moved out and not yet handed on, in order
        self.panels: list[PanelOnLine] = []

    def request(self) -> Generator[simpy.Event, Any, Request | None]:
        """Wait until Conveyor 2 is free for the next panel (the robot is blocked while the
        previous one cannot be handed on); returns the request to pass to :meth:`carry_on`
        (None: free at once)."""
        if self.place.seize():
            return None
        r = self.robot
        req = self.place.request()
        r.flow("blocked")
        yield req
        r.flow("unblocked")
        return req

    def move_out(self, panel: PanelOnLine) -> float:
        """The belts and Conveyor 2 move the panel out until it is clear of LB23; returns the
        duration [s] of the move."""
        self.panels.append(panel)
        cfg = self.robot.cfg
        return conveyor_move(self.robot, panel, cfg.x_lb23 + panel.job.length,
                             "table2+conveyor2")

    def carry_on(self, panel: PanelOnLine, req: Request | None) -> Generator:
        """Carry the moved-out panel on until it is clear of the robot, hand it on (the
        robot's ``on_leave``; the next station may make it wait) and free the conveyor."""
        r = self.robot
        cfg = r.cfg
        x_to = cfg.x_lb23 + cfg.outfeed_clearance + panel.job.length
        yield r.env.timeout(conveyor_move(r, panel, x_to, "conveyor2"))
        r.downstream.fire()
        if r.on_leave is not None:
            res = r.on_leave(panel.job)  # downstream may make the panel wait here
            if isinstance(res, simpy.events.Event):
                yield res
        self.panels.remove(panel)
        self.place.hand_back(req)
        panel.left = r.env.now
        r.finished += 1
        r.log.event(r.env.now, r.name, "leave", panel.id)
        job = panel.job
        r.log.add("sides", panel=job.panel, side=job.side, station=r.name, length=job.length,
                  width=job.width, mass=job.mass, arrived=panel.arrived,
                  entered=panel.entered, left=panel.left)
        r.downstream.fire()
        r.left.fire()
