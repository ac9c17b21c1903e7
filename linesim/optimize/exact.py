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

#: Under an overlap limit, the largest radius [R] with which a start's descent may leave the
#: defect's points for its covering to be polished (:func:`find_cover`).  The polish moves
#: the centres to cover the exact cells, which raises that radius by 1-7 % under the
#: lattice's limit and 1-2 % under 0.3: of the starts polished in bench_placement's
#: generated defects (20 panels), those that ended covered began at most 0.985 R from the
#: points (0.3 limit; none under the lattice's, where every polish in 0.990-1.008 R failed).
POLISH_REACH = 0.985

#: :data:`POLISH_REACH` under the lattice's overlap limit (centres at least sqrt(3) R apart,
#: the default) or a stricter one, where the polish's pushes raise the radius most: none of
#: the 33 starts polished there (0.990-1.008 R; bench_placement's 20 panels and 300
#: multi-patch defects of the 8 h envisaged shift) ended covered, and each polish costs
#: about as much as the lattice search of its defect.
LATTICE_POLISH_REACH = 0.97

#: Centre distance of two lattice neighbours [R] (the lattice's overlap limit, the default of
#: ``max_overlap_fraction``), less a rounding margin.
LATTICE_DISTANCE = math.sqrt(3.0) * (1.0 - 1e-6)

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
    half = np.sqrt(np.maximum(radius**2 - (0.5 * d) ** 2, 0.0))
    with np.errstate(over="ignore", invalid="ignore"):
        perp = np.c_[-v[:, 1], v[:, 0]] * (half / d)[:, None]
    bad = ~np.isfinite(perp).all(axis=1)
    if bad.any():
        # near-coincident points (d subnormal): the unit normal first, then the half chord
        u = v[bad] / d[bad, None]
        perp[bad] = np.c_[-u[:, 1], u[:, 0]] * half[bad, None]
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
    # (imported here: scipy.optimize costs ~0.5 s to import, and under the overlap limit
    # most defects are settled by the separated bound without a programme)
    from scipy.optimize import Bounds, LinearConstraint, milp
    from scipy.sparse import csc_array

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
# The lower bound under the overlap limit

#: Samples per circle of the feasible-centre regions in :func:`separated_infeasible` (their
#: arcs between samples bulge at most R (1 - cos(pi / SEP_SAMPLES)) = 0.005 R beyond the
#: chords, which the test adds back, so the bound stays proved).
SEP_SAMPLES = 32

#: Branch-and-bound nodes of one :func:`separated_infeasible` search (its work bound; a
#: search stopped by it proves nothing).
SEP_NODE_LIMIT = 3_000

#: Rounds of :func:`separated_infeasible` (searches over the splits of a growing point set).
SEP_ROUNDS = 8

#: Rounds of :func:`separated_infeasible` with which the exact method tries to prove its
#: count optimal under the overlap limit, by default (``proof_rounds`` of
#: :func:`exact_cover`, the ``exact_proof_rounds`` setting).  Cheap, because the exact
#: method as the default must cost about what ``reduce`` costs: on the 8 h envisaged
#: shift's three-patch defects 1 round proves 6 of 222 optimal (1.8 ms each), 4 rounds 44
#: (3.5 ms), 8 rounds 92 (7.2 ms), against some 3.4 ms of the lattice search and
#: reduction.
SEP_QUICK_ROUNDS = 1

#: The first point set of :func:`separated_infeasible`: one point per this length of the
#: defect's boundary [R] (farthest-point samples of the defect's points).
SEP_SPACING = 0.5


@njit(cache=True)
def _inside_all(x, y, px, py, members, m, r2):
    for q in range(m):
        t = members[q]
        if (x - px[t]) ** 2 + (y - py[t]) ** 2 > r2:
            return False
    return True


@njit(cache=True)
def _append(outx, outy, n, x, y):
    """(x, y) written at index n; returns n + 1, or -1 when the arrays are full."""
    if n >= outx.shape[0]:
        return -1
    outx[n] = x
    outy[n] = y
    return n + 1


