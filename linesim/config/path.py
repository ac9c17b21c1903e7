"""Path planning (3.2) and processing-program (5.1) parameters, with their thesis sources."""

from __future__ import annotations

import difflib
from typing import Literal

from pydantic import Field, field_validator, model_validator

from linesim.config._base import Model, Param, PathValueError
from linesim.config.motion import RobotLimits
from linesim.config.panels import MAX_PANEL_LENGTH
from linesim.config.placement import PlacementConfig
from linesim.config.robot import RobotConfig

CostKind = Literal["time", "euclid"]

#: Names of the path-planning methods (3.2) a layout may name; the methods themselves live
#: in ``linesim.optimize.paths`` (``register_method`` adds its name here, so a layout that
#: names a method is checked when it is loaded, not when the first program is planned).
PATH_METHODS: set[str] = {"l2r", "nn", "aco", "ls", "lsrh"}


class AntColonyConfig(Model):
    """Ant Colony Algorithm parameters (3.2.3, Table 3.1)."""

    alpha: int = Param(
        1, ge=0, le=20, source="thesis Table 3.1", doc="pheromone exponent alpha of (3.10)")
    beta: int = Param(
        5, ge=0, le=20, source="thesis Table 3.1", doc="heuristic exponent beta of (3.10)")
    rho: float = Param(
        0.2, gt=0.0, le=1.0, unit="1", source="thesis Table 3.1",
        doc="evaporation rate rho of (3.12)")
    ants: int | None = Param(
        None, ge=1, le=10_000, source="thesis Table 3.1", doc="population size M; null: M = n")
    iterations: int = Param(
        70, ge=1, le=100_000, source="thesis Table 3.1", doc="iterations Theta")
    elitist_weight: float = Param(
        1.0, ge=0.0, le=1000.0, source="thesis Table 3.1",
        doc="elitist-ant weight epsilon of (3.17)")
    # 3.2.3 "Start solution": l2r and nn are added to the set of start solutions.  We let them
    # deposit pheromone (3.13) once before the first iteration, as if they were ants of
    # iteration 0; the better one also seeds the elitist ant (Algorithm 3, lines 7-12).
    # Assumption (the thesis does not say how they enter besides the elitist ant).
    start_deposit: bool = Param(
        True, source="assumption; 3.2.3",
        doc="the l2r and nn start solutions deposit pheromone before iteration 1")


class LocalSearchConfig(Model):
    """3-exchange Local Search (3.2.4): from each start solution, at most I = 4 n iterations."""

    iterations_per_node: int = Param(
        4, ge=1, le=1000, source="thesis 3.2.4: I = 4n",
        doc="iterations I per node: I = iterations_per_node n")
    starts: tuple[Literal["l2r", "nn"], ...] = Param(
        ("l2r", "nn"), min_length=1, strict=False, source="thesis 3.2.2, 3.2.4",
        doc="start solutions")
    # Extension, not in the thesis: after Local Search converges, kick the path with a
    # random 4-exchange and search again, keeping the best (iterated local search).
    restarts: int = Param(
        0, ge=0, le=1000, source="linesim",
        doc="kicked restarts per start solution (an extension; 0: the thesis)")


#: The thesis's horizons (3.2.4: h_o = 5 h_i = 20, h_i = 4); the thesis figures use them.
THESIS_H_O = 20
THESIS_H_I = 4


class RecedingHorizonConfig(Model):
    """Local Search Receding Horizon (3.2.4, Algorithm 4): h_o = 30, h_i = 8 (thesis: 20, 4).

    ASSUMPTION (a documented change of the thesis's setting): h_o = 30 and h_i = 8 instead of
    the thesis's h_o = 5 h_i = 20, h_i = 4.  On travel-time costs (3.5), the plant's, the
    thesis's horizons end 2.2-3.3 % above LKH-3 on Example-B-sized instances (1000 nodes on
    50 m x 0.5 m); a wider window (h_o = 30) brings it within 1.7 % (worst of 6 instances,
    mean 1.5 %), and moving it on by 8 instead of 4 positions halves the number of windows:
    about 2.1 times the thesis's time instead of 3.4 times it (paired runs on the same six
    instances, ``benchmarks/bench_paths.py --target``: 23 ms CPU per 1000-node path, slowest
    25 ms, within the 50 ms asked of it; the thesis's horizons 11 ms; h_o = 30 with h_i = 4:
    1.2 % in 37 ms).  With the Euclidean costs of 3.2.5 all are within 1.3 %.  Zones of up to
    h_o + 2 patches are one window either way.
    """

    h_o: int = Param(
        30, ge=2, le=1000, source="linesim (thesis 3.2.4: h_o = 5 h_i = 20)",
        doc="optimisation horizon h_o (an assumption: 30 instead of the thesis's 20)")
    h_i: int = Param(
        8, ge=1, le=1000, source="linesim (thesis 3.2.4: h_i = 4)",
        doc="implementation horizon h_i (an assumption: 8 instead of the thesis's 4)")
    # Extension, not in the thesis (0 = Algorithm 4): kicked Local Search restarts per window.
    restarts: int = Param(
        0, ge=0, le=1000, source="linesim",
        doc="kicked Local Search restarts per window (an extension; 0: Algorithm 4)")

    @model_validator(mode="after")
    def _horizons(self) -> RecedingHorizonConfig:
        if self.h_i >= self.h_o:
            raise PathValueError(
                "h_i", f"implementation horizon h_i={self.h_i} must be smaller than the "
                f"optimisation horizon h_o={self.h_o} (3.2.4)"
            )
        return self


