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
from linesim.optimize import Move, Program
from linesim.record import log as log_module
from linesim.record import probes
from linesim.record.log import STREAMED, EventLog
from linesim.record.scanned import ScannedTables, read_scanned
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
    from linesim.record.source import records
    from linesim.record.store import RESULTS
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
        pd.testing.assert_frame_equal(got, records(con.execute(
            "SELECT * FROM states ORDER BY rowid").fetchall(), table.names))
    finally:
        con.close()


@settings(max_examples=80, deadline=None)
@given(chunks=st.lists(st.one_of(
    _rows([_TEXT, _INTEGER, _TEXT, _TEXT, _REAL, _REAL]),
    _rows([_ANY, _ANY, _ANY, _ANY, _ANY, _ANY])), min_size=1, max_size=4),
    homogeneous=st.booleans(), at_a_time=st.integers(1, 7))
def test_a_store_read_a_few_rows_at_a_time_equals_its_rows_read_at_once(chunks, homogeneous,
                                                                         at_a_time):
    """The store's reader (typed columns filled ``at_a_time`` rows at a time, text in Arrow
    arrays) against pandas' reading of every row at once, also for a part (``WHERE``) and a
    window of the table; where the reader gives up, the rows are read at once."""
    from linesim.record import source as S
    from linesim.record.store import RESULTS
    from linesim.record.store_sqlite import connect

    if homogeneous:
        chunks = chunks[:1]
    table = RESULTS.table("states")
    con = connect(None, RESULTS, "private")
    try:
        con.execute(table.ddl())
        try:
            for rows in chunks:
                con.executemany(table.insert(), rows)
        except (OverflowError, sqlite3.Error):
            return  # the store refuses the rows
        sql = "SELECT * FROM states ORDER BY rowid"
        want = S.records(con.execute(sql).fetchall(), table.names)
        got = S.read_rows(con.execute(sql), S._declared("states", table.names), at_a_time)
        if got is None:  # nothing, or not exactly: select reads the rows at once
            assert not len(want) or not S.read_rows(con.execute(sql), table.columns)
        else:
            pd.testing.assert_frame_equal(got, want)
        pd.testing.assert_frame_equal(S.select(con, "states"), want)
        where = "WHERE component IN (?, ?)"
        part = S.records(con.execute(f"SELECT * FROM states {where} ORDER BY rowid",
                                     ("line1.robot1", "")).fetchall(), table.names)
        pd.testing.assert_frame_equal(
            S.select(con, "states", ("component", ["line1.robot1", ""])), part)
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


# -- the KPIs, the Parquet files and the report from the store, a part at a time -----------
def _plant_tables(seed: int, hours: float = 2.0) -> dict[str, pd.DataFrame]:
    """Synthetic tables of two robots (flow, XY-Tables, tool), a scanner, a fingerprinter
    and a turner: state sequences with ties across components and zero-length states."""
    from linesim.record.bottleneck import ACTIVE_STATES

    rng = np.random.default_rng(seed)
    end = hours * 3600.0
    names = {"flow": ["working", "starved", "blocked", "down", "break"],
             "table1": [*ACTIVE_STATES["table1"], "idle"],
             "table2": [*ACTIVE_STATES["table2"], "idle"],
             "scanner": ["scanning", "starved", "down"],
             "fingerprinter": ["identifying", "transfer", "idle", "blocked"],
             "turner1": ["turning", "starved", "blocked"]}
    comps = ["scanner", "line1.fingerprinter", "line1.turner1"] + [
        f"line1.robot{r}.{k}" for r in (1, 2) for k in ("flow", "table1", "table2")]
    states = []
    for c in comps:
        kind = c.rsplit(".", 1)[-1]
        t, k = 0.0, 0
        while t < end:
            d = float(rng.integers(0, 40)) / 4.0  # quarter seconds: ties, some zero-length
            states.append((c, k % 7, str(rng.choice(sorted(names[kind]))),
                           None if k % 3 else f"P{k:05d}", t, min(t + d, end)))
            t, k = t + d, k + 1
    patches = []
    for r in (1, 2):
        t = 0.0
        while t < end - 10:
            t += float(rng.integers(1, 60)) / 2.0
            patches.append((f"line1.robot{r}", f"P{int(t):05d}", "top", 0, 0.1, 0.2, "table1",
                            t, t + 2.5))
            t += 2.5
    signals = [(float(t), s, float(rng.integers(0, 8))) for t in range(0, int(end), 7)
               for s in ("buffer.level", "scanner.id")]
    events = [(float(t), "line1.robot1", "deadline_miss" if t % 5 else "fault", None, "")
              for t in range(0, int(end), 300)]
    scanned = np.arange(0.0, end, 60.0)
    n = scanned.size
    panels = pd.DataFrame({
        "panel": [f"P{k:05d}" for k in range(n)], "length": 2.5, "width": 1.0,
        "thickness": 0.02, "mass": 20.0, "area": 2.5, "defects_top": 3, "defects_bottom": 2,
        "patches_top": 1, "patches_bottom": 1, "scanned": scanned,
        "finished": np.where(np.arange(n) % 4 == 3, np.nan, scanned + 900.0),
        "fate": np.where(np.arange(n) % 4 == 3, "in_process", "outbound"), "reason": None,
        "line": "line1"})
    order = rng.permutation(len(states))  # recorded out of time order, as a log may
    return {"states": [states[i] for i in order], "patches": patches, "signals": signals,
            "events": events, "panels": panels}


