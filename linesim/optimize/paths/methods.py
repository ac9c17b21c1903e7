"""The path-planning methods (3.2.2 - 3.2.4) behind one Protocol, and their registry.

A method takes a :class:`PathProblem` (nodes, fixed start and end, arc costs) and returns
a path and a status.  ``METHODS`` maps the names to the methods; :func:`register_method`
adds one (STYLE practice 9).  Methods never raise on a time budget: they return the best
path found so far (3.2.5, anytime).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Protocol, cast

import numpy as np
from numpy.typing import NDArray

from linesim.config import PathConfig, RobotLimits
from linesim.config.path import PATH_METHODS
from linesim.optimize.costs import COSTS, CostKind, cost_matrix, limits_array
from linesim.optimize.paths import _kernels as K

__all__ = [
    "METHODS",
    "PathMethod",
    "PathProblem",
    "left_to_right",
    "register_method",
]


@dataclass(frozen=True, eq=False)
class PathProblem:
    """An open-path problem: visit all ``xy`` from node ``start`` to node ``end`` (3.6).

    ``y_free`` marks nodes whose y is copied from their predecessor (only their x-move is
    paid, see :mod:`linesim.optimize.costs`).  ``deadline`` is an absolute
    ``time.perf_counter()`` value (``inf`` for no budget).
    """

    xy: NDArray[np.float64]
    start: int
    end: int
    cost: str = "time"
    limits: RobotLimits = field(default_factory=RobotLimits)
    y_free: NDArray[np.bool_] | None = None
    deadline: float = np.inf

    @property
    def n(self) -> int:
        return int(self.xy.shape[0])

    @cached_property
    def matrix(self) -> NDArray[np.float64]:
        """The full cost matrix (3.5), computed on first use."""
        return cost_matrix(self.xy, cast(CostKind, self.cost), self.limits, y_free=self.y_free)

    @property
    def no_y(self) -> NDArray[np.bool_]:
        return np.zeros(self.n, dtype=bool) if self.y_free is None else self.y_free

    def seed_state(self, rng: np.random.Generator) -> NDArray[np.uint64]:
        """A kernel PRNG state drawn from ``rng``."""
        return np.array([rng.integers(0, 2**63, dtype=np.uint64)], dtype=np.uint64)


class PathMethod(Protocol):
    """A path-planning method: ``(problem, config, rng) -> (path, status)``.

    ``path`` is a permutation of ``range(problem.n)`` with ``path[0] == problem.start`` and
    ``path[-1] == problem.end``; ``status`` is ``"converged"``, ``"iteration_limit"``,
    ``"time_budget"`` or ``"complete"`` (constructive methods).
    """

    def __call__(
        self, problem: PathProblem, config: PathConfig, rng: np.random.Generator
    ) -> tuple[NDArray[np.int64], str]: ...


def left_to_right(problem: PathProblem) -> NDArray[np.int64]:
    """(3.8): the nodes in ascending x (ties by y, then index) between start and end."""
    n = problem.n
    inner = np.ones(n, dtype=bool)
    inner[[problem.start, problem.end]] = False
    interior = np.flatnonzero(inner)  # (ascending; np.setdiff1d's answer at a tenth the cost)
    key = np.lexsort((interior, problem.xy[interior, 1], problem.xy[interior, 0]))
    return np.concatenate(([problem.start], interior[key], [problem.end])).astype(np.int64)


def _trivial(problem: PathProblem) -> NDArray[np.int64] | None:
    if problem.n <= 3:
        return left_to_right(problem)
    return None


def l2r(problem: PathProblem, config: PathConfig, rng: np.random.Generator):
    """From-left-to-right path (3.8)."""
    return left_to_right(problem), "complete"


def nn(problem: PathProblem, config: PathConfig, rng: np.random.Generator):
    """Nearest-neighbour path (3.9) from the start node."""
    if (p := _trivial(problem)) is not None:
        return p, "complete"
    return K.nearest_neighbour(problem.matrix, problem.start, problem.end), "complete"


def _starts(problem: PathProblem, names) -> list[NDArray[np.int64]]:
    out = []
    for name in names:
        if name == "l2r":
            out.append(left_to_right(problem))
        else:
            out.append(K.nearest_neighbour(problem.matrix, problem.start, problem.end))
    return out


def aco(problem: PathProblem, config: PathConfig, rng: np.random.Generator):
    """Ant Colony Algorithm (3.2.3, Algorithm 3, Table 3.1)."""
    if (p := _trivial(problem)) is not None:
        return p, "complete"
    c = config.aco
    starts = np.stack(_starts(problem, ("l2r", "nn")))
    best = starts[0].copy()
    status, _, _ = K.ant_colony(
        problem.matrix,
        starts,
        c.alpha,
        c.beta,
        c.rho,
        c.ants or problem.n,
        c.iterations,
        c.elitist_weight,
        c.start_deposit,
        problem.seed_state(rng),
        problem.deadline,
        best,
    )
    return best, K.STATUS[status]


def ls(problem: PathProblem, config: PathConfig, rng: np.random.Generator):
    """3-exchange Local Search from each start solution, I = 4n iterations each (3.2.4)."""
    if (p := _trivial(problem)) is not None:
        return p, "complete"
    C = problem.matrix
    best, j_best, st_best = None, np.inf, "converged"
    limit = config.ls.iterations_per_node * problem.n
    for p in _starts(problem, config.ls.starts):
        status, _ = K.refine(
            C, p, limit, config.ls.restarts, problem.seed_state(rng), problem.deadline
        )
        j = K.path_cost_kernel(C, p)
        if j < j_best:
            best, j_best = p, j
        if status == K.TIME_BUDGET:
            return best, "time_budget"
        if status == K.ITERATION_LIMIT:
            st_best = "iteration_limit"
    return best, st_best


def lsrh(problem: PathProblem, config: PathConfig, rng: np.random.Generator):
    """Local Search Receding Horizon (3.2.4, Algorithm 4) from the l2r path.

    The window costs are computed inside the kernel from the coordinates, so the full
    n x n matrix is never built (it would cost more than the search on 1000 nodes).
    """
    if (p := _trivial(problem)) is not None:
        return p, "complete"
    h = config.lsrh
    p = left_to_right(problem)
    status, _ = K.receding_horizon(
        problem.xy,
        problem.no_y,
        COSTS[problem.cost],
        limits_array(problem.limits),
        p,
        h.h_o,
        h.h_i,
        config.ls.iterations_per_node,
        h.restarts,
        problem.seed_state(rng),
        problem.deadline,
    )
    return p, K.STATUS[status]


#: The registered methods, by name.
METHODS: dict[str, PathMethod] = {"l2r": l2r, "nn": nn, "aco": aco, "ls": ls, "lsrh": lsrh}


def register_method(name: str, method: PathMethod, *, replace: bool = False) -> None:
    """Make ``method`` available to :func:`plan_path` as ``name``."""
    if name in METHODS and not replace:
        raise ValueError(f"path method {name!r} is already registered; pass replace=True")
    METHODS[name] = method
    PATH_METHODS.add(name)  # layouts may name it now
