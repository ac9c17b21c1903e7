"""Calibration to measurements: fit layout parameters to measured targets (``linesim
calibrate``).

A plant engineer has measured times of the real plant (the positioning actions of one kind,
the time between two handovers, the cycle time per panel) and wants the model to match them
before its what-ifs are believed.  :func:`calibrate` fits chosen parameters of a layout,
each by its dotted YAML path (``robot.t_patch``, ``lines.0.robot.t_patch``,
``control.camera.delay``), to targets read from a CSV file, by bounded nonlinear least
squares (``scipy.optimize.least_squares``, trust region reflective) over common random
numbers: every evaluation runs the same seeds, so the residuals change only with the
parameters, not with the random draws.  It reports the fitted values, the residuals, the
parameters' standard errors and correlations from the Jacobian, and a local sensitivity
table, and writes the calibrated layout as YAML that ``linesim run`` takes.

The targets file (CSV, one target per line; ``#`` lines are comments)::

    target,statistic,measured,tolerance,layout,source
    interval[from=ho1;to=ho2],mean,53.0,2.5,,"6.3: Coupled State at t ~ 10 s, HO2 at ~ 63 s"
    positioning[kind=patch;mode=coupled],mean(duration),1.9,0.2,,"..."

- ``target``: a table of the run with row filters ``key=value`` separated by ``;``:
  ``positioning`` (every positioning action; for robot scenarios with the extra columns
  ``trajectory``, ``positioned`` and ``correction_1``, ``correction_2``, ... of
  :func:`simulate`), ``patches``, ``states``, ``sides``, ``events``; ``interval[from=A;to=B]``
  (per panel side, the time from milestone A to milestone B: ``ho1``, ``ho2``,
  ``move_out``, ``patch`` (the first) as the end of that positioning action, or the robot
  events ``arrive``, ``feed_in``, ``leave``); ``cycle[event=leave]`` (the time between
  successive events of that name); ``kpi[throughput.panels_per_hour]`` (a plant run's KPI).
  A filter ``#=k`` keeps the k-th remaining row (0-based, in time order).
- ``statistic``: ``mean``, ``median``, ``sum``, ``min``, ``max``, ``std``, ``count``,
  ``first``, ``last`` or ``value`` (exactly one row), of the column in brackets
  (``mean(duration)``; default ``duration``, which ``patches`` and ``states`` get as
  ``end - start``).
- ``measured`` and ``tolerance`` in the statistic's unit (SI); the residual is
  ``(simulated - measured) / tolerance``, so the tolerance is the measurement's standard
  uncertainty and weighs the target.
- ``layout`` (optional): the layout this target was measured on, relative to the CSV; the
  layout being calibrated if empty.  The fitted parameters are set in every layout.
- ``source``: where the number comes from (kept in the report).

Every statistic is computed per replication (seed) and averaged over the replications.
"""

from __future__ import annotations

import csv
import math
import os
import re
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from linesim.config import ConfigError, ControlParams, RobotScenario, apply_overrides, get_path
from linesim.config.keys import split_path
from linesim.config.plant import PlantLayout

__all__ = [
    "AGGREGATES",
    "CalibrationError",
    "CalibrationResult",
    "Parameter",
    "Target",
    "calibrate",
    "evaluate",
    "format_report",
    "handover_breakdown",
    "lb13_time",
    "parse_parameter",
    "read_targets",
    "simulate",
    "statistic",
    "write_calibrated_layout",
]

Layout = PlantLayout | RobotScenario

#: Aggregates a target's statistic may name.
AGGREGATES: dict[str, Callable[[pd.Series], float]] = {
    "mean": lambda s: float(s.mean()),
    "median": lambda s: float(s.median()),
    "sum": lambda s: float(s.sum()),
    "min": lambda s: float(s.min()),
    "max": lambda s: float(s.max()),
    "std": lambda s: float(s.std(ddof=1)),
    "count": lambda s: float(len(s)),
    "first": lambda s: float(s.iloc[0]),
    "last": lambda s: float(s.iloc[-1]),
}
TABLES = ("positioning", "patches", "states", "sides", "events", "interval", "cycle", "kpi")
#: Milestones of a panel side on the robot: the end of the positioning action of that kind,
#: or the robot's event of that name.
POSITION_MILESTONES = ("ho1", "ho2", "move_out", "patch")
EVENT_MILESTONES = ("arrive", "feed_in", "leave")
_TARGET_RE = re.compile(r"^\s*([a-z_]+)\s*(?:\[(.*)\])?\s*$")
#: The editor's schema line of a shipped layout (yaml-language-server).
_MODELINE = re.compile(r"^#\s*yaml-language-server:\s*\$schema=(\S+)\s*$")
_STAT_RE = re.compile(r"^\s*([a-z]+)\s*(?:\(\s*([A-Za-z_][A-Za-z_0-9]*)\s*\))?\s*$")


