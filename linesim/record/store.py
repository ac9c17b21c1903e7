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
from collections.abc import Callable, Collection, Iterable, Iterator, Mapping, Sequence
from contextlib import suppress
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from linesim.record.columns import TEXT_DTYPE, TypedColumns
from linesim.record.source import READ_ROWS, TIME_KEYS, StoreSource, column_names
from linesim.record.source import select as _select
from linesim.record.source import time_sorted as _time_sorted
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
    "StoreTables", "entry_name", "export_parquet", "prepare_output_folder", "read_store",
    "safe_name", "write_store",
]

RESULTS_FILE = "results.sqlite"
REPOSITORY_FILE = "repository.sqlite"
#: Every entry a run may write into its output folder (replaced or removed by the next run,
#: also in a folder that an older linesim wrote without a manifest).
RUN_OUTPUTS = (RESULTS_FILE, REPOSITORY_FILE, "parquet", "kpis.json", "report.html", "report")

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

    def order(self, table: str, by: Sequence[str]) -> None:
        """Rewrite ``table`` (of a store of one run) with its rows ordered by the columns
        ``by`` (ties in the order they were appended)."""
        t, tmp = ident(table), ident(f"{table}_unordered")
        self._con.execute(f"ALTER TABLE {t} RENAME TO {tmp}")
        self._con.execute(RESULTS.table(table).ddl())
        keys = ", ".join([*map(ident, by), "rowid"])
        self._con.execute(f"INSERT INTO {t} SELECT * FROM {tmp} ORDER BY {keys}")
        self._con.execute(f"DROP TABLE {tmp}")

    def source(self, held: Mapping[str, pd.DataFrame] | None = None) -> StoreSource:
        """The store as written so far, as a source of its tables a part at a time
        (:class:`~linesim.record.source.StoreSource`; ``held``: the tables the run holds in
        memory); valid until :meth:`finish`."""
        return StoreSource(self._con, held)

    def commit_rows(self) -> Path:
        """Commit the rows appended so far, so that another connection (another process)
        can read them, and go on in a new transaction; returns the file being written (not
        yet a complete store: :meth:`finish` makes it one)."""
        self._con.execute("COMMIT")
        self._con.execute("BEGIN")
        return self._tmp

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


class StoreTables(Mapping[str, pd.DataFrame]):
    """The tables of a run whose event-log records went to its results store: the tables
    the run held (``held``) as they are, each of the ``streamed`` ones read from the store
    at ``path`` when first asked for (:func:`read_store`; a table of ``loaders`` by its
    function of the path), then kept."""

    def __init__(self, path: str | os.PathLike, held: Mapping[str, pd.DataFrame],
                 streamed: Iterable[str],
                 loaders: Mapping[str, Callable[[Path, str], pd.DataFrame]] | None = None
                 ) -> None:
        self.path = Path(path)
        self._held = dict(held)
        self._loaders = dict(loaders or {})
        self._names = [*(n for n in streamed if n not in self._held), *self._held,
                       *(n for n in self._loaders if n not in self._held)]

    def __getitem__(self, name: str) -> pd.DataFrame:
        if name not in self._held:
            if name not in self._names:
                raise KeyError(name)
            load = self._loaders.get(name)
            self._held[name] = (read_store(self.path, tables=[name])[0][name] if load is None
                                else load(self.path, name))
        return self._held[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)

    def __repr__(self) -> str:
        return f"StoreTables({str(self.path)!r}, {self._names})"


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


#: Rows a Parquet file is written from at a time (a row group each) when its table is read
#: from the results store.
PARQUET_ROWS = 100_000


def export_parquet(tables: Mapping[str, pd.DataFrame] | StoreSource, folder: str | os.PathLike,
                   names: tuple[str, ...] = ("events", "states")) -> list[Path]:
    """Parquet files of the named tables (the event and state tables by default).

    From a :class:`~linesim.record.source.StoreSource` (a run's results store), each table
    is read and written :data:`PARQUET_ROWS` rows at a time (one row group each), with the
    column types the whole table has as read from the store (:func:`_store_dtypes`): the
    file holds what one ``to_parquet`` of the whole table writes."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for name in names:
        target = folder / f"{name}.parquet"
        with atomic_open(target, "wb") as f:
            dtypes = _store_dtypes(tables, name) if isinstance(tables, StoreSource) else None
            if dtypes is None:
                tables[name].to_parquet(f, index=False)
            else:
                _parquet_by_chunks(tables, name, dtypes, f)
        out.append(target)
    return out


def _store_dtypes(source: StoreSource, table: str) -> dict[str, Any] | None:
    """The dtype of each column of a store's table as pandas reads the whole table
    (``from_records(..., coerce_float=True)``): a column of nothing but NULLs ``object``;
    ``TEXT`` text; ``REAL`` float64; ``INTEGER`` int64, or float64 with a NULL or a fraction
    in it.  None where that is not all (an empty table, a value of another storage class in
    a column: the table is then read whole, as before)."""
    con = source.con
    if not source.has(table) or table in source.held:
        return None
    t = ident(table)
    if con.execute(f"SELECT COUNT(*) FROM {t}").fetchone()[0] == 0:
        return None
    names = column_names(con, table)
    declared = dict(RESULTS.table(table).columns)
    out: dict[str, Any] = {}
    for col in names:
        c = ident(col)
        sql = "INTEGER" if col == REPLICATION[0] else declared[col].split()[0].upper()
        kinds = {k for (k,) in con.execute(f"SELECT DISTINCT typeof({c}) FROM {t}")}
        values = kinds - {"null"}
        if not values:
            out[col] = object
        elif sql == "TEXT" and values == {"text"}:
            out[col] = TEXT_DTYPE
        elif sql == "REAL" and values <= {"real", "integer"}:
            out[col] = np.float64
        elif sql == "INTEGER" and values <= {"real", "integer"}:
            whole = values == {"integer"} and "null" not in kinds
            if not whole and "real" in values:
                return None  # (a fraction, or a whole REAL: not emulated here)
            out[col] = np.int64 if whole else np.float64
        else:
            return None
    return out


def _parquet_by_chunks(source: StoreSource, table: str, dtypes: Mapping[str, Any],
                       f: Any) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    writer = None
    group: list[pd.DataFrame] = []  # the next row group's frames, in the table's dtypes

    def write() -> None:
        nonlocal writer
        frame = pd.concat(group, ignore_index=True) if len(group) > 1 else group[0]
        group.clear()
        data = pa.Table.from_pandas(frame, preserve_index=False,
                                    schema=None if writer is None else writer.schema)
        if writer is None:
            writer = pq.ParquetWriter(f, data.schema)
        writer.write_table(data)

    try:
        # read READ_ROWS rows at a time (their Python objects), written PARQUET_ROWS at a time
        for chunk in source.chunks(table, min(READ_ROWS, PARQUET_ROWS)):
            for col, dtype in dtypes.items():
                if dtype is object:
                    chunk[col] = pd.Series([None] * len(chunk), dtype=object)
                elif chunk[col].dtype != dtype:
                    chunk[col] = chunk[col].astype(dtype)
            group.append(chunk)
            if sum(map(len, group)) >= PARQUET_ROWS:
                write()
        if group:
            write()
    finally:
        if writer is not None:
            writer.close()