class PathConfig(Model):
    """Which path-planning method, with which costs and parameters (3.2)."""

    method: str = Param(
        "lsrh", min_length=1, source="thesis 3.2; lsrh, 3.2.5",
        doc="path-planning method: l2r, nn, aco, ls, lsrh or a registered one")
    cost: CostKind = Param(
        "time", source="thesis 3.2", doc="arc cost: travel time (3.5) or Euclidean distance")
    time_budget: float | None = Param(
        None, gt=0.0, le=3600.0, unit="s", source="thesis 3.2.5",
        doc="anytime budget per plan; null: unlimited")
    seed: int = Param(
        0, ge=0, le=2**63 - 1, source="linesim",
        doc="seed used when no random generator is passed")

    @field_validator("method")
    @classmethod
    def _known_method(cls, v: str) -> str:
        if v not in PATH_METHODS:
            near = difflib.get_close_matches(v, sorted(PATH_METHODS), n=1)
            raise ValueError(f"unknown path-planning method {v!r}; expected one of "
                             f"{', '.join(sorted(PATH_METHODS))}"
                             + (f" (did you mean {near[0]!r}?)" if near else ""))
        return v

    # 3.2.2 Patch clustering: the clustered problem uses p_{i,1}, the first patch of each
    # defect, as its node.  "centroid" (mean of the patches) is offered as an alternative.
    cluster_node: Literal["first", "centroid"] = Param(
        "first", source="thesis 3.2.2",
        doc="the node that stands for a defect's patches: the first patch p_{i,1} or their "
            "centroid")
    aco: AntColonyConfig = Field(default_factory=AntColonyConfig)
    ls: LocalSearchConfig = Field(default_factory=LocalSearchConfig)
    lsrh: RecedingHorizonConfig = Field(default_factory=RecedingHorizonConfig)


class OptimizerConfig(Model):
    """The optimisation stack's own settings (3, 5.1): a plant layout's ``optimizer`` section.

    The robot geometry the programs are planned for (conveyor and light-barrier positions) and
    the axis limits their predicted times use belong to the robot and to the layout's
    ``limits``; :class:`ProgramConfig` adds them from there.
    """

    x_ho: float = Param(
        0.375, gt=0.0, le=MAX_PANEL_LENGTH, unit="m", source="thesis 5.1, Figure 3.9",
        doc="handover position: HO1 at x_ho, HO2 at L - x_ho")
    # 5.1: x_fi = [0, y_cnv1]; "the longitudinal position is irrelevant".
    x_fi: float = Param(
        0.0, ge=-MAX_PANEL_LENGTH, le=MAX_PANEL_LENGTH, unit="m", source="thesis 5.1: 0",
        doc="longitudinal feed-in position")
    # The patch placement's own settings (3.1; patch radius R = 15 mm there).
    placement: PlacementConfig = Field(default_factory=PlacementConfig)
    path: PathConfig = Field(default_factory=PathConfig)


_ROBOT = RobotConfig.model_fields


class ProgramConfig(OptimizerConfig):
    """Everything the per-side processing program (5.1) depends on: the optimiser settings,
    the robot's feed-in, handover and move-out geometry, and the axis limits (3.5).

    The geometry fields are the robot's own (:class:`~linesim.config.robot.RobotConfig`:
    the same default, bounds and description); a plant builds this from its layout with
    :meth:`~linesim.config.plant.PlantLayout.program_config`.
    """

    y_cnv1: float = _ROBOT["y_cnv1"]
    y_cnv2: float = _ROBOT["y_cnv2"]
    x_lb21: float = _ROBOT["x_lb21"]
    limits: RobotLimits = Field(default_factory=RobotLimits)
