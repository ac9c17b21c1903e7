"""The wood knowledge repository (2.3): a real SQLite database of panels and programs.

A new entry (made by panel analysis after the scan) triggers the optimisation stack for
each side; the programs become available after the stack's compute time, modelled or
measured (:class:`linesim.config.plant.RepositoryConfig`).  A panel whose two programs are
not ready within the budget (5 s, the scanner cycle, 3) is recorded as a deadline miss.
Robots request a side's data set at feed-in and return it, patches marked, at move-out (5.1).
"""

from __future__ import annotations

import json
from pathlib import Path

import simpy

from linesim.config.plant import RepositoryConfig
from linesim.optimize import Program
from linesim.panels.stock import PanelSummary
from linesim.plant.programs import ComputedProgram
from linesim.record import EventLog
from linesim.record.probes import DeadlineMiss, WaitForProgram
from linesim.record.store_sqlite import REPOSITORY, connect, mark_complete

#: Rows held before they are written in one ``executemany``.
_BATCH_ROWS = 256


class KnowledgeRepository:
    """Panels and their side programs in SQLite (a file, or in memory).

    The file (schema :data:`linesim.record.store_sqlite.REPOSITORY`) is a private one, written
    by this run alone into its staging folder, in one transaction committed at :meth:`close`
    (which also records the schema version, the mark of a complete repository)."""

    def __init__(self, path: str | Path | None, env: simpy.Environment | None = None,
                 cfg: RepositoryConfig | None = None) -> None:
        self.cfg = cfg or RepositoryConfig()
        self.path = None if path is None else Path(path)
        self.db = connect(self.path, REPOSITORY, "private")
        self.db.execute("BEGIN")
        self.env = env
        self.log: EventLog | None = None
        self._ready: dict[tuple[str, str], float] = {}
        self.deadline_misses = 0
        # Rows are written in batches: a side's programs row once it is final (its data set
        # returned at move-out; those still out at the end when the repository closes), so
        # that a row with its program's JSON is written once instead of being rewritten by
        # the two updates at feed-in and move-out.  Same contents as row by row.
        self._panel_rows: list[tuple] = []
        self._open: dict[tuple[str, str], list] = {}  # programs rows not final yet
        self._final: list[list] = []  # programs rows ready to write

    def bind(self, env: simpy.Environment, log: EventLog) -> None:
        self.env, self.log = env, log

    def compute_time(self, panel: PanelSummary, side: str, computed: ComputedProgram,
                     n_patches: int | None = None) -> float:
        """The time [s] the stack takes for one side, as the plant experiences it
        (``n_patches``: the program's patches, if the caller has them parsed)."""
        c = self.cfg
        if c.compute == "measured":
            return computed.wall_time
        if n_patches is None:
            n_patches = computed.program.n_patches
        return (c.base_time + c.per_defect_time * len(panel.side(side))
                + c.per_patch_time * n_patches)

    def create(self, panel: PanelSummary, programs: dict[str, Program],
               computed: dict[tuple[str, str], ComputedProgram], now: float) -> None:
        """Panel analysis makes the entry; the stack computes both sides in turn."""
        self._panel_rows.append((panel.id, panel.length, panel.width, panel.thickness,
                                 panel.mass, now))
        t = now
        for side, prog in programs.items():
            comp = computed[(panel.id, side)]
            n_patches = prog.n_patches
            t += self.compute_time(panel, side, comp, n_patches)
            key = (panel.id, side)
            self._ready[key] = t
            self._open.pop(key, None)  # an entry made again replaces the one before
            # the columns of the programs table; requested, returned, patched still NULL
            self._open[key] = [panel.id, side, int(prog.accepted), prog.reason, n_patches,
                               prog.duration, t - now, t, comp.to_json(), None, None, None]
        if len(self._panel_rows) >= _BATCH_ROWS:
            self._write()
        if t - now > self.cfg.budget:
            self.deadline_misses += 1
            if self.log is not None:
                self.log.event(now, "repository", "deadline_miss", panel.id,
                               DeadlineMiss(t - now, self.cfg.budget))

    def program(self, panel: str, side: str) -> Program:
        self._write(everything=True)
        row = self.db.execute("SELECT program FROM programs WHERE panel = ? AND side = ?",
                              (panel, side)).fetchone()
        if row is None:
            raise KeyError(f"knowledge repository has no program for panel {panel} side {side}")
        return Program.from_json(row[0])

    def request(self, panel: str, side: str) -> simpy.Event | None:
        """Feed-in asks for the data set: an event if it is not ready yet, else None."""
        assert self.env is not None
        row = self._open.get((panel, side))
        if row is not None:
            row[9] = self.env.now
        else:  # (final already: a data set requested again)
            self._write()
            self.db.execute("UPDATE programs SET requested = ? WHERE panel = ? AND side = ?",
                            (self.env.now, panel, side))
        ready = self._ready.get((panel, side))
        if ready is None:
            raise KeyError(f"knowledge repository has no entry for panel {panel} side {side}")
        if ready > self.env.now:
            if self.log is not None:
                self.log.event(self.env.now, "repository", "wait_for_program", panel,
                               WaitForProgram(side, ready))
            return self.env.timeout(ready - self.env.now)
        return None

    def give_back(self, panel: str, side: str, now: float, patched: list[int]) -> None:
        """Move-out returns the data set with the patches marked (5.1)."""
        row = self._open.pop((panel, side), None)
        if row is None:  # (final already: returned again)
            self._write()
            self.db.execute(
                "UPDATE programs SET returned = ?, patched = ? WHERE panel = ? AND side = ?",
                (now, json.dumps(patched), panel, side))
            return
        row[10], row[11] = now, json.dumps(patched)
        self._final.append(row)
        if len(self._final) >= _BATCH_ROWS:
            self._write()

    def settle(self, panel: str) -> None:
        """The plant is done with the panel: its programs rows are final (a panel rejected at
        the scanner or diverted never returns a data set; held to the end, a week's rejects'
        rows with their JSON were some 20 MB)."""
        for side in ("top", "bottom"):
            row = self._open.pop((panel, side), None)
            if row is not None:
                self._final.append(row)
        if len(self._final) >= _BATCH_ROWS:
            self._write()

    def _write(self, everything: bool = False) -> None:
        """Write the panels rows and the final programs rows held (``everything``: the open
        ones too, which are then written and no longer held)."""
        db = self.db
        if self._panel_rows:
            db.executemany("INSERT OR REPLACE INTO panels VALUES (?, ?, ?, ?, ?, ?)",
                           self._panel_rows)
            self._panel_rows.clear()
        rows = self._final
        if everything:
            rows.extend(self._open.values())
            self._open.clear()
        if rows:
            db.executemany("INSERT OR REPLACE INTO programs VALUES "
                           "(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", rows)
            rows.clear()

    def commit(self) -> None:
        self._write(everything=True)
        self.db.execute("COMMIT")
        self.db.execute("BEGIN")

    def close(self) -> None:
        self._write(everything=True)
        mark_complete(self.db, REPOSITORY)
        self.db.execute("COMMIT")
        self.db.close()