@njit(cache=True)
def _region_points(t, px, py, members, m, qx, qy, qn, old, r, nsamp, outx, outy):
    """Boundary points of F(S + {t}) (F(S): the intersection of the disks of radius r about
    the points ``members[:m]`` of S, given by its boundary points ``old``): the points of
    F(S)'s boundary inside the disk about t, the samples of t's circle inside F(S) and the
    intersections of t's circle with the circles of S inside every disk.  Returns their
    number (0: F(S + {t}) is empty; -1: more than ``outx`` holds)."""
    r2 = r * r * (1.0 + 1e-9)
    n = 0
    x0 = px[t]
    y0 = py[t]
    if old >= 0:
        for i in range(qn[old]):
            x = qx[old, i]
            y = qy[old, i]
            if (x - x0) ** 2 + (y - y0) ** 2 <= r2:
                n = _append(outx, outy, n, x, y)
                if n < 0:
                    return -1
    for j in range(nsamp):
        a = 2.0 * math.pi * j / nsamp
        x = x0 + r * math.cos(a)
        y = y0 + r * math.sin(a)
        if _inside_all(x, y, px, py, members, m, r2):
            n = _append(outx, outy, n, x, y)
            if n < 0:
                return -1
    for q in range(m):
        s = members[q]
        vx = px[s] - x0
        vy = py[s] - y0
        d = math.hypot(vx, vy)
        if d <= 0.0 or d > 2.0 * r:
            continue
        h = math.sqrt(max(r * r - 0.25 * d * d, 0.0)) / d
        mx = x0 + 0.5 * vx
        my = y0 + 0.5 * vy
        for sg in (-1.0, 1.0):
            x = mx - sg * vy * h
            y = my + sg * vx * h
            if _inside_all(x, y, px, py, members, m, r2):
                n = _append(outx, outy, n, x, y)
                if n < 0:
                    return -1
    return n


@njit(cache=True)
def _can_separate(qx, qy, a, na, b, nb, dmin, slack):
    """Whether two points of the regions with boundary points ``a`` and ``b`` can be
    ``dmin`` apart: the largest distance of their boundary points, plus ``slack`` for the
    arcs between samples, reaches ``dmin`` (an upper bound of the regions' largest distance,
    so False is proved)."""
    # a cheap witness first: a point of region b (its first boundary point) far enough
    bx0 = qx[b, 0]
    by0 = qy[b, 0]
    d2 = dmin * dmin
    for i in range(na):
        if (qx[a, i] - bx0) ** 2 + (qy[a, i] - by0) ** 2 >= d2:
            return True
    lim = (dmin - slack) ** 2
    for i in range(na):
        x = qx[a, i]
        y = qy[a, i]
        for j in range(nb):
            if (x - qx[b, j]) ** 2 + (y - qy[b, j]) ** 2 >= lim:
                return True
    return False


@njit(cache=True)
def _separated_partition(px, py, k, r, dmin, nsamp, node_limit, assign, rx, ry, rn):
    """Depth-first search for a split of the points into at most ``k`` groups, each with a
    point within ``r`` of all its members (a centre), every two groups' centre regions
    allowing centres ``dmin`` apart.  Returns 0: none exists (proved), 1: one found (in
    ``assign``; the boundary points of group g's centre region in ``rx[g, :rn[g]]``,
    ``ry``), 2: the node limit was reached."""
    n = px.shape[0]
    maxq = rx.shape[1]
    qx = np.empty((n, maxq))
    qy = np.empty((n, maxq))
    qn = np.zeros(n, dtype=np.int64)
    slot = np.full(k, -1, dtype=np.int64)      # the slot holding each group's region
    prev = np.full(n, -1, dtype=np.int64)      # the group's slot before point t joined it
    opt = np.full(n + 1, -1, dtype=np.int64)
    ngroups = np.zeros(n + 1, dtype=np.int64)
    members = np.empty(n, dtype=np.int64)
    slack = 2.0 * r * (1.0 - math.cos(math.pi / nsamp))
    nodes = 0
    t = 0
    while True:
        if t == n:
            for g in range(ngroups[n]):
                rn[g] = qn[slot[g]]
                rx[g, : rn[g]] = qx[slot[g], : rn[g]]
                ry[g, : rn[g]] = qy[slot[g], : rn[g]]
            return 1
        o = opt[t] + 1
        top = min(ngroups[t] + 1, k)
        placed = False
        while o < top:
            nodes += 1
            if nodes > node_limit:
                return 2
            m = 0
            for u in range(t):
                if assign[u] == o:
                    members[m] = u
                    m += 1
            old = slot[o] if o < ngroups[t] else -1
            cnt = _region_points(t, px, py, members, m, qx, qy, qn, old, r, nsamp,
                                 qx[t], qy[t])
            if cnt < 0:
                return 2  # (not expected: the points are distinct)
            ok = cnt > 0
            if ok:
                qn[t] = cnt
                for g in range(ngroups[t]):
                    if g != o and not _can_separate(qx, qy, t, cnt, slot[g], qn[slot[g]],
                                                    dmin, slack):
                        ok = False
                        break
            if ok:
                placed = True
                break
            o += 1
        if placed:
            opt[t] = o
            prev[t] = slot[o]
            slot[o] = t
            assign[t] = o
            ngroups[t + 1] = max(ngroups[t], o + 1)
            t += 1
            opt[t] = -1
        else:
            opt[t] = -1
            t -= 1
            if t < 0:
                return 0
            slot[opt[t]] = prev[t]
            assign[t] = -1