class CalibrationError(ValueError):
    """Bad calibration input (targets file, parameter, layout): the message says where."""


# --------------------------------------------------------------------------- targets


@dataclass(frozen=True)
class Target:
    """One measured target of a calibration (a line of the targets CSV)."""

    target: str
    statistic: str
    measured: float
    tolerance: float
    layout: Path | None = None
    source: str = ""
    where: str = ""  # file:line, for messages
    table: str = field(init=False)
    filters: tuple[tuple[str, str], ...] = field(init=False)
    agg: str = field(init=False)
    column: str | None = field(init=False)

    def __post_init__(self) -> None:
        m = _TARGET_RE.match(self.target)
        if not m or m.group(1) not in TABLES:
            raise CalibrationError(
                f"{self.where}: target {self.target!r}: expected TABLE[FILTERS] with TABLE one "
                f"of {', '.join(TABLES)}")
        table, inner = m.group(1), m.group(2) or ""
        filters: list[tuple[str, str]] = []
        if table == "kpi":
            if not inner.strip():
                raise CalibrationError(f"{self.where}: target {self.target!r}: name the KPI, "
                                       "e.g. kpi[throughput.panels_per_hour]")
            filters.append(("path", inner.strip()))
        else:
            for part in filter(None, (p.strip() for p in inner.split(";"))):
                key, sep, value = part.partition("=")
                if not sep or not key.strip():
                    raise CalibrationError(f"{self.where}: target {self.target!r}: filter "
                                           f"{part!r} is not key=value")
                filters.append((key.strip(), value.strip()))
        keys = dict(filters)
        if table == "interval":
            for k in ("from", "to"):
                if keys.get(k) not in (*POSITION_MILESTONES, *EVENT_MILESTONES):
                    raise CalibrationError(
                        f"{self.where}: target {self.target!r}: interval needs {k}= one of "
                        f"{', '.join((*POSITION_MILESTONES, *EVENT_MILESTONES))}")
        if table == "cycle" and "event" not in keys:
            raise CalibrationError(f"{self.where}: target {self.target!r}: cycle needs "
                                   "event=NAME (e.g. cycle[event=leave])")
        s = _STAT_RE.match(self.statistic)
        if not s or (s.group(1) not in AGGREGATES and s.group(1) != "value"):
            raise CalibrationError(
                f"{self.where}: statistic {self.statistic!r}: expected AGG or AGG(COLUMN) "
                f"with AGG one of {', '.join([*AGGREGATES, 'value'])}")
        if not (math.isfinite(self.measured) and math.isfinite(self.tolerance)
                and self.tolerance > 0):
            raise CalibrationError(f"{self.where}: measured must be finite and tolerance "
                                   f"positive, got {self.measured!r} and {self.tolerance!r}")
        object.__setattr__(self, "table", table)
        object.__setattr__(self, "filters", tuple(filters))
        object.__setattr__(self, "agg", s.group(1))
        object.__setattr__(self, "column", s.group(2))

    @property
    def label(self) -> str:
        where = f" @ {self.layout.name}" if self.layout is not None else ""
        return f"{self.target} {self.statistic}{where}"