def _store_of(tmp_path, raw, chunk: int = 97):
    w = ResultsWriter(tmp_path / "results.sqlite")
    for name in ("states", "patches", "signals", "events"):
        rows = raw[name]
        for i in range(0, len(rows), chunk):
            w.append(name, rows[i:i + chunk])
    return w


@pytest.mark.parametrize("seed", [0, 1])
def test_kpis_part_by_part_from_the_store_equal_those_of_the_whole_tables(tmp_path, seed):
    """The reference: the functions over whole tables (state shares, robot states, station
    periods, the walk), on the tables as the store gives them back."""
    from linesim.record import compute_kpis, state_shares
    from linesim.record.bottleneck import (
        bottleneck_shares,
        bottleneck_walk,
        robot_states,
        station_names,
        station_periods,
    )

    raw = _plant_tables(seed)
    w = _store_of(tmp_path, raw)
    held = {"panels": raw["panels"]}
    whole = {n: w.frame(n) for n in ("states", "patches", "signals", "events")} | held
    t0, t1 = 900.0, 7200.0
    from_store = compute_kpis(w.source(held), end=t1, warmup=t0)
    from_frames = compute_kpis(whole, end=t1, warmup=t0)
    assert json_of(from_store) == json_of(from_frames)
    st, pa = whole["states"], whole["patches"]
    want = state_shares(st, t0, t1) | state_shares(robot_states(st, pa), t0, t1)
    assert from_store["state_shares"] == dict(sorted(want.items()))
    # (the order the store keeps: the states' components in name order, then the robots)
    order = [*state_shares(st, t0, t1), *state_shares(robot_states(st, pa), t0, t1)]
    assert list(from_store["blocking"]) == [c for c in order if c in from_store["blocking"]]
    walk = bottleneck_walk(station_periods(st, pa))
    shares = bottleneck_shares(walk, t0, t1, station_names(st))
    assert from_store["bottleneck"]["stations"] == shares
    assert from_store["throughput"]["patches"] == int(((pa["end"] >= t0)
                                                       & (pa["end"] <= t1)).sum())
    assert from_store["deadline_misses"] == sum(e[2] == "deadline_miss" for e in raw["events"])
    w.abort()


def json_of(kpis):
    import json

    return json.dumps(kpis)  # key order too (the store keeps each KPI as this text)


