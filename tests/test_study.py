"""Studies: Dask equals serial, resume, failed runs, invalid files, CI maths.

Runs use the ``prototype`` base with a tiny stock (``source.count``) and horizon (0.2 h,
0.05 h warm-up) so that each takes about a second.
"""

from __future__ import annotations

import json
import math
import os
import sqlite3
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from linesim.cli import main
from linesim.config import ConfigError
from linesim.study import (
    kpi_value,
    load_study,
    paired_differences,
    replication_seeds,
    run_study,
    summarize,
    t_interval,
)
from linesim.study.store import STORE_FILE, StudyStore

CASES = int(os.environ.get("LINESIM_TEST_CASES", "50"))
KPIS = ["throughput.panels_per_hour", "lead_time.mean", "state_shares.line.robot1.table1.patch"]
# KPIs that depend on the machine, not on the simulation
VOLATILE = {"wall_seconds", "program_cache_hits", "programs_computed"}


def write_study(folder: Path, body: str, name: str = "study.yaml") -> Path:
    path = folder / name
    path.write_text(textwrap.dedent(body), encoding="utf-8")
    return path


TWO_SCENARIOS = """\
    name: two
    base: prototype
    factors:
      scenarios:
        - name: thesis_tool
          set: {lines.0.robot.t_patch: 2.0}
        - name: fast_tool
          set: {lines.0.robot.t_patch: 0.5, buffer.policy: spt}
    set: {source.count: 14}
    replications: 3
    seed: 11
    horizon: 0.2
    warmup: 0.05
    kpis: [throughput.panels_per_hour, lead_time.mean, state_shares.line.robot1.table1.patch]
    baseline: thesis_tool
    """


@pytest.fixture(scope="module")
def program_cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("study_cache") / "programs.sqlite"


@pytest.fixture(scope="module")
def dask_study(tmp_path_factory):
    """The two-scenario, three-replication study on a local Dask cluster of 2 workers.

    It uses the program cache in its own folder, so both workers write to one SQLite
    cache at the same time (WAL, timeout 60 s).
    """
    folder = tmp_path_factory.mktemp("dask_study")
    path = write_study(folder, TWO_SCENARIOS)
    res = run_study(path, folder / "out", executor="dask", workers=2, progress=False)
    return path, folder / "out", res


def _full_kpis(res) -> dict[tuple[str, int], dict]:
    out = {}
    for r in res.runs.itertuples():
        k = json.loads(r.kpis)
        out[(r.scenario, r.replication)] = {a: b for a, b in k.items() if a not in VOLATILE}
    return out


@pytest.mark.slow
def test_dask_equals_serial(dask_study, tmp_path, program_cache):
    path, out, dres = dask_study
    assert dres.executed == 6 and dres.failed == 0
    assert set(dres.runs["status"]) == {"complete"}
    sres = run_study(path, tmp_path / "serial", executor="serial", progress=False,
                     cache=program_cache, report=False)
    assert sres.executed == 6
    # the same numbers, run by run: every KPI of the run (not only the selected ones)
    assert _full_kpis(dres) == _full_kpis(sres)
    pd.testing.assert_frame_equal(dres.summary, sres.summary)
    pd.testing.assert_frame_equal(dres.differences, sres.differences)
    # the concurrent workers filled one shared program cache; its programs are the ones the
    # serial sweep computed in its own cache
    with sqlite3.connect(out / "programs.sqlite") as db:
        dask_programs = dict(db.execute("SELECT key, program FROM programs"))
    with sqlite3.connect(program_cache) as db:
        serial_programs = dict(db.execute("SELECT key, program FROM programs"))
    assert dask_programs and set(dask_programs) <= set(serial_programs)

    def det(program: str) -> dict:  # the program without its wall-clock planning time
        return {k: v for k, v in json.loads(program).items() if k != "planning_time"}

    assert all(det(p) == det(serial_programs[k]) for k, p in dask_programs.items())