def read_targets(path: str | Path) -> list[Target]:
    """Read a targets CSV (see the module docstring); errors name the file and line."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise CalibrationError(f"{path}: cannot read: {exc.strerror}") from exc
    lines = [(i, ln) for i, ln in enumerate(text.splitlines(), 1)
             if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise CalibrationError(f"{path}: no targets (a header line and at least one target)")
    rows = list(csv.reader([ln for _, ln in lines]))
    header = [h.strip() for h in rows[0]]
    need = ("target", "statistic", "measured", "tolerance")
    missing = [h for h in need if h not in header]
    if missing:
        raise CalibrationError(f"{path}:{lines[0][0]}: header lacks {', '.join(missing)} "
                               f"(has {', '.join(header)})")
    unknown = [h for h in header if h not in (*need, "layout", "source", "note")]
    if unknown:
        raise CalibrationError(f"{path}:{lines[0][0]}: unknown column(s) {', '.join(unknown)}")
    out = []
    for (lineno, _), row in zip(lines[1:], rows[1:], strict=True):
        where = f"{path}:{lineno}"
        if len(row) != len(header):
            raise CalibrationError(f"{where}: {len(row)} fields, the header has {len(header)}")
        rec = {h: v.strip() for h, v in zip(header, row, strict=True)}
        try:
            measured, tol = float(rec["measured"]), float(rec["tolerance"])
        except ValueError:
            raise CalibrationError(f"{where}: measured and tolerance must be numbers, got "
                                   f"{rec['measured']!r} and {rec['tolerance']!r}") from None
        layout = None
        if rec.get("layout"):
            layout = (path.parent / rec["layout"]).resolve()
            if not layout.exists():
                raise CalibrationError(f"{where}: layout {rec['layout']!r} does not exist "
                                       f"({layout})")
        out.append(Target(rec["target"], rec["statistic"], measured, tol, layout,
                          rec.get("source", ""), where))
    if not out:
        raise CalibrationError(f"{path}: no targets after the header")
    return out


# ------------------------------------------------------------------------ parameters


@dataclass(frozen=True)
class Parameter:
    """A fitted parameter: its dotted layout path and bounds; the start value is the
    layout's unless given."""

    path: str
    lower: float
    upper: float
    start: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lower) and math.isfinite(self.upper)
                and self.lower < self.upper):
            raise CalibrationError(f"parameter {self.path}: bounds must be finite with "
                                   f"lower < upper, got [{self.lower}, {self.upper}]")
        if self.start is not None and not self.lower <= self.start <= self.upper:
            raise CalibrationError(f"parameter {self.path}: start {self.start} lies outside "
                                   f"[{self.lower}, {self.upper}]")


def parse_parameter(text: str) -> Parameter:
    """``PATH=LOWER:UPPER`` or ``PATH=LOWER:UPPER:START`` (the CLI's ``--fit``)."""
    path, sep, rng = text.partition("=")
    parts = rng.split(":")
    if not sep or not path.strip() or len(parts) not in (2, 3):
        raise CalibrationError(f"--fit {text!r}: expected PATH=LOWER:UPPER[:START], e.g. "
                               "robot.t_patch=1:6")
    try:
        nums = [float(p) for p in parts]
    except ValueError:
        raise CalibrationError(f"--fit {text!r}: bounds must be numbers") from None
    return Parameter(path.strip(), nums[0], nums[1], nums[2] if len(nums) == 3 else None)


# ---------------------------------------------------------------------------- layouts


def _load(path: Path) -> Layout:
    from linesim.api import resolve_layout

    return resolve_layout(path)[0]


# ------------------------------------------------------------------------- simulation


def simulate(layout: Layout, seed: int, *, traces: bool = False) -> dict[str, Any]:
    """One run of ``layout`` with ``seed``: its tables (and ``kpis`` for a plant layout).

    A robot scenario runs with every positioning action recorded, so that its
    ``positioning`` table has, beside the robot's columns, ``trajectory`` (the end of the
    last trajectory [s]), ``positioned`` (from the row's start until the action was known
    positioned [s]) and ``correction_1``, ``correction_2``, ... (the change of the x end
    point at each trajectory update, Algorithm 6 [m]; NaN where there was none) and
    ``end_offset`` (the last end point minus the target [m]; dynamic fidelity only).
    With ``traces``, ``tables["traces"]`` holds each action's 1 ms trace (dynamic fidelity;
    None otherwise) and ``tables["results"]`` its
    :class:`~linesim.control.PositioningResult`, in the order of the ``positioning`` rows.
    """
    if isinstance(layout, RobotScenario):
        return _simulate_robot(layout, seed, traces)
    from linesim.api import run

    res = run(layout, seed=seed, out=None, report=False)
    return {**res.tables, "kpis": res.kpis}


