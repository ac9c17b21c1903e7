"""From a study file to the list of runs: scenarios, resolved layouts and seeds.

Everything is checked here, before a single run starts: the study file (pydantic, errors
with file, YAML path and line), that every factor path exists in the layout schema, and
that every scenario's resolved layout is a valid :class:`~linesim.config.plant.PlantLayout`.

Random streams: ``numpy.random.SeedSequence(study.seed).spawn(replications)``
gives one independent, reproducible stream per replication; its first 63-bit word is the
integer seed handed to :func:`linesim.run`.  Every scenario uses the same seeds, replication
by replication (common random numbers), so scenario differences are paired and not noise:
the same seed makes the same panels and the same random faults.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from linesim.config import (
    ConfigError,
    OverrideError,
    apply_overrides,
    check_path,
    get_path,
    load_model,
)
from linesim.config.keys import format_path
from linesim.config.loader import parse_yaml, read_yaml_text
from linesim.config.plant import PlantLayout
from linesim.config.study import StudyConfig

#: The most scenarios of one study, and runs (scenarios x replications): every scenario's
#: layout is resolved and validated before the first run, and every run is a row of the
#: study store.  The shipped studies have 4 - 16 scenarios.
MAX_SCENARIOS = 10_000
MAX_RUNS = 100_000


@dataclass(frozen=True)
class Scenario:
    """A scenario of a study: its name and the layout parameters it sets."""

    name: str
    set: dict[str, Any]
    layout: PlantLayout
    factors: dict[str, Any]  # resolved value of every factor of the study


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: a scenario's layout, one replication's seed, the horizon."""

    scenario: str
    replication: int
    seed: int
    layout: dict[str, Any]  # the scenario's resolved layout (model_dump, JSON-safe)
    hours: float
    warmup: float
    kpis: tuple[str, ...]
    factors: dict[str, Any] = field(default_factory=dict)

    @property
    def key(self) -> str:
        """Hash of everything the run's result depends on (to resume only identical runs)."""
        payload = json.dumps({"layout": self.layout, "seed": self.seed, "hours": self.hours,
                              "warmup": self.warmup}, sort_keys=True, default=str)
        return hashlib.sha256(payload.encode()).hexdigest()[:32]


@dataclass(frozen=True)
class Study:
    """A loaded, checked study: its config, base layout, scenarios and seeds."""

    config: StudyConfig
    source: str  # the study file (for messages)
    base: PlantLayout
    base_source: str
    scenarios: tuple[Scenario, ...]
    seeds: tuple[int, ...]

    @property
    def name(self) -> str:
        return self.config.name

    @property
    def factor_paths(self) -> list[str]:
        """Every layout path some scenario sets (the columns of the factor plots)."""
        paths: list[str] = []
        for sc in self.scenarios:
            for p in sc.set:
                if p not in paths:
                    paths.append(p)
        return paths

    @property
    def baseline(self) -> str:
        return self.config.baseline or self.scenarios[0].name

    @property
    def rank_by(self) -> str:
        return self.config.rank_by or self.config.kpis[0]

    def runs(self) -> list[RunSpec]:
        """Every run: scenarios in study order, replications 0..R-1 within each."""
        cfg = self.config
        return [RunSpec(sc.name, r, seed, sc.layout.model_dump(mode="json"), cfg.horizon,
                        cfg.warmup, tuple(cfg.kpis), dict(sc.factors))
                for sc in self.scenarios for r, seed in enumerate(self.seeds)]


def replication_seeds(seed: int, replications: int) -> tuple[int, ...]:
    """One independent integer seed per replication (SeedSequence spawning)."""
    children = np.random.SeedSequence(seed).spawn(replications)
    # 63 bits: a non-negative int64, valid as a layout seed (ge=0) and in SQLite.
    return tuple(int(c.generate_state(1, np.uint64)[0] >> np.uint64(1)) for c in children)


