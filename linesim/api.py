"""``linesim.run``: simulate a plant layout and write its results (the product's main job).

The run: load and validate the layout, make the panels (synthetic, seeded, or from a file),
compute every side's program (cached, in worker processes, ahead of the clock), simulate,
then write the results store (SQLite), a Parquet export of the event and state tables,
the KPI summary as JSON, and the report.  Nothing is written before the layout is valid;
an interrupted run (Ctrl-C) stops cleanly and keeps what it simulated.
"""

from __future__ import annotations

import builtins
import difflib
import json
import math
import os
import platform
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from linesim import __version__
from linesim.config import RobotScenario, apply_overrides, load_model
from linesim.config.control import FIDELITIES
from linesim.config.plant import PlantLayout

DEFAULT_LAYOUT = "envisaged.yaml"


def shipped_layouts() -> dict[str, Path]:
    """The layouts shipped with linesim, by file name."""
    folder = resources.files("linesim") / "layouts"
    return {p.name: Path(str(p)) for p in folder.iterdir() if p.name.endswith(".yaml")}


def resolve_layout(config: str | os.PathLike | PlantLayout | RobotScenario | None
                   ) -> tuple[PlantLayout | RobotScenario, str]:
    """A validated layout from a path, a shipped layout name, or a loaded layout.

    A file with ``kind: robot`` is a single-robot scenario (e.g. ``fig5_3.yaml``), any
    other a plant layout.
    """
    if isinstance(config, PlantLayout | RobotScenario):
        return config, "<layout>"
    if config is None:
        config = DEFAULT_LAYOUT
    path = Path(config)
    if not path.exists():
        shipped = shipped_layouts()
        if path.name in shipped and len(path.parts) == 1:
            path = shipped[path.name]
        elif f"{path.name}.yaml" in shipped and len(path.parts) == 1:
            path = shipped[f"{path.name}.yaml"]
        else:
            from linesim.config import ConfigError

            names = sorted(n.removesuffix(".yaml") for n in shipped)
            near = difflib.get_close_matches(path.stem, names, n=1)
            raise ConfigError(f"{config}: no such layout file, nor a shipped layout (shipped: "
                              f"{', '.join(names)})"
                              + (f"; did you mean {near[0]!r}?" if near else ""))
    kind = _peek_kind(path)
    model = RobotScenario if kind == "robot" else PlantLayout
    return load_model(path, model), str(path)


def _peek_kind(path: Path) -> str | None:
    from linesim.config import ConfigError
    from linesim.config.loader import parse_yaml, read_yaml_text

    try:
        data, _ = parse_yaml(read_yaml_text(path), name=str(path))
    except ConfigError:
        return None  # load_model reports the problem with the file's name
    return data.get("kind") if isinstance(data, dict) else None


def show(config: str | os.PathLike | PlantLayout | RobotScenario | None = None, *,
         set: Mapping[str, Any] | None = None) -> str:
    """The resolved layout as YAML: every key with its value, defaults filled in, after
    ``set``; running the text as a layout gives the same results as running ``config``.

    A relative panel file (``source.path``) is written as the absolute path it resolves to,
    so that the text runs from anywhere."""
    layout, source = resolve_layout(config)
    layout = apply_overrides(layout, dict(set or {}))
    data = layout.model_dump(mode="json")
    src = data.get("source") if isinstance(layout, PlantLayout) else None
    if src and src.get("kind") == "file" and src.get("path") and source != "<layout>":
        p = Path(src["path"])
        if not p.is_absolute() and (Path(source).parent / p).exists():
            src["path"] = str((Path(source).parent / p).resolve())
    head = [f"# yaml-language-server: $schema={schema_path().as_uri()}",
            f"# The resolved layout of {source}"]
    head += [f"#   --set {k}={json.dumps(v)}" for k, v in (set or {}).items()]
    head += ["# with every key and default (linesim show); running it gives the same results."]
    return "\n".join(head) + "\n" + yaml.dump(data, Dumper=_LayoutDumper, sort_keys=False,
                                              allow_unicode=True, width=100)


