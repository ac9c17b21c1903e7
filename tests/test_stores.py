"""The store module: declared schemas, chunked writing, migrations of older files, the program
cache under concurrent processes and after code changes, worker processes that die with
their parent, names that stay inside a folder.

Bad stores, folders and caches as a user meets them (exit status 2 and a message) are in
test_bad_stores.py.
"""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

import linesim
from linesim.record import SCHEMA, EventLog
from linesim.record.store import (
    RESULTS_FILE,
    TIME_KEYS,
    ResultsWriter,
    StoreError,
    atomic_open,
    read_store,
    safe_name,
    write_store,
)
from linesim.record.store_sqlite import (
    KINDS,
    PROGRAM_CACHE,
    RESULTS,
    RESULTS_TABLES,
    STUDY,
    connect,
)

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


# -- schemas ------------------------------------------------------------------------------------
def test_results_schema_declares_every_event_log_table():
    declared = {t.name: t.names for t in RESULTS_TABLES}
    for table, cols in SCHEMA.items():
        assert declared[table] == cols, table


def test_every_kind_has_its_own_header_id():
    ids = [k.application_id for k in KINDS]
    assert len(set(ids)) == len(ids) and 0 not in ids
    assert all(k.version >= 1 for k in KINDS)


def test_new_files_record_kind_and_version(tmp_path):
    from linesim.plant.programs import ProgramCache
    from linesim.study.store import StudyStore

    ProgramCache(tmp_path / "c.sqlite").close()
    StudyStore(tmp_path / "s.sqlite").close()
    for name, kind in (("c.sqlite", PROGRAM_CACHE), ("s.sqlite", STUDY)):
        con = sqlite3.connect(tmp_path / name)
        assert con.execute("PRAGMA application_id").fetchone()[0] == kind.application_id
        assert con.execute("PRAGMA user_version").fetchone()[0] == kind.version
        assert con.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        con.close()


# -- the results store --------------------------------------------------------------------------
def _log_frames(seed: int = 0, n: int = 200) -> dict[str, pd.DataFrame]:
    """Frames of an event log filled with random rows (states closed out of time order)."""
    rng = np.random.default_rng(seed)
    log = EventLog()
    for i in range(n):
        t = float(rng.uniform(0, 100))
        log.state(t, f"c{i % 3}", int(rng.integers(0, 5)), "s", None if i % 4 else f"P{i}")
        log.signal(t, "elevated", float(i % 2))
        log.event(t, "scanner", "arrival", f"P{i}", "")
        log.add("patches", station="r", panel=f"P{i}", side="top", order=i, x=0.1, y=0.2,
                done_by="table1", start=t, end=t + 1)
    log.close(200.0)
    return log.frames()


def test_chunked_writing_equals_one_write(tmp_path):
    frames = _log_frames()
    a = write_store(tmp_path / "a.sqlite", frames, {"k": 1}, {"seed": 3})
    # rows appended in chunks and in another order: read back in time order all the same
    with ResultsWriter(tmp_path / "b.sqlite") as w:
        for name, df in frames.items():
            rows = list(df.itertuples(index=False, name=None))[::-1]
            for i in range(0, len(rows), 37):
                w.append(name, rows[i:i + 37])
        b = w.finish({"k": 1}, {"seed": 3})
    ta, ka, ra = read_store(a)
    tb, kb, rb = read_store(b)
    assert ka == kb == {"k": 1} and ra == rb == {"seed": 3}
    for name in frames:
        a_, b_ = ta[name], tb[name]
        # stable sort by time: ties keep the stored (append) order, so compare as sets per time
        key = next(k for k in TIME_KEYS if k in a_)
        assert len(a_) == len(b_)
        assert sorted(map(repr, a_.itertuples(index=False, name=None))) == \
            sorted(map(repr, b_.itertuples(index=False, name=None)))
        assert a_[key].is_monotonic_increasing and b_[key].is_monotonic_increasing