def load_study(path: str | os.PathLike, set: Mapping[str, Any] | None = None) -> Study:
    """Load and check a study file; raise :class:`ConfigError` naming file, path and line.

    ``set`` (``linesim sweep --set``) adds layout parameters applied to every scenario,
    after the study's own ``set``.
    """
    from linesim.api import _panel_count, panel_file, resolve_layout

    path = Path(path)
    cfg = load_model(path, StudyConfig)
    extra = dict(set or {})
    _, lines = parse_yaml(read_yaml_text(path), name=str(path))
    name = str(path)

    def where(*loc: Any) -> str:
        for k in range(len(loc), -1, -1):
            if tuple(loc[:k]) in lines:
                return f"{name}:{lines[tuple(loc[:k])]}"
        return name

    base_ref = cfg.base
    bpath = Path(base_ref)
    if not bpath.is_absolute() and (path.parent / bpath).exists():
        base_ref = str(path.parent / bpath)  # a layout beside the study file
    try:
        base, base_source = resolve_layout(base_ref)
    except ConfigError as exc:
        raise ConfigError(f"{where('base')}: base: the base layout {cfg.base!r} is invalid: "
                          f"{exc}") from None
    if not isinstance(base, PlantLayout):
        raise ConfigError(f"{where('base')}: base: {cfg.base!r} is a single-robot scenario "
                          "(kind: robot); a study needs a plant layout")

    # every path that is set somewhere, with the YAML location it came from
    specs: list[tuple[str, dict[str, Any], dict[str, tuple[Any, ...]]]] = []
    common = {**cfg.set, **extra}
    common_loc = {p: ("set", p) for p in cfg.set}
    common_loc.update({p: ("--set", p) for p in extra})
    f = cfg.factors
    if f.grid is not None:
        paths = list(f.grid)
        n_sc = math.prod(len(v) for v in f.grid.values())
        if n_sc > MAX_SCENARIOS or n_sc * cfg.replications > MAX_RUNS:
            sizes = " x ".join(str(len(v)) for v in f.grid.values())
            raise ConfigError(
                f"{where('factors', 'grid')}: factors.grid: {sizes} = {n_sc:,} scenarios x "
                f"{cfg.replications} replications = {n_sc * cfg.replications:,} runs; at most "
                f"{MAX_SCENARIOS:,} scenarios and {MAX_RUNS:,} runs per study (each scenario "
                "is a layout checked and kept in memory before the first run)")
        short = _short_names(paths)
        for combo in itertools.product(*(f.grid[p] for p in paths)):
            values = dict(zip(paths, combo, strict=True))
            sc_name = ", ".join(f"{short[p]}={_fmt(v)}" for p, v in values.items())
            locs = {p: ("factors", "grid", p, f.grid[p].index(v)) for p, v in values.items()}
            specs.append((sc_name, values, locs))
    else:
        assert f.scenarios is not None
        for i, sc in enumerate(f.scenarios):
            specs.append((sc.name, dict(sc.set),
                          {p: ("factors", "scenarios", i, "set", p) for p in sc.set}))
    for p, loc in [*common_loc.items(),
                   *((p, loc) for _, _, locs in specs for p, loc in locs.items())]:
        try:
            check_path(base, p)
        except OverrideError as exc:
            at = loc.index(p)
            place = "--set" if loc[0] == "--set" else (
                f"{where(*loc[:at + 1])}: {format_path(loc[:at])}")
            raise ConfigError(f"{place}: factor {p!r} is not a layout parameter: "
                              f"{exc.problem}") from None

    factor_paths: list[str] = []
    for _, values, _ in specs:
        factor_paths += [p for p in values if p not in factor_paths]
    scenarios = []
    for sc_name, values, locs in specs:
        try:
            layout = apply_overrides(base, {**common, **values})
        except OverrideError as exc:
            loc = locs.get(exc.path) or common_loc.get(exc.path)
            if loc is None:
                loc = next(iter(locs.values()), ("factors",))
            place = "--set" if loc[0] == "--set" else where(*loc)
            raise ConfigError(f"{place}: scenario {sc_name!r}: its layout is invalid at "
                              f"{exc.at}: {exc.problem}") from None
        try:
            _panel_count(layout, cfg.horizon, None)
        except ConfigError as exc:
            raise ConfigError(f"{where('horizon')}: scenario {sc_name!r}: {exc}") from None
        if layout.source.kind == "file" and not panel_file(layout).is_file():
            p = "source.path"
            loc = locs.get(p) or common_loc.get(p) or ("base",)
            raise ConfigError(f"{where(*loc)}: scenario {sc_name!r}: source.path "
                              f"{layout.source.path!r} is not a file (a run resolves it from "
                              f"the current folder, {Path.cwd()})")
        resolved = {p: get_path(layout, p) for p in factor_paths}
        scenarios.append(Scenario(sc_name, values, layout, resolved))

    names = [s.name for s in scenarios]
    if cfg.baseline is not None and cfg.baseline not in names:
        raise ConfigError(f"{where('baseline')}: baseline: {cfg.baseline!r} is not a scenario "
                          f"of the study; expected one of {names}")
    return Study(cfg, name, base, base_source, tuple(scenarios),
                 replication_seeds(cfg.seed, cfg.replications))


def _fmt(v: Any) -> str:
    if isinstance(v, dict | list):
        return json.dumps(v, separators=(",", ":"))
    return str(v)


def _short_names(paths: list[str]) -> dict[str, str]:
    """The shortest dotted suffix of each path that tells the paths apart."""
    out = {}
    for p in paths:
        parts = p.split(".")
        for k in range(1, len(parts) + 1):
            s = ".".join(parts[-k:])
            if not s.isdigit() and sum(q.endswith(s) and
                                       (q == s or q.endswith("." + s)) for q in paths) == 1:
                out[p] = s
                break
        else:
            out[p] = p
    return out


def kpi_value(kpis: dict[str, Any], path: str) -> float:
    """The KPI at a dotted path; keys holding dots (``line.robot1``) match longest first.

    A value that is missing in a run (None, e.g. a lead time when no panel left the plant)
    is NaN; a path that is not in the KPI dict raises :class:`KeyError` naming the keys
    there are at the level where it stops matching.
    """
    parts = path.split(".")
    cur: Any = kpis
    i = 0
    while i < len(parts):
        if cur is None:
            return float("nan")
        if not isinstance(cur, dict):
            raise KeyError(f"KPI {path!r}: {'.'.join(parts[:i])} is a value, not a section")
        for j in range(len(parts), i, -1):
            k = ".".join(parts[i:j])
            if k in cur:
                cur = cur[k]
                i = j
                break
        else:
            here = ".".join(parts[:i]) or "the KPI dict"
            raise KeyError(f"KPI {path!r}: {here} has no {'.'.join(parts[i:])!r} (known: "
                           f"{', '.join(sorted(map(str, cur)))})")
    if cur is None:
        return float("nan")
    if isinstance(cur, dict):
        raise KeyError(f"KPI {path!r} is a section (keys: {', '.join(sorted(map(str, cur)))}), "
                       "not a value")
    try:
        return float(cur)
    except (TypeError, ValueError):
        raise KeyError(f"KPI {path!r} is not a number: {cur!r}") from None