class _LayoutDumper(yaml.SafeDumper):
    """Sections in block style, lists of plain values on one line (``[1.015, 1.515]``),
    list entries indented under their key."""

    def increase_indent(self, flow: bool = False, indentless: bool = False) -> None:
        return super().increase_indent(flow, False)


def _represent_list(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    flat = all(not isinstance(x, dict | list) for x in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flat)


_LayoutDumper.add_representer(list, _represent_list)


def schema_path() -> Path:
    """The layouts' JSON Schema shipped with linesim (``linesim schema`` prints it)."""
    return Path(str(resources.files("linesim") / "layouts" / "layout.schema.json"))


@dataclass
class RunResult:
    """What a run produced: KPIs, tables (pandas), the output folder and its files."""

    kpis: dict[str, Any]
    #: every table of the run; with an output folder, those that grow with the horizon are
    #: read from its results store when first asked for
    tables: Mapping[str, pd.DataFrame]
    layout: PlantLayout
    out: Path | None = None
    files: dict[str, Path] = field(default_factory=dict)
    interrupted: bool = False


def panel_file(layout: PlantLayout, base: Path | None = None) -> Path:
    """The panel file of a ``source: {kind: file}`` layout: ``source.path``, relative to the
    layout file's folder ``base`` when the file is there, else to the current folder."""
    path = Path(layout.source.path)  # type: ignore[arg-type]
    if not path.is_absolute() and base is not None and (base / path).exists():
        path = base / path
    return path


def make_panels(layout: PlantLayout, n: int, seed: int, base: Path | None = None, *,
                index: Path | None = None):
    """The panel stock of the inbound storage (:mod:`linesim.panels.stock`): synthetic
    (seeded; with an ``index`` folder, panels generated once are read back, not generated
    again) or read from the layout's file (a relative ``source.path`` is relative to the
    layout file's folder ``base``).

    A panel file must be JSON Lines (one panel per line) with at least one panel; a GeoJSON
    file holds one side's defects, not panels, and is an error naming ``source.path``.
    """
    from linesim.panels import PanelDataError, read_jsonl
    from linesim.panels.stock import GeneratedStock, ListStock

    src = layout.source
    if src.kind == "file":
        path = panel_file(layout, base)
        if path.suffix.lower() == ".geojson":
            raise PanelDataError(
                "source.path: a panel source is a JSON Lines file (.jsonl, one panel per "
                f"line: id, length, width, thickness, mass, outline, top, bottom); {path.name}"
                " is GeoJSON (one panel side's defects); linesim.panels.write_jsonl "
                "writes panels", file=path)
        panels = read_jsonl(path)
        if not panels:
            raise PanelDataError("source.path: the panel file holds no panels (empty or "
                                 "only blank lines)", file=path)
        return ListStock(panels)
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(2)[1])
    return GeneratedStock(n, rng, src.generator, index=index)


#: The most panels a run may make (synthetic stock).  A run keeps every scanned panel's
#: records in memory until it writes them (a few hundred kB per panel); an 8-hour shift of
#: the envisaged plant makes about 5,800.  Longer studies are replications.
MAX_PANELS_PER_RUN = 200_000


def _panel_count(layout: PlantLayout, hours: float | None, panels: int | None) -> int:
    from linesim.config import ConfigError

    src = layout.source
    if src.count is not None:
        n, why = src.count, f"source.count = {src.count:,}"
    elif panels is not None:
        n, why = panels, f"a horizon of {panels:,} panels"
    else:
        assert hours is not None
        # enough that the scanner never runs dry over the horizon
        per_hour = 3600.0 / layout.scanner.cycle
        if src.arrival == "rate":
            per_hour = min(per_hour, src.rate * 1.5)
        n = int(math.ceil(min(hours * per_hour, 1e18))) + 10
        why = (f"a horizon of {hours:g} h at {per_hour:g} panels per hour (scanner.cycle = "
               f"{layout.scanner.cycle:g} s" + (f", source.rate = {src.rate:g} /h)"
                                                 if src.arrival == "rate" else ")"))
    if n > MAX_PANELS_PER_RUN:
        raise ConfigError(f"{why} means {n:,} panels, more than the {MAX_PANELS_PER_RUN:,} a "
                          "run may make (it keeps every panel's records in memory); shorten "
                          "the horizon (horizon.hours, --hours) or split the run into "
                          "replications")
    return n


