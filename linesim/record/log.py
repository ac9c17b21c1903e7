"""The event log of one simulation run: what happened, when, to whom.

Model code calls the probe methods (:meth:`EventLog.state`, :meth:`~EventLog.signal`,
:meth:`~EventLog.event`, :meth:`~EventLog.add`); it never formats output: an event's detail
and a panel's reason are typed records (:mod:`linesim.record.probes`), made text only when
the tables are made.  The log is append-only and kept in plain Python lists while the
simulation runs (cheap), and becomes pandas DataFrames through :meth:`EventLog.frames`
afterwards.  The results store (SQLite, Parquet) is built from these frames.
"""

from __future__ import annotations

import sys
from collections import defaultdict
from collections.abc import Iterable
from typing import Any, Protocol

import pandas as pd

from linesim.record.probes import Detail, as_text

#: Columns of every table the log produces (also the schema of the results store).
SCHEMA: dict[str, tuple[str, ...]] = {
    # state intervals of every state machine / station
    "states": ("component", "state", "state_name", "panel", "start", "end"),
    # step signals: value holds from ``time`` until the next row of the same signal
    "signals": ("time", "signal", "value"),
    # panel motion segments in robot coordinates (x = front end); the panel follows a
    # rest-to-rest profile of kind ``profile`` over [start, start + t_move], then rests
    "motion": ("station", "panel", "start", "end", "t_move", "x0", "x1", "y0", "y1", "profile",
               "by"),
    # one row per panel side that went through a robot, written when it leaves
    "sides": ("panel", "side", "station", "length", "width", "mass", "arrived", "entered",
              "left"),
    # one row per panel that entered the plant (the scanner took it), written at the end
    "panels": ("panel", "length", "width", "thickness", "mass", "area", "defects_top",
               "defects_bottom", "patches_top", "patches_bottom", "scanned", "finished",
               "fate", "reason", "line"),
    "patches": ("station", "panel", "side", "order", "x", "y", "done_by", "start", "end"),
    "positioning": (
        "station", "panel", "side", "step", "kind", "mode", "start", "duration",
        "error_x", "error_y", "updates",
    ),
    "events": ("time", "component", "event", "panel", "detail"),
}


#: The column of each table that holds probe records (:mod:`linesim.record.probes`).
RECORD_COLUMNS: dict[str, str] = {"events": "detail", "panels": "reason"}


def rows_as_text(table: str, rows: list[tuple[Any, ...]]) -> list[tuple[Any, ...]]:
    """``rows`` of ``table`` with their probe records made text (the stored form)."""
    col = RECORD_COLUMNS.get(table)
    if col is None:
        return rows
    i = SCHEMA[table].index(col)
    return [r if r[i].__class__ is str or r[i] is None else
            (*r[:i], as_text(r[i]), *r[i + 1:]) for r in rows]


#: The tables a log streams to its sink during the run: those that grow with the horizon
#: (the sides and panels, a row per panel, stay), whose stored form reads back as the log
#: holds them.
STREAMED = ("states", "signals", "events", "motion", "positioning", "patches")


#: Rows of a streamed table held before they go to the sink (some 2 MB of tuples).
CHUNK_ROWS = 20_000


class TableSink(Protocol):
    """Where a log streams rows to (:class:`linesim.record.store.ResultsWriter`)."""

    def append(self, table: str, rows: Iterable[tuple[Any, ...]]) -> None: ...

    def frame(self, table: str, *, release: bool = False) -> pd.DataFrame: ...


