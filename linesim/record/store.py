"""The results store of a run (SQLite), its Parquet export, and the one store module's
public surface.

Every SQLite file linesim writes (this results store, the knowledge repository, the program
cache, the study store) is declared in :mod:`linesim.record.store_sqlite` (schema, version,
connection policy); files and folders (the staged output folder, atomic single files,
names confined to a folder) are :mod:`linesim.record.store_files`; the program cache is
:mod:`linesim.record.store_cache`.  This module re-exports what the other layers use.

Schema: the event-log tables (:data:`linesim.record.log.SCHEMA`, column types in
:data:`~linesim.record.store_sqlite.RESULTS_TABLES`), plus

``kpis(key TEXT, value TEXT)``
    the KPI summary, one row per top-level key, JSON values;
``run(key TEXT, value TEXT)``
    the resolved configuration (``layout``), seed, horizon, versions, wall time, status;
``defects(panel, side, defect, kind, area, vertices)`` and
``programs(panel, side, accepted, reason, n_patches, predicted_duration, method, wall_time,
program)``.

Writing (:class:`ResultsWriter`) goes to a temporary file beside the store, created
exclusively, with no journal and no fsync while rows go in; :meth:`ResultsWriter.finish`
writes the KPIs and run metadata, records the schema version (the mark of a complete
store), syncs once and renames the file into place.  Rows can be appended table by table,
in chunks, at any time before that (a run may stream its event log to the store as it goes,
so that its memory does not grow with the horizon)::

    w = ResultsWriter(stage / "results.sqlite")
    w.append("events", rows)          # tuples in the table's column order, any number of calls
    w.append_frame("panels", df)      # or a DataFrame with exactly the table's columns
    w.frame("events")                 # read back so far, in time order (for the KPIs)
    w.finish(kpis, run)               # complete and in place; w.abort() discards it

Rows are stored in the order they are appended; :func:`read_store` and
:meth:`ResultsWriter.frame` return the event-log tables in time order (stable, as
:meth:`linesim.record.EventLog.frames` sorts them), whatever that order was.  The rows of the
tables named in ``ResultsWriter(path, keep=...)`` are also kept as typed columns
(:mod:`linesim.record.columns`), from which :meth:`ResultsWriter.frame` makes the table as
the store would give it back, without reading it back.
"""

from __future__ import annotations

import json
import os
import sqlite3
from collections.abc import Collection, Iterable, Mapping
from contextlib import suppress
from pathlib import Path
from typing import Any

import pandas as pd

from linesim.record.columns import TypedColumns
from linesim.record.store_cache import ProgramStore
from linesim.record.store_files import (
    RUN_MANIFEST,
    STAGE_PREFIX,
    OutputStage,
    atomic_open,
    entry_name,
    exclusive_temp,
    prepare_output_folder,
    put_in_place,
    safe_name,
)
from linesim.record.store_sqlite import (
    REPLICATION,
    RESULTS,
    StoreCorrupt,
    StoreError,
    Table,
    columns_of,
    connect,
    damage,
    ident,
    mark_complete,
    tables_of,
)

__all__ = [
    "REPOSITORY_FILE", "RESULTS_FILE", "RUN_MANIFEST", "RUN_OUTPUTS", "STAGE_PREFIX", "TIME_KEYS",
    "OutputStage", "ProgramStore", "ResultsWriter", "StoreCorrupt", "StoreError", "atomic_open",
    "entry_name", "export_parquet", "prepare_output_folder", "read_store",
    "safe_name", "write_store",
]

RESULTS_FILE = "results.sqlite"
REPOSITORY_FILE = "repository.sqlite"
#: Every entry a run may write into its output folder (replaced or removed by the next run,
#: also in a folder that an older linesim wrote without a manifest).
RUN_OUTPUTS = (RESULTS_FILE, REPOSITORY_FILE, "parquet", "kpis.json", "report.html", "report")

#: The time column a table is ordered by when read (the first of these it has).
TIME_KEYS = ("start", "time", "arrived", "scanned")