def run(
    config: str | os.PathLike | PlantLayout | None = None,
    *,
    hours: float | None = None,
    panels: int | None = None,
    seed: int | None = None,
    fidelity: str | None = None,
    warmup: float | None = None,
    out: str | os.PathLike | None = None,
    progress: bool | Callable[[str, float, float], None] = False,
    cache: str | os.PathLike | None | bool = True,
    report: bool = True,
    check: bool = False,
    replications: int = 1,
    set: Mapping[str, Any] | None = None,
) -> RunResult:
    """Simulate a plant layout.

    Parameters
    ----------
    config
        A layout file, a shipped layout name (``"envisaged"``, ``"prototype"``), or a
        loaded :class:`PlantLayout`; default: the shipped envisaged plant.
    set
        Parameters to change, by their dotted YAML paths: ``{"control.camera.delay": 0.2,
        "lines.0.robot.t_patch": 1.5}`` (:func:`linesim.config.apply_overrides`; a bad path
        or value raises :class:`~linesim.config.OverrideError` before anything is written).
    hours, panels
        The horizon: simulated hours, or stop after this many panels have left the plant.
        Default: the layout's horizon.
    seed, fidelity
        Override the layout's seed and positioning fidelity (kinematic | dynamic).
    warmup
        Override the warm-up [h] excluded from the KPIs.
    out
        Output folder for the results store, Parquet files, KPI JSON and report; nothing is
        written if None.
    progress
        True for a progress bar on stderr (simulated time and panels done), or a callback
        ``(phase, done, total, panels)``.
    cache
        Program cache: True for the default file (``$LINESIM_CACHE`` or
        ``~/.cache/linesim/programs.sqlite``), a path, or False/None for none.
    check
        Check conservation of panels at every transition (slower; tests use it).
    replications
        Run the layout this many times with independent seeds (``SeedSequence(seed)
        .spawn(replications)``), in parallel worker processes, and write one results folder:
        every table with a ``replication`` column, the mean KPIs with ``replications`` and
        ``intervals`` (95 % Student-t, by dotted KPI path); see
        :mod:`linesim.study.replicate`.  1 (the default) is a single run as it always was.
    """
    if replications != 1:
        return _run_replications(
            config, replications, hours=hours, panels=panels, seed=seed, fidelity=fidelity,
            warmup=warmup, out=out, progress=progress, cache=cache, report=report,
            check=check, set=set)
    return _run_single(config, hours=hours, panels=panels, seed=seed, fidelity=fidelity,
                       warmup=warmup, out=out, progress=progress, cache=cache, report=report,
                       check=check, set=set)


