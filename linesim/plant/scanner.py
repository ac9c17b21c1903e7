"""The inbound storage and the defect scanner (thesis 2.3).

The inbound storage holds the raw panels: the whole stock (``source.arrival: stock``; a
panel is made, generated or read, only as the scanner takes the one before, so that a short
run does not make a shift's stock), or panels arriving at random (``rate``).  The scanner
takes one at a time, scans it in ``cycle`` seconds, makes its entry in the knowledge
repository (panel analysis) and conveys it into a place it reserved in the buffer.  A panel
whose scanner data are corrupt, or one side of which cannot be patched, leaves the plant
at the scanner (rework, reject).
"""

from __future__ import annotations

import math
from collections.abc import Generator, Sequence

import numpy as np
import simpy

from linesim.config import ControlParams, RobotConfig
from linesim.config.plant import ScannerConfig, SourceConfig
from linesim.optimize import Program
from linesim.panels.stock import PanelSummary
from linesim.plant.accounts import PanelState, ProgramFacts, predicted_time
from linesim.plant.buffer import Buffer
from linesim.plant.faults import Availability
from linesim.plant.programs import ComputedProgram, ProgramSource
from linesim.plant.repository import KnowledgeRepository
from linesim.plant.station import Accounts, Inbox
from linesim.record.probes import CORRUPT_SCAN, Rejected

__all__ = ["Scanner", "Source"]


class Source:
    """The inbound storage: offers the scanner its panels, in order, through the scanner's
    inbox (one place for the stock: the next panel is made when the scanner has taken the
    one before; room for every panel that arrives at random).

    ``states`` gets every panel's :class:`PanelState` as it is made; corrupt scanner data
    (a fault) are drawn per panel in arrival order from ``rng_corrupt`` (``corrupt``: ids
    that are corrupt anyway)."""

    def __init__(self, env: simpy.Environment, cfg: SourceConfig,
                 panels: Sequence[PanelSummary], states: dict[str, PanelState], *,
                 rng_arrivals: np.random.Generator, rng_corrupt: np.random.Generator,
                 corrupt: set[str] | None = None) -> None:
        self.env, self.cfg, self.panels, self.states = env, cfg, panels, states
        self.rng_arrivals, self.rng_corrupt = rng_arrivals, rng_corrupt
        self.corrupt = corrupt or set()
        self.inbox = Inbox(env, 1 if cfg.arrival == "stock" else math.inf)

    def run(self) -> Generator:
        inbox = self.inbox
        if self.cfg.arrival == "stock":
            for p in self.panels:
                yield from inbox.reserve()  # the scanner has taken the panel before
                inbox.fill(self._enter(p))
            return
        rate = self.cfg.rate / 3600.0
        for p in self.panels:
            yield self.env.timeout(self.rng_arrivals.exponential(1.0 / rate))
            inbox.add(self._enter(p))

    def _enter(self, panel: PanelSummary) -> PanelState:
        share = self.cfg.corrupt_share
        bad = panel.id in self.corrupt or (share > 0 and self.rng_corrupt.random() < share)
        st = PanelState(panel, {}, 0.0, corrupt=bad)
        self.states[panel.id] = st
        return st


class Scanner:
    """The defect scanner: panel analysis, the repository entry, the hand-on to the buffer.

    ``programs.get(panel)`` gives the optimisation stack's result for every side (computed
    ahead in worker processes; the compute time the plant experiences is the repository's
    business); ``robot`` and ``control`` are the robot configuration and the positioning
    control the panel's predicted time is reckoned with (the buffer's scheduling policies
    use it)."""

    name = "scanner"

    def __init__(self, accounts: Accounts, cfg: ScannerConfig, source: Source,
                 avail: Availability, buffer: Buffer, transfer_time: float,
                 repository: KnowledgeRepository, programs: ProgramSource,
                 robot: RobotConfig, control: ControlParams) -> None:
        self.accounts, self.cfg, self.source, self.avail = accounts, cfg, source, avail
        self.buffer, self.transfer_time = buffer, transfer_time
        self.repository, self.programs, self.robot = repository, programs, robot
        self.control = control
        self.scanning = 0  # panels being scanned
        self.to_buffer = 0  # panels on their way to a place reserved in the buffer

    def run(self) -> Generator:
        acc, source, buffer, av = self.accounts, self.source, self.buffer, self.avail
        env = acc.env
        while True:
            av.state(env.now, 0, "starved")
            state: PanelState = yield source.inbox.get()
            # a stopped scanner leaves the panel in the inbound storage (not yet entered)
            yield from av.begin()
            acc.enter(state)
            self.scanning += 1
            state.scanned = env.now
            computed = self.programs.get(state.panel.id)
            # parsed for the panel's time in the plant only (the state drops the moves when
            # the panel leaves; the provider keeps the JSON, not a parse of it)
            state.programs = {side: _parsed(c) for side, c in computed.items()}
            state.facts = {side: ProgramFacts.of(p) for side, p in state.programs.items()}
            state.predicted = predicted_time(state.programs, self.robot, self.control)
            acc.move(state, "scanner")
            av.state(env.now, 1, "scanning", state.panel.id)
            yield env.timeout(self.cfg.cycle)
            av.end()
            self.scanning -= 1
            if state.corrupt:  # panel analysis cannot make an entry: divert
                acc.finish(state, "rework", CORRUPT_SCAN)
                continue
            self.repository.create(state.panel, state.programs,
                                   {(state.panel.id, k): c for k, c in computed.items()},
                                   env.now)
            rejected = [p for p in state.programs.values() if not p.accepted]
            if rejected:
                acc.finish(state, "reject", Rejected(rejected[0].side, rejected[0].reason))
                continue
            self.to_buffer += 1
            av.state(env.now, 2, "blocked", state.panel.id)
            yield from buffer.reserve()
            env.process(self._convey(state))

    def _convey(self, state: PanelState) -> Generator:
        """The transfer into the place reserved in the buffer."""
        yield self.accounts.env.timeout(self.transfer_time)
        self.to_buffer -= 1
        self.buffer.add(state, state.predicted)
        self.accounts.move(state, "buffer")


def _parsed(computed: ComputedProgram) -> Program:
    """The program of ``computed``, parsed from its JSON into a new object if it has one
    (not kept by ``computed``), else the program it holds."""
    if computed.json:
        return ComputedProgram.from_json(computed.json, computed.wall_time).program
    return computed.program