def test_parquet_by_row_groups_equals_one_write_of_the_whole_table(tmp_path, monkeypatch):
    """Chunks whose columns alone would read as other types (all NULL, whole numbers
    only) are written with the whole table's types."""
    from linesim.record import store as store_module
    from linesim.record.store import export_parquet

    raw = _plant_tables(3, hours=0.5)
    states = sorted(raw["states"], key=lambda r: r[4])
    states = [(c, s, n, None, a, b) for c, s, n, _, a, b in states[:40]] + [
        (c, None if k == 20 else s, n, p, a, b) for k, (c, s, n, p, a, b)
        in enumerate(states[40:])]  # the panel NULL in the first chunks, a NULL state late
    raw["states"] = states
    w = _store_of(tmp_path, raw)
    monkeypatch.setattr(store_module, "PARQUET_ROWS", 16)
    got = export_parquet(w.source(), tmp_path / "by_chunks")
    whole = {n: w.frame(n) for n in ("states", "events")}
    assert whole["states"]["state"].dtype == np.float64  # (the late NULL)
    want = export_parquet(whole, tmp_path / "whole")
    for a, b in zip(got, want, strict=True):
        pd.testing.assert_frame_equal(pd.read_parquet(a), pd.read_parquet(b), check_exact=True)
        assert pd.read_parquet(a).equals(whole[a.stem])
    import pyarrow.parquet as pq

    assert pq.ParquetFile(got[1]).num_row_groups > 1  # (states)
    w.abort()


@pytest.mark.slow  # a 30 h plant run and its report: an integration run
def test_a_long_run_s_report_reads_and_draws_a_window_and_says_so(tmp_path):
    from linesim.record.bottleneck import bottleneck_walk, station_periods
    from linesim.report import data as D
    from linesim.report import interactive as H
    from linesim.report import report_tables

    assert D.drawn_window({"window": {"start": 3600.0, "end": 8 * 3600.0}}) is None
    raw = _plant_tables(4, hours=30.0)
    w = _store_of(tmp_path, raw, chunk=5000)
    kpis = {"window": {"start": 3600.0, "end": 30 * 3600.0}, "throughput":
            {"panels_per_hour": 1.0}}
    a, b = D.drawn_window(kpis)
    assert (a, b) == (3600.0, 25 * 3600.0)
    got = report_tables(w.source({"panels": raw["panels"]}), kpis)
    st = w.frame("states")
    inside = (st["end"] > a) & (st["start"] < b)
    assert 0 < len(got["states"]) == int(inside.sum()) < len(st)
    pd.testing.assert_frame_equal(got["states"], st[inside].reset_index(drop=True))
    # the bottleneck timeline: the walk over the whole run, not over the window
    want = bottleneck_walk(station_periods(st, w.frame("patches"))).intervals()
    pd.testing.assert_frame_equal(got["walk"], want)
    fig, _ = H.fig_gantt(got, kpis)
    assert "over hours 1 to 25 of 30" in fig["layout"]["title"]["text"]
    ends = np.concatenate([tr["intervals"]["end"].a for tr in fig["data"]])
    starts = np.concatenate([tr["intervals"]["start"].a for tr in fig["data"]])
    assert ends.min() > a / 3600.0 - 1e-6 and starts.max() < b / 3600.0
    w.abort()


# -- the outputs made by a worker process of their own -------------------------------------
def _outputs_of(out):
    """What a run wrote that its simulation determines: the store's tables, the KPIs (less
    the machine's figures), the Parquet files and the report page (less its wall time)."""
    import json
    import re

    tables, kpis, run = read_store(out / "results.sqlite")
    # (the time a program took to compute, measured where it was computed)
    tables["programs"] = tables["programs"].drop(columns=["wall_time", "program"])
    page = re.sub(r"simulated in [0-9.]+ s|<th>wall time</th><td>[0-9.]+</td>", "",
                  (out / "report.html").read_text())
    return (tables, {k: v for k, v in kpis.items() if k not in MACHINE},
            {k: v for k, v in json.loads((out / "kpis.json").read_text()).items()
             if k not in MACHINE},
            {p.name: pd.read_parquet(p) for p in sorted((out / "parquet").glob("*"))}, page,
            sorted(p.name for p in (out / "report").glob("*.png")))


def _same_outputs(a, b):
    ta, *ra = _outputs_of(a)
    tb, *rb = _outputs_of(b)
    assert set(ta) == set(tb)
    for name in ta:
        pd.testing.assert_frame_equal(ta[name], tb[name], obj=name)
    kpis_a, json_a, pq_a, page_a, png_a = ra
    kpis_b, json_b, pq_b, page_b, png_b = rb
    assert kpis_a == kpis_b and json_a == json_b and json_a == kpis_a
    assert set(pq_a) == set(pq_b) == {"events.parquet", "states.parquet"}
    for name in pq_a:
        pd.testing.assert_frame_equal(pq_a[name], pq_b[name], check_exact=True)
    assert page_a == page_b and png_a == png_b and png_a


