"""The report of a run: one interactive offline HTML page and PNG figures for papers.

``write_report(out, tables, kpis, meta)`` writes ``out/report.html`` (plotly charts, with
plotly.js inline: the page works without a network; see :mod:`linesim.report.interactive`) and
``out/report/*.png`` (matplotlib, :mod:`linesim.report.png`); ``linesim report DIR``
regenerates both from the results store.  A store of a run with replications has a
``replication`` column in every table: rates, shares and distributions use every
replication, the trajectories (Gantt, animation, WIP, PNGs) replication 0.

The PNGs are drawn in a worker process (``python -m linesim.report.png``) while this
process writes the HTML page; a run starts it before it writes the results store
(:func:`start_pngs`), so that the figures are drawn while the store is written.  Where no
worker can be started, or it fails, the figures are drawn in this process.
"""

from __future__ import annotations

import html
import os
import pickle
import subprocess
import sys
import threading
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = ["write_report", "report_from_store", "report_tables", "start_pngs", "PngJob",
           "FIGURES", "SECTIONS", "REPORT_TABLES"]

#: The sections of the HTML page, by the ids of their elements.
SECTIONS = ("plant", "bottleneck", "utilisation", "throughput", "wip", "lead-time", "fates",
            "gantt", "animation", "kpis")

#: The tables of the results store the report reads.
REPORT_TABLES = ("panels", "states", "signals", "sides", "patches")
#: Of those, the rows the report draws where it does not draw all: of the signals, the
#: buffer level (one row in about 65 of an 8 h shift's signal record).
REPORT_ROWS = {"signals": ("signal", ("buffer.level",))}


def __getattr__(name: str) -> Any:
    # the PNG module is imported on demand: ``python -m linesim.report.png`` (the worker)
    # runs it as ``__main__`` after importing this package, which must not import it too
    if name == "FIGURES":
        from linesim.report.png import FIGURES

        return FIGURES
    raise AttributeError(f"module 'linesim.report' has no attribute {name!r}")


#: How long the report waits for its PNG worker [s] before it kills it and draws the
#: figures itself.
PNG_WORKER_TIMEOUT = 300.0

_EXPLAIN = {
    "plant": "Source, scanner, buffer, every line's fingerprinter and stations, and the sinks; "
             "each station coloured by its utilisation after the warm-up (a robot: working, "
             "or XY-Table 2 or the tool working while XY-Table 1 is starved), the main "
             "bottleneck framed in red. Hover a node for its state shares.",
    "bottleneck": "Active-period method (Roser, Nakano, Tanaka 2002): a station is active "
                  "while working or in repair, inactive while starved, blocked, idle or on a "
                  "break; a robot is active while its flow works, in repair, and while "
                  "XY-Table 2 or the tool works with XY-Table 1 starved (parts_working), "
                  "inactive while blocked, on a break or with both tables idle. At every "
                  "instant the station whose uninterrupted active period is "
                  "the longest is the momentary bottleneck; where the periods of two "
                  "successive bottlenecks overlap the bottleneck is shifting. The main "
                  "bottleneck is the station with the largest share of time as sole or "
                  "shifting bottleneck.",
    "utilisation": "Share of the window after the warm-up in each state, one colour per "
                   "state; every robot as the bottleneck method sees it (working / "
                   "parts_working: XY-Table 2 or the tool working while XY-Table 1 is "
                   "starved / starved / blocked / down / break), its two XY-Tables "
                   "(states of Table 5.1) and the patching tool.",
    "throughput": "Panels reaching outbound per hour, per line and in total, in 15-minute "
                  "bins; the warm-up (excluded from every KPI) shaded.",
    "wip": "Panels scanned and not yet finished, and panels in the buffer, over time.",
    "lead-time": "Time from the scan to outbound of each panel finished after the warm-up.",
    "fates": "Where the scanned panels went over the whole run: through which line to "
             "outbound, rejected or diverted to rework (by reason), or still in process.",
    "gantt": "Every state interval of the scanner, fingerprinters, XY-Tables and turners "
             "over the whole run (of a run longer than 24 h, the 24 h after the warm-up: the "
             "chart's title says which hours).",
    "animation": "Panels moving from the scanner through the buffer and the lines' stations, "
                 "stations coloured by their state, replayed from the results store.",
    "kpis": "Every key figure with its unit and its time window.",
}