@pytest.mark.slow
def test_common_random_numbers(dask_study):
    path, _, res = dask_study
    study = load_study(path)
    runs = res.runs
    # replication r of every scenario has the same seed; the seeds are the spawned ones
    for sc in ("thesis_tool", "fast_tool"):
        sub = runs[runs["scenario"] == sc].sort_values("replication")
        assert list(sub["seed"]) == list(study.seeds) == list(replication_seeds(11, 3))
    assert len(set(study.seeds)) == 3
    # same seed -> same panels: both scenarios scanned the same panels in replication 0
    k0 = {sc: json.loads(runs[(runs["scenario"] == sc) & (runs["replication"] == 0)]
                         ["kpis"].iloc[0]) for sc in ("thesis_tool", "fast_tool")}
    for sc in k0:
        assert sum(k0[sc]["panels"].values()) == 14  # the stock of set: source.count
    assert k0["thesis_tool"]["throughput"] != k0["fast_tool"]["throughput"]
    # different replications see different panels (different numbers)
    tp = runs[runs["scenario"] == "thesis_tool"]["lead_time.mean"]
    assert tp.nunique() > 1


@pytest.mark.slow
def test_resume_skips_finished_runs(dask_study, tmp_path):
    path, out, first = dask_study
    again = run_study(path, out, executor="dask", workers=2, progress=False, report=False)
    assert again.executed == 0
    pd.testing.assert_frame_equal(again.summary, first.summary)
    # an interrupted sweep: drop two finished runs from the store; only those run again
    with sqlite3.connect(out / STORE_FILE) as db:
        db.execute("DELETE FROM runs WHERE scenario = 'fast_tool' AND replication IN (0, 2)")
    # resumed on an existing cluster, by its scheduler address (``--scheduler``)
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster:
        third = run_study(path, out, scheduler=cluster.scheduler_address, progress=False,
                          report=False)
    assert third.executed == 2
    assert _full_kpis(third) == _full_kpis(first)


@pytest.mark.slow
def test_changed_scenario_reruns_only_it(dask_study, tmp_path, program_cache):
    path, out, _ = dask_study
    changed = write_study(tmp_path, TWO_SCENARIOS.replace("t_patch: 0.5", "t_patch: 0.75"))
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    res = run_study(changed, copy, executor="serial", progress=False, report=False,
                    cache=program_cache)
    assert res.executed == 3  # fast_tool's layout changed: its key differs
    assert len(res.runs) == 6


FAILING = """\
    name: failing
    base: prototype
    factors:
      scenarios:
        - name: ok
          set: {}
        - name: bad_panel_file
          set: {source.kind: file, source.path: PANELS}
    set: {source.count: 12}
    replications: 3
    seed: 3
    horizon: 0.2
    warmup: 0.05
    kpis: [throughput.panels_per_hour]
    """


def write_failing(tmp_path: Path, body: str = FAILING) -> tuple[Path, Path]:
    """The FAILING study and its panel file: a panel file is read when a run starts, and
    one whose first panel is not JSON fails the run."""
    panels = tmp_path / "panels.jsonl"
    panels.write_text("{not json\n")
    return write_study(tmp_path, body.replace("PANELS", str(panels))), panels


@pytest.mark.slow
def test_failed_run_is_recorded_and_sweep_completes(tmp_path, program_cache):
    path, panels = write_failing(tmp_path)
    res = run_study(path, tmp_path / "out", executor="serial", progress=False,
                    cache=program_cache)
    assert res.executed == 6 and res.failed == 3
    runs = res.runs.set_index(["scenario", "replication"])
    for r in range(3):
        assert runs.loc[("ok", r), "status"] == "complete"
        row = runs.loc[("bad_panel_file", r)]
        assert row["status"] == "failed"
        assert "Traceback" in row["error"] and "PanelDataError" in row["error"]
        assert f"{panels} line 1: not valid JSON" in row["error"]
    sm = res.summary.set_index("scenario")
    assert sm.loc["ok", "n"] == 3 and sm.loc["bad_panel_file", "n"] == 0
    assert math.isnan(sm.loc["bad_panel_file", "mean"])
    html = res.files["report"].read_text()
    assert "bad_panel_file" in html and "PanelDataError" in html
    # resuming retries the failed runs only
    again = run_study(path, tmp_path / "out", executor="serial", progress=False,
                      cache=program_cache, report=False)
    assert again.executed == 3 and again.failed == 3


