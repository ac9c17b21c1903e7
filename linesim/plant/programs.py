"""Computing the processing programs of panel sides: cached, and ahead of the clock.

The program of a panel side depends on the panel and the optimiser settings only, not on the
plant (DESIGN "Where a shift's time goes"), so it is cached under a hash of both: scenarios
and replications of a study that share panels pay for it once.  When a run starts, the
programs of all its panels are computed in worker processes before the simulated clock
needs them.  The compute *time* that the plant sees is a separate matter (modelled by
default, see :class:`linesim.config.plant.RepositoryConfig`).

A program's key includes :func:`stack_digest`, a digest of the code of the optimisation
stack (this module's import closure: optimize, motion, panels, the config models, and the
versions of the libraries it imports), so that any change of that code computes the
programs anew while a change elsewhere (the plant, the report, the stores) keeps them.  The
worker processes die with the process that started them (``kill -9`` included).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any, Protocol

from linesim._code_digest import code_digest
from linesim._process import die_with_parent
from linesim.config.path import ProgramConfig
from linesim.optimize import Program
from linesim.panels import Panel
from linesim.panels.io import PanelDataError
from linesim.panels.stock import (
    ListStock,
    PanelRecipe,
    PanelStock,
    PanelSummary,
    materialise,
    panel_fingerprint,
)
from linesim.record.store_cache import ProgramStore

#: The code a program depends on: this module's import closure, less the record layer (the
#: stores, which only keep programs).
STACK_ROOTS = ("linesim.plant.programs",)
STACK_EXCLUDE = ("linesim.record",)


def stack_digest() -> str:
    """Digest of the optimisation stack's code (see the module docstring); once per process."""
    return code_digest(STACK_ROOTS, STACK_EXCLUDE)


def optimizer_fingerprint(optimizer: ProgramConfig) -> bytes:
    return json.dumps(optimizer.model_dump(mode="json"), sort_keys=True,
                      allow_nan=False).encode()


def program_key(panel: Panel, side: str, optimizer: ProgramConfig, *,
                _opt: bytes | None = None, _panel: bytes | None = None) -> str:
    """Hash of everything a side's program depends on (the stack's code, panel, side,
    optimiser settings).

    ``_opt`` and ``_panel`` pass :func:`optimizer_fingerprint` and
    :func:`panel_fingerprint` when the caller already has them (one per run, one per panel
    for all its sides)."""
    h = hashlib.sha256()
    h.update(f"{stack_digest()}:{side}:".encode())
    h.update(_panel if _panel is not None else panel_fingerprint(panel))
    h.update(_opt if _opt is not None else optimizer_fingerprint(optimizer))
    return h.hexdigest()


class ComputedProgram:
    """A program, its JSON form and the wall time [s] its computation took on this machine.

    Read from the cache, the program is parsed from its JSON only when first needed (a run
    looks up its panels' programs ahead of the clock, and never needs those of the panels it
    does not reach)."""

    __slots__ = ("_program", "json", "wall_time")

    def __init__(self, program: Program | None, wall_time: float, json: str = "") -> None:
        if program is None and not json:
            raise ValueError("a computed program needs the program or its JSON")
        self._program = program
        self.wall_time = wall_time
        self.json = json

    @classmethod
    def from_json(cls, text: str, wall_time: float) -> ComputedProgram:
        return cls(None, wall_time, text)

    @property
    def program(self) -> Program:
        if self._program is None:
            self._program = Program.from_json(self.json)
        return self._program

    def to_json(self) -> str:
        return self.json or self.program.to_json()


def compute_program(panel: Panel, side: str, optimizer: ProgramConfig) -> ComputedProgram:
    """Run the optimisation stack for one side (sanity, placement, path, program)."""
    # the stack (shapely, SciPy, compiled kernels) is imported with the first program computed:
    # a run whose programs all come from the cache does not import it
    from linesim.optimize.placement import place_patches
    from linesim.optimize.program import build_program
    from linesim.optimize.sanity import sanity_check

    t0 = time.perf_counter()
    try:
        program = build_program(panel, side, optimizer, placer=place_patches,
                                sanity=sanity_check)
    except PanelDataError as exc:  # bad panel data: the side cannot be processed
        program = Program(panel.id, side, float(panel.length), float(panel.width), False,
                          f"bad panel data: {exc}")
    return ComputedProgram(program, time.perf_counter() - t0)


def _compute_many(items: Sequence[tuple[Panel | PanelRecipe, Sequence[str]]],
                  optimizer: ProgramConfig) -> list[tuple[str, str, str, float]]:
    """The programs of the given sides of each panel (a full panel, or its recipe: a worker
    regenerates it), as ``(panel, side, JSON, wall time)`` rows."""
    out = []
    for source, sides in items:
        panel = materialise(source)
        for side in sides:
            c = compute_program(panel, side, optimizer)
            out.append((panel.id, side, c.program.to_json(), c.wall_time))
    return out


#: New programs a :class:`ProgramProvider` stores in the cache at once, as they come (a cold
#: week computes some 80,000: all held to the end of the run, they were some 300 MB).
CACHE_BATCH = 256

