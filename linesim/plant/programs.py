"""Computing the processing programs of panel sides: cached, and ahead of the clock.

The program of a panel side depends on the panel and the optimiser settings only, not on the
plant (DESIGN "Where a shift's time goes"), so it is cached under a hash of both: scenarios
and replications of a study that share panels pay for it once.  When a run starts, the
programs of all its panels are computed in worker processes before the simulated clock
needs them.  The compute *time* that the plant sees is a separate matter (modelled by
default, see :class:`linesim.config.plant.RepositoryConfig`).
"""

from __future__ import annotations

import hashlib
import json
import os
import sqlite3
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any, Protocol
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from linesim.config.plant import OptimizerConfig
from linesim.optimize import Program, build_program, place_patches, sanity_check
from linesim.panels import Panel
from linesim.panels.io import PanelDataError, panel_to_dict

#: Bump when the program computation changes in a way that invalidates cached programs.
CACHE_VERSION = 1


def program_key(panel: Panel, side: str, optimizer: OptimizerConfig) -> str:
    """Hash of everything a side's program depends on."""
    payload = json.dumps(
        {"v": CACHE_VERSION, "panel": panel_to_dict(panel), "side": side,
         "optimizer": optimizer.model_dump(mode="json")},
        sort_keys=True, allow_nan=False,
    )
    return hashlib.sha256(payload.encode()).hexdigest()


@dataclass(frozen=True)
class ComputedProgram:
    """A program and the wall time [s] its computation took on this machine."""

    program: Program
    wall_time: float


def compute_program(panel: Panel, side: str, optimizer: OptimizerConfig) -> ComputedProgram:
    """Run the optimisation stack for one side (sanity, placement, path, program)."""
    t0 = time.perf_counter()
    try:
        program = build_program(panel, side, optimizer, placer=place_patches,
                                sanity=sanity_check)
    except PanelDataError as exc:  # bad panel data: the side cannot be processed
        program = Program(panel.id, side, float(panel.length), float(panel.width), False,
                          f"bad panel data: {exc}")
    return ComputedProgram(program, time.perf_counter() - t0)


def _compute_many(items: Sequence[tuple[Panel, str]], optimizer: OptimizerConfig
                  ) -> list[tuple[str, str, str, float]]:
    out = []
    for panel, side in items:
        c = compute_program(panel, side, optimizer)
        out.append((panel.id, side, c.program.to_json(), c.wall_time))
    return out


class ProgramCache:
    """Programs by key in an SQLite file (or in memory), safe to share between runs."""

    def __init__(self, path: str | Path | None = None) -> None:
        self.path = None if path is None else Path(path)
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        self._db = sqlite3.connect(":memory:" if self.path is None else str(self.path),
                                   timeout=60)
        self._db.execute("PRAGMA journal_mode=WAL" if self.path else "PRAGMA journal_mode=MEMORY")
        self._db.execute("CREATE TABLE IF NOT EXISTS programs (key TEXT PRIMARY KEY, "
                         "program TEXT NOT NULL, wall_time REAL NOT NULL)")
        self._db.commit()

    def get_many(self, keys: Iterable[str]) -> dict[str, ComputedProgram]:
        keys = list(keys)
        out: dict[str, ComputedProgram] = {}
        for i in range(0, len(keys), 500):
            chunk = keys[i:i + 500]
            q = f"SELECT key, program, wall_time FROM programs WHERE key IN ({','.join('?' * len(chunk))})"
            for key, prog, wall in self._db.execute(q, chunk):
                out[key] = ComputedProgram(Program.from_json(prog), wall)
        return out

    def put_many(self, rows: Iterable[tuple[str, ComputedProgram]]) -> None:
        self._db.executemany(
            "INSERT OR REPLACE INTO programs VALUES (?, ?, ?)",
            [(k, c.program.to_json(), c.wall_time) for k, c in rows],
        )
        self._db.commit()

    def close(self) -> None:
        self._db.close()


def default_cache_path() -> Path:
    """``$LINESIM_CACHE`` or ``~/.cache/linesim/programs.sqlite``."""
    env = os.environ.get("LINESIM_CACHE")
    if env:
        return Path(env)
    return Path.home() / ".cache" / "linesim" / "programs.sqlite"


