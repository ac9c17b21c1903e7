"""A what-if study: a base layout, the factors to vary, replications, KPIs.

A study file lives under ``experiments/``::

    name: lines_needed
    base: envisaged                 # a layout path or a shipped layout name
    factors:
      grid:                         # cartesian product of the values ...
        lines.0.count: [1, 2, 3, 4]
      # scenarios:                  # ... or named scenarios, each a dict of path: value
      #   - {name: thesis, set: {lines.0.robot.t_patch: 2.0}}
    set: {source.generator.density_median: 6.0}   # applied to every scenario (optional)
    replications: 3
    seed: 1                         # SeedSequence(seed).spawn(replications)
    horizon: 1.0                    # simulated hours per run
    warmup: 0.25                    # hours excluded from the KPIs
    kpis: [throughput.panels_per_hour, lead_time.mean]
    baseline: lines.0.count=3       # scenario the paired differences refer to
    rank_by: throughput.panels_per_hour

A factor is any layout parameter by its YAML path (keys separated by dots, list indices as
numbers: ``lines.0.robot.t_patch``).  Whether the path exists in the layout schema and
whether every scenario's layout is valid is checked by :mod:`linesim.study` before anything
runs (it needs the base layout, which this leaf package does not load).
"""

from __future__ import annotations

import re
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, Field, field_validator, model_validator

from linesim.config._base import Model, PathValueError
from linesim.config.keys import PATH_RE

#: A KPI path: dotted keys into the KPI dict; KPI keys may themselves hold dots
#: (``state_shares.line.robot1.table1.patch``), resolved by longest match.
KPI_RE = re.compile(r"^[A-Za-z0-9_]+(\.[A-Za-z0-9_:\- ]+)*$")

#: Confidence level of every interval of a study (95 % intervals).
CONFIDENCE = 0.95


def _check_path(path: str) -> str:
    if not PATH_RE.match(path):
        raise ValueError(f"factor path {path!r} is not a dotted YAML path "
                         "(keys and list indices separated by dots, e.g. 'lines.0.count')")
    return path


def _check_paths(v: dict[str, Any]) -> dict[str, Any]:
    for p in v:
        _check_path(p)
    return v


#: Layout parameters by their dotted path (``linesim.config.apply_overrides`` sets them).
LayoutSets = Annotated[dict[str, Any], AfterValidator(_check_paths)]


class ScenarioSpec(Model):
    """One named scenario: the layout parameters it sets (YAML path: value)."""

    name: str = Field(min_length=1, max_length=120)
    set: LayoutSets = Field(default_factory=dict)
    description: str = ""

    @field_validator("name")
    @classmethod
    def _name(cls, v: str) -> str:
        if "/" in v or "\\" in v or v.strip() != v:
            raise ValueError(f"scenario name {v!r} must not contain slashes or surrounding "
                             "spaces (it names a folder)")
        return v


class FactorsSpec(Model):
    """The factors: a ``grid`` (cartesian product) or a list of named ``scenarios``."""

    grid: dict[str, list[Any]] | None = None
    scenarios: list[ScenarioSpec] | None = None

    @field_validator("grid")
    @classmethod
    def _grid(cls, v: dict[str, list[Any]] | None) -> dict[str, list[Any]] | None:
        if v is None:
            return v
        if not v:
            raise ValueError("grid needs at least one factor")
        for p, values in v.items():
            _check_path(p)
            if not values:
                raise ValueError(f"grid factor {p!r} has no values")
            reprs = [repr(x) for x in values]
            if len(set(reprs)) != len(reprs):
                raise ValueError(f"grid factor {p!r} repeats a value: {values}")
        return v

    @model_validator(mode="after")
    def _one_of(self) -> FactorsSpec:
        if (self.grid is None) == (self.scenarios is None):
            raise ValueError("factors needs exactly one of 'grid' or 'scenarios'")
        if self.scenarios is not None:
            if not self.scenarios:
                raise ValueError("scenarios needs at least one scenario")
            names = [s.name for s in self.scenarios]
            dup = sorted({n for n in names if names.count(n) > 1})
            if dup:
                raise ValueError(f"scenario names must be unique, repeated: {dup}")
        return self


class StudyConfig(Model):
    """A what-if study: which runs to make and which KPIs to compare."""

    kind: Literal["study"] = "study"
    name: str = Field("study", min_length=1)
    description: str = ""
    base: str = Field(min_length=1, description="layout path or shipped layout name")
    factors: FactorsSpec
    set: LayoutSets = Field(default_factory=dict,
                                description="parameters applied to every scenario")
    replications: int = Field(3, ge=1, le=10_000)
    seed: int = Field(0, ge=0, le=2**63 - 1,
    description="study seed: SeedSequence(seed).spawn(replications)")
    horizon: float = Field(gt=0, description="simulated hours per run")
    warmup: float = Field(ge=0, description="hours excluded from the KPIs")
    kpis: list[str] = Field(min_length=1, max_length=100,
    description="dotted paths into the KPI dict")
    baseline: str | None = Field(None, description="scenario of the paired differences; "
                                                   "default: the first scenario")
    rank_by: str | None = Field(None, description="KPI the scenarios are ranked by; "
                                                  "default: the first KPI")
    rank_order: Literal["max", "min"] = Field("max", description="max: larger is better")
    # Processes each run may use to compute its programs.  A sweep's parallelism is over
    # runs (one per Dask worker), so 1 by default: Dask worker processes are daemonic and
    # may not start process pools of their own.
    run_workers: int = Field(1, ge=1, le=256, description="program-computing processes per run")
    keep_runs: bool = Field(False, description="keep each run's full output "
                                               "(runs/<scenario>/<rep>/)")

    @field_validator("kpis")
    @classmethod
    def _kpis(cls, v: list[str]) -> list[str]:
        for k in v:
            if not KPI_RE.match(k):
                raise ValueError(f"KPI {k!r} is not a dotted path into the KPI dict "
                                 "(e.g. 'throughput.panels_per_hour')")
        dup = sorted({k for k in v if v.count(k) > 1})
        if dup:
            raise ValueError(f"KPIs repeated: {dup}")
        return v

    @model_validator(mode="after")
    def _check(self) -> StudyConfig:
        if self.warmup >= self.horizon:
            raise PathValueError("warmup", f"warmup ({self.warmup} h) must be shorter than "
                                 f"the horizon ({self.horizon} h)")
        if self.rank_by is not None and self.rank_by not in self.kpis:
            raise PathValueError("rank_by", f"rank_by {self.rank_by!r} is not one of the "
                                 f"study's kpis {self.kpis}")
        if self.baseline is not None and self.factors.scenarios is not None:
            names = [s.name for s in self.factors.scenarios]
            if self.baseline not in names:
                raise PathValueError("baseline", f"baseline {self.baseline!r} is not a "
                                     f"scenario; expected one of {names}")
        return self