@pytest.mark.slow
def test_cli_sweep(tmp_path, program_cache, capsys, monkeypatch):
    monkeypatch.setenv("LINESIM_CACHE", str(program_cache))
    path, _ = write_failing(tmp_path)
    rc = main(["sweep", str(path), "--out", str(tmp_path / "o"), "--serial", "--quiet"])
    out = capsys.readouterr().out
    assert rc == 1  # some runs failed
    assert "6 runs simulated now, 3 failed" in out
    assert (tmp_path / "o" / STORE_FILE).exists() and (tmp_path / "o" / "runs.parquet").exists()
    pq = pd.read_parquet(tmp_path / "o" / "runs.parquet")
    assert len(pq) == 6 and "throughput.panels_per_hour" in pq
    rc = main(["sweep", str(tmp_path / "nope.yaml"), "--serial"])
    assert rc == 2 and "cannot read" in capsys.readouterr().err


@pytest.mark.slow
def test_report_ranks_and_links(dask_study):
    _, out, res = dask_study
    html = (out / "report" / "index.html").read_text()
    import re
    from html.parser import HTMLParser

    class Sources(HTMLParser):  # the src/href of real elements, not strings inside scripts
        def __init__(self):
            super().__init__()
            self.refs: list[str] = []

        def handle_starttag(self, tag, attrs):
            self.refs += [v for k, v in attrs if k in ("src", "href") and v]

    parser = Sources()
    parser.feed(html)
    for src in parser.refs:
        if src.startswith(("data:", "#")):
            continue  # inline content and links within the page
        assert not src.startswith(("/", "http")), src
        assert (out / "report" / src).exists(), src
    th = res.summary[res.summary["kpi"] == KPIS[0]].sort_values("mean", ascending=False)
    first, second = th["scenario"].iloc[0], th["scenario"].iloc[1]
    ranked = html[html.index("Scenarios ranked"):html.index("Paired differences")]
    rows = re.findall(r"<tr><td>\d+</td><td>([^<]+)</td>", ranked)
    assert rows.index(first) < rows.index(second)


# --- invalid study files ------------------------------------------------------------------

VALID = dict(base="prototype", factors={"grid": {"buffer.capacity": [5, 10]}},
             replications=2, horizon=0.2, warmup=0.05, kpis=["throughput.panels_per_hour"])


def _yaml(tmp_path: Path, **over) -> Path:
    import yaml

    data = {**VALID, **over}
    data = {k: v for k, v in data.items() if v is not None}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.parametrize(("over", "match"), [
    (dict(replicatons=3), r"bad\.yaml:\d+: replicatons: unknown key"),
    (dict(replications=0), r"bad\.yaml:\d+: replications: Input should be greater than"),
    (dict(warmup=0.3), r"warmup \(0\.3 h\) must be shorter than the horizon \(0\.2 h\)"),
    (dict(factors={"grid": {"buffer.capacity": [5]}, "scenarios": [{"name": "a"}]}),
     r"exactly one of 'grid' or 'scenarios'"),
    (dict(factors={"grid": {"buffer.capacity": []}}), r"grid factor 'buffer.capacity' has no"),
    (dict(factors={"grid": {"buffer..capacity": [1]}}), r"'buffer\.\.capacity' is not a dotted"),
    (dict(factors={"scenarios": [{"name": "a"}, {"name": "a"}]}), r"repeated: \['a'\]"),
    (dict(rank_by="lead_time.mean"), r"rank_by 'lead_time.mean' is not one of the study's"),
    (dict(kpis=["throughput.panels_per_hour", "throughput.panels_per_hour"]),
     r"KPIs repeated"),
])
def test_invalid_study_schema(tmp_path, over, match):
    with pytest.raises(ConfigError, match=match):
        load_study(_yaml(tmp_path, **over))


