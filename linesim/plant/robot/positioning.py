"""The tables' positioning actions (5.1, 5.2.1, 4.2.2): each one a call of the control
sub-simulation, whose duration the table's process waits; retries of an unconfirmed action
and the divert to rework; the interlock that keeps a gap to the panel ahead.

Faults: a positioning action that is not confirmed within the tolerance (1 mm,
``control.action.tolerance``; ``PositioningResult.confirmed``, or injected with
``RobotConfig.p_unconfirmed``) is repeated from where the panel is, up to
``positioning_retries`` times; then the panel is *diverted*: it skips its remaining patches
(the handover and move-out positions are still needed to get it off the robot, and they are
accepted as reached: the handshakes check the light barriers, not the tolerance), leaves by
move-out, and the line sends it to rework; ``RobotJob.diverted`` holds the reason.
"""

from __future__ import annotations

from collections.abc import Callable, Generator
from typing import Any, NamedTuple, Protocol

import numpy as np
import simpy

from linesim.plant.kinematics import P2P
from linesim.plant.robot.context import RobotContext
from linesim.plant.robot.job import PanelOnLine, RobotStep
from linesim.record.probes import (
    PositioningNotConfirmed,
    PositioningUnconfirmed,
    WaitedForPanelAhead,
)

__all__ = ["KinematicResult", "Positioner", "PositioningResultLike", "Positioning",
           "default_positioner", "kinematic_positioner"]


class PositioningResultLike(Protocol):
    """What the plant reads of a positioning action's result
    (:class:`linesim.control.PositioningResult`)."""

    @property
    def duration(self) -> float: ...

    @property
    def error_x(self) -> float: ...

    @property
    def error_y(self) -> float: ...

    @property
    def updates(self) -> int: ...


#: ``positioner(mode, start, target, panel_mass=, panel_length=, fidelity=, rng=)``
Positioner = Callable[..., PositioningResultLike]


def default_positioner(mode: Any, start: tuple[float, float], target: tuple[float, float],
                       *, panel_mass: float, panel_length: float, fidelity: Any,
                       rng: np.random.Generator, params: Any = None) -> PositioningResultLike:
    """:func:`linesim.control.simulate_positioning` (``mode`` and ``fidelity`` as it takes
    them)."""
    from linesim.control import simulate_positioning

    return simulate_positioning(mode, start, target, panel_mass=panel_mass,
                                panel_length=panel_length, fidelity=fidelity, rng=rng,
                                params=params)


class KinematicResult(NamedTuple):
    """A positioning action of the kinematic fidelity: on target after its time."""

    duration: float
    error_x: float = 0.0
    error_y: float = 0.0
    updates: int = 0
    confirmed: bool = True


def kinematic_positioner(control: Any) -> Positioner:
    """The kinematic fidelity of :func:`linesim.control.simulate_positioning` with the
    control parameters ``control``: the time-optimal trajectory time of the slower axis plus
    the settling time (6.2), the same floats (a test checks them against it), without its
    argument checks (the plant's moves come from validated programs) and without the
    compiled kernels (:func:`linesim.plant.kinematics.p2p_duration`)."""
    p2p_x, p2p_y = P2P(*control.limits.x.as_tuple()), P2P(*control.limits.y.as_tuple())
    settle = control.action.settling_time

    def positioner(mode: Any, start: tuple[float, float], target: tuple[float, float],
                   **_: Any) -> KinematicResult:
        t = max(p2p_x(target[0] - start[0]), p2p_y(target[1] - start[1]))
        return KinematicResult(t + settle)

    return positioner


