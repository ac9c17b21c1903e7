"""The defects and programs tables of a run: a row per defect and per side's program of every
panel the scanner took, written to the results store as the panels are scanned.

The scanner's panel analysis (2.3) gets a panel's programs from the program provider
(:class:`linesim.plant.programs.ProgramProvider`), which hands them over and keeps nothing;
:meth:`ScannedTables.handed` is its listener (``on_handed``).  The rows of a few panels are
held (:data:`PANELS_HELD`) until the plant has recorded what it needs of their programs
(:class:`linesim.plant.accounts.ProgramFacts`, made by the scanner right after it got them:
no program is parsed again for its row), then they go to the results store, so that a run
holds neither the programs' JSON (some 300 MB of a week) nor its panels' defect summaries to
its end.  Without a results store (replications, runs without an output folder) the rows are
held and become the two DataFrames at the end.

The tables are those that the run made at its end before (:func:`defects_frame`,
:func:`programs_frame`): the defects of the scanned panels in the order they were scanned,
the programs ordered by panel and side.  Panels are scanned in the order of the stock, whose
generated ids (``P000000``, ...) sort in that order; where they do not (a panel file's ids),
the programs table is ordered in the store at :meth:`ScannedTables.close`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

__all__ = ["DEFECT_COLUMNS", "PANELS_HELD", "PROGRAM_COLUMNS", "ScannedTables",
           "defects_frame", "programs_frame", "read_scanned"]

DEFECT_COLUMNS = ("panel", "side", "defect", "kind", "area", "vertices")
PROGRAM_COLUMNS = ("panel", "side", "accepted", "reason", "n_patches", "predicted_duration",
                   "method", "wall_time", "program")
#: Panels whose rows are held before they are written (a few hundred kB of JSON).
PANELS_HELD = 128


def defects_frame(rows: Iterable[tuple[Any, ...]]) -> pd.DataFrame:
    """The defects table of its rows (in :data:`DEFECT_COLUMNS` order)."""
    return pd.DataFrame(list(rows), columns=list(DEFECT_COLUMNS))


def programs_frame(rows: Iterable[tuple[Any, ...]]) -> pd.DataFrame:
    """The programs table of its rows (in :data:`PROGRAM_COLUMNS` order; ``accepted`` a
    bool or the stored 0/1)."""
    rows = list(rows)
    df = pd.DataFrame([(*r[:2], bool(r[2]), *r[3:8]) for r in rows],
                      columns=list(PROGRAM_COLUMNS[:-1]))
    # the programs' JSON as an object column of the texts the rows hold already: pandas'
    # text dtype would copy them (an 8 h shift: 14 MB of JSON, 43 MB as that column)
    df["program"] = pd.Series(np.array([r[8] for r in rows], dtype=object), dtype=object)
    return df


_FRAMES = {"defects": (DEFECT_COLUMNS, defects_frame),
           "programs": (PROGRAM_COLUMNS, programs_frame)}


def read_scanned(path: str | Path, table: str) -> pd.DataFrame:
    """The ``defects`` or ``programs`` table of the results store ``path`` as the run gave
    it (the same values and column types as :class:`ScannedTables` without a store)."""
    from linesim.record.store_sqlite import RESULTS, connect, ident

    cols, frame = _FRAMES[table]
    con = connect(Path(path), RESULTS, "read")
    try:
        names = ", ".join(map(ident, cols))
        return frame(con.execute(f"SELECT {names} FROM {ident(table)} ORDER BY rowid"))
    finally:
        con.close()


class ScannedTables:
    """The defects and programs rows of the scanned panels (module docstring).

    ``writer``: the results store being written (:class:`linesim.record.store.ResultsWriter`),
    or None to hold the rows; ``states``: the plant's panel states by id (``scanned``,
    ``panel``, its summary, and ``facts``, by side, the program facts the plant recorded)."""

    def __init__(self, writer: Any = None, states: Mapping[str, Any] | None = None, *,
                 held: int = PANELS_HELD) -> None:
        self.writer = writer
        self.states: Mapping[str, Any] = {} if states is None else states
        self._held = held
        self._pending: list[tuple[str, Mapping[str, Any]]] = []
        self._defects: list[tuple[Any, ...]] = []  # held (without a store: every row)
        self._programs: list[tuple[Any, ...]] = []  # without a store
        self._last: tuple[str, str] | None = None  # the last program's (panel, side)
        self._sorted = True
        if writer is not None:  # (the tables a complete run's store has, rows or not)
            writer.append("defects", [])
            writer.append("programs", [])

    def handed(self, panel_id: str, programs: Mapping[str, Any]) -> None:
        """The programs (:class:`~linesim.plant.programs.ComputedProgram` by side) of the
        panel the scanner takes, as the program provider hands them over."""
        st = self.states.get(panel_id)
        if st is None or st.scanned is None:
            return  # (not scanned: not the run's)
        p = st.panel  # (its summary now: the plant keeps only its counts once done with it)
        for side in ("top", "bottom"):
            self._defects += [(panel_id, side, d.id, d.kind.value, d.area, d.vertices)
                              for d in p.side(side)]
        pending = self._pending
        pending.append((panel_id, programs))
        if len(pending) > self._held:  # all but the newest have their facts recorded
            self._write(pending[:-1])
            del pending[:-1]

    def _write(self, panels: list[tuple[str, Mapping[str, Any]]]) -> None:
        programs = []
        for pid, computed in panels:
            st = self.states[pid]
            for side in sorted(computed):
                c = computed[side]
                f = st.facts.get(side)
                if f is None:  # (not recorded: a run interrupted at the scan)
                    prog = c.program
                    f = (prog.accepted, prog.reason, prog.n_patches, prog.duration, prog.method)
                key = (pid, side)
                if self._last is not None and key < self._last:
                    self._sorted = False
                self._last = key
                programs.append((pid, side, *f, c.wall_time, c.to_json()))
        if self.writer is None:
            self._programs += programs
        else:
            self.writer.append("defects", self._defects)
            self.writer.append("programs", programs)
            self._defects = []

    def close(self) -> dict[str, pd.DataFrame]:
        """Write the rows still held; without a store, the two tables (else none: they are
        in the store, the programs ordered by panel and side)."""
        self._write(self._pending)
        self._pending = []
        if self.writer is None:
            programs = self._programs if self._sorted else sorted(
                self._programs, key=lambda r: (r[0], r[1]))
            out = {"defects": defects_frame(self._defects), "programs": programs_frame(programs)}
            self._defects, self._programs = [], []
            return out
        if not self._sorted:  # (SQLite's binary order of text is the order of Python's
            # strings: UTF-8 keeps the order of code points)
            self.writer.order("programs", ("panel", "side"))
        return {}