def test_read_back_equals_the_written_frames(tmp_path):
    frames = _log_frames(1)
    path = write_store(tmp_path / RESULTS_FILE, frames, {}, {})
    with pytest.raises(StoreError, match="no KPIs"):  # a store without KPIs is incomplete
        read_store(path)
    path = write_store(tmp_path / RESULTS_FILE, frames, {"x": [1, 2]}, {"r": "s"})
    tables, kpis, run = read_store(path)
    for name, df in frames.items():
        got = tables[name]
        assert list(got.columns) == list(df.columns)
        pd.testing.assert_frame_equal(got.reset_index(drop=True), df.reset_index(drop=True),
                                      check_dtype=False)


def test_rows_read_are_those_of_the_filtered_table(tmp_path):
    """``rows={table: (column, values)}`` reads what the whole table holds in those rows, in
    the same order; an undeclared column is an error naming the table."""
    log = EventLog()
    for i in range(300):
        log.signal(float(i % 97), ("buffer.level", "elevated", "gap")[i % 3], float(i))
    log.close(100.0)
    path = write_store(tmp_path / RESULTS_FILE, log.frames(), {"k": 1}, {})
    whole = read_store(path)[0]["signals"]
    for values in (("buffer.level",), ("gap", "elevated"), ()):
        got = read_store(path, tables=["signals"], rows={"signals": ("signal", values)})[0]
        expected = whole[whole["signal"].isin(values)].reset_index(drop=True)
        # (no rows: no values to infer the dtypes from, as for an empty table)
        pd.testing.assert_frame_equal(got["signals"], expected, check_dtype=bool(values))
    with pytest.raises(ValueError, match="'signals' has no column 'component'"):
        read_store(path, rows={"signals": ("component", ("x",))})


def test_store_of_replications_round_trips(tmp_path):
    """A run with replications: every data table has a replication column first."""
    runs = [_log_frames(3), _log_frames(4)]
    frames = {n: pd.concat([r[n].assign(replication=i) for i, r in enumerate(runs)],
                           ignore_index=True) for n in runs[0]}
    frames = {n: df[["replication", *runs[0][n].columns]] for n, df in frames.items()}
    tables, _, _ = read_store(write_store(tmp_path / RESULTS_FILE, frames, {"k": 1}, {}))
    for name, df in frames.items():
        pd.testing.assert_frame_equal(tables[name], df.reset_index(drop=True),
                                      check_dtype=False)
    with ResultsWriter(tmp_path / "mixed.sqlite") as w:
        w.append_frame("events", frames["events"])
        with pytest.raises(ValueError, match="replication column, or none"):
            w.append_frame("states", runs[0]["states"])


def test_writer_frame_reads_what_was_appended(tmp_path):
    with ResultsWriter(tmp_path / "r.sqlite") as w:
        w.append("events", [(5.0, "a", "e", None, ""), (1.0, "b", "e", "P1", "x")])
        got = w.frame("events")
        assert list(got["time"]) == [1.0, 5.0] and list(got["component"]) == ["b", "a"]
        assert w.frame("motion").empty
    assert not (tmp_path / "r.sqlite").exists()  # never finished: discarded
    assert not list(tmp_path.iterdir())


def test_writer_refuses_undeclared_tables_and_columns(tmp_path):
    with ResultsWriter(tmp_path / "r.sqlite") as w:
        with pytest.raises(KeyError, match="no table 'gantt'"):
            w.append("gantt", [])
        with pytest.raises(ValueError, match="columns"):
            w.append_frame("events", pd.DataFrame({"time": [1.0]}))


def test_numpy_scalars_are_stored_as_numbers(tmp_path):
    with ResultsWriter(tmp_path / "r.sqlite") as w:
        w.append("patches", [("r", "P", "top", np.int64(3), np.float64(0.5), 0.1, "table1",
                              np.float32(1.0), 2)])
        w.finish({"k": 1}, {})
    con = sqlite3.connect(tmp_path / "r.sqlite")
    types = con.execute('SELECT typeof("order"), typeof(x), typeof(start), typeof("end") '
                        "FROM patches").fetchone()
    assert types == ("integer", "real", "real", "real")  # the declared affinity decides


