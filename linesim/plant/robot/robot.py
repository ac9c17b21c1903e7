"""The patching robot assembled from its parts (Figure 2.2), and a run of one robot."""

from __future__ import annotations

import math
from collections.abc import Callable, Generator, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
import simpy

from linesim.config import ControlParams, RobotConfig, RobotLimits
from linesim.config.control import Fidelity
from linesim.plant.environment import Environment, quiet_gc
from linesim.plant.faults import Availability
from linesim.plant.robot.conveyor1 import Conveyor1
from linesim.plant.robot.conveyor2 import Conveyor2
from linesim.plant.robot.job import PanelOnLine, RobotJob
from linesim.plant.robot.positioning import Positioner, Positioning
from linesim.plant.robot.table1 import XYTable1
from linesim.plant.robot.table2 import XYTable2
from linesim.plant.robot.tool import Tool
from linesim.plant.signal import Signal
from linesim.plant.station import Inbox
from linesim.record import EventLog
from linesim.record.probes import FaultIgnored

__all__ = ["DeadlockError", "Robot", "RobotRun", "simulate_robot"]

_FLOW_CODES = {"working": 0, "starved": 1, "blocked": 2}
_DEFAULT_CONTROL = ControlParams()


class DeadlockError(RuntimeError):
    """The robot's state machines stopped making progress while holding work."""


class Robot:
    """One patching robot: Conveyor 1, two xy-tables, the tool and Conveyor 2.

    Parameters
    ----------
    env
        The SimPy environment.
    name
        Component name used in the event log (e.g. ``"line1.robot1"``).
    cfg
        Robot parameters (defaults from the thesis).
    limits
        The axis limits, when ``control`` is not given (else they must be its limits).
    log
        The event log the robot's probes write to.
    rng
        Seeded generator for the positioning sub-simulations.
    positioner
        The positioning sub-simulation; :func:`linesim.control.simulate_positioning`.
    on_feed_in, on_move_out
        Hooks called with the job when the panel data set is requested at feed-in and
        returned at move-out (5.1); the knowledge repository connects here.
    on_leave
        Called with the job when a panel has left the robot on Conveyor 2 (the hand-on to
        the next station; an event it returns keeps the panel on Conveyor 2 until it fires).
    availability
        Breakdowns and breaks of the robot (:mod:`linesim.plant.faults`); none if None.
        Its component should be ``f"{name}.flow"``.
    fault_rng
        Stream of the injected positioning failures (``cfg.p_unconfirmed``).
    places
        Places for waiting panels on Conveyor 1, counting those on their way (the
        robot's inbox, :attr:`inbox`).
    control
        The control parameters of its positioning actions, axis limits included (thesis
        defaults if None); the default positioner simulates every action with them, and the
        light barriers count a panel within ``control.action.tolerance`` as positioned.
    fidelity
        How positioning actions are simulated (kinematic or dynamic).
    """

    def __init__(
        self,
        env: simpy.Environment,
        name: str = "robot",
        cfg: RobotConfig | None = None,
        limits: RobotLimits | None = None,
        log: EventLog | None = None,
        rng: np.random.Generator | None = None,
        positioner: Positioner | None = None,
        on_feed_in: Callable[[RobotJob], Any] | None = None,
        on_move_out: Callable[[RobotJob, list[int]], Any] | None = None,
        on_leave: Callable[[RobotJob], Any] | None = None,
        availability: Availability | None = None,
        fault_rng: np.random.Generator | None = None,
        places: float = 1,
        control: ControlParams | None = None,
        fidelity: Fidelity = "kinematic",
    ) -> None:
        self.env = env
        self.name = name
        self.cfg = cfg or RobotConfig()
        if control is None:
            control = _DEFAULT_CONTROL if limits is None else ControlParams(limits=limits)
        elif limits is not None and limits != control.limits:
            raise ValueError(f"{name}: limits differ from control.limits; give one of them")
        self.control = control
        self.limits: RobotLimits = control.limits
        self.fidelity = fidelity
        self.log = log or EventLog()
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.avail = availability or Availability(env, self.log, f"{name}.flow", name, None,
                                                  None, np.random.default_rng(0))
        self.fault_rng = fault_rng if fault_rng is not None else np.random.default_rng(0)
        self.on_feed_in = on_feed_in
        self.on_move_out = on_move_out
        self.on_leave = on_leave
        self.diverted: list[str] = []
        #: panels that have left the robot (a count: a shift's panels are not held)
        self.finished = 0
        #: the panels downstream of XY-Table 1 moved on (XY-Table 2's, Conveyor 2's)
        self.downstream = Signal(env)
        #: a panel has left the robot
        self.left = Signal(env)
        self._numbers: dict[str, int] = {}
        self._flow_state = -1
        self._blocked = self._starved = False
        if control.camera.dropout > 0.0 and fidelity == "kinematic":
            self.log.event(env.now, name, "fault_ignored", None,
                           FaultIgnored("control.camera.dropout",
                                        "kinematic fidelity has no camera"))
        # the parts, each given what it works with
        self.conveyor1 = Conveyor1(self, places)
        self.conveyor2 = Conveyor2(self)
        self.positioning = Positioning(self, positioner, self.conveyor2.panels,
                                       lambda: self.table2.panel)
        self.tool = Tool(self, self.positioning)
        self.table2 = XYTable2(self, self.positioning, self.tool, self.conveyor2)
        self.table1 = XYTable1(self, self.positioning, self.tool, self.conveyor1, self.table2)
        self.table1.holders = self.table2.holders = (self.table1, self.table2)
        self._procs = [env.process(self.table1.run()), env.process(self.table2.run()),
                       env.process(self._watchdog())]
        for table in (self.table1, self.table2):
            table.enter(table.states(0))
        self.flow("starved")

    # -- the station's face ---------------------------------------------------------------
    @property
    def inbox(self) -> Inbox:
        """Conveyor 1's places: reserve one before handing a panel on (:meth:`feed`)."""
        return self.conveyor1.inbox

    def feed(self, job: RobotJob, x: float | None = None) -> PanelOnLine:
        """Put a panel on Conveyor 1 (into the place reserved for it, or a free one)."""
        return self.conveyor1.feed(job, x)

    @property
    def queue(self) -> list[PanelOnLine]:
        """The panels waiting on Conveyor 1, in order."""
        return self.conveyor1.queue

    @property
    def outfeed(self) -> list[PanelOnLine]:
        """The panels moved out onto Conveyor 2 and not yet handed on."""
        return self.conveyor2.panels

    @property
    def busy(self) -> bool:
        return bool(self.queue or self.table1.panel or self.table2.panel)

    # -- what the parts share -------------------------------------------------------------
    def flow(self, what: str) -> None:
        """Robot-level flow state for blocking / starving KPIs: 2 blocked while XY-Table 2
        cannot move out because Conveyor 2 cannot hand the previous panel on; else 1 starved
        while XY-Table 1 waits for a panel; else 0 working."""
        if what == "blocked":
            self._blocked = True
        elif what == "unblocked":
            self._blocked = False
        elif what == "starved":
            self._starved = True
        else:
            self._starved = False
        what = "blocked" if self._blocked else ("starved" if self._starved else "working")
        code = _FLOW_CODES[what]
        if code != self._flow_state:
            self._flow_state = code
            self.avail.state(self.env.now, code, what)

    def panel_number(self, panel: PanelOnLine | None) -> int:
        """The panel's number on this robot (the tables' ``id`` signals; 0: none)."""
        if panel is None:
            return 0
        return self._numbers.setdefault(panel.id, len(self._numbers) + 1)

    # -- watchdog ----------------------------------------------------------------------
    def _watchdog(self) -> Generator:
        """Turn a deadlock (no transition for ``watchdog_timeout`` while holding work)
        into a :class:`DeadlockError` naming the states of both tables."""
        timeout = self.cfg.watchdog_timeout
        t1, t2 = self.table1, self.table2
        while True:
            yield self.env.timeout(timeout / 4)
            if not self.avail.available:  # down or on a break: not a deadlock
                continue
            last = max(t1.last_change, t2.last_change, self.avail.last_resumed)
            holding = t1.panel is not None or t2.panel is not None
            if holding and self.env.now - last >= timeout:
                raise DeadlockError(self.describe_deadlock())

    def describe_deadlock(self) -> str:
        return (f"{self.name}: no state transition for {self.cfg.watchdog_timeout:.0f} s at "
                f"t={self.env.now:.3f} s: {self.table1.describe()}; {self.table2.describe()}; "
                f"{len(self.queue)} panel(s) waiting on Conveyor 1")