@pytest.mark.parametrize(("over", "match"), [
    (dict(factors={"grid": {"buffer.capasity": [5]}}),
     r"bad\.yaml:4: factors\.grid: factor 'buffer\.capasity' is not a layout parameter: "
     r"unknown key; did you mean capacity\? \(valid keys of buffer: capacity, policy, "
     r"transfer_time\)"),
    (dict(factors={"grid": {"lines.1.count": [2]}}),
     r"factor 'lines\.1\.count' is not a layout parameter: index 1 is out of range: lines "
     r"has 1 entry \(0 to 0\)"),
    (dict(factors={"grid": {"scanner.cycle.x": [2]}}),
     r"scanner\.cycle is a value \(5\.0\), not a section with 'x'"),
    (dict(set={"sorce.count": 3}), r"bad\.yaml:\d+: set: factor 'sorce\.count' is not a layout "),
    (dict(factors={"scenarios": [{"name": "a", "set": {"lines.0.robt.t_patch": 1.0}}]}),
     r"factors\.scenarios\.0\.set: factor 'lines\.0\.robt\.t_patch' is not a layout "
     r"parameter: unknown key; did you mean robot\?"),
    (dict(factors={"grid": {"buffer.capacity": [5, 0]}}),
     r"bad\.yaml:\d+: scenario 'capacity=0': its layout is invalid at buffer\.capacity: "
     r"Input should be greater than or equal to 1 \(got 0\)"),
    (dict(factors={"scenarios": [{"name": "p", "set": {"buffer.policy": "lifo"}}]}),
     r"scenario 'p': its layout is invalid at buffer\.policy: Input should be 'fifo'"),
    (dict(factors={"scenarios": [{"name": "f", "set": {"fidelity": "exact"}}]}),
     r"scenario 'f': its layout is invalid at fidelity"),
    (dict(baseline="capacity=7"), r"baseline: 'capacity=7' is not a scenario of the study; "
                                  r"expected one of \['capacity=5', 'capacity=10'\]"),
    (dict(base="no_such_layout"), r"base: the base layout 'no_such_layout' is invalid"),
    (dict(base="fig5_3"), r"single-robot scenario"),
])
def test_invalid_study_against_layout(tmp_path, over, match):
    with pytest.raises(ConfigError, match=match):
        load_study(_yaml(tmp_path, **over))


def test_error_line_numbers(tmp_path):
    path = write_study(tmp_path, """\
        base: prototype
        factors:
          grid:
            buffer.capacity: [5, 10]
            buffer.policy: [fifo, stack]
        horizon: 0.2
        warmup: 0.05
        kpis: [throughput.panels_per_hour]
        """)
    with pytest.raises(ConfigError, match=r"study\.yaml:5: scenario 'capacity=5, policy=stack'"):
        load_study(path)


@pytest.mark.slow
def test_unknown_kpi_stops_the_sweep(tmp_path, program_cache):
    path, _ = write_failing(tmp_path, FAILING.replace("[throughput.panels_per_hour]",
                                                      "[throughput.panels_per_huor]"))
    with pytest.raises(ValueError, match=r"kpis: KPI 'throughput.panels_per_huor': "
                                         r"throughput has no 'panels_per_huor' \(known: "):
        run_study(path, tmp_path / "o", executor="serial", progress=False,
                  cache=program_cache)


def test_grid_expansion_and_resolution(tmp_path):
    path = _yaml(tmp_path, factors={"grid": {"lines.0.count": [1, 2, 3],
                                             "buffer.policy": ["fifo", "balance"],
                                             "lines.0.robot.t_patch": [2.0]}},
                 set={"source.count": 5, "scanner.cycle": 4.0})
    study = load_study(path)
    assert len(study.scenarios) == 6
    combos = {(s.layout.lines[0].count, s.layout.buffer.policy) for s in study.scenarios}
    assert combos == {(c, p) for c in (1, 2, 3) for p in ("fifo", "balance")}
    for s in study.scenarios:
        assert s.layout.source.count == 5 and s.layout.scanner.cycle == 4.0
        assert s.factors == {"lines.0.count": s.layout.lines[0].count,
                             "buffer.policy": s.layout.buffer.policy,
                             "lines.0.robot.t_patch": 2.0}
    assert study.scenarios[0].name == "count=1, policy=fifo, t_patch=2.0"
    assert len({r.key for r in study.runs()}) == 12


# --- seeds and KPI paths -------------------------------------------------------------------

def test_replication_seeds():
    s5 = replication_seeds(42, 5)
    assert s5 == replication_seeds(42, 5)  # reproducible
    assert s5[:3] == replication_seeds(42, 3)  # adding replications keeps the old ones
    assert len(set(s5)) == 5 and all(0 <= s < 2**63 for s in s5)
    assert set(s5).isdisjoint(replication_seeds(43, 5))
    # independent of numpy's convenience: the first word of each spawned child's state
    kids = np.random.SeedSequence(42).spawn(5)
    assert s5 == tuple(int(k.generate_state(1, np.uint64)[0]) >> 1 for k in kids)