def _walk_intervals(tables: Mapping[str, Any]):
    """The sole and shifting intervals of the station-level bottleneck walk (the tables'
    ``walk`` where :func:`report_tables` read only a window of the states)."""
    from linesim.record.bottleneck import bottleneck_walk, station_periods

    if "walk" in tables:
        return tables["walk"]
    return bottleneck_walk(station_periods(tables["states"], tables.get("patches"),
                                           robots=tables.get("robots"))).intervals()


def report_tables(source: Any, kpis: Mapping[str, Any]) -> dict[str, Any]:
    """What the report draws, read from a run's tables (a
    :class:`~linesim.record.source.TableSource`, such as a results store): the panels, the
    sides and the buffer level (:data:`REPORT_ROWS`) whole; the states and patches whole,
    or, of a run longer than :data:`linesim.report.data.DRAWN_HOURS`, those of the window
    the Gantt chart and the animation draw, with the bottleneck walk over the whole run
    (``walk``, computed a part at a time: :func:`linesim.record.bottleneck.run_parts`)."""
    from linesim.record.bottleneck import (
        bottleneck_walk,
        merged_periods,
        part_periods,
        run_parts,
    )
    from linesim.report.data import drawn_window

    out: dict[str, Any] = {name: source.table(name) for name in ("panels", "sides")
                           if source.has(name)}
    for name, (column, values) in REPORT_ROWS.items():
        out[name] = source.rows(name, column, values)
    window = drawn_window(kpis)
    for name in ("states", "patches"):
        out[name] = source.table(name) if window is None else source.between(name, *window)
    if window is not None and "replication" not in out["panels"].columns:
        # (a store of replications: replication 0's walk within the window, from its states)
        out["walk"] = bottleneck_walk(merged_periods(
            part_periods(p) for p in run_parts(source))).intervals()
    return out


def _report_kpis(kpis: Mapping[str, Any], meta: Mapping[str, Any]
                 ) -> tuple[dict[str, Any], dict[str, Any]]:
    """The KPIs as the report draws them (with the buffer's capacity) and the layout."""
    kp = dict(kpis)
    layout = meta.get("layout") or {}
    layout = layout if isinstance(layout, dict) else {}
    capacity = layout.get("buffer", {}).get("capacity") if layout else None
    if capacity:
        kp["buffer_capacity"] = capacity
    return kp, layout


#: The PNG worker's program: ``linesim.report.png.main`` with ``argv[1]`` first on the path.
_WORKER = ("import sys; sys.path.insert(0, sys.argv[1]); "
           "from linesim.report.png import main; raise SystemExit(main(sys.argv[2:]))")


