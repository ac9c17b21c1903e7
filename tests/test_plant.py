"""The whole plant: conservation, determinism, KPIs, layouts, ``linesim run``."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pandas as pd
import pytest

import linesim
from linesim.api import resolve_layout, shipped_layouts
from linesim.cli import main
from linesim.config import ConfigError, apply_overrides, parse_model
from linesim.config.plant import PlantLayout

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def cache(tmp_path_factory):
    """One program cache for the whole session: runs with the same panels share programs."""
    return tmp_path_factory.mktemp("cache") / "programs.sqlite"


def layout(name: str = "envisaged", **changes) -> PlantLayout:
    """A shipped layout with ``changes`` (dotted paths spelt with ``__``: ``lines__0__count``)
    applied by the one override function."""
    base, _ = resolve_layout(name)
    return apply_overrides(base, {k.replace("__", "."): v for k, v in changes.items()})


def test_shipped_layouts_are_valid():
    names = set(shipped_layouts())
    assert {"envisaged.yaml", "prototype.yaml", "fig5_3.yaml"} <= names
    for name in names:
        resolve_layout(name)
    # configs/ shows the same files
    for name in names:
        assert (ROOT / "configs" / name).read_text() == shipped_layouts()[name].read_text()


@pytest.mark.slow
def test_conservation_under_faults(cache):
    """Every panel is accounted for at every transition (check=True raises otherwise),
    with fingerprinting failures, corrupt scanner data and rejected panels."""
    lay = layout(source__corrupt_share=0.1, buffer__capacity=6)
    data = lay.model_dump()
    data["lines"][0]["fingerprinter"].update(p_fail=0.3, on_fail="retry", retries=1)
    lay = PlantLayout.model_validate(data)
    res = linesim.run(lay, hours=0.4, seed=3, cache=cache, check=True, report=False,
                      warmup=0.1)
    panels = res.tables["panels"]
    fates = panels["fate"].value_counts().to_dict()
    scanned = panels["scanned"].notna().sum()
    assert scanned == sum(v for k, v in fates.items() if k != "inbound")
    assert fates.get("rework", 0) > 0  # corrupt data and failed identifications
    assert fates.get("outbound", 0) > 0
    reasons = set(panels["reason"].dropna())
    assert "corrupt scanner data" in reasons
    assert "fingerprinting failed" in reasons
    # each outbound panel had both sides patched by the robots, as planned
    sides = res.tables["sides"]
    out = set(panels.loc[panels.fate == "outbound", "panel"])
    assert out <= set(sides.loc[sides.side == "top", "panel"])
    assert out <= set(sides.loc[sides.side == "bottom", "panel"])


@pytest.mark.slow
def test_same_seed_same_results(cache):
    a = linesim.run("envisaged", hours=0.25, seed=5, cache=cache, report=False, warmup=0.05)
    b = linesim.run("envisaged", hours=0.25, seed=5, cache=cache, report=False, warmup=0.05)
    for name in ("events", "states", "patches", "positioning", "panels"):
        pd.testing.assert_frame_equal(a.tables[name], b.tables[name])
    assert a.kpis["throughput"] == b.kpis["throughput"]
    c = linesim.run("envisaged", hours=0.25, seed=6, cache=cache, report=False, warmup=0.05)
    assert not a.tables["panels"]["length"].equals(c.tables["panels"]["length"])


@pytest.mark.slow
def test_utilisations_are_shares(cache):
    res = linesim.run("envisaged", hours=0.4, seed=1, cache=cache, report=False, warmup=0.1)
    k = res.kpis
    assert k["utilisation"]
    for comp, u in k["utilisation"].items():
        assert 0.0 <= u <= 1.0 + 1e-9, comp
    for comp, shares in k["state_shares"].items():
        assert sum(shares.values()) == pytest.approx(1.0, abs=1e-6), comp
    assert k["throughput"]["panels_per_hour"] > 0
    assert k["lead_time"]["p50"] <= k["lead_time"]["p95"]


@pytest.mark.parametrize("slow, expected", [
    ({"scanner__cycle": 120.0}, "scanner"),
    ({"lines__0__stations__1__t_turn": 400.0}, "turner1"),
])
@pytest.mark.slow
def test_slow_station_is_the_bottleneck(cache, slow, expected):
    res = linesim.run(layout(**slow), hours=0.6, seed=2, cache=cache, report=False, warmup=0.1)
    assert res.kpis["bottleneck"]["component"].endswith(expected)


@pytest.mark.slow
def test_more_lines_more_throughput(cache):
    one = linesim.run(layout(lines__0__count=1), hours=0.6, seed=4, cache=cache, report=False,
                       warmup=0.1)
    three = linesim.run(layout(), hours=0.6, seed=4, cache=cache, report=False,
                       warmup=0.1)
    assert (three.kpis["throughput"]["panels_per_hour"]
            > 1.8 * one.kpis["throughput"]["panels_per_hour"])


BAD = [
    ("lines:\n  - name: a\n    stations: [{kind: robot, sidee: top}]\n",
     r"<s>:3: lines\.0\.stations\.0\.sidee: unknown key; did you mean side\?"),
    ("buffer:\n  capacity: 0\n", r"<s>:2: buffer\.capacity: Input should be greater than or "
                                r"equal to 1 \(got 0\)"),
    ("source:\n  kind: file\n", r"<s>:1: source\.path: source\.kind 'file' needs source\.path"),
    ("scanner: {cycle: fast}\n", r"<s>:1: scanner\.cycle: Input should be a valid number"),
    ("lines:\n  - {name: a}\n  - {name: a}\n",
     r"<s>:3: lines\.1\.name: line names must be unique: 'a' is the name of line 0 too"),
    ("lines:\n  - stations: [{kind: turner}]\n", r"<s>:2: lines\.0\.stations: .* has no robot"),
    ("horizon: {hours: null, panels: null}\n", r"<s>:1: horizon: horizon needs hours or panels"),
    ("control:\n  action:\n    setling_time: 1.5\n",
     r"<s>:3: control\.action\.setling_time: unknown key; did you mean settling_time\?"),
    ("control: {camera: {delay: 2.0}}\n",
     r"<s>:1: control\.camera\.delay: camera delay \(2\.0 s\) must be at most 7 sample times"),
    ("lines:\n  - control: {camera: {sample_time: -1}}\n",
     r"<s>:2: lines\.0\.control\.camera\.sample_time: Input should be greater than or equal "
     r"to 0\.001 \(got -1\); allowed \[0\.001, 10\] s"),
    ("lines:\n  - control: {camera: {delay: 1.5}}\n",
     r"<s>:2: lines\.0\.control\.camera\.delay: camera delay \(1\.5 s\) must be at most"),
    ("optimizer: {limits: {x: {v_max: 2}}}\n",
     r"optimizer\.limits: unknown key; it moved to limits"),
    ("lines:\n  - {name: a, robot: {y_cnv1: 0.3}}\n  - {name: b}\n",
     r"lines\.1\.robot\.y_cnv1: y_cnv1 = 0\.25 differs from lines\.0\.robot\.y_cnv1 = 0\.3"),
    ("optimizer: {x_ho: 0.1}\n", r"<s>:1: optimizer\.x_ho: x_ho = 0\.1 m must exceed x_lb21"),
]


@pytest.mark.parametrize("text, message", BAD)
def test_invalid_layouts_name_path_and_line(text, message):
    with pytest.raises(ConfigError, match=message):
        parse_model(text, PlantLayout, name="<s>")


def test_warmup_longer_than_horizon_is_an_error():
    with pytest.raises(ValueError, match=r"warm-up \(0.5 h\) must be shorter than the horizon"):
        linesim.run("envisaged", hours=0.4, cache=False)


def test_invalid_layout_writes_nothing(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("kind: plant\nbuffer: {capacity: -3}\n")
    out = tmp_path / "out"
    assert main(["run", str(bad), "--out", str(out), "--quiet"]) == 2
    assert not out.exists()


@pytest.mark.parametrize("name", ["prototype", "envisaged", "fig5_3"])
@pytest.mark.slow
def test_linesim_run_writes_every_artefact(tmp_path, cache, monkeypatch, name, capsys):
    monkeypatch.setenv("LINESIM_CACHE", str(cache))
    out = tmp_path / name
    args = ["run", name, "--out", str(out), "--quiet"]
    if name != "fig5_3":
        args += ["--hours", "0.3", "--warmup", "0.1"]
    assert main(args) == 0
    for f in ("results.sqlite", "kpis.json", "report.html", "parquet/events.parquet",
              "parquet/states.parquet", "report/throughput.png", "report/gantt.png",
              "report/states.png", "report/buffer.png", "report/lead_times.png",
              "report/patches.png"):
        assert (out / f).is_file() and (out / f).stat().st_size > 0, f
    kpis = json.loads((out / "kpis.json").read_text())
    assert kpis["events"] > kpis["throughput"]["patches"] > 0  # SimPy events processed
    con = sqlite3.connect(out / "results.sqlite")
    tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    assert {"panels", "patches", "events", "states", "positioning", "kpis", "run"} <= tables
    n_patches = con.execute("SELECT COUNT(*) FROM patches").fetchone()[0]
    assert n_patches >= kpis["throughput"]["patches"]
    # the store keeps rows in the order they were appended (streamed during the run); in
    # time order, ties as appended, they are the Parquet file's rows
    pd.testing.assert_frame_equal(
        pd.read_parquet(out / "parquet" / "states.parquet"),
        pd.read_sql("SELECT * FROM states ORDER BY start, rowid", con), check_dtype=False)
    con.close()
    html = (out / "report.html").read_text()
    assert 'src="report/gantt.png"' in html
    # the report regenerates from the store alone
    (out / "report.html").unlink()
    assert main(["report", str(out)]) == 0
    assert (out / "report.html").is_file()
    if name != "fig5_3":
        repo = sqlite3.connect(out / "repository.sqlite")
        returned = repo.execute("SELECT COUNT(*) FROM programs WHERE returned IS NOT NULL")
        assert returned.fetchone()[0] > 0
        repo.close()


@pytest.mark.slow
def test_interrupt_keeps_what_was_simulated(tmp_path, cache):
    """Ctrl-C during the simulation: the run stops cleanly and writes every artefact."""
    def progress(phase, done, total, panels=None):
        if phase == "simulate" and done >= 900.0:
            raise KeyboardInterrupt

    out = tmp_path / "out"
    res = linesim.run("prototype", hours=1.0, warmup=0.1, out=out, cache=cache,
                      progress=progress)
    assert res.interrupted and res.kpis["interrupted"]
    assert 900.0 <= res.kpis["simulated_seconds"] < 3600.0
    con = sqlite3.connect(out / "results.sqlite")
    status = json.loads(con.execute("SELECT value FROM run WHERE key = 'status'").fetchone()[0])
    assert status == "interrupted"
    assert con.execute("SELECT COUNT(*) FROM states").fetchone()[0] > 0
    con.close()
    assert (out / "report.html").is_file()
    assert not list(out.rglob("*.tmp"))  # nothing half-written


@pytest.mark.slow
def test_axis_limits_reach_programs_and_positioning(cache):
    """One ``limits`` setting drives the programs' predictions and the positioning itself."""
    slow = {"x": {"v_max": 0.25, "a_max": 2.0, "j_max": 100.0},
            "y": {"v_max": 0.125, "a_max": 0.7, "j_max": 36.0}}
    data = layout("prototype").model_dump()
    data["limits"] = slow
    lay = PlantLayout.model_validate(data)
    assert lay.program_config().limits == lay.limits == lay.line_control(lay.lines[0]).limits
    fast = linesim.run("prototype", hours=0.3, warmup=0.1, seed=1, cache=cache, report=False)
    slowrun = linesim.run(lay, hours=0.3, warmup=0.1, seed=1, cache=cache, report=False)
    d_fast = fast.tables["positioning"]["duration"].mean()
    d_slow = slowrun.tables["positioning"]["duration"].mean()
    assert d_slow > 1.5 * d_fast
    # the limits have one home: the optimizer section has none of its own
    data["optimizer"]["limits"] = slow
    with pytest.raises(ValueError, match="optimizer.limits"):
        PlantLayout.model_validate(data)