def _run_single(config, *, hours, panels, seed, fidelity, warmup, out, progress, cache,
                report, check, set, replica_repository: Path | None = None) -> RunResult:
    """:func:`run` without replications.  ``replica_repository``: where a replication
    (which has no output folder) writes its knowledge repository; None keeps it in memory
    (a run with ``out`` writes it into its output folder)."""
    from linesim.plant.programs import ProgramCache, ProgramProvider, default_cache_path

    t_wall = time.perf_counter()
    layout, source = resolve_layout(config)
    layout = apply_overrides(layout, dict(set or {}))
    if isinstance(layout, RobotScenario):
        return _run_robot_scenario(layout, source, seed=seed, fidelity=fidelity, out=out,
                                   report=report, t_wall=t_wall)
    # the keyword arguments are overrides too, after ``set``
    updates: dict[str, Any] = {}
    if seed is not None:
        updates["seed"] = seed
    if fidelity is not None:
        updates["fidelity"] = fidelity
    if hours is not None or panels is not None:
        updates.update({"horizon.hours": hours, "horizon.panels": panels})
    if warmup is not None:
        updates["horizon.warmup"] = warmup
    layout = apply_overrides(layout, updates)
    hz = layout.horizon
    if hz.hours is not None and hz.warmup >= hz.hours:
        raise ValueError(f"the warm-up ({hz.warmup} h) must be shorter than the horizon "
                         f"({hz.hours} h): no time would be left for the KPIs")
    report_cb = _progress(progress)
    repo_name = _repository_name(layout)

    stage = None if out is None else _open_stage(out)  # every file goes through it
    plist = cache_obj = provider = None
    try:
        n = _panel_count(layout, hz.hours, hz.panels)
        base = Path(source).parent if source != "<layout>" else None
        cache_path = (default_cache_path() if cache is True else Path(cache)) if cache else None
        # the panel stock's index lives beside the program cache (both are keyed by content)
        plist = make_panels(layout, n, layout.seed, base,
                            index=None if cache_path is None else cache_path.parent / "panels")
        # drawn by the plant as panels arrive (corrupt_share); ``set`` is the argument here
        corrupt: set[str] = builtins.set()
        sides = sorted({st.side for ln in layout.lines for st in ln.stations
                        if getattr(st, "kind", "") == "robot"})
        if cache_path is not None:
            cache_obj = ProgramCache(cache_path)
        provider = ProgramProvider(plist, sides, layout.program_config(), cache=cache_obj,
                                   workers=layout.repository.workers)
        repo_path = (replica_repository if stage is None
                     else None if repo_name is None else stage.file(repo_name))
        return _simulate(layout, plist, provider, corrupt, stage, repo_path, check, report_cb,
                         source, report, t_wall)
    finally:
        if provider is not None:
            provider.close()
        if plist is not None:
            plist.close()
        if cache_obj is not None:
            cache_obj.close()
        if stage is not None:
            stage.discard()  # what was not committed (an error, Ctrl-C while writing)


def _repository_name(layout) -> str | None:
    """The repository's file name in the output folder (``repository.path``: a file name,
    confined to the folder), or None for a repository in memory."""
    from linesim.record.store import REPOSITORY_FILE, RUN_OUTPUTS, StoreError, entry_name

    rep = getattr(layout, "repository", None)
    if rep is None or rep.in_memory:
        return None
    name = entry_name(rep.path or REPOSITORY_FILE, "repository.path")
    if name != REPOSITORY_FILE and name in RUN_OUTPUTS:
        raise StoreError(f"repository.path {name!r}: the run writes a file of that name "
                         "itself; choose another name")
    return name


def _open_stage(out):
    """The run's staging folder in ``out`` (checked before any work: a file, a folder under
    a file, an unwritable folder are errors naming it)."""
    from linesim.record.store import OutputStage

    return OutputStage(out)


def _simulate(layout, plist, provider, corrupt, stage, repo_path, check, report_cb, source,
              report, t_wall) -> RunResult:
    from linesim.record.memory import arrow_system_pool
    from linesim.record.store import RESULTS_FILE, ResultsWriter

    # the results store is written while the run goes on: the state, signal, event, motion,
    # positioning and patch records stream to it in chunks, and the KPIs, the Parquet files
    # and the report read them back a part at a time (memory does not grow with the horizon;
    # what each step frees goes back to the system: linesim.record.memory)
    writer = None if stage is None else ResultsWriter(stage.file(RESULTS_FILE))
    worker = None
    if writer is not None and _long_run(layout.horizon):  # (linesim.record.outputs)
        from linesim.record.outputs import OutputsWorker

        worker = OutputsWorker(report, stage.path)
    try:
        with arrow_system_pool():
            return _simulate_into(layout, plist, provider, corrupt, stage, repo_path, check,
                                  report_cb, source, report, t_wall, writer, worker)
    finally:
        if worker is not None:
            worker.close()
        if writer is not None:
            writer.abort()  # unless finished


def _long_run(horizon) -> bool:
    """Whether a run makes its outputs in a worker process of their own (a horizon of at
    least :data:`linesim.record.outputs.WORKER_HOURS`, or as many panels as it takes)."""
    from linesim.record.outputs import WORKER_HOURS, WORKER_PANELS

    if horizon.hours is not None:
        return horizon.hours >= WORKER_HOURS
    return horizon.panels is not None and horizon.panels >= WORKER_PANELS