@pytest.mark.slow  # three short plant runs with their reports
def test_outputs_made_by_the_worker_equal_those_made_by_the_simulating_process(
        tmp_path, monkeypatch):
    """The KPIs, the store, the Parquet files and the report made by the outputs' worker
    (the run's horizon above WORKER_HOURS) are those the simulating process makes; a worker
    that fails leaves the outputs to the simulating process."""
    from linesim.record import outputs

    kw = dict(hours=0.3, warmup=0.05, seed=2, report=True)
    here = linesim.run("envisaged", out=tmp_path / "here", cache=tmp_path / "here.sqlite",
                       **kw)
    monkeypatch.setattr(outputs, "WORKER_HOURS", 0.25)

    def not_here(*a, **k):
        raise AssertionError("the outputs were made in the simulating process")

    monkeypatch.setattr(outputs, "make_outputs", not_here)
    # (its programs computed anew: the program workers are forked after the outputs' worker
    # started, and hold its pipes too)
    by_worker = linesim.run("envisaged", out=tmp_path / "worker",
                            cache=tmp_path / "worker.sqlite", **kw)
    assert by_worker.kpis["programs_computed"] > 0
    _same_outputs(tmp_path / "here", tmp_path / "worker")
    assert set(by_worker.files) == set(here.files)
    for name in STREAMED:
        pd.testing.assert_frame_equal(by_worker.tables[name], here.tables[name], obj=name)
    assert {k: v for k, v in by_worker.kpis.items() if k not in MACHINE} == {
        k: v for k, v in here.kpis.items() if k not in MACHINE}
    monkeypatch.undo()
    monkeypatch.setattr(outputs, "WORKER_HOURS", 0.25)
    monkeypatch.setattr(outputs, "_WORKER", "raise SystemExit(3)")  # a worker that fails
    linesim.run("envisaged", out=tmp_path / "fallback", cache=tmp_path / "here.sqlite", **kw)
    _same_outputs(tmp_path / "here", tmp_path / "fallback")


def test_the_report_hands_its_figures_to_the_png_process_started_early(tmp_path,
                                                                       monkeypatch):
    """The outputs' worker starts the report's PNG process for the run's staging folder at
    once; the report hands that process its inputs, and starts a process of its own where
    the early one is for another folder or is gone (as without one)."""
    import time

    import linesim.report as R
    from linesim.record.outputs import OutputsWorker

    worker = OutputsWorker(True, tmp_path / "stage")
    try:
        limit = time.monotonic() + 60
        while not (tmp_path / "stage" / "report").is_dir():  # made by the early PngJob
            assert worker._proc.poll() is None and time.monotonic() < limit, worker.error
            time.sleep(0.05)
    finally:
        worker.close()
    monkeypatch.setattr(R, "_png_inputs", lambda tables, kpis, meta: {"inputs": 1})
    early = R.PngJob(tmp_path / "report")
    assert R.start_pngs(tmp_path, {}, {}, {}, job=early) is early
    assert early.inputs == {"inputs": 1}
    early.close()
    other = R.PngJob(tmp_path / "elsewhere")
    job = R.start_pngs(tmp_path, {}, {}, {}, job=other)
    assert job is not other and other._proc is None and job.folder == tmp_path / "report"
    job.close()
    monkeypatch.setattr(R, "_WORKER", "raise SystemExit(3)")  # an early process that died
    gone = R.PngJob(tmp_path / "report")
    gone._proc.wait()
    job = R.start_pngs(tmp_path, {}, {}, {}, job=gone)
    assert job is not gone and gone._proc is None and job.inputs == {"inputs": 1}
    job.close()