def test_kpi_value_paths():
    k = {"throughput": {"panels_per_hour": 12.5}, "lead_time": {"mean": None},
         "state_shares": {"line.robot1.table1": {"patch": 0.25}}, "interrupted": False}
    assert kpi_value(k, "throughput.panels_per_hour") == 12.5
    assert kpi_value(k, "state_shares.line.robot1.table1.patch") == 0.25
    assert math.isnan(kpi_value(k, "lead_time.mean"))
    assert kpi_value(k, "interrupted") == 0.0
    with pytest.raises(KeyError, match=r"state_shares has no 'line.robot2.table1.patch'"):
        kpi_value(k, "state_shares.line.robot2.table1.patch")
    with pytest.raises(KeyError, match=r"is a section"):
        kpi_value(k, "throughput")


# --- confidence intervals against independent references ----------------------------------

def test_t_interval_known_data():
    x = [10.0, 12.0, 14.0]
    ci = t_interval(x)
    # hand formula: mean 12, s = 2; Student t with 2 degrees of freedom has the closed-form
    # quantile t_p = (2p - 1) / sqrt(2 p (1 - p)), so t_{0.975, 2} = 4.3027 (t tables: 4.303)
    t975 = (2 * 0.975 - 1) / math.sqrt(2 * 0.975 * 0.025)
    assert t975 == pytest.approx(4.303, abs=5e-4)
    assert ci["n"] == 3 and ci["mean"] == pytest.approx(12.0) and ci["std"] == pytest.approx(2.0)
    assert ci["half_width"] == pytest.approx(t975 * 2.0 / math.sqrt(3), rel=1e-10)
    lo, hi = stats.t.interval(0.95, 2, loc=12.0, scale=stats.sem(x))
    assert (ci["ci_low"], ci["ci_high"]) == pytest.approx((lo, hi), rel=1e-12)
    one = t_interval([5.0, float("nan")])
    assert one["n"] == 1 and one["mean"] == 5.0 and math.isnan(one["half_width"])
    with pytest.raises(ValueError, match=r"confidence must be in \(0, 1\), got 1.5"):
        t_interval(x, 1.5)


@settings(max_examples=CASES)
@given(st.integers(2, 12), st.integers(0, 2**32 - 1))
def test_paired_differences_match_scipy(n, seed):
    rng = np.random.default_rng(seed)
    base = rng.normal(100, 10, n)
    other = base + rng.normal(3, 2, n)  # correlated, as with common random numbers
    runs = pd.DataFrame({
        "scenario": ["b"] * n + ["s"] * n, "replication": list(range(n)) * 2,
        "status": "complete", "k": np.concatenate([base, other])})
    # shuffle rows: pairing must be by replication, not by row order
    runs = runs.sample(frac=1.0, random_state=seed % 1000).reset_index(drop=True)
    d = paired_differences(runs, ["k"], ["b", "s"], "b").iloc[0]
    ref = stats.ttest_rel(other, base).confidence_interval(0.95)
    assert d["n"] == n
    assert d["mean"] == pytest.approx(float(np.mean(other - base)), rel=1e-9)
    assert (d["ci_low"], d["ci_high"]) == pytest.approx((ref.low, ref.high), rel=1e-9, abs=1e-9)
    assert d["significant"] == bool(ref.low > 0 or ref.high < 0)
    sm = summarize(runs, ["k"], ["b", "s"]).set_index("scenario")
    ref1 = stats.ttest_1samp(base, 0.0).confidence_interval(0.95)
    assert (sm.loc["b", "ci_low"], sm.loc["b", "ci_high"]) == pytest.approx(
        (ref1.low, ref1.high), rel=1e-9)
    assert sm.loc["b", "std"] == pytest.approx(float(np.std(base, ddof=1)), rel=1e-9)


def test_paired_differences_skip_unpaired_and_failed():
    runs = pd.DataFrame({
        "scenario": ["b", "b", "b", "s", "s", "s"], "replication": [0, 1, 2, 0, 1, 2],
        "status": ["complete", "complete", "failed", "complete", "failed", "complete"],
        "k": [1.0, 2.0, 99.0, 4.0, 99.0, 7.0]})
    d = paired_differences(runs, ["k"], ["b", "s"], "b").iloc[0]
    assert d["n"] == 1 and d["mean"] == 3.0  # only replication 0 is complete in both
    with pytest.raises(ValueError, match=r"baseline 'x' is not a scenario"):
        paired_differences(runs, ["k"], ["b", "s"], "x")


