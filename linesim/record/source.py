"""Where the KPIs, the Parquet export and the report read a run's tables from: held in memory
(:class:`FrameSource`) or in the results store, a part at a time (:class:`StoreSource`).

A run's event-log tables grow with its horizon (an 8 h shift of the envisaged plant: 580,000
rows; a week: 12 million).  The KPIs need them a component (or a robot with its tables and
tool) at a time: a state share is a sum over one component's rows, a robot's derived states
come from its own flow, tables and patches, and an active period belongs to one station.  A
:class:`TableSource` hands out exactly those parts, each in the order the whole table has (time
order, stable), so that every figure computed part by part is the figure computed from the
whole table, bit for bit (sums over a group run over the group's rows in the same order).
:class:`StoreSource` reads each part from the store with a ``WHERE`` on the part's names,
so a run's memory at the end holds one part, not the tables.

The tables a run does not stream (``panels``, ``sides``, ``defects``, ``programs``: a row per
panel or side) are held in memory as the run made them, in both kinds of source.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Collection, Iterator, Mapping, Sequence
from typing import Any, Protocol

import pandas as pd

from linesim.record.columns import TypedColumns
from linesim.record.store_sqlite import REPLICATION, RESULTS, columns_of, ident, tables_of

__all__ = ["FrameSource", "StoreSource", "TableSource", "as_source", "time_sorted",
           "TIME_KEYS"]

#: The time column a table is ordered by when read (the first of these it has).
TIME_KEYS = ("start", "time", "arrived", "scanned")


def time_sorted(df: pd.DataFrame) -> pd.DataFrame:
    """In time order, stable (replication by replication in a store of replications)."""
    key = next((k for k in TIME_KEYS if k in df.columns), None)
    if key is None:
        return df
    keys = [REPLICATION[0], key] if REPLICATION[0] in df.columns else [key]
    return df.sort_values(keys, kind="stable").reset_index(drop=True)


class TableSource(Protocol):
    """A run's tables, a part at a time (module docstring).  Every part is in the whole
    table's order (time order, stable)."""

    def names(self, table: str, column: str) -> list[str]:
        """The distinct values of a text column, sorted (the components of ``states``)."""
        ...

    def rows(self, table: str, column: str, values: Collection[Any]) -> pd.DataFrame:
        """The rows of ``table`` whose ``column`` holds one of ``values``."""
        ...

    def count(self, table: str, column: str, value: Any) -> int:
        """How many rows of ``table`` have ``column == value``."""
        ...

    def table(self, name: str) -> pd.DataFrame:
        """A whole table (meant for the small ones: panels, sides)."""
        ...

    def between(self, table: str, a: float, b: float) -> pd.DataFrame:
        """The intervals of ``table`` (``start``, ``end``) that overlap ``(a, b)``."""
        ...

    def has(self, name: str) -> bool:
        """Whether the run has the table."""
        ...


class FrameSource:
    """A :class:`TableSource` over tables held in memory (a run without an output folder,
    a single-robot scenario, tests)."""

    def __init__(self, tables: Mapping[str, pd.DataFrame]) -> None:
        self.tables = tables

    def names(self, table: str, column: str) -> list[str]:
        df = self.tables.get(table)
        if df is None or df.empty:
            return []
        return sorted(df[column].dropna().astype(str).unique())

    def rows(self, table: str, column: str, values: Collection[Any]) -> pd.DataFrame:
        df = self.tables[table]
        return df[df[column].isin(list(values))]

    def count(self, table: str, column: str, value: Any) -> int:
        df = self.tables[table]
        return int((df[column] == value).sum())

    def table(self, name: str) -> pd.DataFrame:
        return self.tables[name]

    def between(self, table: str, a: float, b: float) -> pd.DataFrame:
        df = self.tables[table]
        return df[(df["end"] > a) & (df["start"] < b)]

    def has(self, name: str) -> bool:
        return name in self.tables


def as_source(tables: Mapping[str, pd.DataFrame] | TableSource) -> TableSource:
    """``tables`` as a source (a mapping of DataFrames is wrapped in a :class:`FrameSource`)."""
    if isinstance(tables, FrameSource | StoreSource):
        return tables
    return FrameSource(tables)  # type: ignore[arg-type]


def column_names(con: sqlite3.Connection, table: str) -> tuple[str, ...]:
    """A results store table's declared columns (after ``replication`` where it has one)."""
    names = RESULTS.table(table).names
    if REPLICATION[0] in columns_of(con, table):
        names = (REPLICATION[0], *names)
    return names


def select(con: sqlite3.Connection, table: str,
           only: tuple[str, Collection[Any]] | None = None, *,
           between: tuple[float, float] | None = None) -> pd.DataFrame:
    """A declared table's rows in stored order (with the ``replication`` column if it has
    one), as pandas reads SQL (numbers coerced); ``only=(column, values)``: just the rows
    whose ``column`` is one of ``values``; ``between=(a, b)``: just the intervals (``start``,
    ``end``) that overlap ``(a, b)``."""
    names = column_names(con, table)
    cols = ", ".join(ident(c) for c in names)
    where, params = "", ()
    if only is not None:
        column, values = only
        if column not in names:
            raise ValueError(f"read_store: table {table!r} has no column {column!r}")
        params = tuple(values)
        where = f" WHERE {ident(column)} IN ({', '.join('?' * len(params))})"
    if between is not None:
        where += " AND" if where else " WHERE"
        where += f" {ident('end')} > ? AND {ident('start')} < ?"
        params = (*params, float(between[0]), float(between[1]))
    sql = f"SELECT {cols} FROM {ident(table)}{where} ORDER BY rowid"
    got = read_rows(con.execute(sql, params), _declared(table, names))
    if got is not None:
        return got
    return records(con.execute(sql, params).fetchall(), names)


