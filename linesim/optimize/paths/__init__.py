"""Path planning (thesis 3.2): the order in which the robot visits the patch positions.

``plan_path`` solves the open-path problem (3.6) - (3.7) from the node of lowest x to the
node of highest x with one of the registered methods: ``l2r`` (3.8), ``nn`` (3.9), ``aco``
(Ant Colony, 3.2.3), ``ls`` (3-exchange Local Search, 3.2.4) and ``lsrh`` (Local Search
Receding Horizon, 3.2.4).  The hot loops are compiled (numba) in ``_kernels``.
"""

from linesim.optimize.paths.methods import (
    METHODS,
    PathMethod,
    PathProblem,
    left_to_right,
    register_method,
)
from linesim.optimize.paths.planner import EXACT_CLUSTER_SIZE, PathResult, plan_path, warm_up

__all__ = [
    "EXACT_CLUSTER_SIZE",
    "METHODS",
    "PathMethod",
    "PathProblem",
    "PathResult",
    "left_to_right",
    "plan_path",
    "register_method",
    "warm_up",
]
