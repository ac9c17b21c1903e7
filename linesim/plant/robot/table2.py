"""XY-Table 2's state machine (5.1, Figure 5.2, Table 5.1) as one SimPy process, and the
handshake with XY-Table 1.

The process reads like the thesis's list of states.  Entering and leaving coupled
positioning is the handshake of 5.1: XY-Table 1 sends a :class:`Handover` at Handover
Position 1; XY-Table 2 takes it in its Idle State (its mailbox holds one), moves there,
elevates, clamps, and answers ``clamped`` (XY-Table 1 goes Coupled); at Handover Position 2
it answers ``released`` (XY-Table 1 goes Idle) and waits in Coupled Exit for ``lowered``
(XY-Table 1 is down and clear of its workspace).  Each event wakes only the table that waits
for it.
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

import simpy

from linesim.plant.robot.context import RobotContext
from linesim.plant.robot.conveyor2 import Conveyor2
from linesim.plant.robot.job import PanelOnLine
from linesim.plant.robot.positioning import Positioning
from linesim.plant.robot.table import Table
from linesim.plant.robot.tool import Tool

__all__ = ["Handover", "Table2State", "XYTable2"]


class Table2State(IntEnum):
    """States of XY-Table 2, numbered as in Table 5.1 (Initial is not simulated)."""

    IDLE = 0
    COUPLED_ENTER = 1
    COUPLED_POSITION = 2
    COUPLED_PATCH = 3
    COUPLED_EXIT = 4
    POSITION = 5
    PATCH = 6
    MOVE_OUT = 7


@dataclass(eq=False)
class Handover:
    """XY-Table 1's trigger of Coupled Enter: the panel, the lateral position ``y`` [m] of
    Handover Position 1, and XY-Table 2's answers."""

    panel: PanelOnLine
    y: float
    #: XY-Table 2 clamped the panel: XY-Table 1 goes Coupled
    clamped: simpy.Event
    #: XY-Table 2 reached Handover Position 2: XY-Table 1 goes Idle
    released: simpy.Event
    #: XY-Table 1 is lowered and clear: XY-Table 2 leaves Coupled Exit
    lowered: simpy.Event


class XYTable2(Table):
    """XY-Table 2: couples with XY-Table 1 at Handover Position 1, patches on alone from
    Handover Position 2 and moves the panel out onto Conveyor 2."""

    empty_mode = "empty2"

    def __init__(self, robot: RobotContext, positioning: Positioning, tool: Tool,
                 conveyor2: Conveyor2) -> None:
        super().__init__(robot, "table2", Table2State, robot.cfg.y_cnv2, positioning, tool)
        self.conveyor2 = conveyor2
        self._mailbox = simpy.Store(robot.env, capacity=1)

    def send_handover(self, panel: PanelOnLine, y: float) -> Handover:
        """XY-Table 1, Position State, state action 1: send Handover Position 1 (taken once
        XY-Table 2 is in Idle)."""
        env = self.robot.env
        h = Handover(panel, y, env.event(), env.event(), env.event())
        self._mailbox.put(h)
        return h

    # XY-Table 2's changes of its panel (which, where, its next step) are reported as
    # settled changes of ``robot.downstream`` (linesim.plant.signal): only this process makes
    # them, each is followed by a report before the process schedules an event or waits, and
    # nothing waits on the signal at the instant of a report but XY-Table 1 (on its feed-in
    # hold, a settled waiter) before this process goes on later.  The move-out's conveyor
    # move is reported by the next report (the empty table's) as it always was.
    def assign(self, panel: PanelOnLine | None) -> None:
        super().assign(panel)
        self.robot.downstream.fire(settled=True)  # the panel ahead of XY-Table 1 changed

    def progressed(self) -> None:
        self.robot.downstream.fire(settled=True)  # the panel ahead of XY-Table 1 moved on

    def run(self) -> Generator[simpy.Event, Any, None]:
        r, cfg, env = self.robot, self.robot.cfg, self.robot.env
        cnv2 = self.conveyor2
        while True:
            # -- Idle State: delete data, release, lower, stay; wait for the trigger
            self.assign(None)
            yield from self.set_clamped(False)
            yield from self.set_elevated(False)
            handover: Handover = yield self._mailbox.get()
            panel = handover.panel
            # -- Coupled Enter State: move to HO1, elevate, clamp once LB21 is interrupted
            self.enter(Table2State.COUPLED_ENTER)
            yield env.timeout(self.move_empty(handover.y))
            yield from self.set_elevated(True)
            if not panel.x > cfg.x_lb21 - r.control.action.tolerance:
                raise ValueError(f"panel {panel.id}: Handover Position 1 x = {panel.x:.3f} m does "
                                 f"not reach LB21 ({cfg.x_lb21} m); XY-Table 2 cannot clamp")
            yield from self.set_clamped(True)
            panel.next_step += 1  # HO1 marked
            self.assign(panel)
            handover.clamped.succeed()
            # -- Coupled Position / Coupled Patch States until Handover Position 2
            yield from self.position_and_patch(
                panel, "ho2", Table2State.COUPLED_POSITION, Table2State.COUPLED_PATCH,
                "coupled")
            handover.released.succeed()
            # -- Coupled Exit State: hold HO2 until XY-Table 1 is lowered
            self.enter(Table2State.COUPLED_EXIT)
            yield handover.lowered
            panel.next_step += 1  # HO2 marked
            self.progressed()
            # -- Position / Patch States until the Move-Out Position
            step = yield from self.position_and_patch(
                panel, "move_out", Table2State.POSITION, Table2State.PATCH, "table2")
            if not panel.rear >= cfg.x_lb21 - r.control.action.tolerance:
                raise ValueError(f"panel {panel.id}: at the Move-Out Position x = {step.x:.3f} "
                                 f"m its rear end is {panel.rear:.3f} m, before LB21 "
                                 f"({cfg.x_lb21} m): it cannot be moved out")
            panel.next_step += 1
            self.progressed()
            place = yield from cnv2.request()  # Conveyor 2 holds the previous panel: blocked
            # -- Move-Out State: return data, lower, belts and Conveyor 2 move the panel out
            yield from r.avail.begin()
            self.enter(Table2State.MOVE_OUT)
            if r.on_move_out is not None:  # the data set goes back, patches marked
                res = r.on_move_out(panel.job, list(panel.done))
                if isinstance(res, simpy.events.Event):
                    yield res
            yield from self.set_elevated(False)
            yield env.timeout(cnv2.move_out(panel))
            r.avail.end()
            self.y = cfg.y_cnv2
            env.process(cnv2.carry_on(panel, place))
            self.enter(Table2State.IDLE)
