"""A plant run's outputs (the KPIs, the Parquet files, ``kpis.json``, the report) made from its
results store, in a worker process of their own.

The simulating process ends a run holding what the simulation built (the plant's panels and
their states, the programs, the imported optimisation stack or control kernels).  Reading the
results store back for the KPIs (a component or a robot at a time), the Parquet export (row
groups) and the report (what it draws) needs working memory of its own, which would come on
top of that, at the run's peak (an 8 h shift: some 60-130 MiB).  So a run with an output
folder starts :class:`OutputsWorker` with the plant: a Python process that imports pandas,
pyarrow and the report's modules while the plant runs, on the other core, and then waits.  When
the simulation ends, the simulating process completes the store's tables and commits them;
the worker reads them (:func:`make_outputs`), writes its files into the run's staging folder
and sends the KPIs back; the simulating process writes them into the store and puts the
outputs in place at once (:class:`linesim.record.store.OutputStage`).  The figures are those
the simulating process would compute from the same store: the same functions over the same
rows (the held tables, ``panels`` and ``sides``, are handed over as they are).  With a
report, the worker starts the report's PNG process (:class:`linesim.report.PngJob`) as soon as
it starts itself, so that matplotlib's imports (some 1 s) overlap the simulation too, and hands
it the figures' inputs when the report's tables are read.

If the worker cannot start, dies or fails, the simulating process makes the outputs itself
(:func:`make_outputs` in-process, where a real error is raised as itself).  A run shorter
than :data:`WORKER_HOURS` makes them in-process too: its tables are small, and an interpreter
more is not worth starting.
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any
from urllib.parse import quote

__all__ = ["WORKER_HOURS", "WORKER_PANELS", "OutputsWorker", "make_outputs"]

#: Runs of at least this simulated horizon [h] make their outputs in a worker process (and
#: runs bounded by a number of panels, of at least :data:`WORKER_PANELS`).
WORKER_HOURS = 2.0
WORKER_PANELS = 500
#: The worker's program: :func:`main` with ``argv[1]`` first on the path.
_WORKER = ("import sys; sys.path.insert(0, sys.argv[1]); "
           "from linesim.record.outputs import main; raise SystemExit(main(sys.argv[2:]))")


def make_outputs(store: str | os.PathLike | Any, held: Mapping[str, Any], folder: str | Path, *,
                 end: float, warmup: float, run: Mapping[str, Any], meta: Mapping[str, Any],
                 report: bool, pngs: Any = None) -> dict[str, Any]:
    """The KPIs of a run and its output files in ``folder`` (its staging folder).

    ``store``: the results store's file with every table but the KPIs and the run metadata
    committed (or a :class:`~linesim.record.source.TableSource` over it); ``held``: the
    tables the run held in memory that the outputs read; ``run``: the run statistics that
    follow the KPIs (``wall_seconds`` until the KPIs are asked for, to which their
    computation is added); ``meta``: the run metadata the report shows; ``pngs``: the
    :class:`~linesim.report.PngJob` started earlier for ``folder/report`` (or None: the
    report starts its own, :func:`linesim.report.start_pngs`).  Returns
    ``{"kpis": ..., "files": {key: path}}`` (the keys of :attr:`linesim.RunResult.files`)."""
    import sqlite3

    from linesim.record.kpi import compute_kpis
    from linesim.record.memory import arrow_system_pool
    from linesim.record.source import StoreSource

    folder = Path(folder)
    con = None
    if isinstance(store, str | os.PathLike):
        con = sqlite3.connect(f"file:{quote(str(Path(store).resolve()))}?mode=ro", uri=True)
        source = StoreSource(con, held)
    else:
        source = store
    try:
        with arrow_system_pool():
            t = time.perf_counter()
            kpis = compute_kpis(source, end=end, warmup=warmup)
            for key, value in run.items():
                kpis[key] = value + time.perf_counter() - t if key == "wall_seconds" else value
            return {"kpis": kpis, "files": _files(source, folder, kpis, meta, report, pngs)}
    finally:
        if con is not None:
            con.close()


def _files(source: Any, folder: Path, kpis: dict[str, Any], meta: Mapping[str, Any],
           report: bool, pngs: Any = None) -> dict[str, Path]:
    """The Parquet files, ``kpis.json`` and the report (its PNGs drawn in a worker process of
    their own while the Parquet files are written: ``pngs``'s, if it was started earlier)."""
    import json

    from linesim.record.store import atomic_open, export_parquet

    files: dict[str, Path] = {}
    drawn = None
    if report:
        from linesim.report import report_tables, start_pngs

        drawn = report_tables(source, kpis)
        pngs = start_pngs(folder, drawn, kpis, meta, job=pngs)
    elif pngs is not None:
        pngs.close()
        pngs = None
    try:
        for p in export_parquet(source, folder / "parquet"):
            files[p.stem + ".parquet"] = p
        with atomic_open(folder / "kpis.json") as f:
            f.write(json.dumps(kpis, indent=2, default=float))
        files["kpis"] = folder / "kpis.json"
    except BaseException:
        if pngs is not None:
            pngs.close()
        raise
    if report:
        from linesim.report import write_report

        files["report"] = write_report(folder, drawn, kpis, meta, pngs=pngs)
    return files


class OutputsWorker:
    """The worker process that makes a run's outputs (module docstring); started at once,
    it imports what the outputs need and waits for :meth:`make`.  ``folder``: the run's
    staging folder, into which the outputs will go; with a report, the worker starts the
    report's PNG process for it at once (without a folder, when the tables are read)."""

    def __init__(self, report: bool, folder: str | Path | None = None) -> None:
        root = str(Path(__file__).resolve().parents[2])  # this very linesim, first on its path
        self.error = ""  # the worker's standard error, if it failed
        args = ["report" if report else "no-report"]
        if report and folder is not None:
            args.append(str(folder))
        try:
            self._proc: subprocess.Popen | None = subprocess.Popen(
                [sys.executable, "-c", _WORKER, root, *args],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        except OSError as exc:
            self._proc = None
            self.error = str(exc)

    def make(self, store: str | os.PathLike, held: Mapping[str, Any], folder: str | Path,
             **kw: Any) -> dict[str, Any] | None:
        """:func:`make_outputs` in the worker: its answer, or None if the worker is not
        there or failed (:attr:`error` says why; the caller then makes them itself)."""
        proc, self._proc = self._proc, None
        if proc is None:
            return None
        task = dict(store=str(store), held=dict(held), folder=str(folder), **kw)
        try:
            out, err = proc.communicate(pickle.dumps(task, protocol=pickle.HIGHEST_PROTOCOL))
        except BaseException:
            _stop(proc)
            raise
        if proc.returncode != 0:
            self.error = err.decode(errors="replace")
            return None
        try:
            answer = pickle.loads(out)
        except (pickle.UnpicklingError, EOFError, ValueError) as exc:
            self.error = f"unreadable answer ({exc})"
            return None
        answer["files"] = {k: Path(p) for k, p in answer["files"].items()}
        return answer

    def close(self) -> None:
        """Stop the worker if it was not used."""
        proc, self._proc = self._proc, None
        if proc is not None:
            _stop(proc)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.kill()
    proc.communicate()


def main(argv: list[str] | None = None) -> int:
    """The worker: the task (pickled :func:`make_outputs` arguments) on standard input, the
    answer pickled on standard output.  It dies with the process that started it.  ``argv``:
    ``report`` or ``no-report``, then the staging folder for which the report's PNG process
    starts at once (:class:`OutputsWorker`)."""
    from linesim._process import die_with_parent

    args = sys.argv[1:] if argv is None else list(argv)
    die_with_parent(os.getppid())
    pngs = None
    if args[:1] == ["report"] and len(args) > 1:  # matplotlib imported there meanwhile
        from linesim.report import PngJob

        pngs = PngJob(Path(args[1]) / "report")
    try:
        return _serve(args, pngs)
    finally:
        if pngs is not None:
            pngs.close()  # (nothing left to stop once the PNGs are drawn)


def _serve(args: list[str], pngs: Any) -> int:
    """The worker's imports, then its task (:func:`main`)."""
    # what the outputs need, imported while the plant runs
    import pyarrow.parquet  # noqa: F401

    import linesim.record.kpi  # noqa: F401
    import linesim.record.source  # noqa: F401
    import linesim.record.store  # noqa: F401

    if "report" in args:
        import plotly.offline  # noqa: F401

        import linesim.report.data  # noqa: F401
        import linesim.report.interactive  # noqa: F401
    try:  # (one pickle, read to its end: the processes a run forks after this worker was
        # started hold the other end of this pipe too, so its end of file may never come)
        task = pickle.load(sys.stdin.buffer)
    except EOFError:  # the run ended without asking (an error, Ctrl-C)
        return 0
    answer = make_outputs(task.pop("store"), task.pop("held"), task.pop("folder"), pngs=pngs,
                          **task)
    answer["files"] = {k: str(p) for k, p in answer["files"].items()}
    sys.stdout.buffer.write(pickle.dumps(answer, protocol=pickle.HIGHEST_PROTOCOL))
    sys.stdout.buffer.flush()
    return 0