def split_separated(points: np.ndarray, k: int, radius: float, dmin: float
                    ) -> tuple[int, np.ndarray, list[np.ndarray]]:
    """A split of ``points`` into at most ``k`` groups that circles of radius R with centres
    ``dmin`` apart may cover, group by group (:func:`_separated_partition`).

    Returns (0: none exists, proved; 1: found; 2: the search's node limit was reached,
    ``SEP_NODE_LIMIT``), the group of each point (-1 unless found), and when found the
    boundary points of each group's centre region.
    """
    n = len(points)
    assign = np.full(n, -1, dtype=np.int64)
    maxq = 2 * SEP_SAMPLES + 4 * n + 16
    rx, ry = np.empty((k, maxq)), np.empty((k, maxq))
    rn = np.zeros(k, dtype=np.int64)
    status = _separated_partition(np.ascontiguousarray(points[:, 0], dtype=np.float64),
                                  np.ascontiguousarray(points[:, 1], dtype=np.float64), int(k),
                                  float(radius), float(dmin), SEP_SAMPLES, SEP_NODE_LIMIT,
                                  assign, rx, ry, rn)
    regions = ([np.c_[rx[g, : rn[g]], ry[g, : rn[g]]] for g in range(int(assign.max()) + 1)]
               if status == 1 else [])
    return int(status), assign, regions