# -- the defects and programs of the scanned panels, written as they are scanned --------
def _scanned_run(writer, ids, held):
    """The scan record of panels ``ids`` (two sides each; one panel not scanned, one whose
    facts the plant did not record), as a run's program provider hands them over."""
    from types import SimpleNamespace

    from linesim.panels.model import DefectKind
    from linesim.panels.stock import DefectSummary, PanelSummary
    from linesim.plant.accounts import ProgramFacts
    from linesim.plant.programs import ComputedProgram

    states = {}
    tables = ScannedTables(writer, states, held=held)
    for k, pid in enumerate(ids):
        defects = tuple(DefectSummary(f"{pid}-t{j:03d}", list(DefectKind)[j % 2], 0.001 * j + k,
                                      4 + j) for j in range(k % 3))
        panel = PanelSummary(pid, 2.5, 1.25, 0.021, 30.0 + k, defects, defects[:1], b"f" * 32)
        computed = {}
        for side in ("top", "bottom"):
            prog = Program(pid, side, 2.5, 1.25, k % 4 != 1, None if k % 4 != 1 else "too big",
                           (Move("patch", "table1", (0.1 * k, 0.2), (0.0, 0.0), 1.5 * k + 0.25),)
                           * (k % 3), method="lsrh" if k % 2 else None)
            computed[side] = ComputedProgram(prog, 0.001 * k, prog.to_json())
        facts = {s: ProgramFacts.of(c.program) for s, c in computed.items()}
        states[pid] = SimpleNamespace(panel=panel, scanned=None if k == 3 else 10.0 * k,
                                      facts={} if k == 5 else facts)
        tables.handed(pid, computed)
    return tables.close()


@pytest.mark.parametrize("ids", [[f"P{k:06d}" for k in range(9)],  # a generated stock's
                                 ["b7", "a2", "zz", "a10", "c", "a1", "x", "é", "B"]])  # a file's
def test_scanned_panels_tables_in_the_store_equal_those_held(tmp_path, ids):
    held = _scanned_run(None, ids, held=2)
    w = ResultsWriter(tmp_path / "results.sqlite")
    assert _scanned_run(w, ids, held=2) == {}
    w.finish({"k": 1}, {"r": 2})
    scanned = [pid for k, pid in enumerate(ids) if k != 3]
    assert list(held["defects"].panel.unique()) == [p for k, p in enumerate(ids)
                                                    if k != 3 and k % 3]  # in scan order
    assert list(held["programs"].panel) == sorted(scanned * 2)
    assert list(held["programs"].side) == ["bottom", "top"] * len(scanned)
    assert held["programs"].accepted.dtype == bool
    for name in ("defects", "programs"):
        pd.testing.assert_frame_equal(read_scanned(tmp_path / "results.sqlite", name),
                                      held[name], obj=name)
    got = read_store(tmp_path / "results.sqlite", tables=["programs"])[0]["programs"]
    assert list(got.panel) == list(held["programs"].panel)  # stored in that order


def test_the_program_provider_hands_programs_over_and_keeps_none(monkeypatch):
    from linesim.config import ProgramConfig
    from linesim.panels import generate_panels
    from linesim.panels.stock import ListStock
    from linesim.plant import programs as P

    def fake(items, optimizer):  # (the stack itself is not under test here)
        out = []
        for source, sides in items:
            panel = P.materialise(source)
            for side in sides:
                prog = Program(panel.id, side, panel.length, panel.width, True, None, [])
                out.append((panel.id, side, prog.to_json(), 0.5))
        return out

    monkeypatch.setattr(P, "_compute_many", fake)
    monkeypatch.setattr(P, "CACHE_BATCH", 4)
    panels = generate_panels(7, np.random.default_rng(3))
    cache = P.ProgramCache(None)
    provider = P.ProgramProvider(ListStock(panels), ["top", "bottom"], ProgramConfig(),
                                 cache=cache, workers=1)
    handed = []
    provider.on_handed = lambda pid, progs: handed.append((pid, sorted(progs)))
    first = {p.id: provider.get(p.id)["top"].to_json() for p in panels[:3]}
    # nothing held for the panels handed over (the keys of those ahead are looked up)
    assert not provider.ready and not {pid for pid, _ in provider.keys} & set(first)
    assert len(cache._store) == 4  # new programs stored as they come, a batch at a time
    assert handed == [(p.id, ["bottom", "top"]) for p in panels[:3]]
    assert provider.get(panels[1].id)["top"].to_json() == first[panels[1].id]  # asked again
    assert provider.computed == 6 and provider.hits == 2  # (again: from the cache)
    provider.close()
    assert len(cache._store) == 6
    cache.close()
