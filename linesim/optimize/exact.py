"""Exact patch placement: the fewest circles of radius R that cover a defect (3.1a, 3.1b).

3.1.3: minimising the number of patches "has the largest contribution to savings of both
production time and wood", so it is "worth computing the global minimum of patches required
for each defect, even at higher computational costs".  The lattice search (Algorithm 1) gives
the minimum over the poses of one tessellation, an upper bound; this module computes the
minimum over all centres, with a proof:

Lower bound (a relaxation, so valid under every constraint of (3.1b)).
    Any covering of the defect covers every finite set P of its points.  The fewest disks of
    radius R that cover P is a set-covering problem over a finite candidate set: the feasible
    centres of a disk covering a subset S of P are the intersection of the disks of radius R
    about the points of S, a convex region with a vertex at an intersection point of two of
    their circles (or, when it is one whole disk, its centre, a point of S).  So the points of
    P and the pairwise intersection points of their circles are enough (Drezner's
    discretisation of the planar covering problem).  Candidates whose covered subset is
    contained in another's are dropped (they never help a covering), and the integer
    programme is solved by HiGHS (``scipy.optimize.milp``); its dual bound, rounded up, is a
    lower bound of the patch count.  Refining P (adding points where a candidate covering
    leaves the defect uncovered) raises the bound.

Upper bound.
    The incumbent is the lattice result (``"reduce"``: Algorithm 1, dropping and refinement).
    Every covering of P found by the integer programme is a start for a continuous polish,
    the minimax Lloyd iteration: the defect is split into the Voronoi cells of the centres
    (exactly, shapely), every centre moves to the centre of the minimum enclosing circle of
    its cell; the largest of those radii never grows and, once it is at most R, the circles
    provably cover the defect.  Pairs closer than the overlap limit allows are pushed apart.
    A polished covering replaces the incumbent only if it has fewer patches, the exact
    shapely coverage check holds and every constraint of (3.1b) does
    (:func:`linesim.optimize.placement.check_constraints`).  Where the polish fails, the
    points of the defect farthest from its centres join P and the programme is solved again.

The method stops when the lower bound reaches the incumbent (the count is proved optimal),
when the candidate coverings stop changing, or when its work is done: a fixed number of
set-covering rounds (each programme limited in branch-and-bound nodes), of starts per count
and of further attempts at one fewer, so the same defect gives the same placement on every
machine.  A deadline is an optional extra cap (anytime: the incumbent is always a valid
placement, never more patches than the lattice's).

Under an overlap limit (centres at least ``dmin`` apart, (3.1b)) the lower bound stays the
unconstrained one, so it mostly cannot prove the incumbent optimal; the starts then descend
projected onto the limit (:func:`separated_descent`) and the search begins at one patch fewer
than the incumbent.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import shapely
from numba import njit
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import csc_array
from shapely.geometry import Polygon

from linesim.optimize import _placement_kernels as _k

__all__ = ["ExactResult", "cover_lower_bound", "exact_cover", "polish_cover",
           "separated_descent"]

#: Relative tolerance of "a candidate covers a point" in the lower bound: intersection points
#: lie on both circles up to rounding, so the test is |p - c| <= R (1 + COVER_RTOL).  The bound
#: is thus proved for disks of radius R (1 + 1e-9): 15 fm larger for R = 15 mm.
COVER_RTOL = 1e-9

#: Spacing of the defect's points from which P is drawn, in units of R: its boundary every
#: R/8, its interior on a square grid of R/4.
BOUNDARY_STEP = 1.0 / 8.0
INTERIOR_STEP = 1.0 / 4.0

#: Branch-and-bound nodes of one set-covering programme (HiGHS ``mip_max_nodes``): its work
#: bound instead of a clock.  The programmes of a defect of a panel solve in a few nodes;
#: one stopped by the limit still gives a valid (weaker) dual bound.
NODE_LIMIT = 10_000


@dataclass(frozen=True)
class ExactResult:
    """What :func:`exact_cover` found.

    Attributes
    ----------
    centers : (k, 2) array or None
        A covering with fewer patches than the incumbent that meets the constraints, or None.
    lower_bound : int
        Proved: no covering of the defect by fewer circles of radius R exists.
    rounds : int
        Integer programmes solved.
    stopped_early : bool
        The time budget ran out before the lower bound met the best count.
    """

    centers: np.ndarray | None
    lower_bound: int
    rounds: int
    stopped_early: bool


# ----------------------------------------------------------------------------------------
# Points, candidates and the set-covering programme


def defect_points(defect: Polygon, radius: float) -> np.ndarray:
    """The points P may be drawn from: the boundary every R/8, the interior on an R/4 grid."""
    b = shapely.get_coordinates(shapely.segmentize(defect.exterior, BOUNDARY_STEP * radius))[:-1]
    x0, y0, x1, y1 = defect.bounds
    h = INTERIOR_STEP * radius
    mx, my = np.meshgrid(np.arange(x0 + h / 2, x1, h), np.arange(y0 + h / 2, y1, h))
    gx, gy = mx.ravel(), my.ravel()
    inside = shapely.contains_xy(defect, gx, gy)
    return np.concatenate([b, np.c_[gx[inside], gy[inside]]])


def farthest_points(pool: np.ndarray, m: int, first: np.ndarray | None = None) -> np.ndarray:
    """``m`` points of ``pool`` spread by farthest-point sampling (after ``first``, if given)."""
    if first is None or len(first) == 0:
        chosen = [int(np.argmax(np.hypot(*(pool - pool.mean(axis=0)).T)))]
        d = np.hypot(*(pool - pool[chosen[0]]).T)
    else:
        chosen = []
        d = np.min(np.hypot(*(pool[:, None, :] - first[None, :, :]).transpose(2, 0, 1)), axis=1)
    while len(chosen) < m:
        i = int(np.argmax(d))
        if d[i] <= 0.0:
            break
        chosen.append(i)
        d = np.minimum(d, np.hypot(*(pool - pool[i]).T))
    return pool[chosen]


def candidate_centres(points: np.ndarray, radius: float) -> np.ndarray:
    """The points and the intersection points of every two of their circles of radius R."""
    n = len(points)
    i, j = np.triu_indices(n, 1)
    v = points[j] - points[i]
    d = np.hypot(v[:, 0], v[:, 1])
    ok = (d > 0) & (d <= 2.0 * radius)
    i, j, v, d = i[ok], j[ok], v[ok], d[ok]
    mid = 0.5 * (points[i] + points[j])
    h = np.sqrt(np.maximum(radius**2 - (0.5 * d) ** 2, 0.0)) / d
    perp = np.c_[-v[:, 1], v[:, 0]] * h[:, None]
    return np.concatenate([points, mid + perp, mid - perp])


@njit(cache=True)
def _maximal_columns(bits, order):
    """Indices of the columns (rows of ``bits``, packed point sets) that no other contains.

    ``order`` lists the columns by falling count of covered points, so a column can only be
    contained in one before it; equal sets keep their first.
    """
    keep = np.empty(order.size, dtype=np.int64)
    m = 0
    w = bits.shape[1]
    for q in range(order.size):
        c = order[q]
        dominated = False
        for t in range(m):
            k = keep[t]
            sub = True
            for b in range(w):
                if bits[c, b] & ~bits[k, b]:
                    sub = False
                    break
            if sub:
                dominated = True
                break
        if not dominated:
            keep[m] = c
            m += 1
    return keep[:m]


def maximal_candidates(cands: np.ndarray, points: np.ndarray, radius: float
                       ) -> tuple[np.ndarray, np.ndarray]:
    """The candidates whose covered point set is maximal, and their (points x kept) matrix."""
    d2 = ((cands[:, None, :] - points[None, :, :]) ** 2).sum(axis=2)
    cov = d2 <= (radius * (1.0 + COVER_RTOL)) ** 2
    cnt = cov.sum(axis=1)
    use = cnt > 0
    idx = np.flatnonzero(use)
    bits = np.packbits(cov[use], axis=1).view(np.uint8)
    pad = (-bits.shape[1]) % 8
    if pad:
        bits = np.pad(bits, ((0, 0), (0, pad)))
    bits = np.ascontiguousarray(bits).view(np.uint64)
    order = np.argsort(-cnt[use], kind="stable").astype(np.int64)
    keep = idx[_maximal_columns(bits, order)]
    return cands[keep], cov[keep].T


def solve_cover(cov: np.ndarray, time_limit: float | None = None
                ) -> tuple[np.ndarray | None, float]:
    """Fewest columns of ``cov`` (points x candidates) that cover every row (HiGHS).

    Bounded by work (``NODE_LIMIT`` branch-and-bound nodes; HiGHS is deterministic, so the
    same programme gives the same answer on every machine), and by ``time_limit`` [s] only
    when one is given.  Returns (chosen column indices or None, proved lower bound of their
    number).
    """
    n_pts, n_c = cov.shape
    options: dict = {"node_limit": NODE_LIMIT, "disp": False}
    if time_limit is not None:
        options["time_limit"] = max(time_limit, 1e-3)
    res = milp(
        c=np.ones(n_c),
        constraints=LinearConstraint(csc_array(cov.astype(np.float64)), lb=1.0, ub=np.inf),
        integrality=np.ones(n_c),
        bounds=Bounds(0.0, 1.0),
        options=options,
    )
    bound = getattr(res, "mip_dual_bound", None)
    if bound is None or not np.isfinite(bound):
        bound = res.fun if res.status == 0 else 1.0
    chosen = None if res.x is None else np.flatnonzero(res.x > 0.5)
    return chosen, float(bound)


def cover_lower_bound(points: np.ndarray, radius: float, time_limit: float | None = None
                      ) -> tuple[int, np.ndarray | None]:
    """(proved minimum number of circles of radius R covering ``points``, one such covering)."""
    cands, cov = maximal_candidates(candidate_centres(points, radius), points, radius)
    chosen, bound = solve_cover(cov, time_limit)
    lb = max(1, math.ceil(bound - 1e-6))
    return lb, None if chosen is None else cands[chosen]


# ----------------------------------------------------------------------------------------
# Continuous polish


def _frame(defect: Polygon, radius: float) -> Polygon:
    """A box around the defect that every Voronoi cell of its centres is cut to."""
    x0, y0, x1, y1 = defect.bounds
    return shapely.box(x0 - 4 * radius, y0 - 4 * radius, x1 + 4 * radius, y1 + 4 * radius)


def _cells(c: np.ndarray, defect: Polygon, frame: Polygon) -> np.ndarray:
    """The defect split into the Voronoi cells of the centres ``c`` (in their order)."""
    if len(c) == 1:
        return np.array([defect], dtype=object)
    # Coincident centres (a start may have them) share one cell: GEOS refuses repeated
    # input points, so the cells are made for the distinct ones and the repeats get none.
    uniq, first = np.unique(c, axis=0, return_index=True)
    out = np.full(len(c), shapely.Polygon(), dtype=object)
    if len(uniq) == 1:
        out[first[0]] = defect
        return out
    cells = shapely.get_parts(shapely.voronoi_polygons(shapely.multipoints(uniq),
                                                       extend_to=frame, ordered=True))
    out[first] = shapely.intersection(cells, defect)
    return out


def _cell_circles(cells: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimum enclosing circle (centre, radius) of every cell; an empty cell keeps its centre
    with radius 0."""
    xy, which = shapely.get_coordinates(cells, return_index=True)
    k = len(c)
    starts = np.searchsorted(which, np.arange(k + 1)).astype(np.int64)
    out = np.empty((k, 2))
    _k.min_enclosing_circles(np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1]),
                             starts, out)
    empty = np.isnan(out[:, 0])
    out[empty] = c[empty]
    rad = np.zeros(k)
    if len(xy):
        dist = np.hypot(*(xy - out[which]).T)
        np.maximum.at(rad, which, dist)
    return out, rad