def _simulate_robot(scenario: RobotScenario, seed: int, keep: bool) -> dict[str, Any]:
    from linesim.control import simulate_positioning
    from linesim.plant import run_robot_scenario

    calls: list[dict[str, Any]] = []
    kept: list[Any] = []
    # the scenario's control parameters, as run_robot_scenario gives its own positioner
    control = ControlParams(**dict(scenario.control), limits=scenario.limits)

    def recording(mode, start, target, *, panel_mass, panel_length, fidelity, rng,
                  params=None):
        res = simulate_positioning(mode, start, target, panel_mass=panel_mass,
                                   panel_length=panel_length, fidelity=fidelity, rng=rng,
                                   params=control if params is None else params,
                                   record=fidelity == "dynamic")
        rec = {"result_duration": res.duration, "trajectory": res.trajectory_time,
               "positioned_time": res.positioned_time}
        if res.trace is not None:
            tr = res.trace
            ends = np.concatenate([[float(target[0])], tr.loc[tr["updated"], "x_target"]])
            # the end point the belt is sent to starts at the target (Algorithm 6, line 4)
            for k, c in enumerate(np.diff(ends), 1):
                rec[f"correction_{k}"] = float(c)
            rec["end_offset"] = float(ends[-1] - ends[0])
        calls.append(rec)
        if keep:
            kept.append(res)
        return res

    run = run_robot_scenario(scenario, seed=seed, positioner=recording)
    tables: dict[str, Any] = dict(run.frames())
    pos = tables["positioning"].reset_index(drop=True)
    if len(pos) != len(calls):  # pragma: no cover - one row per positioner call
        raise RuntimeError(f"{len(pos)} positioning rows for {len(calls)} actions")
    extra = pd.DataFrame(calls)
    # time of the action before the sub-simulation started (switching the controllers on)
    extra["before_motion"] = pos["duration"].to_numpy() - extra["result_duration"].to_numpy()
    extra["positioned"] = extra["positioned_time"] + extra["before_motion"]
    tables["positioning"] = pd.concat(
        [pos, extra.drop(columns=["result_duration", "positioned_time"])], axis=1)
    if keep:
        tables["traces"] = [r.trace for r in kept]
        tables["results"] = kept
    return tables


# ------------------------------------------------------------------------- statistics


def _rows(target: Target, tables: Mapping[str, Any]) -> pd.DataFrame:
    t = target.table
    if t == "interval":
        return _intervals(tables, dict(target.filters))
    if t == "cycle":
        ev = tables["events"]
        name = dict(target.filters)["event"]
        times = np.sort(ev.loc[ev["event"] == name, "time"].to_numpy(float))
        return pd.DataFrame({"duration": np.diff(times)})
    df = tables.get(t)
    if df is None:
        raise CalibrationError(f"{target.where}: the run has no table {t!r}")
    df = df.copy()
    if "duration" not in df and {"start", "end"} <= set(df):
        df["duration"] = df["end"] - df["start"]
    order = [c for c in ("start", "time") if c in df]
    if order:
        df = df.sort_values(order[0], kind="stable")
    for key, value in target.filters:
        if key == "#":
            k = int(value)
            if not 0 <= k < len(df):
                raise CalibrationError(f"{target.where}: target {target.target!r}: row #{k} "
                                       f"does not exist ({len(df)} rows match)")
            df = df.iloc[[k]]
            continue
        if key not in df:
            raise CalibrationError(f"{target.where}: target {target.target!r}: table {t!r} "
                                   f"has no column {key!r} (has {', '.join(map(str, df))})")
        col = df[key]
        if pd.api.types.is_numeric_dtype(col):
            try:
                df = df[np.isclose(col.astype(float), float(value))]
            except ValueError:
                raise CalibrationError(f"{target.where}: {key}={value!r}: {key} is a number"
                                       ) from None
        else:
            df = df[col.astype(str) == value]
    return df


def _intervals(tables: Mapping[str, Any], filters: dict[str, str]) -> pd.DataFrame:
    """Per panel side, the time from milestone ``from`` to milestone ``to``."""
    pos, ev = tables["positioning"], tables["events"]

    def times(name: str) -> pd.Series:
        if name in POSITION_MILESTONES:
            p = pos[pos["kind"] == name].sort_values("start", kind="stable")
            end = p["start"] + p["duration"]
            return pd.Series(end.to_numpy(), index=pd.MultiIndex.from_arrays(
                [p["panel"], p["side"]])).groupby(level=[0, 1]).first()
        e = ev[ev["event"] == name].sort_values("time", kind="stable")
        sides = tables["sides"].drop_duplicates("panel").set_index("panel")["side"]
        idx = pd.MultiIndex.from_arrays([e["panel"], e["panel"].map(sides)])
        return pd.Series(e["time"].to_numpy(), index=idx).groupby(level=[0, 1]).first()

    a, b = times(filters["from"]), times(filters["to"])
    both = a.index.intersection(b.index)
    return pd.DataFrame({"duration": (b[both] - a[both]).to_numpy()})