@pytest.mark.slow
def test_keep_runs_writes_each_run_workspace(tmp_path, program_cache):
    path = write_study(tmp_path, """\
        name: keep
        base: prototype
        factors:
          grid:
            buffer.policy: [fifo]
        set: {source.count: 6}
        replications: 1
        horizon: 0.1
        warmup: 0.02
        kpis: [throughput.panels_per_hour]
        keep_runs: true
        """)
    res = run_study(path, tmp_path / "o", executor="serial", progress=False,
                    cache=program_cache, report=False)
    ws = tmp_path / "o" / "runs" / "policy=fifo" / "0"
    kpis = json.loads((ws / "kpis.json").read_text())
    assert (ws / "results.sqlite").exists() and (ws / "report").is_dir()
    assert kpis["throughput"]["panels_per_hour"] == res.runs["throughput.panels_per_hour"][0]


def _leaf_paths(data, prefix=""):
    if isinstance(data, dict):
        for k, v in data.items():
            yield from _leaf_paths(v, f"{prefix}{k}.")
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from _leaf_paths(v, f"{prefix}{i}.")
    else:
        yield prefix[:-1]


def test_every_layout_parameter_is_a_factor_and_typos_are_not():
    """Each leaf of the envisaged layout is a valid factor path; a one-letter typo in any
    key is rejected with a message that names the bad key and proposes the right one."""
    from linesim.api import resolve_layout
    from linesim.config import OverrideError, check_path

    base, _ = resolve_layout("envisaged")
    data = base.model_dump(mode="json")
    paths = [p for p in _leaf_paths(data) if p]
    assert {"lines.0.count", "buffer.policy", "lines.0.robot.t_patch", "scanner.cycle",
            "source.generator.density_median", "fidelity", "control.action.settling_time",
            "control.camera.delay", "optimizer.path.method"} <= set(paths)
    rng = np.random.default_rng(0)
    for p in paths:
        check_path(base, p)
    # (a key of a mapping such as kind_weights may be new: not a typo of a parameter)
    named = [p for p in paths if ".kind_weights." not in p]
    for p in rng.choice(named, size=min(CASES, len(named)), replace=False):
        parts = p.split(".")
        keys = [i for i, x in enumerate(parts) if not x.isdigit()]
        i = int(rng.choice(keys))
        bad = parts[i] + "x"
        typo = ".".join([*parts[:i], bad, *parts[i + 1:]])
        with pytest.raises(OverrideError, match="unknown key") as exc:
            check_path(base, typo)
        assert exc.value.path == typo and parts[i] in exc.value.suggestions, typo


@pytest.mark.slow
def test_store_columns(dask_study):
    _, out, _ = dask_study
    with sqlite3.connect(out / STORE_FILE) as db:
        cols = [r[1] for r in db.execute("PRAGMA table_info(runs)")]
        n = db.execute("SELECT COUNT(*) FROM runs WHERE status = 'complete'").fetchone()[0]
        # the factor and KPI values: one row each in run_values (names are data, not columns)
        names = {r[0] for r in db.execute("SELECT DISTINCT name FROM run_values")}
        t_patch = dict(db.execute(
            "SELECT r.scenario, v.value FROM runs r JOIN run_values v USING (scenario, "
            "replication) WHERE v.name = 'factor:lines.0.robot.t_patch'"))
    assert {"scenario", "replication", "seed", "status", "error", "wall_time", "factors",
            "kpis"} <= set(cols)
    assert {*KPIS, "factor:lines.0.robot.t_patch", "factor:buffer.policy"} <= names
    assert n == 6 and t_patch == {"thesis_tool": 2.0, "fast_tool": 0.5}
    wide = StudyStore(out / STORE_FILE).runs()  # a column per factor and KPI, as before
    assert {*KPIS, "factor:lines.0.robot.t_patch", "factor:buffer.policy"} <= set(wide)
    assert dict(zip(wide["scenario"], wide["factor:lines.0.robot.t_patch"],
                    strict=True)) == {"thesis_tool": 2.0, "fast_tool": 0.5}
    assert dict(zip(wide["scenario"], wide["factor:buffer.policy"], strict=True)) == {
        "thesis_tool": "fifo", "fast_tool": "spt"}
    pq = pd.read_parquet(out / "runs.parquet")
    assert len(pq) == 6 and set(KPIS) <= set(pq.columns)