def polish_cover(centres: np.ndarray, defect: Polygon, radius: float, dmin: float,
                 iterations: int, deadline: float | None = None,
                 push=None) -> tuple[np.ndarray, float]:
    """Minimax Lloyd iteration on ``centres``; returns (centres, covering radius bound).

    The bound is the largest minimum-enclosing radius of the cells at the returned centres
    (they cover the defect with circles of that radius); ``push(c, dmin)`` keeps pairs at
    least ``dmin`` apart (the overlap limit) after every step.
    """
    c = np.asarray(centres, dtype=float).reshape(-1, 2).copy()
    frame = _frame(defect, radius)
    best_c, best_r = c, math.inf
    stall = 0
    for _ in range(iterations):
        if deadline is not None and time.perf_counter() > deadline:
            break
        new, rad = _cell_circles(_cells(c, defect, frame), c)
        rho = float(rad.max())
        if push is not None and dmin > 0:
            moved = push(new, dmin)
            if not np.array_equal(moved, new):
                # pushed apart: the covering radius of the pushed centres, exactly
                new = moved
                rho = _cover_radius(new, defect, frame)
        if rho < best_r * (1 - 1e-9):
            best_c, best_r = new, rho
            stall = 0
        else:
            stall += 1
        if best_r <= radius * (1 - 1e-7) or stall >= 8:
            break
        c = new
    return best_c, best_r