def statistic(target: Target, tables: Mapping[str, Any]) -> float:
    """The target's statistic on one run's tables (NaN if no row matches)."""
    if target.table == "kpi":
        from linesim.study.design import kpi_value

        if "kpis" not in tables:
            raise CalibrationError(f"{target.where}: kpi targets need a plant layout (a robot "
                                   "scenario has no KPI summary)")
        return kpi_value(tables["kpis"], dict(target.filters)["path"])
    df = _rows(target, tables)
    col = target.column or "duration"
    if col not in df:
        raise CalibrationError(f"{target.where}: {target.table} has no column {col!r} (has "
                               f"{', '.join(map(str, df))})")
    s = pd.to_numeric(df[col], errors="coerce").dropna()
    if target.agg == "value":
        if len(s) != 1:
            raise CalibrationError(f"{target.where}: value({col}) needs exactly one row, "
                                   f"{len(s)} match {target.target!r}")
        return float(s.iloc[0])
    if s.empty:
        return float("nan")
    return AGGREGATES[target.agg](s)


def evaluate(layouts: Mapping[Path | None, Layout], targets: Sequence[Target],
             seeds: Sequence[int]) -> np.ndarray:
    """The simulated statistic of every target, averaged over ``seeds`` (one run of each
    layout per seed): array (targets, seeds)."""
    runs = {(key, s): simulate(lay, s) for key, lay in layouts.items() for s in seeds}
    return np.array([[statistic(t, runs[(t.layout, s)]) for s in seeds] for t in targets])


# ------------------------------------------------------------------------ calibration


@dataclass
class CalibrationResult:
    """What :func:`calibrate` found."""

    parameters: list[Parameter]
    start: np.ndarray  # start values
    values: np.ndarray  # fitted values
    std_errors: np.ndarray  # from (J^T J)^-1 with the tolerances as standard uncertainties
    correlation: np.ndarray
    targets: list[Target]
    simulated_start: np.ndarray  # statistic per target at the start values
    simulated: np.ndarray  # statistic per target at the fitted values (mean over seeds)
    simulated_spread: np.ndarray  # std over the seeds at the fitted values
    sensitivity: np.ndarray  # d statistic_i / d parameter_j at the fit (SI units)
    seeds: tuple[int, ...]
    evaluations: int
    wall_seconds: float
    status: str
    layout: Layout | None = None
    source: Path | None = None

    @property
    def residuals(self) -> np.ndarray:
        """(simulated - measured) / tolerance per target, at the fitted values."""
        m = np.array([t.measured for t in self.targets])
        tol = np.array([t.tolerance for t in self.targets])
        return (self.simulated - m) / tol

    @property
    def chi2(self) -> float:
        return float(np.sum(self.residuals**2))

    @property
    def fitted(self) -> dict[str, float]:
        return {p.path: float(v) for p, v in zip(self.parameters, self.values, strict=True)}


