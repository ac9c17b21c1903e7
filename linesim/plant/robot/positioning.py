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

from linesim.plant.kinematics import p2p_duration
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
    lim_x, lim_y = control.limits.x.as_tuple(), control.limits.y.as_tuple()
    settle = control.action.settling_time

    def positioner(mode: Any, start: tuple[float, float], target: tuple[float, float],
                   **_: Any) -> KinematicResult:
        t = max(p2p_duration(target[0] - start[0], *lim_x),
                p2p_duration(target[1] - start[1], *lim_y))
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
        self._lim_x = control.limits.x.as_tuple()
        self._lim_y = control.limits.y.as_tuple()
        if positioner is None and robot.fidelity == "kinematic":
            positioner = kinematic_positioner(control)
        elif positioner is None:
            # the positioning sub-simulation gets this robot's control parameters

            def positioner(*args: Any, **kw: Any) -> PositioningResultLike:
                return default_positioner(*args, params=control, **kw)
        self.positioner: Positioner = positioner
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
        r.log.add("positioning", station=r.name, panel=None, side=None, step=-1,
                  kind="empty", mode=mode, start=r.env.now, duration=res.duration,
                  error_x=res.error_x, error_y=res.error_y, updates=res.updates)
        return float(res.duration), y_to + res.error_y

    def position(self, panel: PanelOnLine, step: RobotStep, index: int
                 ) -> Generator[simpy.Event, Any, bool]:
        """One positioning action, repeated while it is not confirmed within the tolerance, at
        most ``positioning_retries`` times.  Returns whether the panel was confirmed on target."""
        r = self.robot
        cfg = r.cfg
        yield from self.keep_gap(panel, step.x)
        attempts = cfg.positioning_retries + 1
        av = r.avail
        for attempt in range(1, attempts + 1):
            if not av.begin_now():
                yield from av.begin()
            res = yield from self._once(panel, step, index)
            av.end()
            confirmed = bool(getattr(res, "confirmed", True))
            if cfg.p_unconfirmed > 0.0 and r.fault_rng.random() < cfg.p_unconfirmed:
                confirmed = False  # injected fault
            if confirmed:
                return True
            r.log.event(r.env.now, r.name, "positioning_unconfirmed", panel.id,
                        PositioningUnconfirmed(panel.job.side, index, step.kind, attempt,
                                               attempts, res.error_x, res.error_y))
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

    def _once(self, panel: PanelOnLine, step: RobotStep, index: int
              ) -> Generator[simpy.Event, Any, PositioningResultLike]:
        r = self.robot
        mode, job, log = step.mode, panel.job, r.log
        t_entry = r.env.now
        if self.controllers(mode, True) and r.cfg.t_controller_on > 0.0:
            # Position State, entry action 1 (5.1): controllers that are off are reset and
            # switched on before the panel moves; the action's record includes this time
            yield r.env.timeout(r.cfg.t_controller_on)
        x0, y0 = panel.x, panel.y
        res = self.positioner(mode, (x0, y0), (step.x, step.y), panel_mass=job.mass,
                              panel_length=job.length, fidelity=r.fidelity, rng=r.rng)
        t0 = r.env.now
        duration = res.duration
        x_true, y_true = step.x + res.error_x, step.y + res.error_y
        tx = p2p_duration(x_true - x0, *self._lim_x)
        ty = p2p_duration(y_true - y0, *self._lim_y)
        t_move = min(max(tx, ty), duration)
        log.add("motion", station=r.name, panel=job.panel, start=t0, end=t0 + duration,
                t_move=t_move, x0=x0, x1=x_true, y0=y0, y1=y_true, profile="p2p", by=mode)
        log.add("positioning", station=r.name, panel=job.panel, side=job.side, step=index,
                kind=step.kind, mode=mode, start=t_entry, duration=t0 - t_entry + duration,
                error_x=res.error_x, error_y=res.error_y, updates=res.updates)
        yield r.env.timeout(duration)
        panel.x, panel.y = x_true, y_true
        return res

    def keep_gap(self, panel: PanelOnLine, x_to: float) -> Generator:
        """Interlock (beyond the thesis's state logic): keep ``min_panel_gap`` to the panel
        ahead (on XY-Table 2, or moved out onto Conveyor 2) at the target ``x_to``."""
        r = self.robot
        gap = r.cfg.min_panel_gap
        outfeed, on_table2 = self._outfeed, self._on_table2

        def clear() -> bool:
            ahead = on_table2()
            if ahead is not None and ahead is not panel and not x_to <= ahead.rear - gap:
                return False
            return all(x_to <= p.rear - gap for p in outfeed if p is not panel)

        if not clear():
            t0 = r.env.now
            # waiting for a panel that Conveyor 2 cannot hand on: the robot is blocked
            blocked = bool(outfeed)
            if blocked:
                r.flow("blocked")
            yield from r.downstream.until(clear)
            if blocked:
                r.flow("unblocked")
            r.log.event(r.env.now, r.name, "interlock", panel.id,
                        WaitedForPanelAhead(r.env.now - t0))