def _simulate_into(layout, plist, provider, corrupt, stage, repo_path, check, report_cb,
                   source, report, t_wall, writer, worker=None) -> RunResult:
    from linesim.plant.plant import Plant
    from linesim.plant.repository import KnowledgeRepository
    from linesim.record import EventLog, compute_kpis
    from linesim.record.scanned import ScannedTables

    hz = layout.horizon
    repository = KnowledgeRepository(repo_path, None, layout.repository)
    plant = Plant(layout, plist, provider, repository=repository, check=check,
                  corrupt=corrupt, log=EventLog(sink=writer))
    # the scanned panels' defects and programs, written to the store as they are scanned
    scanned = ScannedTables(writer, plant.states)
    provider.on_handed = scanned.handed
    until = None if hz.hours is None else hz.hours * 3600.0
    if until is not None and hasattr(provider, "reach_until"):  # no programs past the horizon
        provider.reach_until(lambda: plant.env.now, until, layout.scanner.cycle)
    interrupted = False
    try:
        plant.run(until=until, panels=hz.panels,
                  progress=(lambda t, k: report_cb("simulate", t, until or 0.0, k))
                  if report_cb else None)
    except KeyboardInterrupt:
        interrupted = True
        plant.end = plant.env.now
    plant.collect(interrupted=interrupted)
    repository.close()
    # with a results store, the tables that grow with the horizon are in it, not here
    tables = plant.log.frames(streamed=writer is None)
    provider.on_handed = None
    tables.update(scanned.close())  # (without a store: the defects and programs tables)
    run = {"simulated_seconds": plant.end, "wall_seconds": time.perf_counter() - t_wall,
           "events": plant.env.processed,  # SimPy events processed (a run statistic)
           "interrupted": interrupted, "program_cache_hits": provider.hits,
           "programs_computed": provider.computed}
    if writer is not None:  # (an output folder) the KPIs and the outputs from the store
        return _outputs_of_store(writer, tables, stage, layout, source, report, repo_path,
                                 run, t_wall, end=plant.end, warmup=hz.warmup * 3600.0,
                                 worker=worker)
    kpis = compute_kpis(tables, end=plant.end, warmup=hz.warmup * 3600.0)
    kpis.update(run)
    kpis["wall_seconds"] = time.perf_counter() - t_wall
    return RunResult(kpis, tables, layout, interrupted=interrupted)


def _run_meta(layout, source, seed, fidelity, status: str) -> dict[str, Any]:
    """The run metadata of the results store's ``run`` table (and the report's)."""
    return {"layout": layout.model_dump(mode="json"), "source": source, "seed": seed,
            "fidelity": fidelity, "version": __version__,
            "python": platform.python_version(), "status": status}


def _outputs_of_store(writer, tables, stage, layout, source, report, repo_path, run, t_wall, *,
                      end, warmup, worker) -> RunResult:
    """The KPIs and the outputs of a run that streamed its records to the results store
    ``writer``: its held ``tables`` go in, then the KPIs, the Parquet files, ``kpis.json``
    and the report are made from it a part at a time, by the outputs' worker process if the
    run has one (:mod:`linesim.record.outputs`: the working memory of reading the store is
    not added to the simulating process's), else here; the store is completed with the
    KPIs and everything is put in place at once."""
    from linesim.record.log import STREAMED
    from linesim.record.outputs import make_outputs
    from linesim.record.scanned import read_scanned
    from linesim.record.store import RUN_OUTPUTS, StoreTables

    interrupted = run["interrupted"]
    meta = _run_meta(layout, source, layout.seed, layout.fidelity,
                     "interrupted" if interrupted else "complete")
    for name, df in tables.items():
        if name not in STREAMED:
            writer.append_frame(name, df)
    # (the outputs read the held panels and sides; the defects and programs are in the store)
    held = dict(tables)
    kw = dict(end=end, warmup=warmup, meta=meta, report=report,
              run={**run, "wall_seconds": time.perf_counter() - t_wall})
    made = None if worker is None else worker.make(writer.commit_rows(), held, stage.path,
                                                   **kw)
    if made is None:  # no worker, or it failed: here (a real error is raised as itself)
        made = make_outputs(writer.source(tables), held, stage.path, **kw)
    kpis = made["kpis"]
    files = {"store": writer.finish(kpis, meta), **made["files"]}  # (the store named first)
    if repo_path is not None:
        files["repository"] = repo_path
    stage.commit(replaces=RUN_OUTPUTS)
    result = RunResult(kpis, tables, layout, stage.out, interrupted=interrupted)
    result.files.update({k: stage.out / p.relative_to(stage.path) for k, p in files.items()})
    # the streamed tables, the defects and the programs read from the store when asked for
    result.tables = StoreTables(result.files["store"], tables, STREAMED,
                                {name: read_scanned for name in ("defects", "programs")})
    return result


