"""The whole patching plant as a tree of SimPy components built from one layout (2.3).

Inbound storage -> defect scanner (panel analysis, entry in the knowledge repository, which
triggers the optimisation stack) -> buffer storage (scheduling) -> lines: fingerprinter ->
robot -> [turner -> robot] -> outbound storage; failures go to rework or reject.  Each
station is a module of its own (:mod:`.scanner`, :mod:`.buffer`, :mod:`.fingerprinter`,
:mod:`.robot`, :mod:`.turner`, :mod:`.outbound`, assembled into lines by :mod:`.line`) and
hands panels on through the station protocol (:mod:`.station`).

Lifecycle (desmod): :meth:`Plant.__init__` constructs and connects every component from the
layout, :meth:`Plant.run` starts the processes and runs the clock, :meth:`Plant.collect`
finishes the record.  Every panel is accounted for at all times: the ledger's counts
(entered = out + rejected + rework + in process) are checked against a census of what the
stations physically hold, at every transition when ``check=True`` and always at the end.

Faults (:mod:`linesim.plant.faults`): every station (scanner, fingerprinter, each robot,
each turner) has an :class:`~linesim.plant.faults.Availability` built from its ``faults``
config and the plant calendar; it gates the station's actions, so a station that is down
or on a break takes no new work.  A panel waiting at a stopped station stays where the
census already counts it (in the inbound storage before the scanner takes it, in the
line's ``state_of`` from the fingerprinter on).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager, nullcontext
from typing import Any

import numpy as np
import simpy

from linesim.config.plant import PlantLayout
from linesim.panels.stock import PanelSummary
from linesim.plant.accounts import (
    ConservationError,
    Ledger,
    PanelCounts,
    PanelState,
    predicted_time,
)
from linesim.plant.buffer import Buffer
from linesim.plant.environment import Environment, quiet_gc
from linesim.plant.faults import Availability, fault_rng
from linesim.plant.line import Line
from linesim.plant.outbound import Outbound
from linesim.plant.programs import ProgramSource
from linesim.plant.repository import KnowledgeRepository
from linesim.plant.scanner import Scanner, Source
from linesim.plant.scheduling import POLICIES
from linesim.record import EventLog
from linesim.record.probes import Detail, Interrupted

__all__ = ["ConservationError", "Ledger", "PanelState", "Plant", "predicted_time"]


class Plant:
    """A plant built from a :class:`PlantLayout`.

    Parameters
    ----------
    layout
        The validated layout.
    panels
        The panels of the inbound storage, in order: summaries (a
        :class:`~linesim.panels.stock.PanelStock`), the plant needs no geometry.
    programs
        Where the programs come from: ``programs.get(panel_id)`` returns the computed
        program of every side (a :class:`ProgramProvider`, or a dict-backed source).
    repository
        The knowledge repository (SQLite); created in memory if None.
    check
        Check conservation at every panel transition (tests); always at the end.
    """

    def __init__(self, layout: PlantLayout, panels: Sequence[PanelSummary],
                 programs: ProgramSource, *,
                 seed: int | None = None, fidelity: str | None = None,
                 repository: KnowledgeRepository | None = None, log: EventLog | None = None,
                 check: bool = False, corrupt: set[str] | None = None) -> None:
        self.layout = layout
        self.seed = layout.seed if seed is None else seed
        self.fidelity = fidelity or layout.fidelity
        self.env = Environment()
        self.log = log or EventLog()
        self.check = check
        self.ledger = Ledger()
        self._stop: simpy.Event = self.env.event()
        self._stop_after: int | None = None
        self.states: dict[str, PanelState] = {}
        seeds = np.random.SeedSequence(self.seed).spawn(3 + len(layout.lines))
        self.rng_source = np.random.default_rng(seeds[0])
        self.rng_corrupt = np.random.default_rng(seeds[2])
        scanner_avail = self.availability("scanner", "scanner", layout.scanner.faults)
        self.repository = repository or KnowledgeRepository(None, self.env, layout.repository)
        self.repository.bind(self.env, self.log)
        self.programs = programs
        self.source = Source(self.env, layout.source, panels, self.states,
                             rng_arrivals=self.rng_source, rng_corrupt=self.rng_corrupt,
                             corrupt=corrupt)
        self.outbound = Outbound(self)
        names = []
        for lc in layout.lines:
            for c in range(lc.count):
                names.append((lc.name if lc.count == 1 else f"{lc.name}{c + 1}", lc))
        policy = POLICIES[layout.buffer.policy]()
        self.buffer = Buffer(self.env, layout.buffer.capacity, policy, [n for n, _ in names],
                             on_level=lambda t, n: self.log.signal(t, "buffer.level", float(n)))
        self.scanner = Scanner(self, layout.scanner, self.source, scanner_avail, self.buffer,
                               layout.buffer.transfer_time, self.repository, programs,
                               layout.lines[0].robot, layout.line_control(layout.lines[0]))
        line_seeds = np.random.SeedSequence(seeds[1].entropy).spawn(len(names))
        self.lines = [Line(self, name, lc, np.random.default_rng(ss))
                      for (name, lc), ss in zip(names, line_seeds, strict=True)]
        self.env.process(self.source.run())
        self.env.process(self.scanner.run())
        self.log.signal(0.0, "buffer.level", 0.0)

    @property
    def scanner_avail(self) -> Availability:
        return self.scanner.avail

    def availability(self, component: str, station: str, faults: Any) -> Availability:
        """The breakdowns and breaks of one station, on its own random stream."""
        return Availability(self.env, self.log, component, station, faults,
                            self.layout.calendar, fault_rng(self.seed, station))

    # -- accounting -----------------------------------------------------------------------
    def enter(self, state: PanelState) -> None:
        """The scanner took the panel: it is in the plant from now on."""
        self.ledger.entered += 1
        self.ledger.in_process += 1

    def move(self, state: PanelState, where: str) -> None:
        state.location = where
        if self.check:
            self.check_conservation()

    def finish(self, state: PanelState, fate: str, reason: Detail | None) -> None:
        state.fate, state.reason, state.finished = fate, reason, self.env.now
        state.location = fate
        state.done()
        self.repository.settle(state.panel.id)
        self.ledger.in_process -= 1
        if fate == "outbound":
            self.ledger.out += 1
        elif fate == "reject":
            self.ledger.rejected += 1
        else:
            self.ledger.rework += 1
        self.log.event(self.env.now, "plant", fate, state.panel.id, reason or "")
        if (self._stop_after is not None and not self._stop.triggered
                and self._done_count() >= self._stop_after):
            self._stop.succeed()
        if self.check:
            self.check_conservation()

    def _done_count(self) -> int:
        """Panels that have left the plant: outbound, rejected or diverted to rework."""
        return self.ledger.out + self.ledger.rejected + self.ledger.rework

    def census(self) -> int:
        """Panels physically held by the stations (everything between scanner and OS)."""
        sc, buf = self.scanner, self.buffer
        n = len(buf.items) + buf.handed + sc.scanning + sc.to_buffer
        for line in self.lines:
            n += len(line.state_of)
        return n

    def check_conservation(self) -> None:
        led = self.ledger
        if not led.balanced():
            raise ConservationError(f"t={self.env.now:.3f} s: entered {led.entered} != out "
                                    f"{led.out} + rejected {led.rejected} + rework {led.rework} "
                                    f"+ in process {led.in_process}")
        held = self.census()
        if held != led.in_process:
            raise ConservationError(f"t={self.env.now:.3f} s: the stations hold {held} panels, "
                                    f"the ledger says {led.in_process} are in process")

    # -- running --------------------------------------------------------------------------
    def run(self, until: float | None = None, *, panels: int | None = None,
            progress: Callable[[float, int], None] | None = None,
            step: float = 60.0) -> None:
        """Run until simulated time ``until`` [s] or ``panels`` panels have finished."""
        env = self.env
        if until is None and panels is None:
            raise ValueError("run needs until (seconds) or panels")
        self._stop = stop = env.event()
        self._stop_after = panels  # finish() triggers ``stop`` when this many are done
        done_count = self._done_count
        if panels is not None and done_count() >= panels:
            stop.succeed()
        horizon = math.inf if until is None else until
        t = env.now
        with quiet_gc(), self._prompt_threads():
            while not stop.triggered and t < horizon:
                t = min(horizon, t + step)
                env.run(until=simpy.events.AnyOf(env, [stop, env.timeout(t - env.now)]))
                if progress is not None:
                    progress(env.now, done_count())
        self.end = env.now

    def _prompt_threads(self) -> AbstractContextManager[None]:
        """The dynamic fidelity's robots compute positioning actions ahead on a thread
        (linesim.control.positioning.ActionRunner), which gets the GIL promptly while the
        plant runs; the kinematic fidelity has no such thread (and imports no kernel)."""
        if self.fidelity != "dynamic":
            return nullcontext()
        from linesim.control.positioning import prompt_threads

        return prompt_threads()

    def collect(self, *, interrupted: bool = False) -> dict[str, Any]:
        """Close the record: the panels table, the conservation check, the end time.

        After an interruption (Ctrl-C) the clock may have stopped inside a transition; the
        check is then recorded as an event instead of raising, so that what was simulated
        is still written."""
        try:
            self.check_conservation()
        except ConservationError as exc:
            if not interrupted:
                raise
            self.log.event(self.env.now, "plant", "interrupted", None, Interrupted(exc))
        self.log.close(self.end)
        for st in self.states.values():
            p = PanelCounts.of(st.panel)
            progs = st.programs
            self.log.add(
                "panels", panel=p.id, length=p.length, width=p.width, thickness=p.thickness,
                mass=p.mass, area=float(p.length * p.width),
                defects_top=p.n_top, defects_bottom=p.n_bottom,
                patches_top=progs["top"].n_patches if "top" in progs else 0,
                patches_bottom=progs["bottom"].n_patches if "bottom" in progs else 0,
                scanned=st.scanned, finished=st.finished,
                fate=st.fate or ("inbound" if st.scanned is None else "in_process"),
                reason=st.reason, line=st.line)
        return {"end": self.end, "ledger": self.ledger}
