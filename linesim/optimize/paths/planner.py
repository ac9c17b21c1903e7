"""``plan_path``: patch clustering (3.2.2), a method from the registry, expansion, result."""

from __future__ import annotations

import functools
import itertools
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from linesim.config import PathConfig, RobotLimits
from linesim.optimize.costs import _check_cost, _check_xy, cost_matrix, pair_costs
from linesim.optimize.paths import _kernels as K
from linesim.optimize.paths.methods import METHODS, PathProblem

__all__ = ["PathResult", "plan_path", "warm_up"]

#: Clusters of at most this many free patches are ordered exactly (all permutations);
#: larger ones by 3-exchange Local Search from the nearest-neighbour order.
EXACT_CLUSTER_SIZE = 7


@dataclass(frozen=True)
class PathResult:
    """A planned path.

    Attributes
    ----------
    order
        Node indices in visiting order; ``order[0]`` is the start node, ``order[-1]`` the end.
    cost
        Its cost J (3.7) [s for ``"time"``, m for ``"euclid"``], over all nodes.
    method, cost_kind
        What planned it, with which arc cost.
    computing_time
        Wall-clock time of the whole call [s].
    status
        ``"complete"``, ``"converged"``, ``"iteration_limit"`` or ``"time_budget"``.
    """

    order: NDArray[np.int64]
    cost: float
    method: str
    cost_kind: str
    computing_time: float
    status: str


def _order_cost(xy, order, cost, limits, y_free) -> float:
    if order.size < 2:
        return 0.0
    free = None
    if y_free is not None:
        free = y_free[order[:-1]] | y_free[order[1:]]
    return float(pair_costs(xy[order[:-1]], xy[order[1:]], cost, limits, y_free=free).sum())


@functools.cache
def _open_paths(m: int) -> NDArray[np.int64]:
    """Every path 0 -> (a permutation of 1..m-2) -> m-1, one per row (read-only)."""
    perms = np.array(list(itertools.permutations(range(1, m - 1))), dtype=np.int64)
    full = np.hstack(
        [np.zeros((len(perms), 1), np.int64), perms, np.full((len(perms), 1), m - 1, np.int64)]
    )
    full.flags.writeable = False
    return full


def _best_open_path(C: NDArray, rng: np.random.Generator) -> NDArray[np.int64]:
    """Best order of nodes 1..m-2 between fixed nodes 0 and m-1 of the small matrix ``C``."""
    m = C.shape[0]
    inner = np.arange(1, m - 1)
    if inner.size <= 1:
        return np.arange(m)
    if inner.size <= EXACT_CLUSTER_SIZE:
        full = _open_paths(m)
        costs = C[full[:, :-1], full[:, 1:]].sum(axis=1)
        return full[int(np.argmin(costs))].copy()
    p = K.nearest_neighbour(C, 0, m - 1)
    state = np.array([rng.integers(0, 2**63, dtype=np.uint64)], dtype=np.uint64)
    K.local_search(C, p, 4 * m, state, np.inf)
    return p


def _clusters(labels: ArrayLike, n: int, start: int, end: int) -> list[NDArray[np.int64]]:
    lab = np.asarray(labels)
    if lab.shape != (n,):
        raise ValueError(f"clusters must give one label per node, shape ({n},), got {lab.shape}")
    if lab.dtype.kind in "iu":
        # integer labels (the program's defects): grouped in Python, which for the few
        # nodes of a zone costs a fraction of np.unique; the same groups, in the same order
        # (by label, members ascending)
        members: dict[int, list[int]] = {}
        for i, v in enumerate(lab.tolist()):
            members.setdefault(v, []).append(i)
        groups = [np.array(members[v], dtype=np.intp) for v in sorted(members)]
    else:
        _, inv = np.unique(lab, return_inverse=True)
        groups = [np.flatnonzero(inv == g) for g in range(inv.max() + 1)]
    if len(groups) > 1:
        # The start and end node must begin / finish the path; if they share a cluster
        # with other clusters around, that cluster cannot be visited in one go: split it.
        out: list[np.ndarray] = []
        for g in groups:
            if start in g and end in g:
                out.extend(np.array([v]) for v in g)
            else:
                out.append(g)
        groups = out
    return groups


