"""Replications on a run, and the interactive report rendered in a real browser.

The browser is Debian's ``chromium`` driven through the DevTools protocol by Playwright
(used only as a driver: ``executable_path=/usr/bin/chromium``).  A missing browser or
driver fails these tests; nothing here is skipped.
"""

from __future__ import annotations

import json
import shutil
import sqlite3
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import linesim
from linesim.cli import main
from linesim.report import SECTIONS
from linesim.study.design import replication_seeds
from linesim.study.stats import t_interval

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
#: the charts the page reports as drawn (``window.linesimDrawn``)
CHARTS = ("plant", "bottleneck", "bottleneck-timeline", "utilisation", "throughput", "wip",
          "lead-time", "fates", "gantt", "animation")
KW = {"hours": 0.3, "warmup": 0.1}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """A run with 2 replications and the two single runs with the same seeds."""
    base = tmp_path_factory.mktemp("reps")
    cache = base / "programs.sqlite"
    rep = linesim.run("envisaged", seed=5, replications=2, out=base / "reps", cache=cache,
                      **KW)
    singles = [linesim.run("envisaged", seed=s, out=base / f"single{i}", cache=cache, **KW)
               for i, s in enumerate(replication_seeds(5, 2))]
    return rep, singles


def check_page(path: Path, timeout_ms: int = 90_000) -> dict:
    """Open ``path`` in headless Chromium: the console errors and uncaught exceptions, every
    request that is not for the file itself, and what the page drew (waiting up to
    ``timeout_ms`` for every chart to be drawn)."""
    from playwright.sync_api import sync_playwright

    errors: list[str] = []
    requests: list[str] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            page = browser.new_page(viewport={"width": 1300, "height": 900})
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(f"uncaught: {e}"))
            page.on("request", lambda r: requests.append(r.url))
            page.goto(path.as_uri())
            try:
                page.wait_for_function(
                    f"Object.keys(window.linesimDrawn || {{}}).length >= {len(CHARTS)}",
                    timeout=timeout_ms)
            except Exception as exc:  # noqa: BLE001 - reported below as not drawn
                errors.append(f"not all charts drawn: {exc}")
            drawn = page.evaluate("Object.keys(window.linesimDrawn || {})")
            sections = page.evaluate("""ids => ids.map(id => {
                const el = document.getElementById(id);
                if (!el) return [id, 0, 0, 0];
                return [id, el.querySelectorAll('.js-plotly-plot .main-svg').length,
                        el.querySelectorAll('.js-plotly-plot .trace, .js-plotly-plot canvas, ' +
                                            '.js-plotly-plot .sankey-link')
                          .length, el.querySelectorAll('table.kpi tbody tr').length];
            })""", list(SECTIONS))
            # charts whose title runs under the tool bar (plotly's mode bar: laid out in
            # the page, shown while the mouse is over the chart)
            overlaps = page.evaluate("""() => Array.from(
                document.querySelectorAll('.js-plotly-plot')).filter(el => {
                const t = el.querySelector('.gtitle'), m = el.querySelector('.modebar');
                if (!t || !m) return false;
                const a = t.getBoundingClientRect(), b = m.getBoundingClientRect();
                return a.left < b.right && b.left < a.right && a.top < b.bottom &&
                       b.top < a.bottom;
            }).map(el => el.id)""")
        finally:
            browser.close()
    own = path.as_uri()
    return {"errors": errors, "drawn": drawn,
            "requests": [u for u in requests if u != own],
            "sections": {s[0]: s[1:] for s in sections}, "overlaps": overlaps}


def _assert_drawn(res: dict) -> None:
    assert res["errors"] == []
    assert res["requests"] == []
    assert sorted(res["drawn"]) == sorted(CHARTS)
    assert res["overlaps"] == []
    for sid, (svgs, traces, rows) in res["sections"].items():
        if sid == "kpis":
            assert rows > 20, sid
        else:
            assert svgs >= 1 and traces >= 1, (sid, svgs, traces)