def _write_outputs(result: RunResult, stage, layout, source, seed, fidelity, report, *,
                   repo_path, status: str = "complete") -> None:
    """Write the outputs of a run that held its tables in memory (a single-robot scenario,
    replications) into the run's stage, then move them into the output folder at once
    (:class:`linesim.record.store.OutputStage`)."""
    from linesim.record.store import (
        RESULTS_FILE,
        RUN_OUTPUTS,
        atomic_open,
        export_parquet,
        write_store,
    )

    tables, kpis = result.tables, result.kpis
    meta = _run_meta(layout, source, seed, fidelity, status)
    files = {}
    pngs = None
    if report:  # the report's PNGs are drawn in a worker process while the store is written
        from linesim.report import start_pngs

        pngs = start_pngs(stage.path, tables, kpis, meta)
    try:
        files["store"] = write_store(stage.file(RESULTS_FILE), tables, kpis, meta)
        for p in export_parquet(tables, stage.file("parquet")):
            files[p.stem + ".parquet"] = p
        with atomic_open(stage.file("kpis.json")) as f:
            f.write(json.dumps(kpis, indent=2, default=float))
    except BaseException:
        if pngs is not None:
            pngs.close()
        raise
    files["kpis"] = stage.file("kpis.json")
    if repo_path is not None:
        files["repository"] = repo_path
    if report:
        from linesim.report import write_report

        files["report"] = write_report(stage.path, tables, kpis, meta, pngs=pngs)
    stage.commit(replaces=RUN_OUTPUTS)
    result.files.update({k: stage.out / p.relative_to(stage.path) for k, p in files.items()})


def _progress(progress) -> Callable[[str, float, float], None] | None:
    if not progress:
        return None
    if callable(progress):
        return progress
    from tqdm import tqdm

    bars: dict[str, Any] = {}

    def cb(phase: str, done: float, total: float, panels: int | None = None) -> None:
        bar = bars.get(phase)
        if bar is None:
            bar = bars[phase] = tqdm(total=total or None, desc="simulating", unit="sim-s",
                                     dynamic_ncols=True, leave=True,
                                     bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} sim-s "
                                                "[{elapsed}<{remaining}{postfix}]")
        bar.n = done
        if panels is not None:
            bar.set_postfix_str(f"{panels} panels done", refresh=False)
        bar.refresh()
        if total and done >= total:
            bar.close()

    return cb


def _run_robot_scenario(scenario: RobotScenario, source: str, *, seed, fidelity, out, report,
                        t_wall) -> RunResult:
    """``linesim run`` on a single-robot scenario: the same artefacts as a plant run."""
    if fidelity is not None and fidelity not in FIDELITIES:
        raise ValueError(f"fidelity must be one of {', '.join(FIDELITIES)}, got {fidelity!r}")
    stage = None if out is None else _open_stage(out)
    try:
        return _robot_scenario(scenario, source, stage, seed=seed, fidelity=fidelity,
                               report=report, t_wall=t_wall)
    finally:
        if stage is not None:
            stage.discard()


