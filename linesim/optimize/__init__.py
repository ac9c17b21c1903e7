"""The per-side optimisation stack: sanity check (3.1.4), patch placement (3.1), path
planning (3.2) and the processing program."""

from linesim.optimize.placement import Placement, place_patches  # noqa: E402,F401
from linesim.optimize.sanity import sanity_check  # noqa: E402,F401

from linesim.optimize.costs import cost_matrix, pair_costs, path_cost  # noqa: E402,F401
from linesim.optimize.paths import METHODS, PathResult, plan_path, register_method  # noqa: E402,F401
from linesim.optimize.program import (  # noqa: E402,F401
    Move,
    Program,
    build_program,
    panel_to_robot,
    program_from_patches,
    program_from_placements,
)