def test_store_of_the_previous_linesim_is_read(tmp_path):
    """The unversioned store that pandas.to_sql wrote before the store module."""
    frames = _log_frames(2)
    path = tmp_path / RESULTS_FILE
    con = sqlite3.connect(path)
    for name, df in frames.items():
        df.to_sql(name, con, index=False)
    pd.DataFrame({"key": ["k"], "value": ["1"]}).to_sql("kpis", con, index=False)
    pd.DataFrame({"key": ["seed"], "value": ["4"]}).to_sql("run", con, index=False)
    con.commit()
    con.close()
    tables, kpis, run = read_store(path)
    assert kpis == {"k": 1} and run == {"seed": 4}
    assert len(tables["states"]) == len(frames["states"])


# -- migrations ---------------------------------------------------------------------------------
def test_study_store_of_the_previous_linesim_is_migrated(tmp_path):
    from linesim.study.store import StudyStore

    path = tmp_path / "study.sqlite"
    con = sqlite3.connect(path)
    con.execute(
        "CREATE TABLE runs (scenario TEXT NOT NULL, replication INTEGER NOT NULL, seed "
        "INTEGER NOT NULL, key TEXT NOT NULL, status TEXT NOT NULL, error TEXT, wall_time "
        "REAL, worker TEXT, finished TEXT, factors TEXT, kpis TEXT, "
        "PRIMARY KEY (scenario, replication))")
    con.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT)")
    con.execute('ALTER TABLE runs ADD COLUMN "factor:lines.0.count" REAL')
    con.execute('ALTER TABLE runs ADD COLUMN "throughput.panels_per_hour" REAL')
    con.execute("INSERT INTO runs VALUES ('a', 0, 1, 'k1', 'complete', NULL, 1.0, 'w', 't', "
                "'{}', '{}', 2, 101.5)")
    con.execute("INSERT INTO runs VALUES ('b', 0, 1, 'k2', 'failed', 'tb', 1.0, 'w', 't', "
                "'{}', NULL, 3, NULL)")
    con.execute("INSERT INTO meta VALUES ('study', '{\"name\": \"old\"}')")
    con.commit()
    con.close()
    store = StudyStore(path)
    runs = store.runs()
    assert store.complete() == {("a", 0): "k1"} and store.meta() == {"study": {"name": "old"}}
    assert list(runs["factor:lines.0.count"]) == [2.0, 3.0]
    assert runs["throughput.panels_per_hour"].iloc[0] == 101.5
    assert np.isnan(runs["throughput.panels_per_hour"].iloc[1])
    store.close()
    con = sqlite3.connect(path)
    cols = [r[1] for r in con.execute("PRAGMA table_info(runs)")]
    assert "factor:lines.0.count" not in cols  # the names are data now, not columns
    assert con.execute("PRAGMA user_version").fetchone()[0] == STUDY.version


def test_study_values_with_any_name_are_data(tmp_path):
    """A KPI or factor name is a value, never a piece of SQL."""
    from linesim.study.store import StudyStore

    store = StudyStore(tmp_path / "study.sqlite")
    evil = 'x"; DROP TABLE runs; --'
    store.record({"scenario": "s", "replication": 0, "seed": 1, "key": "k",
                  "status": "complete", "factors": {evil: 1}}, {evil: 2.5})
    runs = store.runs()
    assert runs["factor:" + evil].iloc[0] == 1.0 and runs[evil].iloc[0] == 2.5
    store.close()