def _select(con: sqlite3.Connection, table: str,
            only: tuple[str, Collection[Any]] | None = None) -> pd.DataFrame:
    """A declared table's rows in stored order (with the ``replication`` column if it has
    one), as pandas reads SQL (numbers coerced); ``only=(column, values)``: just the rows
    whose ``column`` is one of ``values``."""
    names = RESULTS.table(table).names
    if REPLICATION[0] in columns_of(con, table):
        names = (REPLICATION[0], *names)
    cols = ", ".join(ident(c) for c in names)
    where, params = "", ()
    if only is not None:
        column, values = only
        if column not in names:
            raise ValueError(f"read_store: table {table!r} has no column {column!r}")
        params = tuple(values)
        where = f" WHERE {ident(column)} IN ({', '.join('?' * len(params))})"
    rows = con.execute(f"SELECT {cols} FROM {ident(table)}{where} ORDER BY rowid",
                       params).fetchall()
    return pd.DataFrame.from_records(rows, columns=list(names), coerce_float=True)


def _time_sorted(df: pd.DataFrame) -> pd.DataFrame:
    """In time order, stable (replication by replication in a store of replications)."""
    key = next((k for k in TIME_KEYS if k in df.columns), None)
    if key is None:
        return df
    keys = [REPLICATION[0], key] if REPLICATION[0] in df.columns else [key]
    return df.sort_values(keys, kind="stable").reset_index(drop=True)


class ResultsWriter:
    """A results store being written (see the module docstring)."""

    def __init__(self, path: str | os.PathLike, keep: Iterable[str] = ()) -> None:
        self.path = Path(path)
        self._kept = {name: TypedColumns(RESULTS.table(name).columns) for name in keep}
        fd, self._tmp = exclusive_temp(self.path)
        os.close(fd)
        try:
            self._con = connect(self._tmp, RESULTS, "private")
        except BaseException:
            self._tmp.unlink(missing_ok=True)
            raise
        self._made: dict[str, Table] = {}
        self.replicated: bool | None = None  # decided by the first data table appended
        self._con.execute("BEGIN")  # one transaction for the whole write
        self.finished = False

    def _table(self, name: str, replicated: bool = False) -> str:
        table = RESULTS.table(name)
        if name in ("kpis", "run"):
            replicated = False
        elif self.replicated is None:
            self.replicated = replicated
        elif replicated != self.replicated:
            raise ValueError(f"results store table {name!r}: every data table of a store "
                             "has a replication column, or none has")
        if replicated:
            table = table.replicated()
        if name not in self._made:
            self._con.execute(table.ddl())
            self._made[name] = table
        return table.insert()

    def append(self, table: str, rows: Iterable[tuple[Any, ...]], *,
               replicated: bool = False) -> None:
        """Append rows (tuples in the table's declared column order, after the replication
        number if ``replicated``: a run with replications) to ``table``."""
        kept = self._kept.get(table)
        if kept is not None:
            rows = rows if isinstance(rows, list) else list(rows)
            if replicated:
                kept.exact = False  # (kept only for a store of one run)
            kept.add(rows)
        self._con.executemany(self._table(table, replicated), rows)

    def append_frame(self, table: str, df: pd.DataFrame) -> None:
        """Append a DataFrame whose columns are exactly the table's (in its order), after a
        ``replication`` column for a run with replications."""
        names = RESULTS.table(table).names
        cols = tuple(df.columns)
        replicated = cols[:1] == (REPLICATION[0],)
        if cols[replicated:] != names:
            raise ValueError(f"results store table {table!r} has the columns {names}, "
                             f"got {cols}")
        # columns to Python values at C speed (tolist), then rows: faster than itertuples
        self.append(table, zip(*(df[c].tolist() for c in cols), strict=True),
                    replicated=replicated)

    def frame(self, table: str, *, release: bool = False) -> pd.DataFrame:
        """The rows of ``table`` appended so far, in time order: from its kept columns if
        it has them, else read back.  ``release``: forget the kept columns (the caller has
        the table; a later call reads it back)."""
        cols = RESULTS.table(table).names
        if table not in self._made:
            return pd.DataFrame(columns=list(cols))
        kept = self._kept.pop(table, None) if release else self._kept.get(table)
        df = None if kept is None else kept.frame()
        if df is None:
            df = _select(self._con, table)
        return _time_sorted(df)

    def finish(self, kpis: Mapping[str, Any], run: Mapping[str, Any]) -> Path:
        """Write the KPIs and the run metadata, and put the complete store in place (with
        every table a complete store has, empty where nothing was appended)."""
        for table in RESULTS.tables:
            if table.required:
                self.append(table.name, [], replicated=bool(self.replicated))
        self.append("kpis", [(k, json.dumps(v)) for k, v in kpis.items()])
        self.append("run", [(k, json.dumps(v, default=str)) for k, v in run.items()])
        mark_complete(self._con, RESULTS)
        self._con.execute("COMMIT")
        self._con.close()
        put_in_place(self._tmp, self.path)  # synced once, then renamed over the store
        self.finished = True
        return self.path

    def abort(self) -> None:
        """Discard the store being written."""
        if self.finished:
            return
        with suppress(sqlite3.Error):
            self._con.close()
        self._tmp.unlink(missing_ok=True)
        self.finished = True

    def __enter__(self) -> ResultsWriter:
        return self

    def __exit__(self, *exc: Any) -> None:
        if not self.finished:
            self.abort()


