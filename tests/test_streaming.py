"""A run that streams its event-log records to the results store in chunks has exactly the
tables, KPIs and store of a run that holds them in memory."""

from __future__ import annotations

import sqlite3

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import linesim
from linesim.record import log as log_module
from linesim.record import probes
from linesim.record.log import STREAMED, EventLog
from linesim.record.store import ResultsWriter, read_store

MACHINE = ("wall_seconds", "program_cache_hits", "programs_computed")


def test_the_log_hands_full_chunks_to_its_sink_and_reads_them_back(tmp_path):
    w = ResultsWriter(tmp_path / "results.sqlite")
    log = EventLog(sink=w, chunk=3)
    held = EventLog()
    for lg in (log, held):
        for k in range(7):
            lg.state(float(k), "scanner", k % 2, "idle" if k % 2 == 0 else "scanning",
                     None if k % 3 else f"p{k}")
            lg.signal(7.0 - k, "scanner.id", float(k))  # out of time order: read back sorted
            lg.event(float(k), "scanner", "breakdown", None,
                     probes.Breakdown(float(k), 1.0, 2.0))
        lg.close(8.0)
    # full chunks went to the store while the run went on; the rest is still held
    assert len(log._signals) == 1 and len(log._events) == 1
    assert len(w.frame("signals")) == 6
    got, want = log.frames(), held.frames()
    for name in STREAMED:
        pd.testing.assert_frame_equal(got[name], want[name])
    assert got["events"].detail.iloc[0] == "failed at t=0.0 s, stopped after 1.0 s, repair 2.0 s"
    w.abort()


@pytest.mark.slow
def test_a_streamed_run_equals_one_held_in_memory(tmp_path, monkeypatch):
    monkeypatch.setattr(log_module, "CHUNK_ROWS", 500)  # many chunks in a short run
    kw = dict(hours=0.3, warmup=0.05, seed=2, cache=tmp_path / "programs.sqlite",
              report=False)
    held = linesim.run("envisaged", **kw)  # no output folder: nothing streamed
    streamed = linesim.run("envisaged", out=tmp_path / "out", **kw)
    assert len(streamed.tables["signals"]) > 2000  # several chunks of each streamed table
    assert set(held.tables) == set(streamed.tables)
    for name, df in held.tables.items():
        pd.testing.assert_frame_equal(streamed.tables[name], df, obj=name)
    clean = {k: v for k, v in held.kpis.items() if k not in MACHINE}
    assert {k: v for k, v in streamed.kpis.items() if k not in MACHINE} == clean
    tables, kpis, _ = read_store(tmp_path / "out" / "results.sqlite")
    for name in STREAMED:
        pd.testing.assert_frame_equal(tables[name], held.tables[name], obj=name)
    assert not list((tmp_path / "out").glob("*.tmp*"))


# -- the kept columns: the table as the store gives it back, without reading it back ------
_REAL = st.one_of(st.none(), st.floats(allow_nan=True, allow_infinity=True),
                  st.integers(-2**53, 2**53), st.booleans(), st.just(-0.0))
_INTEGER = st.one_of(st.none(), st.integers(-2**63, 2**63 - 1), st.booleans(),
                     st.floats(-1e6, 1e6).map(lambda v: float(round(v)) if v > 0 else v))
_TEXT = st.one_of(st.none(), st.sampled_from(["line1.robot1", "P000001", "", "é ü"]),
                  st.text(max_size=5))
_ANY = st.one_of(_REAL, _TEXT)


def _rows(draw_value):
    return st.lists(st.tuples(*draw_value), min_size=0, max_size=12)


@settings(max_examples=80, deadline=None)
@given(chunks=st.lists(st.one_of(
    _rows([_TEXT, _INTEGER, _TEXT, _TEXT, _REAL, _REAL]),  # values of their declared types
    _rows([_ANY, _ANY, _ANY, _ANY, _ANY, _ANY])), min_size=1, max_size=4),  # and anything
    homogeneous=st.booleans())
def test_kept_columns_give_the_table_the_store_gives_back(chunks, homogeneous):
    """SQLite (its type affinity) and pandas' reading of the rows are the reference."""
    from linesim.record.columns import TypedColumns
    from linesim.record.store import RESULTS, _select
    from linesim.record.store_sqlite import connect

    if homogeneous:  # one kind of value per column across the chunks, as a run writes them
        chunks = chunks[:1]
    table = RESULTS.table("states")
    con = connect(None, RESULTS, "private")
    try:
        con.execute(table.ddl())
        kept = TypedColumns(table.columns)
        try:
            for rows in chunks:
                con.executemany(table.insert(), rows)
                kept.add(rows)
        except (OverflowError, sqlite3.Error):
            return  # the store refuses the rows (e.g. an integer beyond 64 bits)
        got = kept.frame()
        if got is None:  # not kept exactly: the table is read back, as before
            assert not kept.exact or not kept.rows
            return
        pd.testing.assert_frame_equal(got, _select(con, "states"))
    finally:
        con.close()


def test_kept_columns_of_a_typical_chunk_are_compact_and_exact(tmp_path):
    w = ResultsWriter(tmp_path / "results.sqlite", keep=("states", "signals"))
    rows = [(f"line1.robot{k % 3}", k % 5, "idle", None if k % 4 else f"P{k:06d}",
             k * 0.5, k * 0.5 + 0.25) for k in range(1000)]
    w.append("states", rows)
    w.append("signals", [(k * 0.1, "buffer.level", float(k % 7)) for k in range(1000)])
    assert w._kept["states"].exact and w._kept["signals"].exact
    for name in ("states", "signals"):
        pd.testing.assert_frame_equal(w.frame(name), read_back(w, name))
    states = w.frame("states", release=True)
    assert states.dtypes["start"] == np.float64 and states.dtypes["state"] == np.int64
    assert "states" not in w._kept  # released: a later call reads the store
    pd.testing.assert_frame_equal(w.frame("states"), states)
    w.abort()


def read_back(w, name):
    from linesim.record.store import _select, _time_sorted

    return _time_sorted(_select(w._con, name))