def simulate_robot(
    jobs: Iterable[RobotJob],
    *,
    cfg: RobotConfig | None = None,
    limits: RobotLimits | None = None,
    seed: int = 0,
    positioner: Positioner | None = None,
    until: float | None = None,
    control: ControlParams | None = None,
    fidelity: Fidelity = "kinematic",
) -> RobotRun:
    """Run one robot over ``jobs`` (all on Conveyor 1 at t = 0, in order) to completion.

    Raises :class:`DeadlockError` if the state machines get stuck, and ``RuntimeError`` if
    the run ends with panels still on the robot.
    """
    env = Environment()
    log = EventLog()
    robot = Robot(env, "robot", cfg=cfg, limits=limits, log=log,
                  rng=np.random.default_rng(seed), positioner=positioner, places=math.inf,
                  control=control, fidelity=fidelity)
    jobs = list(jobs)
    for job in jobs:
        robot.feed(job)
    stop = env.event()

    def _done() -> Generator:
        yield from robot.left.until(lambda: robot.finished == len(jobs))
        stop.succeed()

    env.process(_done())
    with quiet_gc():
        env.run(until=stop if until is None else until)
    log.close(env.now)
    if until is None and robot.finished != len(jobs):
        raise RuntimeError(robot.describe_deadlock())
    return RobotRun(robot=robot, log=log, end=env.now)


@dataclass
class RobotRun:
    """The result of :func:`simulate_robot`: the robot, its log and the end time."""

    robot: Robot
    log: EventLog
    end: float

    def frames(self) -> dict[str, Any]:
        return self.log.frames()