def _cover_radius(c: np.ndarray, defect: Polygon, frame: Polygon) -> float:
    """Covering radius of the defect by the centres ``c``: the farthest point of each cell
    from its own centre (the cells' vertices, exact for polygons)."""
    cells = _cells(c, defect, frame)
    xy, which = shapely.get_coordinates(cells, return_index=True)
    if not len(xy):
        return 0.0
    return float(np.hypot(*(xy - c[which]).T).max())


def kcentre_descent(points: np.ndarray, c: np.ndarray, iterations: int
                    ) -> tuple[np.ndarray, float]:
    """Minimax Lloyd iteration on a point set: every point to its nearest centre, every
    centre to the centre of the minimum enclosing circle of its points; returns (centres,
    largest cluster radius)."""
    c = np.asarray(c, dtype=float).copy()
    px = np.ascontiguousarray(points[:, 0])
    py = np.ascontiguousarray(points[:, 1])
    prev = None
    rho = math.inf
    for _ in range(iterations):
        d2 = (px[:, None] - c[None, :, 0]) ** 2 + (py[:, None] - c[None, :, 1]) ** 2
        a = d2.argmin(axis=1)
        if prev is not None and np.array_equal(a, prev):
            break
        prev = a
        c = _cluster_centres(px, py, a, c)
    d = np.sqrt(((points[:, None, :] - c[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
    rho = float(d.max()) if len(d) else 0.0
    return c, rho


def separated_descent(points: np.ndarray, c: np.ndarray, iterations: int, dmin: float, push
                      ) -> tuple[np.ndarray, float]:
    """:func:`kcentre_descent` projected onto the overlap limit: after every step the pairs
    closer than ``dmin`` are pushed apart (``push(c, dmin)``); returns the iterate, among
    those whose pairs are all at least ``dmin`` apart, that leaves the points least far from
    its centres (centres, that radius; infinite when the push left some pair closer).

    Under the lattice's overlap limit a covering of the points by unconstrained circles
    mostly has neighbours closer than ``dmin``; pushed apart, it no longer covers.  This
    radius, not the unconstrained one, says whether a start is worth the exact polish.
    """
    c = push(np.asarray(c, dtype=float), dmin)
    px = np.ascontiguousarray(points[:, 0])
    py = np.ascontiguousarray(points[:, 1])
    best_c, best_rho = c, math.inf
    prev = None
    for _ in range(iterations):
        d2 = (px[:, None] - c[None, :, 0]) ** 2 + (py[:, None] - c[None, :, 1]) ** 2
        a = d2.argmin(axis=1)
        rho = float(np.sqrt(d2[np.arange(len(a)), a].max())) if len(a) else 0.0
        if rho < best_rho and _separated(c, dmin):
            best_c, best_rho = c, rho
        if prev is not None and np.array_equal(a, prev):
            break
        prev = a
        c = push(_cluster_centres(px, py, a, c), dmin)
    return best_c, best_rho


def _cluster_centres(px: np.ndarray, py: np.ndarray, a: np.ndarray, c: np.ndarray
                     ) -> np.ndarray:
    """The step of the minimax Lloyd iteration: the centre of the minimum enclosing circle
    of the points ``a`` assigns to each centre of ``c`` (a centre without points stays)."""
    k = len(c)
    o = np.argsort(a, kind="stable")
    starts = np.searchsorted(a[o], np.arange(k + 1)).astype(np.int64)
    out = np.empty((k, 2))
    _k.min_enclosing_circles(px[o], py[o], starts, out)
    empty = np.isnan(out[:, 0])
    out[empty] = c[empty]
    return out


def _separated(c: np.ndarray, dmin: float) -> bool:
    """Every pair of the centres ``c`` at least ``dmin`` apart (up to rounding)."""
    if len(c) < 2:
        return True
    i, j = np.triu_indices(len(c), 1)
    return bool(np.hypot(*(c[i] - c[j]).T).min() >= dmin * (1.0 - 1e-9))


def _random_start(points: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """k-means++ seeding (D^2 sampling) of ``k`` centres among ``points``."""
    c = [points[rng.integers(len(points))]]
    d2 = ((points - c[0]) ** 2).sum(axis=1)
    while len(c) < k:
        tot = d2.sum()
        i = int(rng.choice(len(points), p=d2 / tot)) if tot > 0 else int(rng.integers(len(points)))
        c.append(points[i])
        d2 = np.minimum(d2, ((points - points[i]) ** 2).sum(axis=1))
    return np.array(c)


def find_cover(defect: Polygon, radius: float, k: int, starts: list[np.ndarray], accept,
               *, dmin: float, push, deadline: float | None, n_random: int,
               rng: np.random.Generator, points: np.ndarray, rounds: int = 8,
               separate: bool = False) -> tuple[np.ndarray | None, float]:
    """A covering of the defect by ``k`` circles that ``accept`` takes (or None), and the
    smallest radius with which a start covered the defect's points.

    Every start (the given ones, then ``n_random`` k-means++ seedings) goes through the
    minimax descent on the defect's points; the best few are polished: the points of the
    defect that the centres leave farther than R (exactly: the vertices of their Voronoi
    cells, shapely) join the point set and the descent goes on from where it stopped, until
    nothing is left uncovered (then ``accept`` decides) or the points cannot be covered.
    With ``separate`` (and an overlap limit ``dmin``), the descent is projected onto the
    limit (:func:`separated_descent`), so that only starts that cover the points with their
    centres ``dmin`` apart are polished.
    """
    tries = [s for s in starts if len(s) == k]
    tries += [_random_start(points, k, rng) for _ in range(n_random)]
    sep = separate and push is not None and dmin > 0

    def descent(pts: np.ndarray, c0: np.ndarray) -> tuple[np.ndarray, float]:
        if sep:
            return separated_descent(pts, c0, 40, dmin, push)
        return kcentre_descent(pts, c0, 40)

    found = []
    for c0 in tries:
        if deadline is not None and time.perf_counter() > deadline:
            break
        c1, rho1 = descent(points, c0)
        found.append((rho1, c1))
    found.sort(key=lambda t: t[0])
    best_rho = found[0][0] if found else math.inf
    frame = _frame(defect, radius)
    for rho, c in found[:3]:
        if rho > radius * 1.03:
            break
        if deadline is None or time.perf_counter() < deadline:
            # the exact minimax polish on the Voronoi cells
            cp, rp = polish_cover(c, defect, radius, dmin, 30, deadline, push)
            if rp <= radius * (1 - 1e-7) and accept(cp):
                return cp, rp
        if rho > radius * (1 + 1e-9):
            continue
        pts = points
        for _ in range(rounds):
            if deadline is not None and time.perf_counter() > deadline:
                return None, best_rho
            if push is not None and dmin > 0:
                c = push(c, dmin)
            far = _uncovered_vertices(c, defect, frame, radius, 16)
            if not len(far):
                if accept(c):
                    return c, rho
                break
            pts = np.concatenate([pts, far])
            c, rho = descent(pts, c)
            if rho > radius * (1 + 1e-9):
                break
    return None, best_rho


def _uncovered_vertices(c: np.ndarray, defect: Polygon, frame: Polygon, radius: float,
                        m: int) -> np.ndarray:
    """Up to ``m`` vertices of the Voronoi cells (within the defect) farther than R from
    their centre, farthest first; none when the circles cover the defect."""
    xy, which = shapely.get_coordinates(_cells(c, defect, frame), return_index=True)
    d = np.hypot(*(xy - c[which]).T)
    o = np.argsort(-d, kind="stable")
    o = o[d[o] > radius * (1 - 1e-7)]
    return xy[o[:m]]


# ----------------------------------------------------------------------------------------
# The method


def exact_cover(
    defect: Polygon,
    radius: float,
    incumbent: int,
    accept,
    *,
    incumbent_centres: np.ndarray | None = None,
    dmin: float = 0.0,
    push=None,
    deadline: float | None = None,
    random_starts: int = 8,
    bound_rounds: int = 6,
    improve_rounds: int = 3,
    seed: int = 0,
    separate: bool = False,
) -> ExactResult:
    """Search for a covering with fewer than ``incumbent`` circles and prove a lower bound.

    ``accept(centres)`` returns True when a covering meets the constraints of (3.1b) and the
    exact coverage check (the caller's, so the same checks as every other method).  Counts
    are tried from ``incumbent - 1`` down, each from the integer programme's covering of P,
    the incumbent without one of its centres and ``random_starts`` seeded starts; the search
    stops at the first count that fails or at the lower bound.
    """
    ring = np.ascontiguousarray(shapely.get_coordinates(defect.exterior)[:-1])
    mec = np.empty((1, 2))
    _k.min_enclosing_circles(np.ascontiguousarray(ring[:, 0]), np.ascontiguousarray(ring[:, 1]),
                             np.array([0, len(ring)], dtype=np.int64), mec)
    lb = 1 if np.hypot(*(ring - mec[0]).T).max() <= radius else 2
    if lb >= incumbent:
        return ExactResult(None, lb, 0, False)
    rng = np.random.default_rng(seed)
    pool = defect_points(defect, radius)
    pts = farthest_points(pool, max(8, 3 * incumbent))
    milp_starts: list[np.ndarray] = []
    rounds = 0

    def bound(pts: np.ndarray) -> None:
        nonlocal lb, rounds
        left = None if deadline is None else deadline - time.perf_counter()
        if left is not None and left <= 0 and rounds > 0:
            return  # (the first round always runs: the bound is part of the answer)
        cands, cov = maximal_candidates(candidate_centres(pts, radius), pts, radius)
        chosen, b = solve_cover(cov, None if left is None else max(0.5 * left, 0.05))
        rounds += 1
        lb = max(lb, math.ceil(b - 1e-6))
        if chosen is not None:
            milp_starts.append(cands[chosen])

    best: np.ndarray | None = None
    best_n = incumbent
    frame = _frame(defect, radius)
    # The lower bound first (cheap for few patches): the programme's covering of P, the
    # points of the defect it leaves uncovered added to P, until the bound meets the
    # incumbent or a covering of P covers the defect (then it is optimal if accepted).
    for _ in range(bound_rounds):
        bound(pts)
        if lb >= best_n or not milp_starts:
            break
        c = milp_starts[-1]
        far = _uncovered_vertices(c, defect, frame, radius, 8)
        if not len(far):
            if len(c) < best_n and accept(c):
                best, best_n = c, len(c)
            break
        pts = np.concatenate([pts, far])
    if lb >= best_n:
        return ExactResult(best, lb, rounds, False)
    # Counts from the lower bound up: the first that a start covers is the answer.  After a
    # failure the next count is estimated from the radius the best start needed (coverage
    # scales with the square of the radius), never below the next count.  Under an overlap
    # limit with ``separate`` the bound is the unconstrained one, mostly below what the limit
    # allows: the search starts at one fewer than the incumbent (and goes down from a
    # covering it finds, below).
    k = best_n - 1 if separate and dmin > 0 else lb
    while k < best_n:
        starts = [m for m in milp_starts if len(m) == k]
        if incumbent_centres is not None and len(incumbent_centres) == k + 1:
            for i in np.argsort(_cell_sizes(incumbent_centres, defect, radius))[:2]:
                starts.append(np.delete(incumbent_centres, i, axis=0))
        found, rho = find_cover(defect, radius, k, starts, accept, dmin=dmin, push=push,
                                deadline=deadline, n_random=random_starts, rng=rng,
                                points=pool, separate=separate)
        if found is not None:
            best, best_n = found, k
            break
        if deadline is not None and time.perf_counter() > deadline:
            break
        k = max(k + 1, math.floor(k * (rho / radius) ** 2 * 0.97)) if np.isfinite(rho) else k + 1
    # Try one fewer again from more starts (the found covering without one of its centres
    # among them), ``improve_rounds`` times.
    tries = 0
    while best is not None and best_n - 1 >= lb and tries < improve_rounds:
        if deadline is not None and time.perf_counter() > deadline:
            break
        tries += 1
        starts = [np.delete(best, i, axis=0)
                  for i in np.argsort(_cell_sizes(best, defect, radius))[:3]]
        found, _ = find_cover(defect, radius, best_n - 1, starts, accept, dmin=dmin,
                              push=push, deadline=deadline, n_random=3 * random_starts,
                              rng=rng, points=pool, separate=separate)
        if found is not None:
            best, best_n = found, best_n - 1
    stopped = lb < best_n and deadline is not None and time.perf_counter() > deadline
    return ExactResult(best, lb, rounds, stopped)


def _cell_sizes(c: np.ndarray, defect: Polygon, radius: float) -> np.ndarray:
    """Area of each centre's Voronoi cell within the defect."""
    frame = _frame(defect, radius)
    return shapely.area(_cells(np.asarray(c, dtype=float), defect, frame))