class EventLog:
    """Append-only record of a run, table by table (see :data:`SCHEMA`).

    With a ``sink`` (the results store being written), the rows of the :data:`STREAMED`
    tables go to it in chunks of ``chunk`` rows while the run goes on, so that the log's
    memory does not grow with the horizon; :meth:`frames` reads them back from it.
    """

    def __init__(self, sink: TableSink | None = None, chunk: int | None = None) -> None:
        self._rows: dict[str, list[tuple[Any, ...]]] = defaultdict(list)
        self._open_states: dict[str, tuple[int, str, str | None, float]] = {}
        # the most frequent tables, bound once for their probes
        self._states = self._rows["states"]
        self._signals = self._rows["signals"]
        self._events = self._rows["events"]
        self._motion = self._rows["motion"]
        self._positioning = self._rows["positioning"]
        self._patches = self._rows["patches"]
        self.sink = sink
        self._chunk = sys.maxsize if sink is None else (chunk or CHUNK_ROWS)

    # -- probes ------------------------------------------------------------------------
    def state(self, t: float, component: str, state: int, name: str,
              panel: str | None = None) -> None:
        """``component`` enters ``state`` at ``t`` (closes its previous state interval)."""
        prev = self._open_states.get(component)
        if prev is not None:
            rows = self._states
            rows.append((component, prev[0], prev[1], prev[2], prev[3], t))
            if len(rows) >= self._chunk:
                self._flush("states")
        self._open_states[component] = (state, name, panel, t)

    def signal(self, t: float, signal: str, value: float) -> None:
        rows = self._signals
        rows.append((t, signal, value))
        if len(rows) >= self._chunk:
            self._flush("signals")

    def event(self, t: float, component: str, event: str, panel: str | None = None,
              detail: Detail | str = "") -> None:
        """An event; its ``detail`` a record of :mod:`linesim.record.probes` (or none)."""
        rows = self._events
        rows.append((t, component, event, panel, detail))
        if len(rows) >= self._chunk:
            self._flush("events")

    # the three most frequent rows of the other tables, as positional probes (the columns of
    # SCHEMA in order; a test checks the parameter names against it)
    def motion(self, station: str, panel: str, start: float, end: float, t_move: float,
               x0: float, x1: float, y0: float, y1: float, profile: str, by: str) -> None:
        """A panel motion segment (robot coordinates)."""
        rows = self._motion
        rows.append((station, panel, start, end, t_move, x0, x1, y0, y1, profile, by))
        if len(rows) >= self._chunk:
            self._flush("motion")

    def positioning(self, station: str, panel: str | None, side: str | None, step: int,
                    kind: str, mode: str, start: float, duration: float, error_x: float,
                    error_y: float, updates: int) -> None:
        """A positioning action."""
        rows = self._positioning
        rows.append((station, panel, side, step, kind, mode, start, duration, error_x, error_y,
                     updates))
        if len(rows) >= self._chunk:
            self._flush("positioning")

    def patch(self, station: str, panel: str, side: str, order: int | None, x: float,
              y: float, done_by: str, start: float, end: float) -> None:
        """A patching action."""
        rows = self._patches
        rows.append((station, panel, side, order, x, y, done_by, start, end))
        if len(rows) >= self._chunk:
            self._flush("patches")

    def _flush(self, table: str) -> None:
        """Hand the rows of ``table`` held so far to the sink, as text, and forget them."""
        rows = self._rows[table]
        if self.sink is not None and rows:
            self.sink.append(table, rows_as_text(table, rows))
            rows.clear()  # the same list: the probes keep it bound

    def add(self, table: str, **row: Any) -> None:
        """Append one row to ``table``; the keys must be exactly its columns."""
        cols = SCHEMA[table]
        rows = self._rows[table]
        if tuple(row) == cols:  # the keywords in schema order (the probes' usual case)
            rows.append(tuple(row.values()))
        elif set(row) != set(cols):
            raise KeyError(f"{table}: expected columns {cols}, got {tuple(row)}")
        else:
            rows.append(tuple(row[c] for c in cols))
        if len(rows) >= self._chunk and table in STREAMED:
            self._flush(table)

    def close(self, t: float) -> None:
        """Close every open state interval at the end time ``t`` of the run."""
        for component, (state, name, panel, t0) in self._open_states.items():
            self._rows["states"].append((component, state, name, panel, t0, t))
        self._open_states.clear()

    # -- results -----------------------------------------------------------------------
    def frames(self, *, streamed: bool = True) -> dict[str, pd.DataFrame]:
        """Every table as a DataFrame, sorted by time, with the columns of :data:`SCHEMA`
        (``streamed=False``: the tables streamed to the sink are handed to it and left out)."""
        out: dict[str, pd.DataFrame] = {}
        for table, cols in SCHEMA.items():
            if self.sink is not None and table in STREAMED:
                self._flush(table)
                if streamed:  # as stored, in time order (stable), as below
                    out[table] = self.sink.frame(table, release=True).reset_index(drop=True)
                continue
            df = pd.DataFrame(rows_as_text(table, self._rows.get(table, [])), columns=list(cols))
            key = next(k for k in ("start", "time", "arrived", "scanned") if k in cols)
            out[table] = df.sort_values(key, kind="stable").reset_index(drop=True)
        return out
