"""The rows a run streams to its results store, kept beside it as compact typed columns.

A run streams its growing event-log tables to the results store in chunks
(:class:`linesim.record.store.ResultsWriter`); the KPIs, the Parquet files and the report
then need those tables as DataFrames.  Reading them back from SQLite makes a Python object of
every cell again (an 8 h shift: 580,000 rows, some 4 million cells; that read-back was a
quarter of a warm run's wall time).  :class:`TypedColumns` keeps each chunk instead, as it
goes to the store, in the form the store gives back: numbers as ``float64`` / ``int64``
arrays (8 bytes a cell, against a Python float's 24 and its pointer's 8), text as arrays of
references to the (shared) strings, and makes the table from them.

The columns are made as the store would return them, by the declared type of each column
(:data:`linesim.record.store_sqlite.RESULTS_TABLES`) and SQLite's type affinity, then as
pandas reads the rows (``DataFrame.from_records(..., coerce_float=True)``):

* ``REAL``: numbers (int, float, bool) as ``float64``; ``None`` and NaN (which SQLite stores
  as NULL) as NaN; ``-0.0`` as ``0.0`` (SQLite keeps no sign of zero);
* ``INTEGER``: whole numbers as ``int64``; with a NULL or a fraction anywhere in the table the
  column is ``float64`` (NaN for NULL), as pandas reads such a column;
* ``TEXT``: strings (``None`` is NA) as pandas' text dtype (each chunk's strings copied into
  an Arrow array as it comes, when that dtype is Arrow's: no Python string is kept);
* a column with nothing but NULLs is ``object`` (``None``).

Anything else (text in a numeric column, a number in a text column, an integer beyond 64
bits, a row of the wrong length) is not guessed at: the table is then read back from the
store, as before (:attr:`TypedColumns.exact` is False).
"""

from __future__ import annotations

from collections.abc import Sequence
from operator import itemgetter
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa

__all__ = ["TEXT_DTYPE", "TypedColumns"]

#: pandas' text dtype, as it reads a column of strings (NaN for a missing value)
TEXT_DTYPE = pd.StringDtype(na_value=np.nan)
#: whether that dtype holds its strings in Arrow arrays (pandas 3 with pyarrow)
_ARROW_TEXT = getattr(TEXT_DTYPE, "storage", "") == "pyarrow"


class TypedColumns:
    """The rows of one table, appended in chunks, as typed column chunks (module docstring).

    ``columns``: ``(name, SQL type)`` pairs, the declared columns of the store's table.
    """

    __slots__ = ("names", "_types", "_chunks", "exact", "rows")

    def __init__(self, columns: Sequence[tuple[str, str]]) -> None:
        self.names = tuple(c for c, _ in columns)
        self._types = tuple(t.split()[0].upper() for _, t in columns)
        #: per column, its chunks as (kind, array) (see :func:`_chunk`)
        self._chunks: list[list[tuple[str, np.ndarray]]] = [[] for _ in self.names]
        #: whether the columns hold the table exactly (else: read it back from the store)
        self.exact = True
        self.rows = 0

    def add(self, rows: Sequence[tuple[Any, ...]]) -> None:
        """Keep a chunk of rows (tuples in the declared column order)."""
        if not self.exact or not rows:
            return
        n = len(rows)
        if set(map(len, rows)) != {len(self.names)}:  # the store refuses such rows too
            self._give_up()
            return
        made = []
        for k, sql in enumerate(self._types):
            chunk = _chunk(sql, np.fromiter(map(itemgetter(k), rows), dtype=object, count=n))
            if chunk is None:
                self._give_up()
                return
            made.append(chunk)
        for store, chunk in zip(self._chunks, made, strict=True):
            store.append(chunk)
        self.rows += len(rows)

    def _give_up(self) -> None:
        self.exact = False
        self._chunks = [[] for _ in self.names]

    def frame(self) -> pd.DataFrame | None:
        """The table in stored order, as the store would give it back (None if not
        :attr:`exact`)."""
        if not self.exact or not self.rows:
            return None  # (an empty table is read back: its columns have no type)
        data = {}
        for name, chunks in zip(self.names, self._chunks, strict=True):
            col = _column(chunks, self.rows)
            if col is None:
                self._give_up()
                return None
            data[name] = col
        return pd.DataFrame(data, columns=list(self.names))


def _chunk(sql: str, col: np.ndarray) -> tuple[str, np.ndarray] | None:
    """One column of a chunk (an object array) as the store keeps it, or None if not kept
    exactly: kind "t" text (an object array, checked when the column is made), "a" text as
    an Arrow array (checked), "n" a text column's chunk of nothing but NULLs, "f" float64
    (NaN: NULL), "i" int64, "w" float64 of whole numbers (an INTEGER column's, stored as
    integers)."""
    if sql == "TEXT":
        if not _ARROW_TEXT:
            return "t", col
        what = pd.api.types.infer_dtype(col, skipna=True)
        if what == "empty":  # nothing but NULLs (so far)
            return "n", np.empty(len(col), dtype=object)
        if what != "string":
            return None  # a number in a text column, ...
        try:
            return "a", pa.array(col, type=pa.large_string(), from_pandas=True)
        except (pa.ArrowException, UnicodeError):
            return None
    what = pd.api.types.infer_dtype(col, skipna=True)
    if what not in _NUMBERS:
        return None  # text in a number column, ...
    null = pd.isna(col)
    if null.any():
        col = col.copy()
        col[null] = np.nan
    try:
        if sql == "INTEGER" and what in ("integer", "boolean") and not null.any():
            return "i", col.astype(np.int64)
        a = col.astype(np.float64)
    except (TypeError, ValueError, OverflowError):
        return None  # e.g. an integer beyond 64 bits
    if sql == "REAL":
        return "f", a + 0.0  # -0.0 -> 0.0, as SQLite keeps it
    if sql != "INTEGER":
        return None  # a declared type this module does not emulate
    whole = np.isfinite(a).all() and (a == np.trunc(a)).all() and (np.abs(a) < 2.0**63).all()
    return ("w", a) if whole else ("f", a + 0.0)


#: what :func:`pandas.api.types.infer_dtype` says of a column of numbers (and NULLs)
_NUMBERS = ("floating", "integer", "mixed-integer-float", "boolean", "empty")


def _column(chunks: list[tuple[str, np.ndarray]], n: int) -> Any:
    """A whole column from its chunks (None if it cannot be made exactly)."""
    kinds = {k for k, _ in chunks}
    if kinds <= {"a", "n"}:
        if "a" not in kinds:  # nothing but NULLs
            return np.full(n, None, dtype=object)
        parts = [a if k == "a" else pa.nulls(len(a), pa.large_string()) for k, a in chunks]
        return pd.array(pa.chunked_array(parts).combine_chunks(), dtype=TEXT_DTYPE)
    if "t" in kinds:
        if kinds != {"t"}:
            return None
        obj = np.concatenate([a for _, a in chunks]) if len(chunks) > 1 else chunks[0][1]
        what = pd.api.types.infer_dtype(obj, skipna=True)
        if what == "empty":  # nothing but NULLs
            return np.full(n, None, dtype=object)
        if what != "string":
            return None
        return pd.array(obj, dtype=TEXT_DTYPE)
    parts = [a for _, a in chunks]
    out = np.concatenate(parts) if len(parts) > 1 else parts[0]
    if kinds <= {"i", "w"}:
        return out.astype(np.int64)
    out = out.astype(np.float64, copy=False)
    if n and np.isnan(out).all():  # nothing but NULLs
        return np.full(n, None, dtype=object)
    return out
