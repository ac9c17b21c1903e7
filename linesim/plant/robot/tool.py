"""The patching tool (Figure 2.2, 2.2.2): drilling and gluing one patch takes T_p.

Both tables use the one tool, a :class:`simpy.Resource` of capacity 1.  The Patch State of
either table (5.1): controllers off, the tool activated for T_p, the position marked done.
"""

from __future__ import annotations

from collections.abc import Generator

import simpy

from linesim.plant.robot.context import RobotContext
from linesim.plant.robot.job import PanelOnLine, RobotStep
from linesim.plant.robot.positioning import Positioning

__all__ = ["Tool"]


class Tool:
    """The patching tool, shared by the two tables."""

    def __init__(self, robot: RobotContext, positioning: Positioning) -> None:
        self.robot = robot
        self.positioning = positioning
        self.resource = simpy.Resource(robot.env, capacity=1)
        self._sig = f"{robot.name}.tool.trg"

    def patch(self, panel: PanelOnLine, step: RobotStep, done_by: str) -> Generator:
        """Patch State (5.1): controllers off, tool activated for T_p, position marked."""
        r = self.robot
        self.positioning.controllers(step.mode, False)
        env, log, av = r.env, r.log, r.avail
        with self.resource.request() as req:
            yield req
            if not av.begin_now():
                yield from av.begin()
            t0 = env.now
            log.signal(t0, self._sig, 1.0)
            yield env.timeout(r.cfg.t_patch)
            log.signal(env.now, self._sig, 0.0)
            av.end()
        panel.done.append(step.patch if step.patch is not None else -1)
        x_pi, y_pi = step.panel_xy if step.panel_xy is not None else (step.x, float("nan"))
        log.patch(r.name, panel.job.panel, panel.job.side, step.patch, x_pi, y_pi, done_by, t0,
                  env.now)