#: The look-ahead's bound by a run's pace so far (:meth:`ProgramProvider.reach_until`): the
#: panels taken per simulated second so far, times the time left, times ``1 + PACE_MARGIN``,
#: plus ``PACE_SLACK`` panels; trusted after ``PACE_MIN_PANELS`` panels.
PACE_MARGIN = 0.25
PACE_SLACK = 8
PACE_MIN_PANELS = 50

#: Niceness of the worker processes (added to the parent's): the simulation, which waits for
#: nobody, keeps its core when the machine is busy; the workers compute ahead of it.
WORKER_NICENESS = 5


def _lower_priority() -> None:
    """Initializer of a worker process: run below the simulation's priority."""
    try:
        os.nice(WORKER_NICENESS)
    except (AttributeError, OSError):  # pragma: no cover - no nice() here, or not allowed
        pass


def _init_worker(parent: int) -> None:
    """Initializer of a worker process: dies with the process ``parent`` that started it
    (``kill -9`` included), runs below the simulation's priority."""
    die_with_parent(parent)
    _lower_priority()


class ProgramCache:
    """Programs by key in the program cache file (or in memory), safe to share between runs
    and processes (:class:`linesim.record.store_cache.ProgramStore`)."""

    def __init__(self, path: str | Path | None = None) -> None:
        self.path = None if path is None else Path(path)
        self._store = ProgramStore(self.path)

    def get_many(self, keys: Iterable[str]) -> dict[str, ComputedProgram]:
        return {k: ComputedProgram.from_json(prog, wall)
                for k, (prog, wall) in self._store.get_many(keys).items()}

    def put_many(self, rows: Iterable[tuple[str, ComputedProgram]]) -> None:
        self._store.put_many((k, c.to_json(), c.wall_time) for k, c in rows)

    def close(self) -> None:
        self._store.close()


def default_cache_path() -> Path:
    """``$LINESIM_CACHE`` or ``~/.cache/linesim/programs.sqlite``."""
    env = os.environ.get("LINESIM_CACHE")
    if env:
        return Path(env)
    return Path.home() / ".cache" / "linesim" / "programs.sqlite"


def _collect(rows, keys, result) -> list[tuple[str, ComputedProgram]]:
    new = []
    for pid, side, prog, wall in rows:
        c = ComputedProgram.from_json(prog, wall)
        result[(pid, side)] = c
        new.append((keys[(pid, side)], c))
    return new


class ProgramSource(Protocol):
    def get(self, panel_id: str) -> dict[str, ComputedProgram]: ...