def _robot_scenario(scenario, source, stage, *, seed, fidelity, report, t_wall) -> RunResult:
    from linesim.plant import run_robot_scenario
    from linesim.plant.trace import sensor_signals
    from linesim.record import compute_kpis

    robot_run = run_robot_scenario(scenario, fidelity=fidelity, seed=seed)
    tables = robot_run.frames()
    sides = tables["sides"]
    by_id = {p.id: p for p in scenario.panels}
    tables["panels"] = pd.DataFrame({
        "panel": sides["panel"], "length": sides["length"], "width": sides["width"],
        "thickness": np.nan, "mass": sides["mass"], "area": sides["length"] * sides["width"],
        "defects_top": 0, "defects_bottom": 0,
        "patches_top": [len(by_id[p].patches) if by_id[p].side == "top" else 0
                        for p in sides["panel"]],
        "patches_bottom": [len(by_id[p].patches) if by_id[p].side == "bottom" else 0
                           for p in sides["panel"]],
        "scanned": sides["arrived"], "finished": sides["left"], "fate": "outbound",
        "reason": None, "line": "robot"})
    tables.update(sensor_signals(tables, cfg=scenario.robot, limits=scenario.limits,
                                 camera=scenario.control.camera))
    kpis = compute_kpis(tables, end=robot_run.end, warmup=0.0)
    kpis["simulated_seconds"] = robot_run.end
    kpis["wall_seconds"] = time.perf_counter() - t_wall
    kpis["events"] = robot_run.robot.env.processed
    kpis["interrupted"] = False
    result = RunResult(kpis, tables, scenario, None if stage is None else stage.out)
    if stage is not None:
        _write_outputs(result, stage, scenario, source,
                       seed if seed is not None else scenario.seed,
                       fidelity or scenario.fidelity, report, repo_path=None)
    return result


def _replication(config: PlantLayout, seed: int, kw: dict[str, Any],
                 repository: Path | None = None) -> RunResult:
    """One replication in a worker process: the results in memory; only its knowledge
    repository is written, to ``repository`` (a file of the run's stage; the replications'
    files are combined into the run's by ``_replicate``), if given."""
    return _run_single(config, seed=seed, out=None, report=False, progress=False, set=None,
                       replica_repository=repository, **kw)


def _run_replications(config, replications: int, *, hours, panels, seed, fidelity, warmup,
                      out, progress, cache, report, check, set) -> RunResult:
    """``run(..., replications=N)``: N runs in worker processes, combined into one result.

    The replications run in ``min(N, cores)`` processes; each computes its own programs in
    its own process (no pool inside a pool on the same cores).  Replications of a layout
    whose panels come from a file all have the same panels: their programs are computed
    once, by a run's pool in this process, before the replications start.
    """
    from linesim.study.design import replication_seeds

    t_wall = time.perf_counter()
    if not isinstance(replications, int) or isinstance(replications, bool) \
            or replications < 1:
        raise ValueError(f"replications must be a whole number >= 1, got {replications!r}")
    layout, source = resolve_layout(config)
    if isinstance(layout, RobotScenario):
        raise ValueError(f"{source}: replications need a plant layout; a single-robot "
                         "scenario runs its fixed panels once")
    layout = apply_overrides(layout, dict(set or {}))
    src = layout.source
    if src.kind == "file" and source != "<layout>" and not Path(src.path).is_absolute():
        # the workers get the layout, not its file: make the panel file's path absolute
        p = Path(source).parent / src.path
        if p.exists():
            layout = apply_overrides(layout, {"source.path": str(p.resolve())})
    seeds = replication_seeds(layout.seed if seed is None else seed, replications)
    stage = None if out is None else _open_stage(out)  # checked before any work
    try:
        return _replicate(layout, source, seeds, stage, hours=hours, panels=panels,
                          fidelity=fidelity, warmup=warmup, progress=progress, cache=cache,
                          report=report, check=check, t_wall=t_wall)
    finally:
        if stage is not None:
            stage.discard()