def plan_path(
    xy: ArrayLike,
    method: str | None = None,
    cost: str | None = None,
    *,
    limits: RobotLimits | None = None,
    config: PathConfig | None = None,
    clusters: ArrayLike | None = None,
    start: int | None = None,
    end: int | None = None,
    y_free: ArrayLike | None = None,
    rng: np.random.Generator | None = None,
    time_budget: float | None = None,
    _cost: bool = True,
) -> PathResult:
    """Minimum-cost Hamiltonian path through the nodes ``xy`` [m] (3.2.2, (3.6) - (3.7)).

    Parameters
    ----------
    xy
        ``(n, 2)`` node coordinates [m], patch positions in one frame (panel or robot).
    method
        ``"l2r"`` (3.8), ``"nn"`` (3.9), ``"aco"`` (3.2.3), ``"ls"`` or ``"lsrh"`` (3.2.4), or
        a name from :data:`METHODS`; default ``config.method`` (``"lsrh"``).
    cost
        ``"time"`` (3.5) or ``"euclid"``; default ``config.cost`` (``"time"``).
    limits
        Axis limits for the time cost; ``RobotLimits()`` by default.
    config
        Method parameters (Table 3.1, h_o, h_i, I = 4n); ``PathConfig()`` by default.
    clusters
        Optional ``(n,)`` labels; nodes with one label (the patches of one defect) are one
        node for planning, ``config.cluster_node`` (3.2.2: the first patch, p_{i,1}), and are
        visited consecutively in their own best order when the path is expanded (exactly
        for up to ``EXACT_CLUSTER_SIZE`` patches; the next cluster is represented by its
        node).
    start, end
        Fixed first / last node; default the node of lowest x (3.6c) and of highest x (3.6d).
    y_free
        Optional ``(n,)`` booleans: nodes that copy their predecessor's y (5.1 handovers).
    rng
        Seeded generator; ``np.random.default_rng(config.seed)`` by default.
    time_budget
        Wall-clock budget [s] for the whole call (default ``config.time_budget``); when it
        runs out the best path so far is returned with ``status == "time_budget"``.  The
        first call in a process loads the compiled kernels (about a second) before any
        budget check; call :func:`warm_up` once per process where that matters.
    """
    t0 = time.perf_counter()
    config = PathConfig() if config is None else config
    limits = RobotLimits() if limits is None else limits
    method = config.method if method is None else method
    cost = config.cost if cost is None else cost
    _check_cost(cost)
    if method not in METHODS:
        raise ValueError(f"path method must be one of {sorted(METHODS)}, got {method!r}")
    budget = config.time_budget if time_budget is None else time_budget
    if budget is not None and not budget > 0:
        raise ValueError(f"time_budget must be a positive number of seconds, got {budget!r}")
    deadline = np.inf if budget is None else t0 + float(budget)
    rng = np.random.default_rng(config.seed) if rng is None else rng
    pts = _check_xy(xy)
    n = pts.shape[0]
    if n == 0:
        raise ValueError("xy must hold at least one node, got 0")
    free = None
    if y_free is not None:
        free = np.asarray(y_free, dtype=bool)
        if free.shape != (n,):
            raise ValueError(f"y_free must have shape ({n},), got {free.shape}")
    order_x = np.lexsort((np.arange(n), pts[:, 1], pts[:, 0]))
    s = int(order_x[0]) if start is None else int(start)
    e = int(order_x[-1]) if end is None else int(end)
    for name, v in (("start", s), ("end", e)):
        if not 0 <= v < n:
            raise ValueError(f"{name} node must be in [0, {n - 1}], got {v}")
    if n == 1:
        order = np.array([s], dtype=np.int64)
        return PathResult(order, 0.0, method, cost, time.perf_counter() - t0, "complete")
    if s == e:
        raise ValueError(f"start and end node must differ for n={n} nodes, got {s} for both")

    groups = None if clusters is None else _clusters(clusters, n, s, e)
    if groups is None or all(g.size == 1 for g in groups):
        problem = PathProblem(pts, s, e, cost, limits, free, deadline)
        order, status = METHODS[method](problem, config, rng)
        order = np.asarray(order, dtype=np.int64)
    else:
        order, status = _plan_clustered(
            pts, groups, s, e, method, cost, limits, free, config, rng, deadline
        )
    # (``_cost=False``: a caller that uses only the order, the processing program, skips J)
    j = _order_cost(pts, order, cost, limits, free) if _cost else float("nan")
    return PathResult(order, j, method, cost, time.perf_counter() - t0, status)


def _plan_clustered(pts, groups, s, e, method, cost, limits, free, config, rng, deadline):
    """3.2.2 patch clustering: plan over one node per cluster, then expand each cluster."""
    reps = np.empty(len(groups), dtype=np.int64)
    rep_xy = np.empty((len(groups), 2))
    cs = ce = -1
    for g, members in enumerate(groups):
        if s in members:
            reps[g], cs = s, g
        elif e in members:
            reps[g], ce = e, g
        else:
            reps[g] = members[0]  # p_{i,1}
        if config.cluster_node == "centroid" and g not in (cs, ce):
            rep_xy[g] = pts[members].mean(axis=0)
        else:
            rep_xy[g] = pts[reps[g]]
    rep_free = None if free is None else free[reps]
    problem = PathProblem(rep_xy, cs, ce, cost, limits, rep_free, deadline)
    corder, status = METHODS[method](problem, config, rng)

    out: list[int] = []
    for pos, g in enumerate(corder):
        members = groups[g]
        if members.size == 1:
            out.append(int(members[0]))
            continue
        entry = s if g == cs else out[-1]
        exit_ = e if g == ce else int(reps[corder[pos + 1]])
        inner = [int(v) for v in members if v not in (entry, exit_)]
        nodes = np.array([entry, *inner, exit_], dtype=np.int64)
        nxy = np.vstack([pts[nodes[:-1]], rep_xy[corder[pos + 1]] if g != ce else pts[e]])
        nfree = None if free is None else free[nodes]
        sub = _best_open_path(cost_matrix(nxy, cost, limits, y_free=nfree), rng)
        seq = nodes[sub]
        if g == cs and g == ce:
            out.extend(int(v) for v in seq)
        elif g == cs:
            out.extend(int(v) for v in seq[:-1])  # entry = s is a member; exit is not
        elif g == ce:
            out.extend(int(v) for v in seq[1:])  # entry is the previous node
        else:
            out.extend(int(v) for v in seq[1:-1])
    return np.array(out, dtype=np.int64), status


def warm_up() -> float:
    """Load / compile every built-in method's kernels once; returns the time it took [s]."""
    t0 = time.perf_counter()
    xy = np.column_stack([np.linspace(0.0, 1.0, 8), np.tile([0.1, 0.4], 4)])
    for method in ("l2r", "nn", "aco", "ls", "lsrh"):
        for cost in ("time", "euclid"):
            plan_path(xy, method, cost, clusters=[0, 1, 1, 2, 3, 3, 4, 5], time_budget=10.0)
    return time.perf_counter() - t0
