"""Conveyor 1, the robot's feed-in (Figure 2.2, 5.1): the robot's inbox.

Panels handed on to the robot wait on Conveyor 1 in order, the first at a stopper just
before LB11, each following one ``queue_gap`` behind the one ahead (a singulating
conveyor).  The stopper is an interlock beyond the thesis: a panel can run into XY-Table 1
only while the table is in Idle and asks for it (5.1, "activate Conveyor 1").  The inbox
(:class:`~linesim.plant.station.Inbox`) has ``places`` places for waiting panels, counting
those on their way here; a place frees when XY-Table 1 takes the panel in it.

A feed-in moves the head panel to LB13 (the Feed-In State's stop); the others follow until
they reach the stopper or the panel ahead.  Motions are recorded as conveyor segments with
the trapezoidal velocity profile of :mod:`linesim.plant.kinematics`.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import Any

import simpy

from linesim.plant.kinematics import conveyor_time_at
from linesim.plant.robot.context import RobotContext
from linesim.plant.robot.job import PanelOnLine, RobotJob
from linesim.plant.robot.motion import conveyor_move
from linesim.plant.signal import Signal
from linesim.plant.station import Inbox

__all__ = ["Conveyor1"]


class Conveyor1:
    """The feed-in conveyor and its waiting panels."""

    def __init__(self, robot: RobotContext, places: float = 1) -> None:
        self.robot = robot
        cfg = robot.cfg
        self.gate = cfg.x_lb11 - cfg.gate_offset  # where the stopper holds the head panel
        self.inbox = Inbox(robot.env, places)
        self.arrival = Signal(robot.env)
        #: the panel Conveyor 1 last fed to XY-Table 1 (its rear may reach back over the
        #: stopper while it is on the table)
        self.feeding: PanelOnLine | None = None

    @property
    def queue(self) -> list[PanelOnLine]:
        """The panels waiting on the conveyor, the head first."""
        return self.inbox.items

    def feed(self, job: RobotJob, x: float | None = None) -> PanelOnLine:
        """Put a panel on Conveyor 1 behind the panels already waiting there, into a place
        reserved for it (or a free one).

        ``x`` is its front position; by default it waits at the stopper before LB11, or
        behind the last waiting panel.
        """
        r, cfg = self.robot, self.robot.cfg
        queue = self.queue
        if queue:
            limit = queue[-1].rear - cfg.queue_gap
        else:
            limit = self.gate
            # a long panel on XY-Table 1 may still reach back over the stopper
            if self.feeding is not None:
                limit = min(self.gate, self.feeding.rear - cfg.queue_gap)
        x = limit if x is None else min(x, limit)
        panel = PanelOnLine(job, x=x, y=cfg.y_cnv1, arrived=r.env.now)
        r.panel_number(panel)
        if self.inbox.reserved:
            self.inbox.fill(panel)
        else:
            self.inbox.add(panel)
        r.log.event(r.env.now, r.name, "arrive", job.panel)
        r.log.motion(r.name, job.panel, r.env.now, r.env.now, 0.0, x, x, panel.y, panel.y, "none",
                     "conveyor1")
        self.arrival.fire()
        return panel

    def wait_for_panel(self) -> Generator[simpy.Event, Any, PanelOnLine]:
        """Wait until a panel is on the conveyor; returns the head panel."""
        while not self.queue:
            yield self.arrival.wait()
        return self.queue[0]

    def run_in(self, panel: PanelOnLine) -> tuple[float, float]:
        """Conveyor 1 runs: the head ``panel`` moves to LB13 (the Feed-In State's stop) and
        leaves its place; the panels behind follow.  Returns the times [s] from now at which
        its front interrupts LB11 (the Feed-In transition) and at which it reaches LB13."""
        cfg = self.robot.cfg
        total = cfg.x_lb13 - panel.x
        if total < 0:
            raise ValueError(f"panel {panel.id} is already past LB13 on Conveyor 1")
        t_lb11 = conveyor_time_at(max(0.0, cfg.x_lb11 - panel.x), total,
                                  cfg.conveyor_velocity, cfg.conveyor_rise_time)
        self.inbox.take(panel)
        self.feeding = panel
        dur = conveyor_move(self.robot, panel, cfg.x_lb13, "conveyor1+table1")
        self._advance(total)
        return t_lb11, dur

    def _advance(self, displacement: float) -> None:
        """Conveyor 1 runs on by ``displacement``: waiting panels follow until they reach
        the stopper or the panel ahead (a singulating conveyor)."""
        gap = self.robot.cfg.queue_gap
        ahead_rear: float | None = None
        for p in self.queue:
            limit = self.gate if ahead_rear is None else min(self.gate, ahead_rear - gap)
            target = min(p.x + displacement, max(p.x, limit))
            if target > p.x:
                conveyor_move(self.robot, p, target, "conveyor1")
            ahead_rear = p.rear