def _replicate(layout, source, seeds, stage, *, hours, panels, fidelity, warmup, progress,
               cache, report, check, t_wall) -> RunResult:
    from concurrent.futures import ProcessPoolExecutor, as_completed

    from linesim._process import die_with_parent
    from linesim.plant.programs import default_cache_path
    from linesim.study.replicate import combine_kpis, combine_tables

    replications, src = len(seeds), layout.source
    n_proc = max(1, min(replications, os.cpu_count() or 1))
    if n_proc > 1:
        layout = apply_overrides(layout, {"repository.workers": 1})
    cache_arg: str | os.PathLike | None | bool = cache
    if cache is True:
        cache_arg = str(default_cache_path())
    kw = {"hours": hours, "panels": panels, "fidelity": fidelity, "warmup": warmup,
          "cache": cache_arg, "check": check}
    if src.kind != "file":
        # the replications' records are all held at once: their panels count together
        given = hours is not None or panels is not None
        per_run = _panel_count(layout, hours if given else layout.horizon.hours,
                               panels if given else layout.horizon.panels)
        if per_run * replications > MAX_PANELS_PER_RUN:
            from linesim.config import ConfigError

            raise ConfigError(
                f"{replications} replications of {per_run:,} panels are {per_run * replications:,}"
                f" panels, more than the {MAX_PANELS_PER_RUN:,} a run may make (it holds every "
                "replication's records at once); use fewer replications (--replications) or "
                "a shorter horizon, or a study (linesim sweep), which keeps only each run's KPIs")
    if src.kind == "file" and cache_arg:
        # same panels in every replication: fill the cache once with this process's pool
        from linesim.plant.programs import ProgramCache, ProgramProvider

        n = _panel_count(layout, layout.horizon.hours if hours is None else hours,
                         layout.horizon.panels if panels is None else panels)
        plist = make_panels(layout, n, layout.seed)
        sides = sorted({st.side for ln in layout.lines for st in ln.stations
                        if getattr(st, "kind", "") == "robot"})
        pc = ProgramCache(cache_arg)
        prov = ProgramProvider(plist, sides, layout.program_config(), cache=pc, workers=0)
        try:
            for p in plist:
                prov.get(p.id)
        finally:
            prov.close()
            pc.close()
    bar = None
    if progress is True:
        from tqdm import tqdm

        bar = tqdm(total=replications, desc="replications", unit="run", dynamic_ncols=True)
    results: list[RunResult | None] = [None] * replications
    # each replication writes its knowledge repository to a file of its own in the stage;
    # they become one, with a replication column, below
    repo_name = None if stage is None else _repository_name(layout)
    repos: list[Path | None] = [None] * replications
    if repo_name is not None:
        repos = [stage.file(f".repository-{i}.sqlite") for i in range(replications)]
    pool = (ProcessPoolExecutor(max_workers=n_proc, initializer=die_with_parent,
                                initargs=(os.getpid(),)) if n_proc > 1 else None)
    interrupted = False
    try:
        if pool is None:
            for i, s in enumerate(seeds):
                results[i] = _replication(layout, s, kw, repos[i])
                if bar is not None:
                    bar.update(1)
        else:
            futs = {pool.submit(_replication, layout, s, kw, repos[i]): i
                    for i, s in enumerate(seeds)}
            for fut in as_completed(futs):
                results[futs[fut]] = fut.result()
                if bar is not None:
                    bar.update(1)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if pool is not None:
            pool.shutdown(wait=not interrupted, cancel_futures=True)
        if bar is not None:
            bar.close()
    done = [r for r in results if r is not None]
    if not done:
        raise KeyboardInterrupt
    kpis = combine_kpis([r.kpis for r in done])
    kpis["wall_seconds"] = time.perf_counter() - t_wall
    kpis["interrupted"] = interrupted or any(r.interrupted for r in done)
    kpis["seeds"] = [s for s, r in zip(seeds, results, strict=True) if r is not None]
    tables = combine_tables([r.tables for r in done])
    result = RunResult(kpis, tables, done[0].layout, None if stage is None else stage.out,
                       interrupted=kpis["interrupted"])
    if stage is not None:
        repo_path = None
        if repo_name is not None:
            from linesim.study.replicate import combine_repositories

            try:
                repo_path = combine_repositories(
                    [f for f, r in zip(repos, results, strict=True) if r is not None and f],
                    stage.file(repo_name))
            finally:
                for f in repos:
                    if f is not None:
                        f.unlink(missing_ok=True)
        base = done[0].layout
        _write_outputs(result, stage, base, source, list(kpis["seeds"]), base.fidelity,
                       report, repo_path=repo_path,
                       status="interrupted" if kpis["interrupted"] else "complete")
    return result