#: Rows read from a store at a time: the Python objects of one chunk are alive at once, the
#: table itself is kept as typed columns (:class:`linesim.record.columns.TypedColumns`).
READ_ROWS = 20_000


def records(rows: list[tuple[Any, ...]], names: Sequence[str]) -> pd.DataFrame:
    """Rows as pandas reads SQL (numbers coerced): what :func:`read_rows` makes, from every
    row at once (a Python object per cell)."""
    return pd.DataFrame.from_records(rows, columns=list(names), coerce_float=True)


def read_rows(cur: sqlite3.Cursor, columns: Sequence[tuple[str, str]],
              rows: int = READ_ROWS) -> pd.DataFrame | None:
    """The cursor's rows as :func:`records` makes them, read ``rows`` at a time into typed
    columns (``columns``: the ``(name, SQL type)`` of each; a store gives back values of
    those types, which the columns keep exactly); None if there are none or the columns
    could not keep them exactly (the caller then reads them as :func:`records`)."""
    kept = TypedColumns(columns)
    while kept.exact:
        got = cur.fetchmany(rows)
        if not got:
            return kept.frame()
        kept.add(got)
    cur.close()
    return None


def _declared(table: str, names: Sequence[str]) -> list[tuple[str, str]]:
    """``(name, SQL type)`` of the named columns of a results store table."""
    declared = dict(RESULTS.table(table).columns)
    return [(c, "INTEGER" if c == REPLICATION[0] else declared[c]) for c in names]


class StoreSource:
    """A :class:`TableSource` over a results store being written (the writer's connection)
    or complete; ``held``: the tables the run holds in memory (not streamed), which are used
    as they are.

    Each part is read as :func:`linesim.record.read_store` reads a table (the rows in stored
    order as pandas reads SQL, then in time order, stable), restricted to the part's rows:
    the whole table's rows of the part in the whole table's order."""

    def __init__(self, con: sqlite3.Connection, held: Mapping[str, pd.DataFrame] | None = None
                 ) -> None:
        self.con = con
        self.held = dict(held or {})
        self._have = tables_of(con)

    def has(self, name: str) -> bool:
        return name in self.held or name in self._have

    def names(self, table: str, column: str) -> list[str]:
        if table in self.held:
            return FrameSource(self.held).names(table, column)
        if table not in self._have:
            return []
        RESULTS.table(table).names.index(column)  # a declared column (ValueError if not)
        got = self.con.execute(f"SELECT DISTINCT {ident(column)} FROM {ident(table)} "
                               f"WHERE {ident(column)} IS NOT NULL").fetchall()
        return sorted(str(v) for (v,) in got)

    def rows(self, table: str, column: str, values: Collection[Any]) -> pd.DataFrame:
        if table in self.held:
            return FrameSource(self.held).rows(table, column, values)
        if table not in self._have:
            return pd.DataFrame(columns=list(RESULTS.table(table).names))
        return time_sorted(select(self.con, table, (column, values)))

    def count(self, table: str, column: str, value: Any) -> int:
        if table in self.held:
            return FrameSource(self.held).count(table, column, value)
        if table not in self._have:
            return 0
        if column not in RESULTS.table(table).names:
            raise ValueError(f"table {table!r} has no column {column!r}")
        return int(self.con.execute(f"SELECT COUNT(*) FROM {ident(table)} WHERE "
                                    f"{ident(column)} = ?", (value,)).fetchone()[0])

    def table(self, name: str) -> pd.DataFrame:
        if name in self.held:
            return self.held[name]
        if name not in self._have:
            return pd.DataFrame(columns=list(RESULTS.table(name).names))
        return time_sorted(select(self.con, name))

    def between(self, table: str, a: float, b: float) -> pd.DataFrame:
        if table in self.held:
            return FrameSource(self.held).between(table, a, b)
        if table not in self._have:
            return pd.DataFrame(columns=list(RESULTS.table(table).names))
        return time_sorted(select(self.con, table, between=(a, b)))

    def chunks(self, table: str, rows: int) -> Iterator[pd.DataFrame]:
        """The whole table in time order (stable; a missing time last, as pandas sorts), in
        frames of ``rows`` rows, each as pandas reads SQL (:func:`read_rows`; the caller
        makes the dtypes one:
        :func:`linesim.record.store.export_parquet`)."""
        names = column_names(self.con, table)
        key = next(k for k in TIME_KEYS if k in names)
        cols = ", ".join(ident(c) for c in names)
        rep = f"{ident(REPLICATION[0])}, " if REPLICATION[0] in names else ""
        cur = self.con.execute(
            f"SELECT {cols} FROM {ident(table)} ORDER BY {rep}{ident(key)} IS NULL, "
            f"{ident(key)}, rowid")
        declared = _declared(table, names)
        while True:
            got = cur.fetchmany(rows)
            if not got:
                return
            kept = TypedColumns(declared)
            kept.add(got)
            frame = kept.frame()
            yield records(got, names) if frame is None else frame