def calibrate(
    layout: str | Path | Layout,
    targets: str | Path | Sequence[Target],
    parameters: Sequence[Parameter],
    *,
    seeds: Sequence[int] | None = None,
    diff_step: float = 0.05,
    resolution: float = 1e-3,
    max_evaluations: int = 60,
    progress: Callable[[str], None] | None = None,
) -> CalibrationResult:
    """Fit ``parameters`` of ``layout`` to the measured ``targets``.

    Bounded least squares (``scipy.optimize.least_squares``, method ``trf``) on the scaled
    residuals ``(simulated - measured) / tolerance``, each simulated value the mean over
    ``seeds`` (default: the layout's own seed), the same seeds at every evaluation (common
    random numbers).  The Jacobian is taken by forward differences with the step
    ``diff_step`` times each parameter's range: a step large against the model's own
    discreteness (the 1 ms control loop, the 0.2 s camera samples, the camera's 0.1 mm
    resolution make a simulated statistic a step function of a parameter at a fine scale).
    For the same reason every parameter is simulated on a grid of ``resolution`` times its
    range, so that the optimiser's last, tiny steps meet the same simulations instead of
    noise, and the fit stops there.
    """
    from scipy.optimize import least_squares

    t_wall = time.perf_counter()
    src = None
    if not isinstance(layout, PlantLayout | RobotScenario):
        src = Path(layout)
        layout = _load(src)
    if isinstance(targets, str | Path):
        targets = read_targets(targets)
    targets = list(targets)
    parameters = list(parameters)
    if not parameters:
        raise CalibrationError("no parameters to fit (give at least one --fit PATH=LO:HI)")
    if not targets:
        raise CalibrationError("no targets")
    paths = [p.path for p in parameters]
    if len(set(paths)) != len(paths):
        raise CalibrationError(f"a parameter is given twice: {paths}")
    bases: dict[Path | None, Layout] = {None: layout}
    for t in targets:
        if t.layout is not None and t.layout not in bases:
            try:
                bases[t.layout] = _load(t.layout)
            except ConfigError as exc:
                raise CalibrationError(f"{t.where}: {exc}") from None
    start = []
    for p in parameters:
        for key, lay in bases.items():
            v = get_path(lay, p.path)
            if not isinstance(v, int | float) or isinstance(v, bool):
                raise CalibrationError(f"parameter {p.path} of {key or 'the layout'} is "
                                       f"{v!r}, not a number")
        v0 = float(get_path(layout, p.path)) if p.start is None else p.start
        start.append(min(max(v0, p.lower), p.upper))
    x0 = np.array(start)
    lo = np.array([p.lower for p in parameters])
    hi = np.array([p.upper for p in parameters])
    if seeds is None:
        seeds = (int(layout.seed),)
    seeds = tuple(int(s) for s in seeds)
    measured = np.array([t.measured for t in targets])
    tol = np.array([t.tolerance for t in targets])
    cache: dict[tuple[float, ...], np.ndarray] = {}

    span = hi - lo
    quantum = resolution * span

    def grid(x: np.ndarray) -> np.ndarray:
        return np.clip(lo + np.round((x - lo) / quantum) * quantum, lo, hi)

    def sims(x: np.ndarray) -> np.ndarray:
        key = tuple(float(v) for v in grid(x))
        if key not in cache:
            values = dict(zip(paths, key, strict=True))
            lays = {k: apply_overrides(lay, values) for k, lay in bases.items()}
            cache[key] = evaluate(lays, targets, seeds)
            if progress is not None:
                mean = np.nanmean(cache[key], axis=1)
                r = (mean - measured) / tol
                progress(f"evaluation {len(cache)}: "
                         + ", ".join(f"{p}={v:.6g}" for p, v in values.items())
                         + f"; chi2 = {np.nansum(r**2):.4g}")
        return cache[key]

    def residuals(x: np.ndarray) -> np.ndarray:
        mean = sims(x).mean(axis=1)
        r = (mean - measured) / tol
        if not np.all(np.isfinite(r)):
            bad = [targets[i].label for i in np.flatnonzero(~np.isfinite(r))]
            at = dict(zip(paths, x, strict=True))
            raise CalibrationError(f"no simulated value for {bad} at {at}: no row of the run "
                                   "matches the target")
        return r

    sim0 = sims(x0).mean(axis=1)

    def jacobian(x: np.ndarray) -> np.ndarray:
        # forward differences with a step of diff_step times each parameter's range
        # (scipy's relative steps vanish at a parameter of 0), backwards at the upper bound
        r0 = residuals(x)
        jac = np.empty((len(r0), len(x)))
        for j in range(len(x)):
            h = diff_step * span[j]
            if x[j] + h > hi[j]:
                h = -h
            xj = x.copy()
            xj[j] += h
            jac[:, j] = (residuals(xj) - r0) / h
        return jac

    res = least_squares(residuals, x0, jac=jacobian, bounds=(lo, hi), method="trf",
                        x_scale=span, max_nfev=max_evaluations)
    x = grid(res.x)
    runs = sims(x)
    jac = jacobian(x)
    se, corr = _errors(jac)
    return CalibrationResult(
        parameters=parameters, start=x0, values=x, std_errors=se, correlation=corr,
        targets=targets, simulated_start=sim0, simulated=runs.mean(axis=1),
        simulated_spread=runs.std(axis=1, ddof=1) if len(seeds) > 1 else np.zeros(len(targets)),
        sensitivity=jac * tol[:, None], seeds=seeds, evaluations=len(cache),
        wall_seconds=time.perf_counter() - t_wall, status=res.message,
        layout=apply_overrides(layout, dict(zip(paths, map(float, x), strict=True))), source=src)


