"""XY-Table 1's state machine (5.1, Figure 5.2, Table 5.1) as one SimPy process.

The process reads like the thesis's list of states: each state's entry actions, state
actions and transition conditions in order.  The handshake into coupled positioning (5.1,
"a critical phase") goes through a :class:`~linesim.plant.robot.table2.Handover`: XY-Table 1
sends it at Handover Position 1 (state action 1 of its Position State), XY-Table 2 takes it
in its Idle State and answers through the handover's events.
"""

from __future__ import annotations

from collections.abc import Generator
from enum import IntEnum
from typing import Any

import simpy

from linesim.plant.robot.context import RobotContext
from linesim.plant.robot.conveyor1 import Conveyor1
from linesim.plant.robot.job import PanelOnLine
from linesim.plant.robot.positioning import Positioning
from linesim.plant.robot.table import Table
from linesim.plant.robot.table2 import Handover, Table2State, XYTable2
from linesim.plant.robot.tool import Tool
from linesim.record.probes import FeedInHeld

__all__ = ["Table1State", "XYTable1"]


class Table1State(IntEnum):
    """States of XY-Table 1, numbered as in Table 5.1 (Initial is not simulated)."""

    IDLE = 0
    FEED_IN = 1
    POSITION = 2
    PATCH = 3
    COUPLED = 4


class XYTable1(Table):
    """XY-Table 1: feeds the panel in from Conveyor 1 and patches it up to Handover
    Position 1, then moves it coupled with XY-Table 2."""

    def __init__(self, robot: RobotContext, positioning: Positioning, tool: Tool,
                 conveyor1: Conveyor1, table2: XYTable2) -> None:
        super().__init__(robot, "table1", Table1State, robot.cfg.y_cnv1, positioning, tool)
        self.conveyor1 = conveyor1
        self.table2 = table2

    def run(self) -> Generator[simpy.Event, Any, None]:
        r, cfg, env = self.robot, self.robot.cfg, self.robot.env
        cnv1, t2 = self.conveyor1, self.table2
        handover: Handover | None = None
        while True:
            # -- Idle State: delete data; release clamps; lower; move to feed-in; conveyor on
            self.assign(None)
            yield from self.set_clamped(False)
            yield from self.set_elevated(False)
            if handover is not None:  # lowered: clear of XY-Table 2's workspace
                handover.lowered.succeed()
            yield env.timeout(self.move_empty(cfg.y_cnv1))
            if not cnv1.queue:  # XY-Table 1 waits for a panel: the robot's input starves
                r.flow("starved")
            panel = yield from cnv1.wait_for_panel()
            r.flow("working")
            yield from self._hold_feed_in(panel)
            yield from r.avail.begin()  # feed-in: new work only while up
            # Conveyor 1 runs: the head panel moves to LB13 (Feed-In State's stop, 5.1);
            # the Feed-In transition fires when its front interrupts LB11.
            t_lb11, dur = cnv1.run_in(panel)
            t_start = env.now
            yield env.timeout(t_lb11)
            # -- Feed-In State: request the data set, engage the clamps
            panel.entered = env.now
            self.assign(panel)
            self.enter(Table1State.FEED_IN)
            r.log.event(env.now, r.name, "feed_in", panel.id)
            if r.on_feed_in is not None:
                res = r.on_feed_in(panel.job)
                if isinstance(res, simpy.events.Event):
                    yield res
            clamp = env.process(self.set_clamped(True))
            remaining = t_start + dur - env.now
            if remaining > 0:
                yield env.timeout(remaining)
            yield clamp
            r.avail.end()
            self.y = panel.y
            # state action 3: elevate once XY-Table 2 is in Idle or Move-Out
            yield from t2.wait_for(Table2State.IDLE, Table2State.MOVE_OUT)
            yield from self.set_elevated(True)
            # -- Position / Patch States until Handover Position 1
            step = yield from self.position_and_patch(
                panel, "ho1", Table1State.POSITION, Table1State.PATCH, "table1")
            # -- Position State, state action 1: at HO1 send XY-Table 2 the handover
            handover = t2.send_handover(panel, step.y)
            yield handover.clamped  # the handshake: XY-Table 2 clamped the panel
            # -- Coupled State: XY-Table 2 leads until it has reached Handover Position 2
            self.enter(Table1State.COUPLED)
            yield handover.released
            cnv1.feeding = None
            self.enter(Table1State.IDLE)

    def _hold_feed_in(self, panel: PanelOnLine) -> Generator:
        """Hold Conveyor 1 while the panel on XY-Table 2 may still come back over LB13.

        Beyond the thesis: a table-2 patch at ``x > L - x_ho`` puts the rear end at
        ``-x_ho``, behind LB13 (-0.175 m) whenever ``x_ho > 0.175 m``, where the next panel's
        feed-in stops.  The state machines of 5.1 do not exclude this collision; Conveyor 1
        starts only once the lowest rear position left in the program of the panel ahead
        clears LB13 by ``min_panel_gap``.
        """
        r = self.robot
        t2 = self.table2
        limit = r.cfg.x_lb13 + r.cfg.min_panel_gap

        def clear() -> bool:
            ahead = t2.panel
            return ahead is None or ahead is panel or ahead.lowest_rear() >= limit

        if not clear():
            t0 = r.env.now
            # (a settled waiter: XY-Table 2 reports its panel's progress as settled changes)
            yield from r.downstream.until(clear, settled=True)
            r.log.event(r.env.now, r.name, "interlock", panel.id, FeedInHeld(r.env.now - t0))
