"""Patch placement parameters (thesis 3.1.2, 3.1.3; Symbols and Parameters chapter).

Every default is from the thesis where it gives one; the constraint values of (3.1b) are not
given there and are stated assumptions, documented at the field.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import model_validator

from linesim.config._base import Model, Param

#: Patch radius R [m] (Symbols chapter; 2.2.2: "a circular hole, which is 2R = 0.030 m").
PATCH_RADIUS = 0.015

#: Overlap of two lattice-neighbour patches (centre distance sqrt(3) R) as a fraction of one
#: patch area: the lens 2 R^2 acos(sqrt(3)/2) - (sqrt(3)/2) R^2 over pi R^2 = 0.0577.
#: The hexagonal covering (3.1.1, [90]) has exactly this overlap; 3.1.2 asks that "the
#: patches themselves must not overlap too much", i.e. no more than their lattice neighbours.
LATTICE_OVERLAP_FRACTION = (2.0 * math.acos(math.sqrt(3.0) / 2.0) - math.sqrt(3.0) / 2.0) / math.pi

PlacementMethod = Literal["hex", "reduce", "exact"]


class PlacementConfig(Model):
    """Settings of the patch placement (Algorithm 1, 3.1.2) and its constraints (3.1b).

    The pose grid: the defect is shifted by ``dx`` in ``[0, x_period)`` with step ``step_x``,
    by ``dy`` in ``[0, y_period)`` with step ``step_y`` and rotated by ``phi`` in
    ``[0, phi_period)`` with step ``step_phi`` against a tessellation of flat-topped hexagons
    of side ``radius``.  The thesis grid (3.1.2) is 2R x sqrt(3)R x pi/3 in 1 mm, 1 mm, pi/36
    steps: 30 * 26 * 12 = 9360 poses.
    """

    radius: float = Param(
        PATCH_RADIUS, gt=0, le=0.1, unit="m", source="thesis Symbols chapter, 2.2.2: 2R = 0.030 m",
        doc="patch radius R")
    step_x: float = Param(
        0.001, ge=1e-6, unit="m", source="thesis 3.1.2", doc="x step of the pose grid")
    step_y: float = Param(
        0.001, ge=1e-6, unit="m", source="thesis 3.1.2", doc="y step of the pose grid")
    step_phi: float = Param(
        math.pi / 36, ge=1e-6, unit="rad", source="thesis 3.1.2: pi/36",
        doc="rotation step of the pose grid")
    # 3.1.2: "moved over an x-distance of the width of a hexagon, 2R".  (For the flat-topped
    # tessellation a shift of 1.5 R in x combined with sqrt(3)/2 R in y already repeats the
    # pattern, so 2R is a superset of one period; we keep the thesis's 2R to get its 9360.)
    x_period_factor: float = Param(
        2.0, gt=0, le=4.0, unit="1", source="thesis 3.1.2: 2",
        doc="x range of the pose grid in units of R")
    # 3.1.2: "a y-distance of the height of a hexagon, sqrt(3) R".
    y_period_factor: float = Param(
        math.sqrt(3.0), gt=0, le=4.0, unit="1", source="thesis 3.1.2: sqrt 3",
        doc="y range of the pose grid in units of R")
    # 3.1.2: "rotated around pi/3, the pattern starts to repeat itself".
    phi_period: float = Param(
        math.pi / 3, gt=0, le=2 * math.pi, unit="rad", source="thesis 3.1.2: pi/3",
        doc="rotation range of the pose grid")

    # --- constraints (3.1b) -------------------------------------------------------------
    # ASSUMPTION: the thesis asks for "a minimum overlap with solid wood" without a value.
    # 10 % of the patch area on solid wood (inside the panel outline, outside the defect and
    # outside the other patches of the same defect).
    min_solid_fraction: float = Param(
        0.10, ge=0, le=1, unit="1", source="assumption; 3.1b",
        doc="least share of each patch's area on solid wood")
    # 3.1.2: "the patches themselves must not overlap too much": at most what two lattice
    # neighbours overlap (plus a relative tolerance for rounding), as a fraction of one patch.
    max_overlap_fraction: float = Param(
        LATTICE_OVERLAP_FRACTION * (1.0 + 1e-6), ge=0, le=1, unit="1",
        source="thesis 3.1.2: no more than lattice neighbours",
        doc="largest overlap of two patches, as a share of one patch's area")
    # 3.1 and 3.1.3: "the maximum number of patches per defect is limited due to quality
    # reasons" (no value given).  ASSUMPTION: 8; Figure 3.3 shows a six-patch defect accepted.
    max_patches: int = Param(
        8, ge=1, le=1000, source="assumption; 3.1, 3.1.3", doc="most patches per defect")
    # 2.4 / 3.1b: patch centres must lie on the panel (inside its outline).
    centers_on_panel: bool = Param(
        True, source="thesis 2.4, 3.1b", doc="patch centres must lie on the panel")

    # --- method -------------------------------------------------------------------------
    #: "hex": the thesis's Algorithm 1 as it is.  "reduce": the lattice optimum, then
    #: redundant circles dropped and a continuous local refinement (never more patches).
    method: PlacementMethod = Param(
        "reduce", source="thesis 3.1.2, 3.1.3; linesim",
        doc="hex: Algorithm 1 as it is; reduce: its optimum, then redundant patches dropped and a "
            "continuous refinement; exact: reduce as the incumbent, then the minimum over all "
            "centres by set covering with a proved lower bound, and a rescue before reject")
    # 3.1.3: "the algorithm can be terminated any time".  None: no limit (every method is then
    # bounded by work alone: the same programs on every machine).
    time_budget: float | None = Param(
        None, gt=0, le=600.0, unit="s", source="thesis 3.1.3 (anytime)",
        doc="time budget per defect; null: no limit")
    # 3.1.3: a defect that cannot be patched rejects its panel.  Before that, "reduce" and
    # "exact" search all centres (linesim.optimize.exact) for a covering within (3.1b).
    rescue: bool = Param(
        True, source="linesim (3.1.3: rejected panels)",
        doc="reduce, exact: a defect that no lattice pose patches within the constraints gets "
            "the exact search before its panel is rejected")
    # The rescue's search is bounded by work, not by the clock (unless time_budget is given),
    # so that a run gives the same programs on every machine: the set-covering programme's
    # coverings of the defect's points are its starts, plus this many seeded random ones.
    rescue_starts: int = Param(
        0, ge=0, le=1000, source="linesim",
        doc="rescue: seeded random starts of the exact search per patch count (besides the "
            "set-covering programme's coverings)")
    # The exact method is bounded by work, not by the clock (unless time_budget is given), so
    # that a run gives the same programs on every machine: this many set-covering rounds of
    # its lower bound, ``exact_starts`` seeded random starts per patch count, and
    # ``exact_improve`` further attempts at one patch fewer once a covering is found.
    exact_rounds: int = Param(
        6, ge=1, le=100, source="linesim",
        doc="exact: set-covering rounds of the lower bound (the defect's points refined "
            "between rounds)")
    exact_starts: int = Param(
        8, ge=0, le=1000, source="linesim",
        doc="exact: seeded random starts of the continuous polish per patch count")
    # Under the overlap limit the count is proved optimal by refuting one patch fewer on
    # points of the defect (linesim.optimize.exact.separated_infeasible), round by round;
    # few rounds by default, so that "exact" costs about what "reduce" costs.
    exact_proof_rounds: int = Param(
        1, ge=1, le=100, source="linesim",
        doc="exact, under the overlap limit: rounds of the proof that one patch fewer cannot "
            "cover the defect (on three-patch defects, and after a saving; more rounds prove "
            "more counts optimal, at about 1-2 ms a round)")
    exact_improve: int = Param(
        3, ge=0, le=100, source="linesim",
        doc="exact: further attempts at one patch fewer after a covering is found")
    #: "reduce": how many of the best lattice poses are tried for dropping circles.
    reduce_candidates: int = Param(
        2, ge=1, le=10000, source="linesim",
        doc="reduce: best lattice poses tried for dropping patches")
    #: "reduce": iterations of the continuous refinement (k-centre descent) per start, how
    #: many starts (a lattice solution minus one of its least useful patches) per level, and
    #: the spacing of the defect's sample points [m].
    refine_iterations: int = Param(
        15, ge=0, le=100000, source="linesim",
        doc="reduce: iterations of the continuous refinement per start")
    refine_starts: int = Param(
        1, ge=0, le=1000, source="linesim", doc="reduce: refinement starts per level")
    refine_spacing: float = Param(
        0.001, gt=0, le=0.01, unit="m", source="linesim",
        doc="reduce: spacing of the defect's sample points")
    #: "reduce": refine only placements of at most this many patches (larger ones rarely
    #: lose a patch under the overlap limit and cost the most).
    refine_max_count: int = Param(
        8, ge=0, le=1000, source="linesim",
        doc="reduce: refine placements of at most this many patches")

    @model_validator(mode="after")
    def _grid_not_empty(self) -> PlacementConfig:
        n = self.grid_shape
        if n[0] * n[1] * n[2] > 5_000_000:
            raise ValueError(
                f"pose grid has {n[0] * n[1] * n[2]} poses (shape {n}); expected at most 5e6"
            )
        return self

    @property
    def grid_shape(self) -> tuple[int, int, int]:
        """Number of (phi, dy, dx) grid values: (12, 26, 30) for the thesis grid."""
        r = self.radius
        return (
            _count(self.phi_period, self.step_phi),
            _count(self.y_period_factor * r, self.step_y),
            _count(self.x_period_factor * r, self.step_x),
        )

    @property
    def n_poses(self) -> int:
        a, b, c = self.grid_shape
        return a * b * c


def _count(period: float, step: float) -> int:
    # Values 0, step, 2 step, ... strictly below the period (rounded to tolerate 0.03/0.001).
    return max(1, math.ceil(period / step - 1e-9))