def test_program_cache_of_the_previous_linesim_is_reset(tmp_path):
    path = tmp_path / "programs.sqlite"
    con = sqlite3.connect(path)
    con.execute("CREATE TABLE programs (key TEXT PRIMARY KEY, program TEXT NOT NULL, "
                "wall_time REAL NOT NULL)")
    con.execute("INSERT INTO programs VALUES ('old-key', '{}', 1.0)")
    con.commit()
    con.close()
    from linesim.record.store_cache import ProgramStore

    store = ProgramStore(path)
    assert len(store) == 0  # keys of the hand-bumped version: none can match today's
    store.put_many([("k", "{}", 0.5)])
    assert store.get_many(["k", "old-key"]) == {"k": ("{}", 0.5)}
    store.close()


def test_store_of_a_newer_linesim_is_refused(tmp_path):
    path = tmp_path / "s.sqlite"
    connect(path, STUDY).close()
    con = sqlite3.connect(path)
    con.execute(f"PRAGMA user_version = {STUDY.version + 1}")
    con.close()
    with pytest.raises(StoreError, match="newer linesim"):
        connect(path, STUDY)


# -- single files -------------------------------------------------------------------------------
def test_atomic_open_leaves_the_old_file_on_error(tmp_path):
    target = tmp_path / "kpis.json"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_open(target) as f:
        f.write("half")
        raise RuntimeError
    assert target.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["kpis.json"]


def test_atomic_open_does_not_follow_links(tmp_path):
    victim = tmp_path / "victim"
    victim.write_text("precious")
    target = tmp_path / "out.json"
    target.symlink_to(victim)
    with atomic_open(target) as f:
        f.write("new")
    assert victim.read_text() == "precious" and not target.is_symlink()
    assert target.read_text() == "new"


# -- names --------------------------------------------------------------------------------------
@given(st.text(max_size=300))
def test_safe_name_is_one_folder_deep(name):
    s = safe_name(name)
    assert s and s not in (".", "..") and not s.startswith(".")
    assert not set(s) & set('/\\:*?"<>|\0')
    assert Path(s).name == s and len(s) <= 109
    if s == name:  # unchanged only when it was safe already
        assert not name.startswith((".", " "))


@given(st.text(max_size=40), st.text(max_size=40))
def test_safe_names_of_different_names_differ(a, b):
    if a != b:
        assert safe_name(a) != safe_name(b)


# -- the program cache --------------------------------------------------------------------------
_OPEN = """
import sys, time
from linesim.plant.programs import ComputedProgram, ProgramCache
from linesim.optimize import Program
t0 = float(sys.argv[2])
time.sleep(max(0.0, t0 - 0.05 - time.time()))  # asleep while the others import
while time.time() < t0:  # the last 50 ms spun, so that all open at the same instant
    pass
c = ProgramCache(sys.argv[1])
c.put_many([(sys.argv[3], ComputedProgram(Program("P", "top", 1.0, 0.5, True, None), 0.1))])
assert sys.argv[3] in c.get_many([sys.argv[3]])
c.close()
print("ok")
"""