def _errors(jac: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Standard errors and correlations of the parameters from the Jacobian of the scaled
    residuals (Gauss-Newton covariance (J^T J)^-1); inf where a parameter does not act on
    any target (singular J^T J: not identifiable from these targets)."""
    n = jac.shape[1]
    jtj = jac.T @ jac
    if np.linalg.matrix_rank(jtj) < n:
        cov = np.full((n, n), np.nan)
        return np.full(n, np.inf), cov
    cov = np.linalg.inv(jtj)
    se = np.sqrt(np.diag(cov))
    return se, cov / np.outer(se, se)


# ---------------------------------------------------------------------------- output


def _fmt(v: float) -> str:
    return "nan" if not np.isfinite(v) else f"{v:.5g}"


def format_report(res: CalibrationResult) -> str:
    """The fit as text: parameters, targets with residuals, sensitivities."""
    lines = [f"calibration of {res.source or 'the layout'}: {len(res.parameters)} "
             f"parameter(s), {len(res.targets)} target(s), seeds {list(res.seeds)}; "
             f"{res.evaluations} evaluations in {res.wall_seconds:.1f} s ({res.status})",
             "", "parameter                                start      fitted   std.err.  "
             "bounds"]
    for p, a, b, s in zip(res.parameters, res.start, res.values, res.std_errors,
                          strict=True):
        lines.append(f"{p.path:<38} {_fmt(a):>9} {_fmt(b):>11} {_fmt(s):>10}  "
                     f"[{p.lower:g}, {p.upper:g}]")
    lines += ["", "target                                              measured  tolerance"
              "     start    fitted  residual (sigma)"]
    for t, s0, s1, r in zip(res.targets, res.simulated_start, res.simulated, res.residuals,
                            strict=True):
        lines.append(f"{t.label[:50]:<50} {_fmt(t.measured):>10} {_fmt(t.tolerance):>10} "
                     f"{_fmt(s0):>9} {_fmt(s1):>9} {r:>+9.2f}")
    lines.append(f"chi2 = {res.chi2:.3f} over {len(res.targets)} target(s)")
    lines += ["", "local sensitivity at the fit: d target / d parameter (SI units per unit)"]
    head = "target".ljust(50) + "".join(f"{p.path.split('.')[-1][:14]:>15}"
                                        for p in res.parameters)
    lines.append(head)
    for t, row in zip(res.targets, res.sensitivity, strict=True):
        lines.append(f"{t.label[:50]:<50}" + "".join(f"{_fmt(v):>15}" for v in row))
    if len(res.parameters) > 1 and np.all(np.isfinite(res.correlation)):
        lines += ["", "parameter correlation"]
        for p, row in zip(res.parameters, res.correlation, strict=True):
            lines.append(f"{p.path:<38}" + "".join(f"{v:>8.2f}" for v in row))
    return "\n".join(lines)


def write_calibrated_layout(res: CalibrationResult, out: str | Path, *,
                            command: str | None = None, base: str | Path | None = None
                            ) -> Path:
    """Write the calibrated layout: the base layout file with the fitted values set (its
    own keys kept as written, the fitted paths added, values to 6 significant digits),
    headed by a comment with the fit.  The file written must load as exactly the layout
    that the override function makes of the base layout with those values; a link at
    ``out`` is written through (the shipped ``configs/`` link to ``linesim/layouts/``)."""
    base = Path(base) if base is not None else res.source
    if base is None or res.layout is None:
        raise CalibrationError("the calibrated layout needs the base layout's file")
    base_text = base.read_text(encoding="utf-8")
    data = yaml.safe_load(base_text) or {}
    values: dict[str, Any] = {p: float(f"{v:.6g}") for p, v in res.fitted.items()}
    if isinstance(data.get("description"), str):
        values["description"] = f"{data['description']}; calibrated with linesim calibrate"
    expected = apply_overrides(res.layout, values)
    for path, value in values.items():
        *parents, last = split_path(path)
        cur = data
        for part in parents:
            cur = cur[int(part)] if isinstance(cur, list) else cur.setdefault(part, {})
        cur[last] = value
    header = ["Calibrated with `linesim calibrate` (linesim.study.calibrate): the parameters",
              "below were fitted to measured targets; everything else is the base layout's.",
              f"base layout: {base.name}"]
    if command:
        header.append(f"command: {command}")
    header.append(f"fitted over seeds {list(res.seeds)} (std. error):")
    for p, v, s in zip(res.parameters, res.values, res.std_errors, strict=True):
        header.append(f"  {p.path} = {v:.6g} ({_fmt(s)})")
    header.append("targets: measured / simulated, mean over the seeds (residual in tolerances):")
    for t, s, r in zip(res.targets, res.simulated, res.residuals, strict=True):
        header.append(f"  {t.label}: {t.measured:g} / {s:.4g} ({r:+.2f})")
    text = "".join(f"# {h}\n" for h in header)
    lines = base_text.splitlines()
    out = Path(out)
    out = out.resolve() if out.is_symlink() else out
    if lines and (m := _MODELINE.match(lines[0])):
        # the editor's schema line stays first, its relative path made from where we write
        schema = (base.parent / m.group(1)).resolve()
        rel = os.path.relpath(schema, out.resolve().parent)
        text = f"# yaml-language-server: $schema={Path(rel).as_posix()}\n" + text
        lines = lines[1:]
    # the base layout's own leading comment (what the layout is) follows
    lead = []
    for ln in lines:
        if not ln.startswith("#"):
            break
        lead.append(ln)
    if lead:
        text += f"#\n# The base layout ({base.name}):\n" + "\n".join(lead) + "\n"
    text += yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=96)
    # a calibrated layout that does not load as the calibrated model is worse than none
    parsed = yaml.safe_load(text)
    try:
        written = type(expected).model_validate(parsed)
    except ValueError as exc:
        raise CalibrationError(f"{out}: the calibrated layout does not validate: {exc}"
                               ) from None
    if written != expected:  # pragma: no cover - the YAML keys and the paths disagree
        raise CalibrationError(f"{out}: the written layout differs from the calibrated one")
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(out)
    return out


# ---------------------------------------------------------------------- the timeline


def lb13_time(tables: Mapping[str, Any], t_lift: float) -> float:
    """When the first panel interrupts Light Barrier 13 [s]: the Feed-In State elevates XY-Table 1
    there (5.1: elevating "takes T_z seconds, as can be inferred from the time delay between
    lb_13 = 1 and elv_1 = 1"), so ``t_lift`` before the first ``elv`` signal of XY-Table 1
    (the first panel: XY-Table 2 is idle, nothing delays the elevation).  Figure 6.4's record of
    the interferometer x_p,1 starts there (6: "As soon as the panel to be tracked interrupts
    Light Barrier 13 ... the position of the interferometer is reset")."""
    sig = tables["signals"]
    up = sig[(sig["signal"] == "robot.table1.elv") & (sig["value"] == 1.0)]["time"]
    if up.empty:
        raise CalibrationError("the run has no elevation of XY-Table 1 (no panel was fed in)")
    return float(up.min()) - t_lift


def handover_breakdown(tables: Mapping[str, Any], panel: str | None = None) -> pd.DataFrame:
    """Where the time from Handover Position 1 to Handover Position 2 goes (5.1, 6.3).

    Rows in time order: Coupled Enter (XY-Table 2's lateral move to Handover Position 1,
    elevating, clamping), then per coupled positioning action its time before the motion
    (switching the controllers on), the trajectory, the wait until it is known positioned
    (camera confirmation, tracking lag) and the settling, and per patch the patching action.
    Robot scenarios only (the ``positioning`` table of :func:`simulate`).
    """
    pos = tables["positioning"]
    if "trajectory" not in pos:
        raise CalibrationError("handover_breakdown needs a robot scenario run by simulate()")
    if panel is None:
        panel = str(pos.loc[pos["kind"] == "ho1", "panel"].iloc[0])
    p = pos[pos["panel"] == panel].sort_values("start", kind="stable")
    ho1 = p[p["kind"] == "ho1"].iloc[0]
    ho2 = p[p["kind"] == "ho2"].iloc[0]
    t0, t1 = ho1.start + ho1.duration, ho2.start + ho2.duration
    rows: list[tuple[str, str, float]] = []
    coupled = p[(p["mode"] == "coupled")]
    first = coupled.iloc[0]
    empty = pos[(pos["kind"] == "empty") & (pos["mode"] == "empty2") & (pos["start"] >= t0 - 1e-9)
                & (pos["start"] < first.start)]
    lateral = float(empty["duration"].sum())
    rows.append(("coupled enter", "XY-Table 2 moves to Handover Position 1", lateral))
    rows.append(("coupled enter", "XY-Table 2 elevates and clamps (T_z + T_c)",
                 float(first.start - t0 - lateral)))
    patches = tables["patches"]
    patches = patches[patches["panel"] == panel]
    for row in coupled.itertuples():
        pre = float(row.before_motion)
        rows.append((row.kind, "before the motion (controllers switched on)", pre))
        rows.append((row.kind, "trajectory", float(row.trajectory)))
        rows.append((row.kind, "until known positioned (lag, camera confirmation)",
                     float(row.positioned - pre - row.trajectory)))
        rows.append((row.kind, "settling until the controllers are off",
                     float(row.duration - row.positioned)))
        end = row.start + row.duration
        nxt = patches[np.isclose(patches["start"], end)]
        if len(nxt):
            rows.append(("patch", "patching action (T_p)",
                         float((nxt["end"] - nxt["start"]).iloc[0])))
    df = pd.DataFrame(rows, columns=["step", "part", "seconds"])
    rest = (t1 - t0) - df["seconds"].sum()
    if abs(rest) > 1e-6:
        df.loc[len(df)] = ("other", "waiting (interlocks, handshakes)", rest)
    return df