@pytest.mark.slow
def test_panels_horizon_stops_when_that_many_have_left(cache):
    res = linesim.run("prototype", panels=6, warmup=0.0, cache=cache, report=False)
    fates = res.tables["panels"]["fate"].value_counts().to_dict()
    left = sum(fates.get(k, 0) for k in ("outbound", "reject", "rework"))
    assert left == 6
    last = res.tables["panels"]["finished"].max()
    assert res.kpis["simulated_seconds"] == pytest.approx(last)


@pytest.mark.slow
def test_panel_file_source(tmp_path, cache):
    """A layout whose panels come from a JSON Lines file, relative to the layout."""
    import numpy as np

    from linesim.panels import generate_panels, write_jsonl

    panels = generate_panels(8, np.random.default_rng(9))
    write_jsonl(panels, tmp_path / "panels.jsonl")
    (tmp_path / "plant.yaml").write_text(
        "kind: plant\nsource: {kind: file, path: panels.jsonl}\nhorizon: {hours: 1.0, "
        "warmup: 0.0}\nlines:\n  - stations: [{kind: robot, side: top}]\n")
    res = linesim.run(tmp_path / "plant.yaml", cache=cache, report=False)
    got = res.tables["panels"]
    assert sorted(got["panel"]) == sorted(p.id for p in panels)
    assert set(got["fate"]) <= {"outbound", "reject"}
