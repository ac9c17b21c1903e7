"""The per-side optimisation stack: sanity check (3.1.4), patch placement (3.1), path
planning (3.2) and the processing program."""

from linesim import _numba_cache  # noqa: F401  (kernel cache keyed by the package; first)
from linesim.optimize.costs import cost_matrix, pair_costs, path_cost
from linesim.optimize.paths import METHODS, PathResult, plan_path, register_method
from linesim.optimize.placement import Placement, place_patches
from linesim.optimize.program import (
    Move,
    Program,
    build_program,
    panel_to_robot,
    program_from_patches,
    program_from_placements,
)
from linesim.optimize.sanity import sanity_check

__all__ = [
    "METHODS", "Move", "PathResult", "Placement", "Program", "build_program", "cost_matrix",
    "pair_costs", "panel_to_robot", "path_cost", "place_patches", "plan_path",
    "program_from_patches", "program_from_placements", "register_method", "sanity_check",
]