def separated_infeasible(defect: Polygon, radius: float, k: int, dmin: float, *,
                         pool: np.ndarray | None = None, rounds: int | None = None
                         ) -> tuple[bool, np.ndarray, np.ndarray | None]:
    """Whether no ``k`` circles of radius R with centres at least ``dmin`` apart (the overlap
    limit of (3.1b)) cover the defect, proved on a finite set of its points.

    A relaxation, so a proof for the (3.1b) problem: fewer than ``k`` such circles do not
    cover the points either (extra circles can go far away), and the solid-wood and panel
    constraints only remove coverings.  Any such covering of a point set P splits P into at
    most ``k`` groups (the points nearest each centre) whose centre regions F (the
    intersection of the disks of radius R about a group's points) are non-empty and, pair by
    pair, hold points ``dmin`` apart.  A depth-first search over the splits
    (:func:`_separated_partition`; groups opened in order, a group's region kept as its
    boundary points, the largest distance of two regions bounded from above) that finds none
    proves the count.  A split it finds suggests the points to add: the defect's points
    farthest from centres of its groups (centres in the groups' regions, spread apart);
    ``rounds`` times (default ``SEP_ROUNDS``), from farthest-point samples of the defect's
    points, one per ``SEP_SPACING`` R of its boundary.

    Why it is strong under the lattice's limit (sqrt(3) R, the default): a Voronoi vertex
    of the centres that a covering covers is within R of its three centres, so their
    triangle, all sides at least sqrt(3) R, has a circumradius at most R: it is the
    equilateral triangle of side sqrt(3) R.  A covering is a rigid piece of the lattice
    wherever three circles meet inside the defect, and only its boundary leaves freedom.
    Where a count below the lattice's misses by a small margin (the best such circles
    need a radius within a few per cent of R), the rounds end before a proof.

    Returns (proved, the points P of the last round, the centres of its last split or
    None: they cover P, each group's centre in its region, spread as far apart as the
    regions let them, a start for the search).
    """
    if pool is None:
        pool = defect_points(defect, radius)
    # a covering with radius R + COVER_TOL of placement's check counts: prove for slightly
    # larger circles and slightly closer centres
    r = radius * (1.0 + 1e-7) + 1e-9
    dm = dmin * (1.0 - 1e-7)
    m0 = max(2 * k + 2, math.ceil(defect.exterior.length / (SEP_SPACING * radius)))
    pts = farthest_points(pool, min(len(pool), m0))
    frame = _frame(defect, radius)
    c = None
    for _ in range(SEP_ROUNDS if rounds is None else rounds):
        status, assign, regions = split_separated(pts, k, r, dm)
        if status == 0:
            return True, pts, None
        if status == 2:
            return False, pts, c
        # centres in the groups' regions (so they cover P) as far apart as the regions let
        # them be; the points of the defect they leave farthest (the vertices of their
        # Voronoi cells, exactly) join P
        c = _spread_centres(regions)
        far = _new_points(_uncovered_vertices(c, defect, frame, radius, 4), pts)[:2]
        if not len(far):
            return False, pts, c  # these centres cover the defect: no proof
        # (first: the points that refuted the last split prune the search earliest)
        pts = np.concatenate([far, pts])
    return False, pts, c