@pytest.mark.slow
def test_replications_are_the_single_runs_with_spawned_seeds(runs):
    rep, singles = runs
    for name, df in rep.tables.items():
        assert list(df.columns)[0] == "replication", name
        for i, single in enumerate(singles):
            part = df[df["replication"] == i].drop(columns="replication").reset_index(drop=True)
            pd.testing.assert_frame_equal(part, single.tables[name].reset_index(drop=True),
                                          check_dtype=False, obj=f"{name}[{i}]")
    k = json.loads((rep.out / "kpis.json").read_text())
    assert k["replications"] == 2
    for path in ("throughput.panels_per_hour", "lead_time.p95", "wip.mean",
                 "utilisation.line1.robot1.flow", "bottleneck.sole"):
        assert path in k["intervals"], path
    vals = [s.kpis["throughput"]["panels_per_hour"] for s in singles]
    iv = k["intervals"]["throughput.panels_per_hour"]
    ref = t_interval(vals)
    assert iv["n"] == 2
    assert iv["mean"] == pytest.approx(np.mean(vals))
    assert k["throughput"]["panels_per_hour"] == pytest.approx(np.mean(vals))
    assert (iv["low"], iv["high"]) == pytest.approx((ref["ci_low"], ref["ci_high"]))
    mains = [s.kpis["bottleneck"]["component"] for s in singles]
    assert k["bottleneck"]["component"] in mains
    assert sum(k["bottleneck"]["replications"].values()) == pytest.approx(1.0)
    # each station's share of the replications in which it is the main bottleneck
    assert k["bottleneck"]["replications"] == pytest.approx(
        {c: mains.count(c) / len(mains) for c in set(mains)})
    # every numeric KPI has its interval (but the shares of replications in which a
    # station is the main bottleneck, which are counts over the replications)
    from linesim.study.replicate import flatten

    for p, v in flatten({key: k[key] for key in k if key not in ("intervals", "seeds")}).items():
        if isinstance(v, int | float) and not isinstance(v, bool) and "replications" not in p:
            assert ".".join(p) in k["intervals"], p


@pytest.mark.slow
def test_replications_write_one_repository_with_a_replication_column(runs):
    rep, singles = runs
    path = rep.out / "repository.sqlite"
    assert rep.files["repository"] == path
    assert not list(rep.out.glob(".repository-*"))  # no replication's own file left
    con = sqlite3.connect(path)
    try:
        assert con.execute("PRAGMA user_version").fetchone()[0] == 1  # complete
        for table, key in (("panels", ["panel"]), ("programs", ["panel", "side"])):
            info = list(con.execute(f"PRAGMA table_info({table})"))
            assert info[0][1] == "replication"
            assert [c[1] for c in sorted(info, key=lambda c: c[5]) if c[5]] == [
                "replication", *key]
            got = pd.read_sql_query(f"SELECT * FROM {table}", con)
            assert sorted(got["replication"].unique()) == [0, 1]
            for i, single in enumerate(singles):
                one = sqlite3.connect(single.out / "repository.sqlite")
                try:
                    ref = pd.read_sql_query(f"SELECT * FROM {table}", one)
                finally:
                    one.close()
                part = got[got["replication"] == i].drop(columns="replication")
                pd.testing.assert_frame_equal(
                    part.sort_values(key).reset_index(drop=True),
                    ref.sort_values(key).reset_index(drop=True), obj=f"{table}[{i}]")
    finally:
        con.close()


@pytest.mark.slow
def test_single_run_has_no_replication_column(runs):
    _, singles = runs
    assert "replication" not in singles[0].tables["panels"].columns
    k = json.loads((singles[0].out / "kpis.json").read_text())
    assert "intervals" not in k and "replications" not in k


@pytest.mark.slow
def test_report_of_a_run_is_drawn_in_chromium(runs):
    _, singles = runs
    _assert_drawn(check_page(singles[0].out / "report.html"))


@pytest.mark.slow
def test_report_of_replications_is_drawn_from_the_store(runs, tmp_path):
    rep, _ = runs
    folder = tmp_path / "copy"
    shutil.copytree(rep.out, folder)
    (folder / "report.html").unlink()
    assert main(["report", str(folder)]) == 0
    page = (folder / "report.html").read_text()
    assert page.count("plotly.js v") == 1  # plotly.js embedded once
    assert "±" in page
    k = json.loads((folder / "kpis.json").read_text())
    shares = ", ".join(f"{c} {100 * v:.0f} %" for c, v in k["bottleneck"]["replications"].items())
    assert f"<th>main bottleneck in</th><td>{shares}</td>" in page  # the key-figure table
    _assert_drawn(check_page(folder / "report.html"))
    assert sorted(p.name for p in (folder / "report").glob("*.png")) == sorted(
        f"{k}.png" for k in ("throughput", "buffer", "states", "gantt", "lead_times",
                             "patches"))


def page_data(path: Path) -> dict:
    """The figures and data the report's page embeds (``const LINESIM = {...};``)."""
    page = path.read_text(encoding="utf-8")
    return json.loads(page.split("const LINESIM = ", 1)[1].split(";</script>", 1)[0])