def test_fresh_cache_opened_while_another_process_converts_it(tmp_path):
    """The state of a second opener that reads a fresh file while the first holds its write
    lock to switch it to WAL: SQLite says 'database is locked' at once, without waiting."""
    path = tmp_path / "programs.sqlite"
    holder = sqlite3.connect(path, isolation_level=None)
    holder.execute("BEGIN IMMEDIATE")  # what the first opener holds while converting
    proc = subprocess.Popen([sys.executable, "-c", _OPEN, str(path), "0", "k"], env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(1.5)
    holder.execute("ROLLBACK")
    holder.close()
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0 and out.strip() == "ok", err


@pytest.mark.slow
def test_many_processes_open_a_fresh_cache_at_once(tmp_path):
    for round_ in range(2):
        path = tmp_path / f"r{round_}" / "programs.sqlite"
        t0 = time.time() + 4.0  # all start together, after their imports
        procs = [subprocess.Popen([sys.executable, "-c", _OPEN, str(path), str(t0), f"k{i}"],
                                  env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True) for i in range(8)]
        results = [p.communicate(timeout=300) for p in procs]
        assert [p.returncode for p in procs] == [0] * 8, [r[1][-300:] for r in results]
        from linesim.record.store_cache import ProgramStore

        store = ProgramStore(path)
        assert len(store) == 8
        store.close()


@pytest.mark.slow
def test_key_follows_the_code_of_the_stack(tmp_path, monkeypatch):
    """Editing a file of the optimisation stack changes every key; editing the report, the
    plant or the stores does not."""
    import shutil

    import linesim._code_digest as cd
    from linesim.config import ProgramConfig
    from linesim.panels import generate_panels
    from linesim.plant.programs import program_key

    copy = tmp_path / "linesim"
    shutil.copytree(cd._ROOT, copy, ignore=shutil.ignore_patterns("__pycache__", "*.nbi",
                                                                    "*.nbc"))
    monkeypatch.setattr(cd, "_ROOT", copy)
    panel = generate_panels(1, np.random.default_rng(0))[0]
    opt = ProgramConfig()

    def key() -> str:
        cd.code_digest.cache_clear()
        return program_key(panel, "top", opt)

    k0 = key()
    for rel in ("report/__init__.py", "plant/plant.py", "record/store.py", "cli.py"):
        with open(copy / rel, "a") as f:
            f.write("\n# an edit outside the stack\n")
        assert key() == k0, rel
    for rel in ("optimize/placement.py", "motion/p2p.py", "panels/model.py",
                "config/placement.py", "plant/programs.py"):
        with open(copy / rel, "a") as f:
            f.write("\n# an edit of the stack\n")
        k1 = key()
        assert k1 != k0, rel
        k0 = k1
    cd.code_digest.cache_clear()


def test_key_follows_library_versions(monkeypatch):
    import linesim._code_digest as cd
    from linesim.config import ProgramConfig
    from linesim.panels import generate_panels
    from linesim.plant.programs import program_key

    panel = generate_panels(1, np.random.default_rng(0))[0]
    cd.code_digest.cache_clear()
    k0 = program_key(panel, "top", ProgramConfig())
    import shapely

    monkeypatch.setattr(shapely, "__version__", "0.0-other")
    cd.code_digest.cache_clear()
    assert program_key(panel, "top", ProgramConfig()) != k0
    monkeypatch.undo()
    cd.code_digest.cache_clear()


def _passes_in_a_fresh_interpreter(code: str) -> None:
    """Run ``code`` with ``python -c`` (nothing imported before it) and require success."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-1500:]


def test_versions_of_packages_not_imported_are_those_they_report_imported():
    """The digest names a package that is not imported yet by its distribution's version
    (a warm run imports neither numba nor SciPy): the version it reports imported."""
    _passes_in_a_fresh_interpreter(
        "import sys; from linesim._code_digest import _version; "
        "got = {t: _version(t) for t in ('numba', 'scipy', 'numpy', 'pydantic')}; "
        "assert 'numba' not in sys.modules and 'scipy' not in sys.modules, 'imported'; "
        "import importlib; "
        "assert got == {t: importlib.import_module(t).__version__ for t in got}, got")


def test_a_run_with_cached_programs_needs_no_compiled_stack():
    """What a warm kinematic run imports (the plant, the stores, the KPIs, the report, the
    program cache's key) holds neither numba nor SciPy nor the placement: they are imported
    with the first program computed."""
    _passes_in_a_fresh_interpreter(
        "import sys, linesim.api, linesim.cli, linesim.plant.plant, linesim.report, "
        "linesim.record.kpi, linesim.report.data, linesim.report.interactive; "
        "from linesim.plant.programs import stack_digest; stack_digest(); "
        "from linesim.optimize import Program; "
        "bad = [m for m in ('numba', 'scipy', 'linesim.optimize.placement', "
        "'linesim.optimize.paths', 'linesim.motion', 'linesim.control') "
        "if m in sys.modules]; assert not bad, bad")


@pytest.mark.slow
def test_code_change_recomputes_programs(tmp_path, monkeypatch):
    import linesim.plant.programs as programs

    cache = tmp_path / "programs.sqlite"
    kw = dict(panels=3, warmup=0.0, cache=cache, report=False)
    first = linesim.run("prototype", **kw)
    again = linesim.run("prototype", **kw)
    assert first.kpis["programs_computed"] > 0 and again.kpis["programs_computed"] == 0
    assert again.kpis["program_cache_hits"] >= first.kpis["programs_computed"]
    monkeypatch.setattr(programs, "stack_digest", lambda: "the stack after an edit")
    changed = linesim.run("prototype", **kw)
    assert changed.kpis["program_cache_hits"] == 0
    assert changed.kpis["programs_computed"] == first.kpis["programs_computed"]


@pytest.mark.slow
def test_kpis_json_keeps_the_cache_counters(tmp_path):
    res = linesim.run("prototype", panels=2, warmup=0.0, cache=tmp_path / "c.sqlite",
                      out=tmp_path / "out", report=False)
    kpis = json.loads((tmp_path / "out" / "kpis.json").read_text())
    assert kpis["programs_computed"] == res.kpis["programs_computed"] > 0
    assert kpis["program_cache_hits"] == 0


# -- worker processes die with their parent -----------------------------------------------------
def _children(pid: int) -> set[int]:
    out = set()
    for task in Path(f"/proc/{pid}/task").iterdir():
        text = (task / "children").read_text().split()
        out.update(int(c) for c in text)
    return out


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")  # a zombie waits for its reaper: it is dead


def _wait_for(cond, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.1)
    return cond()


_POOL = """
import os, sys, time
from concurrent.futures import ProcessPoolExecutor
from linesim._process import die_with_parent
pool = ProcessPoolExecutor(2, initializer=die_with_parent, initargs=(os.getpid(),))
futs = [pool.submit(time.sleep, 600) for _ in range(2)]
print("ready", flush=True)
time.sleep(600)
"""


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc (Linux)")
def test_pool_workers_die_with_a_killed_parent():
    proc = subprocess.Popen([sys.executable, "-c", _POOL], env=ENV, stdout=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        assert _wait_for(lambda: len(_children(proc.pid)) == 2, 30)
        workers = _children(proc.pid)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert _wait_for(lambda: not any(_running(w) for w in workers), 10), workers


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc (Linux)")
def test_kill_9_of_a_run_leaves_no_orphans(tmp_path):
    """``linesim run`` computing programs in its worker pool, killed with SIGKILL."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "linesim", "run", "envisaged", "--hours", "4",
         "--out", str(tmp_path / "out"), "--quiet"],
        env={**ENV, "LINESIM_CACHE": str(tmp_path / "c.sqlite")},
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        assert _wait_for(lambda: len(_children(proc.pid)) >= 2, 120), "no workers started"
        workers = _children(proc.pid)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert _wait_for(lambda: not any(_running(w) for w in workers), 10), workers


def test_worker_exits_when_its_parent_is_already_gone():
    """The race: the parent dies before the worker has asked the kernel to be told."""
    code = textwrap.dedent("""
        import os
        from linesim._process import die_with_parent
        die_with_parent(2 ** 22 + 12345)   # no such process
        print("survived")
    """)
    r = subprocess.run([sys.executable, "-c", code], env=ENV, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 1 and "survived" not in r.stdout


def test_file_kinds_are_checked_by_a_connection_of_any_mode(tmp_path):
    path = tmp_path / "x.sqlite"
    connect(path, PROGRAM_CACHE).close()
    for mode in ("shared", "private", "read"):
        with pytest.raises(StoreError, match="program cache, not a results store"):
            connect(path, RESULTS, mode)