def _spread_centres(regions: list[np.ndarray], sweeps: int = 4) -> np.ndarray:
    """One boundary point of each region, chosen so that the closest two are far apart:
    every sweep moves each group's centre to its region's point farthest from the others."""
    c = np.array([q.mean(axis=0) for q in regions])
    if len(c) < 2:
        return c
    for _ in range(sweeps):
        for g, q in enumerate(regions):
            others = np.delete(c, g, axis=0)
            d = np.sqrt(((q[:, None, :] - others[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
            c[g] = q[int(np.argmax(d))]
    return c


def _new_points(q: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """The points of ``q`` that are not already in ``pts``, each once (in their order: a
    vertex shared by two Voronoi cells comes once per cell)."""
    q = q[~(q[:, None, :] == pts[None, :, :]).all(axis=2).any(axis=1)]
    _, first = np.unique(q, axis=0, return_index=True)
    return q[np.sort(first)]


# ----------------------------------------------------------------------------------------
# Two patches under the overlap limit: a global search over the splits by a line

#: Directions of the split line in :func:`two_separated_circles` (over half a turn): a pair
#: of centres off the split's normal by half a step loses dmin (1 - cos) = 1.5e-4 dmin of
#: its separation, and the split itself needs no precision (the points near it are about
#: 0.87 R from both centres).
TWO_DIRECTIONS = 48

#: Ordinates of the coarse grid on which :func:`two_separated_circles` chooses the split
#: of each direction before the exact one-dimensional searches.
TWO_ORDINATES = 64

#: Vertices of the regular polygon inscribed in a patch circle in the exact coverage check
#: (``linesim.optimize.placement.CIRCLE_VERTICES``; not imported: placement imports this
#: module).
INSCRIBED_VERTICES = 96

#: Pairs of :func:`two_separated_circles` (the most room first) that the exact method
#: checks exactly before it gives up on two patches.
TWO_TRIES = 3

#: Spacing of the boundary points of :func:`two_separated_circles` [R].
TWO_STEP = 1.0 / 16.0

#: Penalty weight of the infeasible ordinates in the convex searches of
#: :func:`_extent_search` (an exact penalty: the slopes of the searched functions are far
#: below it except within 1e-6 R of a disk's edge).
_PENALTY = 1e3


@njit(cache=True)
def _extent(x, y, lo, hi, yv, r):
    """The abscissae of the centres at ordinate ``yv`` within ``r`` of the points
    ``lo..hi-1``: (xl, xu), with xl > xu when there are none (xl = inf when yv is out of reach
    of a point)."""
    xl = -np.inf
    xu = np.inf
    for p in range(lo, hi):
        dy = yv - y[p]
        if abs(dy) > r:
            return np.inf, -np.inf
        h = math.sqrt(r * r - dy * dy)
        if x[p] - h > xl:
            xl = x[p] - h
        if x[p] + h < xu:
            xu = x[p] + h
    return xl, xu


@njit(cache=True)
def _extent_search(x, y, lo, hi, r, right):
    """The leftmost (``right`` False) or rightmost abscissa of a centre within ``r`` of the
    points ``lo..hi-1`` and its ordinate: golden-section search of the convex function
    xl(y) + P max(0, xl - xu) (or -xu + P max(0, xl - xu)) over the ordinates every point
    reaches.  Returns (abscissa, ordinate, feasible)."""
    y0 = -np.inf
    y1 = np.inf
    for p in range(lo, hi):
        if y[p] - r > y0:
            y0 = y[p] - r
        if y[p] + r < y1:
            y1 = y[p] + r
    if y0 > y1:
        return 0.0, 0.0, False
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    a = y0
    b = y1

    def f(yv):
        xl, xu = _extent(x, y, lo, hi, yv, r)
        if not np.isfinite(xl):
            return np.inf
        v = -xu if right else xl
        return v + _PENALTY * max(0.0, xl - xu)

    c = b - g * (b - a)
    d = a + g * (b - a)
    fc = f(c)
    fd = f(d)
    for _ in range(60):
        if fc <= fd:
            b = d
            d = c
            fd = fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a = c
            c = d
            fc = fd
            d = a + g * (b - a)
            fd = f(d)
        if b - a < 1e-9 * r:
            break
    yv = 0.5 * (a + b)
    xl, xu = _extent(x, y, lo, hi, yv, r)
    if not xl <= xu:
        return 0.0, 0.0, False
    return (xu if right else xl), yv, True


@njit(cache=True)
def _two_circle_splits(bx, by, r, dmin, n_dir, n_y, out):
    """For each of ``n_dir`` directions e: the points sorted along e, the split into a
    prefix A and a suffix B on a coarse grid of ordinates with the most room (the
    rightmost centre of B less the leftmost of A, along e), then that room exactly.
    ``out[i]`` = (room - dmin, direction angle, the two centres); returns the count."""
    n = bx.shape[0]
    x = np.empty(n)
    y = np.empty(n)
    la = np.empty(n)
    ub = np.empty(n)
    m = 0
    for i in range(n_dir):
        th = math.pi * i / n_dir
        ex = math.cos(th)
        ey = math.sin(th)
        xr = bx * ex + by * ey
        o = np.argsort(xr, kind="mergesort")
        for q in range(n):
            x[q] = xr[o[q]]
            y[q] = -bx[o[q]] * ey + by[o[q]] * ex
        ymin = y.min() - r
        ymax = y.max() + r
        la[:] = np.inf
        ub[:] = -np.inf
        for j in range(n_y):
            yv = ymin + (ymax - ymin) * (j + 0.5) / n_y
            xl = -np.inf
            xu = np.inf
            dead = False
            for q in range(n):  # prefixes 0..q
                dy = yv - y[q]
                if dead or abs(dy) > r:
                    dead = True
                    break
                h = math.sqrt(r * r - dy * dy)
                xl = max(xl, x[q] - h)
                xu = min(xu, x[q] + h)
                if xl <= xu and xl < la[q]:
                    la[q] = xl
            xl = -np.inf
            xu = np.inf
            for q in range(n - 1, -1, -1):  # suffixes q..n-1
                dy = yv - y[q]
                if abs(dy) > r:
                    break
                h = math.sqrt(r * r - dy * dy)
                xl = max(xl, x[q] - h)
                xu = min(xu, x[q] + h)
                if xl <= xu and xu > ub[q]:
                    ub[q] = xu
        best = -np.inf
        s = -1
        for q in range(n - 1):
            if ub[q + 1] - la[q] > best:
                best = ub[q + 1] - la[q]
                s = q
        if s < 0 or not np.isfinite(best) or best < dmin - 0.5 * r:
            continue
        xa, ya, oka = _extent_search(x, y, 0, s + 1, r, False)
        xb, yb, okb = _extent_search(x, y, s + 1, n, r, True)
        if not (oka and okb):
            continue
        room = xb - xa - dmin
        # centres as far inside their ranges as the room lets them move
        la_, ua = _extent(x, y, 0, s + 1, ya, r)
        lb_, ubb = _extent(x, y, s + 1, n, yb, r)
        if room > 0:
            xa = min(xa + 0.5 * room, 0.5 * (la_ + ua))
            xb = max(xb - 0.5 * room, 0.5 * (lb_ + ubb))
        out[m, 0] = room
        out[m, 1] = th
        out[m, 2] = xa * ex - ya * ey
        out[m, 3] = xa * ey + ya * ex
        out[m, 4] = xb * ex - yb * ey
        out[m, 5] = xb * ey + yb * ex
        m += 1
    return m


def two_separated_circles(defect: Polygon, radius: float, dmin: float) -> list[np.ndarray]:
    """Pairs of centres at least ``dmin`` apart whose circles of radius R cover the defect's
    boundary points, best first (the most room beyond ``dmin``).

    Two circles split the defect by the bisector of their centres, a line perpendicular to
    the line of the centres; so for every direction e of :data:`TWO_DIRECTIONS` over half
    a turn the boundary points are sorted along e and split into a prefix A and the rest
    B.  The centres of a circle covering A form the intersection of the disks about its
    points, whose leftmost point along e is found by a convex one-dimensional search (the
    same for B's rightmost); the pair is separated enough when B's rightmost less A's
    leftmost reaches ``dmin`` (along e, so at least ``dmin`` apart).  A global search
    where the minimax descent with pushes stays in the basin of its start (two centres
    side by side where the defect needs them one behind the other).  The caller checks
    the coverage of the defect exactly (shapely) and the constraints of (3.1b).
    """
    b = shapely.get_coordinates(shapely.segmentize(defect.exterior, TWO_STEP * radius))[:-1]
    # within the inradius of the regular polygon that stands for a patch in the exact
    # coverage check (linesim.optimize.placement.CIRCLE_VERTICES), whatever its phase
    r = radius * math.cos(math.pi / INSCRIBED_VERTICES) * (1.0 - 1e-7)
    out = np.empty((TWO_DIRECTIONS, 6))
    m = _two_circle_splits(np.ascontiguousarray(b[:, 0]), np.ascontiguousarray(b[:, 1]), r,
                           dmin * (1.0 + 1e-7), TWO_DIRECTIONS, TWO_ORDINATES, out)
    res = out[:m]
    res = res[res[:, 0] >= 0.0]
    res = res[np.argsort(-res[:, 0], kind="stable")]
    return [row[2:].reshape(2, 2).copy() for row in res]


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


#: Passes of :func:`push_apart` over all pairs, at most (it stops at the first pass that
#: moves nothing).
PUSH_PASSES = 64


@njit(cache=True)
def _push_nb(c, dmin, passes):
    """Pairs closer than ``dmin`` moved apart symmetrically along their line, pass after pass
    over all pairs until none is closer (or ``passes`` are done); ``c`` is changed in place."""
    k = c.shape[0]
    for _ in range(passes):
        moved = False
        for i in range(k):
            for j in range(i + 1, k):
                vx = c[j, 0] - c[i, 0]
                vy = c[j, 1] - c[i, 1]
                dist = math.hypot(vx, vy)
                if dist < dmin:
                    if dist > 0:
                        ux = vx / dist
                        uy = vy / dist
                    else:
                        ux = 1.0
                        uy = 0.0
                    push = 0.5 * (dmin - dist) * (1 + 1e-9) + 1e-12
                    c[i, 0] -= push * ux
                    c[i, 1] -= push * uy
                    c[j, 0] += push * ux
                    c[j, 1] += push * uy
                    moved = True
        if not moved:
            break
    return c


def push_apart(c: np.ndarray, dmin: float) -> np.ndarray:
    """The centres ``c`` with every pair at least ``dmin`` apart where the projection gets
    there: pairs closer than ``dmin`` are moved apart symmetrically, pass after pass until
    none is (at most ``PUSH_PASSES``).  A single pass, or a few, as the lattice refinement
    uses, may leave a chain of three or more centres too close."""
    return _push_nb(np.array(c, dtype=np.float64).reshape(-1, 2), float(dmin), PUSH_PASSES)


@njit(cache=True)
def _separated_descent_nb(px, py, c, iterations, dmin, passes):
    """The compiled :func:`separated_descent` with :func:`push_apart`'s projection."""
    n = px.shape[0]
    k = c.shape[0]
    c = _push_nb(c.copy(), dmin, passes)
    best_c = c.copy()
    best_rho = np.inf
    a = np.empty(n, dtype=np.int64)
    prev = np.full(n, -1, dtype=np.int64)
    order = np.empty(n, dtype=np.int64)
    starts = np.empty(k + 1, dtype=np.int64)
    sx = np.empty(n)
    sy = np.empty(n)
    out = np.empty((k, 2))
    d2min = 0.0
    for it in range(iterations):
        d2max = 0.0
        for i in range(n):
            bj = 0
            bd = np.inf
            for j in range(k):
                d2 = (px[i] - c[j, 0]) ** 2 + (py[i] - c[j, 1]) ** 2
                if d2 < bd:
                    bd = d2
                    bj = j
            a[i] = bj
            if bd > d2max:
                d2max = bd
        rho = math.sqrt(d2max)
        sep = True
        d2min = dmin * (1.0 - 1e-9)
        for i in range(k):
            for j in range(i + 1, k):
                if math.hypot(c[j, 0] - c[i, 0], c[j, 1] - c[i, 1]) < d2min:
                    sep = False
        if rho < best_rho and sep:
            best_rho = rho
            best_c[:, :] = c
        same = it > 0
        if same:
            for i in range(n):
                if a[i] != prev[i]:
                    same = False
                    break
        if same:
            break
        prev[:] = a
        # every centre to the minimum enclosing circle of its points (stable order)
        m = 0
        for j in range(k):
            starts[j] = m
            for i in range(n):
                if a[i] == j:
                    order[m] = i
                    m += 1
        starts[k] = m
        for q in range(n):
            sx[q] = px[order[q]]
            sy[q] = py[order[q]]
        _k.min_enclosing_circles(sx, sy, starts, out)
        for j in range(k):
            if not np.isnan(out[j, 0]):
                c[j, 0] = out[j, 0]
                c[j, 1] = out[j, 1]
        c = _push_nb(c, dmin, passes)
    return best_c, best_rho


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
    px = np.ascontiguousarray(points[:, 0])
    py = np.ascontiguousarray(points[:, 1])
    if push is push_apart:
        c0 = np.array(c, dtype=np.float64).reshape(-1, 2)
        bc, br = _separated_descent_nb(px, py, c0, iterations, float(dmin), PUSH_PASSES)
        return bc, float(br)
    c = push(np.asarray(c, dtype=float), dmin)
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
    # Only starts that leave the defect's points within POLISH_REACH of their centres are
    # polished (under an overlap limit; else 1.03 R): the polish (the exact cells) mostly
    # raises that radius.
    reach = 1.03
    if sep:
        reach = LATTICE_POLISH_REACH if dmin >= LATTICE_DISTANCE * radius else POLISH_REACH
    for rho, c in found[:1 if sep else 3]:
        if rho > radius * reach:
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
    proof_rounds: int = SEP_QUICK_ROUNDS,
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
    milp_starts: list[np.ndarray] = []
    rounds = 0
    sep = separate and dmin > 0
    if sep:
        # Under the overlap limit the bound is the separated one (the set-covering bound
        # below ignores the limit, so it mostly stays below the lattice's count, and its
        # programmes cost more than the lattice search).  Three patches: the split search
        # for two, then the proof.  More: the search below tries one patch fewer (it
        # polishes only a start that comes near a covering, so mostly it ends at once),
        # and the bound is settled after it (:func:`_separated_bound`).
        if incumbent == 3:
            # two patches instead of three: the global search over the splits by a line
            # (it is the search at two: the descents below find no pair it misses), then
            # the proof that two separated circles cannot cover the defect
            for c in two_separated_circles(defect, radius, dmin)[:TWO_TRIES]:
                if accept(c):
                    return ExactResult(c, lb, 0, False)
            proved = separated_infeasible(defect, radius, 2, dmin, pool=pool,
                                          rounds=proof_rounds)[0]
            return ExactResult(None, 3 if proved else lb, 0, False)
        bound_rounds = 0
    pts = farthest_points(pool, max(8, 3 * incumbent)) if bound_rounds else pool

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
    k = best_n - 1 if sep else lb
    while k < best_n:
        starts = [m for m in milp_starts if len(m) == k]
        if incumbent_centres is not None and len(incumbent_centres) == k + 1:
            # (under the overlap limit the incumbent without each of its centres, and no
            # random seedings: the projected descents are compiled, cheaper than the cells
            # that would rank them; on the 8 h shift's defects of four or more patches no
            # start of either kind led to a covering under the lattice's limit)
            drop = (range(k + 1) if sep else
                    np.argsort(_cell_sizes(incumbent_centres, defect, radius))[:2])
            starts += [np.delete(incumbent_centres, i, axis=0) for i in drop]
        found, rho = find_cover(defect, radius, k, starts, accept, dmin=dmin, push=push,
                                deadline=deadline,
                                n_random=0 if sep else random_starts, rng=rng, points=pool,
                                separate=separate)
        if found is not None:
            best, best_n = found, k
            break
        if deadline is not None and time.perf_counter() > deadline:
            break
        k = max(k + 1, math.floor(k * (rho / radius) ** 2 * 0.97)) if np.isfinite(rho) else k + 1
    # Try one fewer again from more starts (the found covering without one of its centres
    # among them), ``improve_rounds`` times, unless an attempt's best start stays above
    # 1.03 R from the defect's points (too far for the polish: none of the published
    # coverings' attempts after such a one succeeded, bench_placement).
    tries = 0
    while best is not None and best_n - 1 >= lb and tries < improve_rounds:
        if deadline is not None and time.perf_counter() > deadline:
            break
        tries += 1
        starts = [np.delete(best, i, axis=0)
                  for i in np.argsort(_cell_sizes(best, defect, radius))[:3]]
        found, rho = find_cover(defect, radius, best_n - 1, starts, accept, dmin=dmin,
                                push=push, deadline=deadline, n_random=3 * random_starts,
                                rng=rng, points=pool, separate=separate)
        if found is not None:
            best, best_n = found, best_n - 1
        elif rho > radius * 1.03:
            break
    if sep and best is not None:
        # (with no covering found the bound stays the cheap one: on the 8 h shift's defects
        # of four or more patches even one round of the proof costs more than the search
        # and the lattice together, and proves one in eight)
        lb = _separated_bound(defect, radius, best_n, lb, dmin, pool, proof_rounds)
    stopped = lb < best_n and deadline is not None and time.perf_counter() > deadline
    return ExactResult(best, lb, rounds, stopped)


def _separated_bound(defect: Polygon, radius: float, n: int, lb: int, dmin: float,
                     pool: np.ndarray, rounds: int) -> int:
    """The lower bound under the overlap limit for a placement of ``n`` patches: ``n`` when
    ``n - 1`` separated circles are refuted in ``rounds``, else ``n - 1`` when
    ``n - 2`` are (one round: one patch fewer than that is mostly refuted at once), else
    ``lb``."""
    if n - 1 > lb and separated_infeasible(
            defect, radius, n - 1, dmin, pool=pool, rounds=rounds)[0]:
        return n
    if n - 2 >= lb and separated_infeasible(defect, radius, n - 2, dmin, pool=pool,
                                            rounds=1)[0]:
        return n - 1
    return lb


def _cell_sizes(c: np.ndarray, defect: Polygon, radius: float) -> np.ndarray:
    """Area of each centre's Voronoi cell within the defect."""
    frame = _frame(defect, radius)
    return shapely.area(_cells(np.asarray(c, dtype=float), defect, frame))