class PngJob:
    """The report's PNGs, drawn in a worker process (or, failing that, here).

    The worker (:func:`linesim.report.png.main`, as ``python -m linesim.report.png
    FOLDER``) starts at once and imports
    matplotlib while this process reads the store and prepares the figures' inputs
    (:func:`linesim.report.png.png_inputs`, a few arrays); :meth:`send` pipes them to it.
    :meth:`wait` returns the PNGs' paths; if the worker could not start, failed or took
    longer than :data:`PNG_WORKER_TIMEOUT`, it draws them in this process (where a real
    error is raised as itself).
    """

    def __init__(self, folder: str | Path, inputs: Mapping[str, Any] | None = None, *,
                 worker: bool = True) -> None:
        self.folder = Path(folder)
        self.inputs: Mapping[str, Any] | None = None
        self.drawn_by: str | None = None  # "worker" or "here", once drawn
        self.worker_error = ""  # the worker's standard error, if it failed
        self._proc: subprocess.Popen | None = None
        self._feed: threading.Thread | None = None
        self.folder.mkdir(parents=True, exist_ok=True)
        if worker:
            # the worker imports this very linesim, wherever it was imported from (first on
            # its path, before the working folder)
            root = str(Path(__file__).resolve().parents[2])
            try:
                self._proc = subprocess.Popen(
                    [sys.executable, "-c", _WORKER, root, str(self.folder)],
                    stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            except OSError:
                self._proc = None  # no worker: wait() draws the figures here
        if inputs is not None:
            self.send(inputs)

    def send(self, inputs: Mapping[str, Any]) -> None:
        """Hand the figures' inputs to the worker (written by a thread: the worker may
        still be importing matplotlib)."""
        self.inputs = inputs
        proc = self._proc
        if proc is None or proc.stdin is None:
            return
        data = pickle.dumps(dict(inputs), protocol=pickle.HIGHEST_PROTOCOL)

        def feed() -> None:
            try:
                proc.stdin.write(data)  # type: ignore[union-attr]
                proc.stdin.close()  # type: ignore[union-attr]
            except (BrokenPipeError, OSError, ValueError):
                pass  # the worker died: wait() sees its exit status

        self._feed = threading.Thread(target=feed, name="linesim-png-inputs", daemon=True)
        self._feed.start()

    def wait(self) -> list[Path]:
        """The PNGs' paths, once they are written."""
        from linesim.report.png import FIGURES, write_pngs

        if self.inputs is None:
            raise ValueError("PngJob.wait: no inputs were sent")
        proc, self._proc = self._proc, None
        try:
            if proc is not None:
                try:
                    if self._feed is not None:
                        self._feed.join(PNG_WORKER_TIMEOUT)
                    _closed_stdin(proc)
                    _, err = proc.communicate(timeout=PNG_WORKER_TIMEOUT)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    _, err = proc.communicate()
                if proc.returncode == 0:
                    self.drawn_by = "worker"
                    return [self.folder / f"{key}.png" for key in FIGURES]
                self.worker_error = (err or b"").decode(errors="replace")
            paths = write_pngs(self.folder, self.inputs)
            self.drawn_by = "here"
            return paths
        finally:
            self._proc = proc
            self.close()

    def close(self) -> None:
        """Stop the worker if it still runs."""
        proc, self._proc = self._proc, None
        if proc is not None:
            if proc.poll() is None:
                proc.kill()
            if self._feed is not None:
                self._feed.join()
            _closed_stdin(proc)
            proc.communicate()


def _closed_stdin(proc: subprocess.Popen) -> None:
    """Close the worker's standard input (if the feeding thread did not) and drop it, so
    that ``communicate`` does not flush a closed pipe."""
    if proc.stdin is not None:
        try:
            proc.stdin.close()
        except OSError:
            pass
        proc.stdin = None


def _png_inputs(tables: Mapping[str, Any], kpis: Mapping[str, Any],
                meta: Mapping[str, Any]) -> dict[str, Any]:
    """What the PNGs draw (replication 0; the state-share rows in flow order)."""
    from linesim.report import data as D
    from linesim.report.png import png_inputs

    kp, layout = _report_kpis(kpis, meta)
    first = D.one_replication(tables, 0)
    nodes, _ = D.plant_nodes(layout, first)
    shares = D.shares_with_tool(kp)
    rows = [r for r in D.utilisation_rows(kp, [n.id for n in nodes]) if r in shares]
    return png_inputs(first, kp, rows, shares)


def start_pngs(out: str | Path, tables: Mapping[str, Any], kpis: Mapping[str, Any],
               meta: Mapping[str, Any], *, worker: bool = True,
               job: PngJob | None = None) -> PngJob:
    """Start drawing the report's PNGs into ``out/report/`` (in a worker process); pass
    the job to :func:`write_report` as ``pngs``.  ``job``: a job for that folder started
    earlier, without inputs (its worker importing matplotlib meanwhile), which gets them;
    one whose worker could not start or is gone is closed, and a job started as without."""
    inputs = _png_inputs(tables, kpis, meta)
    folder = Path(out) / "report"
    if job is not None:
        proc = job._proc
        if (worker and proc is not None and proc.poll() is None and job.inputs is None
                and job.folder == folder):
            job.send(inputs)
            return job
        job.close()
    return PngJob(folder, inputs, worker=worker)


def write_report(out: str | Path, tables: Mapping[str, Any],
                 kpis: Mapping[str, Any], meta: Mapping[str, Any], *,
                 pngs: bool | PngJob = True) -> Path:
    """Write ``out/report.html`` and ``out/report/*.png``; return the HTML path.

    ``pngs``: True to draw the PNGs (in a worker process, while this one writes the page),
    False for none, or the :class:`PngJob` that :func:`start_pngs` started."""
    import plotly.offline

    from linesim.report import data as D
    from linesim.report import interactive as H
    from linesim.report.png import FIGURES

    out = Path(out)
    job = start_pngs(out, tables, kpis, meta) if pngs is True else pngs or None
    try:
        kp, layout = _report_kpis(kpis, meta)
        capacity = kp.get("buffer_capacity")
        first = D.with_robots(D.one_replication(tables, 0))
        nodes, edges = D.plant_nodes(layout, first)
        gantt, panel_ids = H.fig_gantt(first, kp)
        figures = {
            "plant": H.fig_plant(nodes, edges, kp),
            "bottleneck": H.fig_bottleneck(kp),
            "bottleneck-timeline": H.fig_bottleneck_timeline(
                first, kp, _walk_intervals(first)),
            "utilisation": H.fig_utilisation(kp, [n.id for n in nodes]),
            "throughput": H.fig_throughput(tables, kp),
            "wip": H.fig_wip(first, kp, capacity),
            "lead-time": H.fig_lead_time(tables, kp),
            "fates": H.fig_fates(tables, kp),
            "gantt": gantt,
        }
        anim = H.animation(first, nodes, edges, kp)
        name = str(layout.get("name", "plant"))
        reps = kp.get("replications")
        seeds = meta.get("seed")
        meta_line = (
            f"{f'{reps} replications, seeds ' if reps else 'seed '}"
            f"{html.escape(', '.join(map(str, seeds)) if isinstance(seeds, list) else str(seeds))}"
            f", fidelity {html.escape(str(meta.get('fidelity')))}, "
            f"{kp.get('simulated_seconds', 0) / 3600:.2f} h simulated in "
            f"{kp.get('wall_seconds', 0):.1f} s, linesim "
            f"{html.escape(str(meta.get('version')))}, "
            f"status {html.escape(str(meta.get('status', 'complete')))}")
        figs = []
        if job is not None:
            figs = [(FIGURES[p.stem][0], p.relative_to(out).as_posix()) for p in job.wait()]
        parts = H.page_parts(name, str(layout.get("description", "")), meta_line, figures,
                             anim, panel_ids, H.kpi_tables(kp, meta), figs,
                             kp["window"]["start"], plotly.offline.get_plotlyjs(), _EXPLAIN,
                             {"bottleneck": H.bottleneck_note(kp)})
        target = out / "report.html"
        tmp = target.with_name("report.html.tmp")
        with open(tmp, "w", encoding="utf-8") as f:
            for part in parts:  # (written as made: the page is never one string)
                f.write(part)
    finally:
        if job is not None:
            job.close()
    os.replace(tmp, target)
    return target


def report_from_store(folder: str | Path) -> Path:
    """Regenerate the report of the run whose results store is in ``folder``.

    A missing or damaged store is a :class:`~linesim.record.store.StoreError` naming what
    is wrong, and nothing is written; the new report replaces the old one at once (through
    a staging folder, like a run's outputs).  The PNG worker starts before the store is
    read."""
    from linesim.record.source import StoreSource
    from linesim.record.store import RESULTS_FILE, OutputStage, StoreError, read_store
    from linesim.record.store_sqlite import RESULTS, connect

    folder = Path(folder)
    if not folder.is_dir():
        raise StoreError(f"{folder}: no such folder (give the output folder of a run)")
    store = folder / RESULTS_FILE
    with OutputStage(folder) as stage:
        job = PngJob(stage.path / "report")
        try:
            _, kpis, run = read_store(store, tables=())  # (checks the store)
            con = connect(store, RESULTS, "read")
            try:
                tables = report_tables(StoreSource(con), kpis)
            finally:
                con.close()
            job.send(_png_inputs(tables, kpis, run))
            page = write_report(stage.path, tables, kpis, run, pngs=job)
        except KeyError as exc:  # a store that lacks what every complete store has
            raise StoreError(f"{store}: the results store lacks {exc.args[0]!r}, which the "
                             "report needs (damaged, or written by another linesim)") from None
        finally:
            job.close()
        stage.commit(keep_others=True)
    return folder / page.relative_to(stage.path)
