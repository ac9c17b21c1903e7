"""The patching tool (Figure 2.2, 2.2.2): drilling and gluing one patch takes T_p.

Both tables use the one tool, an :class:`~linesim.plant.exclusive.Exclusive` resource (one
unit, SimPy's request and release protocol).  The Patch State of
either table (5.1): controllers off, the tool activated for T_p, the position marked done.
"""

from __future__ import annotations

from collections.abc import Generator

from linesim.plant.exclusive import Exclusive, nothing_else_now
from linesim.plant.robot.context import RobotContext
from linesim.plant.robot.job import PanelOnLine, RobotStep
from linesim.plant.robot.positioning import Positioning

__all__ = ["Tool"]


class Tool:
    """The patching tool, shared by the two tables."""

    def __init__(self, robot: RobotContext, positioning: Positioning) -> None:
        self.robot = robot
        self.positioning = positioning
        self.resource = Exclusive(robot.env)
        self._sig = f"{robot.name}.tool.trg"

    def patch(self, panel: PanelOnLine, step: RobotStep, done_by: str) -> Generator:
        """Patch State (5.1): controllers off, tool activated for T_p, position marked."""
        r = self.robot
        self.positioning.controllers(step.mode, False)
        env, log, av, tool = r.env, r.log, r.avail, self.resource
        # the table comes from its positioning action (its own timeout resumed it): free and
        # with nothing else due now, it takes the tool at once (see linesim.plant.exclusive)
        req = None
        if not (nothing_else_now(env) and tool.seize()):
            req = tool.request()
            yield req
        try:
            if not av.begin_now():
                yield from av.begin()
            t0 = env.now
            log.signal(t0, self._sig, 1.0)
            yield env.timeout(r.cfg.t_patch)
            log.signal(env.now, self._sig, 0.0)
            av.end()
        finally:
            tool.hand_back(req)
        panel.done.append(step.patch if step.patch is not None else -1)
        x_pi, y_pi = step.panel_xy if step.panel_xy is not None else (step.x, float("nan"))
        log.patch(r.name, panel.job.panel, panel.job.side, step.patch, x_pi, y_pi, done_by, t0,
                  env.now)