class Positioning:
    """The drives of both tables and their real-time control, as the DES sees them."""

    def __init__(self, robot: RobotContext, positioner: Positioner | None,
                 outfeed: list[PanelOnLine],
                 on_table2: Callable[[], PanelOnLine | None]) -> None:
        self.robot = robot
        # the panels ahead of one being positioned, for the gap interlock: those moved out
        # onto Conveyor 2 (``outfeed``, its list) and the one on XY-Table 2
        self._outfeed = outfeed
        self._on_table2 = on_table2
        control = robot.control
        # the time-optimal durations of the two axes, for the motion record (and the kinematic
        # fidelity's action times)
        self._p2p_x = P2P(*control.limits.x.as_tuple())
        self._p2p_y = P2P(*control.limits.y.as_tuple())
        #: the kinematic fidelity's own positioner (:func:`kinematic_positioner`), whose time
        #: :meth:`_start` computes in place: no result object, each axis timed once
        self._kinematic = positioner is None and robot.fidelity == "kinematic"
        self._settle = control.action.settling_time
        if self._kinematic:
            positioner = kinematic_positioner(control)
        elif positioner is None:
            # the positioning sub-simulation with this robot's control parameters: its
            # dynamic fidelity through the runner that packs them once
            # (linesim.control.positioning.action_runner, the same floats)
            if robot.fidelity == "dynamic":
                from linesim.control.positioning import action_runner

                positioner = action_runner(control, ahead=True)
            else:
                def positioner(*args: Any, **kw: Any) -> PositioningResultLike:
                    return default_positioner(*args, params=control, **kw)
        self.positioner: Positioner = positioner
        #: the positioner's start of the action expected next, if it has one
        #: (linesim.control.positioning.ActionRunner.ahead: this robot's generator draws
        #: for no one else, so a table's next step usually is its next draw)
        self._ahead = getattr(positioner, "ahead", None)
        self._ctrl: dict[str, bool] = {}
        # signal names of the controllers by mode (5.1: coupled switches both tables), made
        # once
        self._ctrl_keys = {mode: tuple(f"{robot.name}.{tab}.ctrl" for tab in tables)
                           for mode, tables in (("table1", ("table1",)),
                                                ("table2", ("table2",)),
                                                ("coupled", ("table1", "table2")))}

    def controllers(self, mode: str, on: bool) -> bool:
        """Signal the real-time controllers of the table(s) of ``mode`` on or off (5.1:
        switched on and reset on entering a Position State, off for the patching action);
        returns whether any of them changed."""
        r, ctrl = self.robot, self._ctrl
        changed = False
        for key in self._ctrl_keys[mode]:
            if ctrl.get(key) != on:
                ctrl[key] = on
                changed = True
                r.log.signal(r.env.now, key, float(on))
        return changed

    def empty_move(self, mode: str, y0: float, y_to: float) -> tuple[float, float]:
        """Lateral move of an empty table (``mode`` ``empty1`` / ``empty2``: to the feed-in
        position, or to Handover Position 1 in Coupled Enter) from ``y0`` to ``y_to``: a
        positioning action of the empty table, the first mode of 5.2.1, through the control
        sub-simulation.  Returns its duration [s] and the slide's final position [m]."""
        if y_to == y0:
            return 0.0, y_to
        r = self.robot
        # (the panel arguments are not used for an empty table; nominal values keep the
        # sub-simulation's input checks satisfied)
        res = self.positioner(mode, (0.0, y0), (0.0, y_to), panel_mass=10.0, panel_length=2.0,
                              fidelity=r.fidelity, rng=r.rng)
        r.log.positioning(r.name, None, None, -1, "empty", mode, r.env.now, res.duration,
                          res.error_x, res.error_y, res.updates)
        return float(res.duration), y_to + res.error_y

    def position(self, panel: PanelOnLine, step: RobotStep, index: int
                 ) -> Generator[simpy.Event, Any, bool]:
        """One positioning action, repeated while it is not confirmed within the tolerance, at
        most ``positioning_retries`` times.  Returns whether the panel was confirmed on target."""
        r = self.robot
        cfg, env, av = r.cfg, r.env, r.avail
        if not self.gap_clear(panel, step.x):
            yield from self._keep_gap(panel, step.x)
        attempts = cfg.positioning_retries + 1
        for attempt in range(1, attempts + 1):
            if not av.begin_now():
                yield from av.begin()
            t_entry = env.now
            if self.controllers(step.mode, True) and cfg.t_controller_on > 0.0:
                # Position State, entry action 1 (5.1): controllers that are off are reset
                # and switched on before the panel moves; the action's record includes this
                # time
                yield env.timeout(cfg.t_controller_on)
            res, duration, x_true, y_true = self._start(panel, step, index, t_entry)
            yield env.timeout(duration)
            panel.x, panel.y = x_true, y_true
            av.end()
            confirmed = res is None or bool(getattr(res, "confirmed", True))
            if cfg.p_unconfirmed > 0.0 and r.fault_rng.random() < cfg.p_unconfirmed:
                confirmed = False  # injected fault
            if confirmed:
                return True
            err_x, err_y = (0.0, 0.0) if res is None else (res.error_x, res.error_y)
            r.log.event(env.now, r.name, "positioning_unconfirmed", panel.id,
                        PositioningUnconfirmed(panel.job.side, index, step.kind, attempt,
                                               attempts, err_x, err_y))
        return False

    def divert(self, panel: PanelOnLine, step: RobotStep, index: int) -> None:
        """Divert the panel to rework: remaining patches are skipped."""
        if panel.job.diverted is not None:
            return
        r = self.robot
        reason = PositioningNotConfirmed(panel.job.side, index, step.kind,
                                         r.cfg.positioning_retries + 1,
                                         r.control.action.tolerance)
        panel.job.diverted = reason
        r.diverted.append(panel.id)
        r.log.event(r.env.now, r.name, "divert", panel.id, reason)

    def _start(self, panel: PanelOnLine, step: RobotStep, index: int, t_entry: float
               ) -> tuple[PositioningResultLike | None, float, float, float]:
        """Start the action (entered at ``t_entry``) from where the panel is: its time, its
        motion and positioning records.  Returns the result (None from the kinematic
        fidelity: on target), the duration [s] to wait and where the panel ends up."""
        r = self.robot
        mode, job = step.mode, panel.job
        x0, y0 = panel.x, panel.y
        t0 = r.env.now
        if self._kinematic:  # kinematic_positioner's floats, each axis timed once
            t_move = max(self._p2p_x(step.x - x0), self._p2p_y(step.y - y0))
            duration = t_move + self._settle
            res, err_x, err_y, updates = None, 0.0, 0.0, 0
            # on target (+ 0.0 as with a result's zero errors: a target -0.0 ends at 0.0)
            x_true, y_true = step.x + 0.0, step.y + 0.0
        else:
            res = self.positioner(mode, (x0, y0), (step.x, step.y), panel_mass=job.mass,
                                  panel_length=job.length, fidelity=r.fidelity, rng=r.rng)
            duration, err_x, err_y, updates = res.duration, res.error_x, res.error_y, res.updates
            x_true, y_true = step.x + err_x, step.y + err_y
            if self._ahead is not None and index + 1 < len(job.steps):
                # the panel's next step from where this one leaves it: computed meanwhile
                # (taken only if it is the action asked for next, with the same draws)
                nxt = job.steps[index + 1]
                self._ahead(nxt.mode, (x_true, y_true), (nxt.x, nxt.y), panel_mass=job.mass,
                            panel_length=job.length, rng=r.rng)
            # the motion record's move: the time-optimal profile to where the panel ends
            t_move = max(self._p2p_x(x_true - x0), self._p2p_y(y_true - y0))
        t_move = min(t_move, duration)
        log = r.log
        log.motion(r.name, job.panel, t0, t0 + duration, t_move, x0, x_true, y0, y_true, "p2p",
                   mode)
        log.positioning(r.name, job.panel, job.side, index, step.kind, mode, t_entry,
                        t0 - t_entry + duration, err_x, err_y, updates)
        return res, duration, x_true, y_true

    def gap_clear(self, panel: PanelOnLine, x_to: float) -> bool:
        """Whether ``panel`` at the target ``x_to`` keeps ``min_panel_gap`` to the panel
        ahead (on XY-Table 2, or moved out onto Conveyor 2)."""
        gap = self.robot.cfg.min_panel_gap
        ahead = self._on_table2()
        if ahead is not None and ahead is not panel and not x_to <= ahead.rear - gap:
            return False
        return all(x_to <= p.rear - gap for p in self._outfeed if p is not panel)

    def _keep_gap(self, panel: PanelOnLine, x_to: float) -> Generator:
        """Interlock (beyond the thesis's state logic): wait until :meth:`gap_clear`."""
        r = self.robot
        t0 = r.env.now
        # waiting for a panel that Conveyor 2 cannot hand on: the robot is blocked
        blocked = bool(self._outfeed)
        if blocked:
            r.flow("blocked")
        yield from r.downstream.until(lambda: self.gap_clear(panel, x_to))
        if blocked:
            r.flow("unblocked")
        r.log.event(r.env.now, r.name, "interlock", panel.id,
                    WaitedForPanelAhead(r.env.now - t0))