@pytest.mark.slow
def test_the_bottleneck_named_is_the_one_the_charts_show(runs):
    from linesim.cli import _bottleneck_line

    _, singles = runs
    run = singles[0]
    k = json.loads((run.out / "kpis.json").read_text())
    main_ = k["bottleneck"]["component"]
    figs = page_data(run.out / "report.html")["figures"]
    # the bottleneck chart: the longest bar (sole + shifting) is the station named
    bars = {tr["name"]: dict(zip(tr["y"], tr["x"], strict=True))
            for tr in figs["bottleneck"]["data"]}
    total = {s: v + bars["shifting bottleneck"][s] for s, v in bars["sole bottleneck"].items()}
    assert max(total, key=total.get) == main_
    assert f"<b>{main_}</b>" in figs["bottleneck"]["layout"]["title"]["text"]
    # the plant diagram frames it
    nodes = figs["plant"]["data"][2]
    framed = [h.split("</b>")[0].removeprefix("<b>") for h, w in
              zip(nodes["hovertext"], nodes["marker"]["line"]["width"], strict=True) if w > 1]
    assert framed == [main_]
    # the state-share chart has its row, busy as kpis.json says (a robot: working, or
    # XY-Table 2 or the tool working while XY-Table 1 is starved)
    shares = {tr["name"]: dict(zip(tr["y"], tr["x"], strict=True))
              for tr in figs["utilisation"]["data"]}
    busy = sum(shares.get(s, {}).get(main_, 0.0) for s in ("working", "parts_working",
                                                           "scanning", "identifying",
                                                           "transfer", "turning"))
    assert busy == pytest.approx(k["utilisation"][main_])
    # and the CLI summary names it
    assert _bottleneck_line(k["bottleneck"]).startswith(f"bottleneck {main_} (")


@pytest.mark.slow
def test_the_check_sees_script_errors_and_network_requests(runs, tmp_path):
    _, singles = runs
    page = (singles[0].out / "report.html").read_text()
    broken = tmp_path / "broken.html"
    broken.write_text(page.replace("<nav>", "<script>null.style;</script>"
                                   "<img src='http://192.0.2.1/x.png'><nav>", 1))
    # these pages are meant to fail: a short wait for charts that need not come (the whole
    # report draws in a few seconds; the 90 s of a real check is for a loaded machine)
    res = check_page(broken, timeout_ms=10_000)
    assert any("uncaught" in e for e in res["errors"])
    assert "http://192.0.2.1/x.png" in res["requests"]
    # a page whose drawing fails is caught too
    nodraw = tmp_path / "nodraw.html"
    nodraw.write_text(page.replace("const LINESIM = {", "const LINESIM = {figures: {}, x: {",
                                   1))
    assert check_page(nodraw, timeout_ms=10_000)["errors"]


@pytest.mark.slow
def test_cli_prints_every_figure_with_its_interval(tmp_path, capsys):
    assert main(["run", "envisaged", "--hours", "0.2", "--warmup", "0.05", "--replications",
                 "2", "--out", str(tmp_path / "o"), "--quiet"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("2 replications of 0.20 h")
    files = ("store", "events", "states", "kpis", "repository", "report")
    figures = [ln for ln in lines[1:] if not ln.lstrip().startswith(files)]
    assert [ln.split()[0] for ln in figures] == ["throughput", "lead", "WIP", "bottleneck"]
    for ln in figures:
        assert "±" in ln or "no interval" in ln, ln
    assert "% of the replications" in figures[-1]  # the share as the main bottleneck


def test_replications_must_be_positive():
    with pytest.raises(ValueError, match="replications must be a whole number >= 1"):
        linesim.run("envisaged", replications=0)
    assert main(["run", "--replications", "0"]) == 2


def test_bottleneck_note_names_busy_stations_seldom_the_bottleneck():
    """The note under the bottleneck chart lists the stations busy at least 80 % of the
    time whose bottleneck share is below 10 %, after the main bottleneck, with their figures;
    a plant without such a station gets no note."""
    from linesim.report.interactive import bottleneck_note

    def kp(util, total, mean):
        return {"utilisation": util,
                "bottleneck": {"component": "line1.robot2", "stations": {
                    c: {"total": total[c], "mean_active_period": mean[c]} for c in total}}}

    util = {"line1.robot1": 0.95, "line1.robot2": 0.97, "line2.robot1": 0.90,
            "line1.turner1": 0.20}
    total = {"line1.robot1": 0.02, "line1.robot2": 0.60, "line2.robot1": 0.12,
             "line1.turner1": 0.0}
    mean = {"line1.robot1": 120.0, "line1.robot2": 2400.0, "line2.robot1": 300.0,
            "line1.turner1": 5.0}
    note = bottleneck_note(kp(util, total, mean))
    assert "line1.robot1" in note and "95.0 %" in note and "120 s" in note
    assert "line2.robot1" not in note  # 12 % of the time the bottleneck: not seldom
    assert "line1.turner1" not in note  # not busy
    assert note.index("line1.robot2 (main bottleneck)") < note.index("line1.robot1<")
    assert "2,400 s" in note
    total["line1.robot1"] = 0.15
    assert bottleneck_note(kp(util, total, mean)) == ""