def compute_programs(
    panels: Sequence[Panel],
    sides: Sequence[str],
    optimizer: OptimizerConfig,
    *,
    cache: ProgramCache | None = None,
    workers: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> dict[tuple[str, str], ComputedProgram]:
    """The programs of ``sides`` of every panel, from the cache or computed in parallel.

    ``workers`` = 0 uses every core; 1 computes in this process.  ``progress(done, total)``
    is called as chunks finish.
    """
    keys = {(p.id, s): program_key(p, s, optimizer) for p in panels for s in sides}
    found = cache.get_many(keys.values()) if cache is not None else {}
    result: dict[tuple[str, str], ComputedProgram] = {}
    todo: list[tuple[Panel, str]] = []
    for p in panels:
        for s in sides:
            k = keys[(p.id, s)]
            if k in found:
                result[(p.id, s)] = found[k]
            else:
                todo.append((p, s))
    total = len(keys)
    if progress:
        progress(len(result), total)
    if todo:
        n_workers = (os.cpu_count() or 1) if workers == 0 else workers
        chunk = max(1, min(64, len(todo) // (4 * n_workers) or 1))
        chunks = [todo[i:i + chunk] for i in range(0, len(todo), chunk)]
        new: list[tuple[str, ComputedProgram]] = []
        if n_workers == 1 or len(chunks) == 1:
            iterator = (_compute_many(c, optimizer) for c in chunks)
            for rows in iterator:
                new.extend(_collect(rows, keys, result))
                if progress:
                    progress(len(result), total)
        else:
            with ProcessPoolExecutor(max_workers=n_workers) as pool:
                for rows in pool.map(_compute_many, chunks, [optimizer] * len(chunks)):
                    new.extend(_collect(rows, keys, result))
                    if progress:
                        progress(len(result), total)
        if cache is not None:
            cache.put_many(new)
    return result


def _collect(rows, keys, result) -> list[tuple[str, ComputedProgram]]:
    new = []
    for pid, side, prog, wall in rows:
        c = ComputedProgram(Program.from_json(prog), wall)
        result[(pid, side)] = c
        new.append((keys[(pid, side)], c))
    return new


class ProgramSource(Protocol):
    def get(self, panel_id: str) -> dict[str, ComputedProgram]: ...


class StaticPrograms:
    """A program source over precomputed programs by ``(panel id, side)``."""

    def __init__(self, programs: dict[tuple[str, str], ComputedProgram]) -> None:
        self.ready = programs

    def get(self, panel_id: str) -> dict[str, ComputedProgram]:
        return {s: c for (pid, s), c in self.ready.items() if pid == panel_id}


class ProgramProvider:
    """Programs on demand, computed ahead in worker processes, in the order panels come.

    Every panel not in the cache is queued for the pool at once, in scan order; the
    simulation asks :meth:`get` as the scanner takes a panel and waits only if the workers
    have not got that far.  Programs of panels the run never reaches are cancelled on
    :meth:`close`, so a short run does not pay for a long stock.
    """

    def __init__(self, panels: Sequence[Panel], sides: Sequence[str],
                 optimizer: OptimizerConfig, *, cache: ProgramCache | None = None,
                 workers: int = 0, chunk: int = 4) -> None:
        self.sides = tuple(sides)
        self.optimizer = optimizer
        self.cache = cache
        self.keys = {(p.id, s): program_key(p, s, optimizer) for p in panels for s in sides}
        found = cache.get_many(self.keys.values()) if cache is not None else {}
        self.ready: dict[tuple[str, str], ComputedProgram] = {}
        for pk, key in self.keys.items():
            if key in found:
                self.ready[pk] = found[key]
        self.hits = len(self.ready)
        self._new: list[tuple[str, ComputedProgram]] = []
        todo = [(p, s) for p in panels for s in sides if (p.id, s) not in self.ready]
        n_workers = (os.cpu_count() or 1) if workers == 0 else workers
        self._pool: ProcessPoolExecutor | None = None
        self._futures: dict[str, Any] = {}
        self._pending: dict[str, list[tuple[Panel, str]]] = {}
        if todo and n_workers > 1:
            self._pool = ProcessPoolExecutor(max_workers=n_workers)
            for i in range(0, len(todo), chunk):
                items = todo[i:i + chunk]
                fut = self._pool.submit(_compute_many, items, optimizer)
                for p, _ in items:
                    self._futures[p.id] = fut
        else:
            for p, s in todo:
                self._pending.setdefault(p.id, []).append((p, s))
        self.computed = 0

    def get(self, panel_id: str) -> dict[str, ComputedProgram]:
        """The programs of every side of the panel (computing or waiting if needed)."""
        if any((panel_id, s) not in self.ready for s in self.sides):
            if panel_id in self._futures:
                rows = self._futures[panel_id].result()
            else:
                rows = _compute_many(self._pending.pop(panel_id), self.optimizer)
            self._new.extend(_collect(rows, self.keys, self.ready))
            self.computed += len(rows)
        return {s: self.ready[(panel_id, s)] for s in self.sides}

    def close(self) -> None:
        """Cancel what is not needed any more and store the new programs in the cache."""
        if self._pool is not None:
            # keep what the workers already finished
            for fut in set(self._futures.values()):
                if fut.done() and not fut.cancelled() and fut.exception() is None:
                    for pid, side, prog, wall in fut.result():
                        if (pid, side) not in self.ready:
                            self._new.extend(_collect([(pid, side, prog, wall)], self.keys,
                                                      self.ready))
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self.cache is not None and self._new:
            self.cache.put_many(self._new)
        self._new = []
