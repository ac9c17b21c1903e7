"""Breakdowns and the shift calendar of a station ("faults and bad days").

The thesis gives no failure data for the plant (2.3 describes the stations only), so the
model here is a stated assumption, configured per station in YAML
(:class:`linesim.config.plant.StationFaults`) and off by default:

* **Breakdowns.**  Times to failure (mean ``mtbf``) and to repair (mean ``mttr``) are
  drawn from the station's own random stream (exponential by default; lognormal or
  constant).  The failure clock runs from the end of the previous repair; a failure that
  falls into a break is deferred to the break's end (an idle station does not wear).
* **Pre-emption at the next safe point.**  A failure does not tear a panel out of an action
  in progress: the station finishes the action it is doing (a scan, an identification, a
  turn; for a robot the positioning, patching, feed-in or move-out in progress) and then
  stops; the repair starts when it has stopped.  While down it starts no new work.  A
  station that is idle or waiting (starved, blocked) when the failure comes stops at once.
* **Breaks.**  At a break's scheduled start the station stops taking new work; it goes on
  break at its next safe point and resumes at the scheduled end (a break whose start is
  delayed by a long action is shorter; one that never starts is skipped with an event).
  Breaks repeat every ``shift_hours``.

Every interval appears in the state table of the station's component as ``down`` or
``break`` (so the KPI state shares and the utilisation see them), and the events table gets
``breakdown``/``repaired``/``break_start``/``break_end`` with the reason.  The station
routes its own state changes through :meth:`Availability.state`, which shows them only
while the station is up and restores the last one when it comes back.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable, Generator

import numpy as np
import simpy

from linesim.config.plant import BreakdownConfig, CalendarConfig, StationFaults
from linesim.record import EventLog
from linesim.record.probes import BREAK_OVER, REPAIRED, Breakdown, BreakSkipped, BreakStart

__all__ = ["Availability", "draw_duration", "fault_rng", "STATE_DOWN", "STATE_BREAK"]

#: State codes of the two fault states in the state table (station codes are small
#: non-negative integers; these stay clear of them).
STATE_DOWN = 90
STATE_BREAK = 91

#: ``spawn_key`` prefix of the fault streams: a child of the run's SeedSequence that no
#: other component uses, so the streams of runs without faults stay unchanged.
FAULT_STREAM = 8


def fault_rng(seed: int, component: str, purpose: int = 0) -> np.random.Generator:
    """The independent random stream of ``component``'s faults in the run ``seed``.

    Keyed by the component's name (CRC-32), so that adding a station does not change the
    streams of the others.
    """
    key = (FAULT_STREAM, zlib.crc32(component.encode()), purpose)
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))


def draw_duration(rng: np.random.Generator, kind: str, mean: float, cv: float) -> float:
    """One draw [same unit as ``mean``] of a positive duration with the given mean."""
    if kind == "constant":
        return float(mean)
    if kind == "exponential":
        return float(rng.exponential(mean))
    if kind == "lognormal":
        s2 = math.log1p(cv * cv)
        return float(rng.lognormal(math.log(mean) - 0.5 * s2, math.sqrt(s2)))
    raise ValueError(f"distribution must be exponential, lognormal or constant, got {kind!r}")


class Availability:
    """Whether one station may work: up, down (breakdown) or on a break.

    Parameters
    ----------
    env, log
        The simulation and its event log.
    component
        The state-table component whose states the faults override (e.g. ``"scanner"``,
        ``"line1.robot1.flow"``); events are logged under ``station``.
    station
        The station's name in events.
    faults
        The station's fault config; ``calendar`` is used when it has none of its own.
    rng
        The station's fault stream (:func:`fault_rng`).
    """

    def __init__(self, env: simpy.Environment, log: EventLog, component: str, station: str,
                 faults: StationFaults | None, calendar: CalendarConfig | None,
                 rng: np.random.Generator) -> None:
        self.env, self.log, self.component, self.station = env, log, component, station
        self.rng = rng
        faults = faults or StationFaults()
        self.breakdowns: BreakdownConfig | None = faults.breakdowns
        self.calendar = faults.calendar if faults.calendar is not None else calendar
        self.down = False
        self.on_break = False
        self._break_due = False  # a break has started on the clock, not yet at the station
        self._failure_due = False
        self._busy = 0  # actions in progress
        self.last_resumed = 0.0  # [s] when the station last came back from down / break
        self._shown: tuple[int, str, str | None] | None = None  # station's own state
        self._displayed: str | None = None
        self._change = env.event()
        self._idle = env.event()
        self.enabled = self.breakdowns is not None or bool(self.calendar
                                                             and self.calendar.breaks)
        if self.breakdowns is not None:
            env.process(self._failures())
        if self.calendar is not None and self.calendar.breaks:
            env.process(self._breaks())

    # -- the station's side --------------------------------------------------------------
    @property
    def available(self) -> bool:
        """True when the station may start an action."""
        return not (self.down or self.on_break or self._failure_due or self._break_due)

    def state(self, t: float, state: int, name: str, panel: str | None = None) -> None:
        """The station enters ``state``; shown unless it is down or on a break."""
        self._shown = (state, name, panel)
        if not (self.down or self.on_break):
            self.log.state(t, self.component, state, name, panel)

    def next_change(self) -> simpy.Event:
        """An event that fires at the station's next change of availability (a breakdown or
        break coming due, a repair, a break's end)."""
        return self._change

    def take(self, request: Callable[[], simpy.Event],
             withdraw: Callable[[simpy.Event], None]) -> Generator:
        """Wait for what ``request()`` asks for (a panel from the buffer or an infeed), asking
        only while the station is available; a breakdown or break that comes due while it
        waits withdraws the request (``withdraw(req)``), so nothing is handed to a stopped
        station, and it asks again once the station is back.  Returns the event's value."""
        while True:
            while not self.available:
                yield from self.begin()
                self.end()
            req = request()
            while not req.triggered and self.available:
                yield req | self.next_change()
            if req.triggered:
                return req.value
            withdraw(req)

    def begin(self) -> Generator:
        """Wait until the station may start an action, then count it as in progress."""
        while not self.available:
            yield self._change
        self._busy += 1

    def begin_now(self) -> bool:
        """:meth:`begin` without waiting: True (and the action counted as in progress) if
        the station may start it now, else False and nothing changes (wait with
        :meth:`begin`).  Saves a generator per action on the hot path of the robots."""
        if self.available:
            self._busy += 1
            return True
        return False

    def end(self) -> None:
        """The action in progress is done (a safe point)."""
        self._busy -= 1
        if self._busy == 0 and self._idle.callbacks:  # no SimPy event unless awaited
            ev, self._idle = self._idle, self.env.event()
            ev.succeed()

    def _changed(self) -> None:
        ev, self._change = self._change, self.env.event()
        ev.succeed()

    def _stopped(self) -> Generator:
        """Wait for the next safe point (no action in progress)."""
        while self._busy > 0:
            yield self._idle

    def _show(self) -> None:
        now = self.env.now
        what = "down" if self.down else ("break" if self.on_break else None)
        if what == self._displayed:
            return
        self._displayed = what
        if what == "down":
            self.log.state(now, self.component, STATE_DOWN, "down")
        elif what == "break":
            self.log.state(now, self.component, STATE_BREAK, "break")
        else:
            self.last_resumed = now
            if self._shown is not None:
                self.log.state(now, self.component, *self._shown)

    # -- processes ------------------------------------------------------------------------
    def _failures(self) -> Generator:
        b, env = self.breakdowns, self.env
        assert b is not None
        while True:
            yield env.timeout(3600.0 * draw_duration(self.rng, b.ttf, b.mtbf, b.ttf_cv))
            while self.on_break or self._break_due:  # idle on a break: deferred
                yield self._change
            self._failure_due = True
            self._changed()
            t_fail = env.now
            yield from self._stopped()
            self._failure_due = False
            self.down = True
            self._show()
            ttr = 3600.0 * draw_duration(self.rng, b.ttr, b.mttr, b.ttr_cv)
            self.log.event(env.now, self.station, "breakdown", None,
                           Breakdown(t_fail, env.now - t_fail, ttr))
            yield env.timeout(ttr)
            self.down = False
            self._show()
            self.log.event(env.now, self.station, "repaired", None, REPAIRED)
            self._changed()

    def _breaks(self) -> Generator:
        cal, env = self.calendar, self.env
        assert cal is not None
        shift = 3600.0 * cal.shift_hours
        spans = sorted((3600.0 * b.start, 3600.0 * (b.start + b.duration)) for b in cal.breaks)
        k = 0
        while True:
            for a, b in spans:
                start, stop = k * shift + a, k * shift + b
                if start > env.now:
                    yield env.timeout(start - env.now)
                self._break_due = True
                self._changed()
                # go on break at the next safe point, unless the break is over by then
                idle = env.process(self._stopped())
                yield idle | env.timeout(max(stop - env.now, 0.0))
                self._break_due = False
                if not idle.triggered or env.now >= stop:
                    self.log.event(env.now, self.station, "break_skipped", None,
                                   BreakSkipped(a, b - a))
                    self._changed()
                    continue
                self.on_break = True
                self._show()
                self.log.event(env.now, self.station, "break_start", None, BreakStart(a, b - a))
                yield env.timeout(stop - env.now)
                self.on_break = False
                self._show()
                self.log.event(env.now, self.station, "break_end", None, BREAK_OVER)
                self._changed()
            k += 1