class ProgramProvider:
    """Programs on demand, computed ahead in worker processes, in the order panels come.

    When the simulation asks for panel ``i`` (the scanner takes it), the panels up to
    ``i + lookahead`` are looked up in the cache and the missing ones queued for the worker
    pool, in order; the simulation waits only if the workers have not got that far.  Panels
    the run never reaches are neither generated nor optimised.  ``panels`` is the run's
    :class:`~linesim.panels.stock.PanelStock` (a plain sequence of panels is wrapped in one):
    the cache is looked up by the panels' summaries, and only the panels whose programs are
    missing are had in full (a worker regenerates a synthetic one from its recipe).

    A panel's programs are handed over, not kept: :meth:`get` forgets them (a week's programs
    are some 300 MB of JSON), after passing them to :attr:`on_handed` if set (the run records
    them there); a panel asked for again is looked up again.  New programs go to the cache
    :data:`CACHE_BATCH` at a time as they come (and the rest at :meth:`close`).
    """

    def __init__(self, panels: PanelStock | Sequence[Panel], sides: Sequence[str],
                 optimizer: ProgramConfig, *, cache: ProgramCache | None = None,
                 workers: int = 0, chunk: int = 4, lookahead: int = 96) -> None:
        self.stock: PanelStock = (panels if hasattr(panels, "source")  # type: ignore[assignment]
                                  else ListStock(panels))
        self.sides = tuple(sides)
        self.optimizer = optimizer
        self.cache = cache
        self.chunk = chunk
        self.lookahead = lookahead
        self._opt = optimizer_fingerprint(optimizer)
        self.keys: dict[tuple[str, str], str] = {}
        self.ready: dict[tuple[str, str], ComputedProgram] = {}
        self._index: dict[str, int] = {}
        self._next = 0
        self._futures: dict[str, Any] = {}
        self._new: list[tuple[str, ComputedProgram]] = []
        #: called with a panel's id and its programs by side when :meth:`get` hands them over
        self.on_handed: Callable[[str, dict[str, ComputedProgram]], None] | None = None
        self.hits = 0
        self.computed = 0
        n_workers = (os.cpu_count() or 1) if workers == 0 else workers
        self._pool = (ProcessPoolExecutor(max_workers=n_workers, initializer=_init_worker,
                                          initargs=(os.getpid(),))
                      if n_workers > 1 else None)
        self._warm = False  # the stack's kernels compiled in this process
        self._reach: Callable[[int], int] | None = None

    def reach_until(self, now: Callable[[], float], until: float, cycle: float) -> None:
        """Look ahead no further than the run can reach before the horizon ``until`` [s].

        The plant's scanner takes at most one panel per scan ``cycle`` [s] (2.3): after the
        panel it asks for at ``now()`` [s], at most ``(until - now()) / cycle + 1`` more.  A
        plant mostly takes them more slowly (the robots set its pace), so the look-ahead is
        also bounded by the pace so far, with a margin (:data:`PACE_MARGIN`,
        :data:`PACE_SLACK`): a run that speeds up at its end waits for a program now and then
        (wall time; the programs and every result are the same).  Without it the look-ahead
        computes up to ``lookahead`` programs past the last panel a run reaches (some 4 % of
        an 8 h shift's)."""
        if not cycle > 0:
            raise ValueError(f"the scan cycle must be positive, got {cycle!r} s")

        def reach(index: int) -> int:
            t = now()
            left = until - t
            n = int(left // cycle) + 1
            if t > 0.0 and index >= PACE_MIN_PANELS:
                n = min(n, math.ceil((index + 1) / t * left * (1.0 + PACE_MARGIN)) + PACE_SLACK)
            return max(n, 1)

        self._reach = reach

    def _schedule(self, upto: int) -> None:
        stock = self.stock
        upto = min(upto, len(stock))
        if upto <= self._next:
            return
        batch = [(i, stock[i]) for i in range(self._next, upto)]
        for i, p in batch:
            self._index[p.id] = i
        self._next = upto
        self._lookup(batch)

    def _lookup(self, batch: Sequence[tuple[int, PanelSummary]]) -> None:
        """Look the programs of the ``(index, summary)`` panels up in the cache and queue the
        missing ones for the workers."""
        stock = self.stock
        for _, p in batch:
            for s in self.sides:
                self.keys[(p.id, s)] = program_key(p, s, self.optimizer,  # type: ignore[arg-type]
                                                   _opt=self._opt, _panel=p.fingerprint)
        found = (self.cache.get_many([self.keys[(p.id, s)] for _, p in batch
                                      for s in self.sides])
                 if self.cache is not None else {})
        todo: list[tuple[int, str, list[str]]] = []
        for i, p in batch:
            missing = []
            for s in self.sides:
                key = self.keys[(p.id, s)]
                if key in found:
                    self.ready[(p.id, s)] = found[key]
                    self.hits += 1
                else:
                    missing.append(s)
            if missing:
                todo.append((i, p.id, missing))
        if self._pool is None:
            return  # computed in this process when asked for
        if todo and not self._warm:
            # Compile the kernels here before the pool forks its workers (at its first
            # task), so that they inherit them instead of each compiling or loading them.
            from linesim.optimize.program import warm_up

            warm_up(self.optimizer)
            self._warm = True
        task: list[tuple[int, str, list[str]]] = []
        for k, item in enumerate(todo):
            task.append(item)
            if sum(len(m) for _, _, m in task) >= self.chunk or k == len(todo) - 1:
                fut = self._pool.submit(_compute_many,
                                        [(stock.source(i), m) for i, _, m in task],
                                        self.optimizer)
                for _, pid, _ in task:
                    self._futures[pid] = fut
                task = []

    def get(self, panel_id: str) -> dict[str, ComputedProgram]:
        """The programs of every side of the panel (computing or waiting if needed)."""
        while panel_id not in self._index and self._next < len(self.stock):
            self._schedule(self._next + self.chunk)
        if panel_id not in self._index:
            raise KeyError(f"panel {panel_id} is not among the run's panels")
        i = self._index[panel_id]
        ahead = self.lookahead if self._reach is None else min(self.lookahead, self._reach(i))
        self._schedule(i + 1 + ahead)
        if (panel_id, self.sides[0]) not in self.keys:  # handed over before: look it up again
            self._lookup([(i, self.stock[i])])
        missing = [s for s in self.sides if (panel_id, s) not in self.ready]
        if missing:
            if panel_id in self._futures:
                rows = self._futures.pop(panel_id).result()
            else:
                rows = _compute_many([(self.stock.source(i), missing)], self.optimizer)
            for row in rows:
                if (row[0], row[1]) not in self.ready and (row[0], row[1]) in self.keys:
                    self._new.extend(_collect([row], self.keys, self.ready))
                    self.computed += 1
            if self.cache is not None and len(self._new) >= CACHE_BATCH:
                self.cache.put_many(self._new)
                self._new = []
        out = {}
        for s in self.sides:  # handed over: the provider keeps neither program nor key
            out[s] = self.ready.pop((panel_id, s))
            del self.keys[(panel_id, s)]
        if self.on_handed is not None:
            self.on_handed(panel_id, out)
        return out

    def close(self) -> None:
        """Cancel what is not needed any more and store the new programs in the cache."""
        if self._pool is not None:
            for fut in set(self._futures.values()):  # keep what the workers finished
                if fut.done() and not fut.cancelled() and fut.exception() is None:
                    for row in fut.result():
                        if (row[0], row[1]) not in self.ready and (row[0], row[1]) in self.keys:
                            self._new.extend(_collect([row], self.keys, self.ready))
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self.cache is not None and self._new:
            self.cache.put_many(self._new)
        self._new = []