def write_store(path: str | os.PathLike, tables: Mapping[str, pd.DataFrame],
                kpis: Mapping[str, Any], run: Mapping[str, Any]) -> Path:
    """Write every table, the KPIs and the run metadata to the SQLite file ``path``."""
    with ResultsWriter(path) as w:
        for name, df in tables.items():
            w.append_frame(name, df)
        return w.finish(kpis, run)


def read_store(path: str | os.PathLike, tables: Iterable[str] | None = None,
               rows: Mapping[str, tuple[str, Collection[Any]]] | None = None
               ) -> tuple[dict[str, pd.DataFrame], dict[str, Any], dict[str, Any]]:
    """Read back ``(tables, kpis, run)`` from a results store (of its data tables only the
    named ``tables``, if given; of a table named in ``rows``, ``{table: (column, values)}``,
    only the rows whose column holds one of the values).

    A missing, damaged (not a database, malformed, truncated), incomplete (missing tables or
    columns, a write that did not finish) or foreign file, or one of a newer schema, is a
    :class:`StoreError` that names the file and what is wrong."""
    path = Path(path)
    if not path.exists():
        raise StoreError(f"{path}: no results store here")
    con = connect(path, RESULTS, "read")
    try:
        return _read(con, path, None if tables is None else set(tables), rows or {})
    except sqlite3.DatabaseError as exc:
        why = damage(exc)
        raise StoreCorrupt(f"{path}: the results store is damaged ({why or exc})") from None
    finally:
        con.close()


def _read(con: sqlite3.Connection, path: Path, wanted: set[str] | None,
          rows: Mapping[str, tuple[str, Collection[Any]]]
          ) -> tuple[dict[str, pd.DataFrame], dict[str, Any], dict[str, Any]]:
    have = tables_of(con)
    missing = [t.name for t in RESULTS.tables if t.required and t.name not in have]
    if missing:
        raise StoreError(f"{path}: an incomplete results store: missing tables "
                         f"{', '.join(missing)}")
    tables: dict[str, pd.DataFrame] = {}
    for table in RESULTS.tables:
        if table.name not in have:
            continue
        got = columns_of(con, table.name)
        lacking = [c for c in table.names if c not in got]
        if lacking:
            raise StoreError(f"{path}: table {table.name!r} of the results store lacks the "
                             f"columns {', '.join(lacking)}")
        if table.name not in ("kpis", "run") and (wanted is None or table.name in wanted):
            tables[table.name] = _time_sorted(_select(con, table.name, rows.get(table.name)))
    meta = {}
    for name in ("kpis", "run"):
        values = {}
        for key, text in con.execute(f"SELECT key, value FROM {ident(name)} ORDER BY rowid"):
            try:
                values[key] = json.loads(text)
            except (TypeError, ValueError):
                raise StoreError(f"{path}: the {name} entry {key!r} is not JSON "
                                 "(the store is damaged)") from None
        meta[name] = values
    if not meta["kpis"]:
        raise StoreError(f"{path}: the results store has no KPIs (incomplete)")
    return tables, meta["kpis"], meta["run"]


def export_parquet(tables: Mapping[str, pd.DataFrame], folder: str | os.PathLike,
                   names: tuple[str, ...] = ("events", "states")) -> list[Path]:
    """Parquet files of the named tables (the event and state tables by default)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for name in names:
        target = folder / f"{name}.parquet"
        with atomic_open(target, "wb") as f:
            tables[name].to_parquet(f, index=False)
        out.append(target)
    return out
