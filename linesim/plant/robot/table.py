"""What both xy-tables share: their state (numbered as in Table 5.1), the panel they hold, the
lift and the clamps (Figure 2.2), and the probes that record them."""

from __future__ import annotations

from collections.abc import Generator
from enum import IntEnum
from typing import Any

import simpy

from linesim.plant.robot.context import RobotContext
from linesim.plant.robot.job import PanelOnLine, RobotStep, StepKind
from linesim.plant.robot.positioning import Positioning
from linesim.plant.robot.tool import Tool

__all__ = ["Table"]


class Table:
    """One xy-table's bookkeeping: state, panel, lift, clamps, lateral slide position.

    A process waiting for the table to reach some states (:meth:`wait_for`) wakes only at a
    transition into one of them, not at every transition.
    """

    #: the positioning mode of the empty table (5.2.1, first mode)
    empty_mode = "empty1"

    def __init__(self, robot: RobotContext, name: str, states: type[IntEnum], y: float,
                 positioning: Positioning, tool: Tool) -> None:
        self.robot = robot
        self.positioning = positioning
        self.tool = tool
        #: the tables that may hold a panel with this one (both, while coupled)
        self.holders: tuple[Table, ...] = (self,)
        self.name = name
        self.states = states
        # the names the probes write, made once (the state machines run ~10^5 transitions
        # per shift)
        self.component = f"{robot.name}.{name}"
        self._codes = {s: (int(s), s.name.lower()) for s in states}
        self._sig_id = f"{self.component}.id"
        self._sig_elv = f"{self.component}.elv"
        self._sig_clp = f"{self.component}.clp"
        self.state: IntEnum = states(0)
        self.panel: PanelOnLine | None = None
        self.elevated = False
        self.clamped = False
        self.y = y
        self.last_change = 0.0
        # the events of the processes waiting for the table to enter a state, by state
        self._awaited: dict[IntEnum, list[simpy.Event]] = {}
        self._env, self._log = robot.env, robot.log  # (bound once: ~10^5 transitions a shift)

    def enter(self, state: IntEnum) -> None:
        """A transition of the state machine (5.1): probe it and wake who waits for it."""
        self.state = state
        now = self.last_change = self._env.now
        code, name = self._codes[state]
        panel = self.panel
        self._log.state(now, self.component, code, name,
                        None if panel is None else panel.job.panel)
        waiting = self._awaited.pop(state, None)
        if waiting is not None:
            for ev in waiting:
                if not ev.triggered:  # (also awaited in another state, entered before)
                    ev.succeed()

    def wait_for(self, *states: IntEnum) -> Generator:
        """Wait until the table is in one of ``states`` (woken by a transition into one)."""
        while self.state not in states:
            ev = self._env.event()
            for s in states:
                self._awaited.setdefault(s, []).append(ev)
            yield ev

    def assign(self, panel: PanelOnLine | None) -> None:
        """The panel data set the table works on (None: deleted)."""
        self.panel = panel
        r = self.robot
        r.log.signal(r.env.now, self._sig_id, r.panel_number(panel))

    def set_elevated(self, value: bool) -> Generator:
        """Elevate or lower the table (T_z)."""
        if self.elevated != value:
            r = self.robot
            yield r.env.timeout(r.cfg.t_lift)
            self.elevated = value
            r.log.signal(r.env.now, self._sig_elv, float(value))

    def set_clamped(self, value: bool) -> Generator:
        """Engage or release the clamps (T_c)."""
        if self.clamped != value:
            r = self.robot
            yield r.env.timeout(r.cfg.t_clamp)
            self.clamped = value
            r.log.signal(r.env.now, self._sig_clp, float(value))

    def position_and_patch(self, panel: PanelOnLine, until: StepKind, position: IntEnum,
                           patch: IntEnum, done_by: str
                           ) -> Generator[simpy.Event, Any, RobotStep]:
        """A Position State and its Patch State (5.1), alternating through the program until
        the panel is positioned at the special position ``until`` (HO1, HO2 or Move-Out);
        returns that step.  A diverted panel skips its remaining patches."""
        pos, tool, holders = self.positioning, self.tool, self.holders
        job = panel.job
        steps = job.steps
        while True:
            if job.diverted is not None:
                panel.skip_to(until)
                self.progressed()
            self.enter(position)
            i = panel.next_step
            step = steps[i]
            if not (yield from pos.position(panel, step, i)):
                pos.divert(panel, step, i)
            for t in holders:
                if t.panel is panel:
                    t.y = panel.y
            self.progressed()
            if step.kind == until:
                return step
            panel.next_step += 1
            self.progressed()
            if job.diverted is not None:
                continue
            self.enter(patch)
            yield from tool.patch(panel, step, done_by)

    def progressed(self) -> None:
        """The table's panel moved or went on to its next step (for who waits on that)."""

    def move_empty(self, y_to: float) -> float:
        """Move the empty table laterally to ``y_to``; returns the duration [s]."""
        duration, self.y = self.positioning.empty_move(self.empty_mode, self.y, y_to)
        return duration

    def describe(self) -> str:
        p = self.panel.id if self.panel else "none"
        return (f"{self.name} in {self.state.name} since t={self.last_change:.3f} s "
                f"(panel {p}, elevated={self.elevated}, clamped={self.clamped})")
