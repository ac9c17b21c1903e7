"""Numba kernels of the hexagonal-tessellation search (thesis 3.1.2, Algorithm 1).

Geometry.  The tessellation consists of flat-topped hexagons of side R (vertices at the
angles 0, 60, ..., 300 degrees) centred at the lattice points
``c(i, j) = (1.5 R i, sqrt(3) R (j + i / 2))``; the lattice rows are the lines
``y = k sqrt(3) R / 2`` and a row ``k`` holds the points ``x = 1.5 R (k mod 2) + 3 R m``.

A pose ``(phi, dx, dy)`` rotates the defect by ``phi`` about its centroid (moved to the
origin, Algorithm 1 line 5) and shifts it by ``t = (dx, dy)``.  Algorithm 1 keeps the
hexagons whose intersection with the moved defect has positive area (lines 15-29); since
the hexagons tile the plane without overlap, this is the same set as "the hexagons whose
interior meets the interior of the defect".  The hexagon at ``c`` does so exactly when
``c - t`` lies in the interior of the Minkowski sum ``M = D_phi (+) H`` of the rotated defect
and one hexagon at the origin (H is centrally symmetric).  ``M`` is the union of ``D_phi``
and the sweeps ``e (+) H`` of all its edges ``e``; every sweep is convex.

So the count of a pose is the number of points ``c - t`` inside ``M``.  For a fixed lattice
row and ``dy`` all these points lie on one horizontal line ``y = y_row - dy``; the kernel
cuts ``M`` with that line (open intervals: one per edge sweep, plus the interior spans of
``D_phi`` by crossing parity), merges them, and adds one to the count of every ``dx`` whose
point falls inside.  Cost per rotation: O(rows * n_dy * n_vertices log n_vertices); the
thesis's intersection/difference loop costs O(n_vertices^2) per pose (Figure 3.4, (3.4)).

Kernels return status codes; the wrappers in :mod:`linesim.optimize.placement` raise.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

OK = 0
ERR_TOO_FEW_VERTICES = 1
ERR_NOT_FINITE = 2

_SQRT3 = math.sqrt(3.0)


@njit(cache=True)
def _edge_ranges(vx, vy, h):
    """Heights ``(ylo, yhi)`` of each edge's sweep ``e (+) H``, widened by 1e-9 R: a line
    outside them meets neither the sweep nor the edge (``_slice_intervals`` skips the edge);
    and the edges' vectors ``(ex, ey)`` (``v[i + 1] - v[i]``, made once per ring instead of
    once per slice: the same values)."""
    n = vx.shape[0]
    ylo = np.empty(n)
    yhi = np.empty(n)
    ex = np.empty(n)
    ey = np.empty(n)
    pad = 1e-9 * h
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        ylo[i] = min(vy[i], vy[j]) - h - pad
        yhi[i] = max(vy[i], vy[j]) + h + pad
        ex[i] = vx[j] - vx[i]
        ey[i] = vy[j] - vy[i]
    return ylo, yhi, ex, ey


@njit(cache=True, inline="always")
def _sweep_point(s, e0, dye, px, dxe, radius, inv_s3):
    """The ends ``x -/+ w(eta)`` of the hexagon's cut at the edge point ``s`` (see below)."""
    eta = e0 - s * dye
    w = radius - abs(eta) * inv_s3
    if w < 0.0:
        w = 0.0
    x = px + s * dxe
    return x - w, x + w


@njit(cache=True)
def _slice_intervals(vx, vy, y, radius, lo, hi, ylo, yhi, ex, ey, cr):
    """Open intervals of the horizontal line ``y`` inside ``M = D (+) H``; returns their number.

    ``lo``/``hi`` are scratch arrays of length >= 2 n (n = number of vertices), ``cr`` one of
    length >= n; ``ylo, yhi, ex, ey`` the edges' :func:`_edge_ranges`: an edge whose sweep
    the line clearly misses is skipped before any arithmetic (by a margin far above rounding:
    exactly the edges that the computation below would find empty, and none that the line
    crosses, so the intervals are the same, bit for bit).
    """
    n = vx.shape[0]
    h = 0.5 * _SQRT3 * radius  # apothem of the hexagon
    inv_s3 = 1.0 / _SQRT3
    m = 0
    nc = 0  # the line's crossings of D's edges, in ``cr``
    # Edge sweeps e (+) H.  The line cuts the convex sweep in an interval whose ends are
    # min_s(p_x + s d_x - w(eta(s))) and max_s(p_x + s d_x + w(eta(s))), eta(s) = y - p_y - s d_y,
    # w(eta) = R - |eta| / sqrt(3) the half-width of H at height eta: piecewise linear, so
    # the extremes are at the ends of the feasible s-range or where eta = 0.
    for i in range(n):
        if y >= yhi[i] or y <= ylo[i]:
            continue
        px = vx[i]
        py = vy[i]
        dxe = ex[i]
        dye = ey[i]
        # a crossing of the edge (for D's interior spans below; half-open rule on the
        # vertices): an edge that the line crosses is never skipped above
        j = i + 1 if i + 1 < n else 0
        if (py > y) != (vy[j] > y):
            cr[nc] = px + (y - py) * dxe / dye
            nc += 1
        e0 = y - py
        if dye == 0.0:
            if abs(e0) >= h:
                continue
            w = radius - abs(e0) * inv_s3
            a = min(px, px + dxe) - w
            b = max(px, px + dxe) + w
        else:
            s1 = (e0 - h) / dye
            s2 = (e0 + h) / dye
            if s1 > s2:
                s1, s2 = s2, s1
            if s1 < 0.0:
                s1 = 0.0
            if s2 > 1.0:
                s2 = 1.0
            if s1 >= s2:
                continue
            a, b = _sweep_point(s1, e0, dye, px, dxe, radius, inv_s3)
            a2, b2 = _sweep_point(s2, e0, dye, px, dxe, radius, inv_s3)
            if a2 < a:
                a = a2
            if b2 > b:
                b = b2
            # the point where eta = 0, s = e0 / dye, counts only strictly inside (s1, s2),
            # a part of [0, 1]: never when e0 = 0, when e0 and dye differ in sign (s <= 0)
            # or when |e0| > |dye| (the rounded quotient is then >= 1), so the division is
            # made only for the edges that the line crosses (min and max: any order)
            if e0 != 0.0 and (e0 > 0.0) == (dye > 0.0) and abs(e0) <= abs(dye):
                s = e0 / dye
                if s1 < s < s2:
                    a2, b2 = _sweep_point(s, e0, dye, px, dxe, radius, inv_s3)
                    if a2 < a:
                        a = a2
                    if b2 > b:
                        b = b2
        if a < b:
            # Consecutive edges usually give overlapping intervals: extend the last one
            # instead of storing another, so that the merge sort sees few intervals and
            # the cost stays linear in the number of vertices (Figure 3.4 experiment).
            if m > 0 and a <= hi[m - 1] and b >= lo[m - 1]:
                if a < lo[m - 1]:
                    lo[m - 1] = a
                if b > hi[m - 1]:
                    hi[m - 1] = b
            else:
                lo[m] = a
                hi[m] = b
                m += 1
    # Interior spans of D itself (crossing parity), from the crossings found above.
    start = m
    for k in range(nc):
        lo[m] = cr[k]
        m += 1
    if nc >= 2:
        # sort the crossings in place (insertion sort: a handful of values), then pair them
        for a_ in range(start + 1, m):
            x = lo[a_]
            b_ = a_ - 1
            while b_ >= start and lo[b_] > x:
                lo[b_ + 1] = lo[b_]
                b_ -= 1
            lo[b_ + 1] = x
        for k in range(0, nc - 1, 2):
            hi[start + k] = lo[start + k + 1]
        m = start
        for k in range(0, nc - 1, 2):
            lo[m] = lo[start + k]
            hi[m] = hi[start + k]
            m += 1
    else:
        m = start
    return m


@njit(cache=True)
def _merge(lo, hi, m, out_lo, out_hi):
    """Merge ``m`` intervals into disjoint sorted ones; returns their number."""
    if m == 0:
        return 0
    # sort the intervals by their lower end in place (insertion sort: few intervals; the
    # order among equal lower ends does not change the merged union)
    for a_ in range(1, m):
        x = lo[a_]
        y = hi[a_]
        b_ = a_ - 1
        while b_ >= 0 and lo[b_] > x:
            lo[b_ + 1] = lo[b_]
            hi[b_ + 1] = hi[b_]
            b_ -= 1
        lo[b_ + 1] = x
        hi[b_ + 1] = y
    k = 0
    cur_lo = lo[0]
    cur_hi = hi[0]
    for t in range(1, m):
        a = lo[t]
        b = hi[t]
        if a <= cur_hi:
            if b > cur_hi:
                cur_hi = b
        else:
            out_lo[k] = cur_lo
            out_hi[k] = cur_hi
            k += 1
            cur_lo = a
            cur_hi = b
    out_lo[k] = cur_lo
    out_hi[k] = cur_hi
    return k + 1


@njit(cache=True)
def count_rotation(vx, vy, radius, step_x, n_x, step_y, n_y, counts):
    """Hexagon counts of all translations for one rotation of the defect.

    Parameters
    ----------
    vx, vy : (n,) float arrays
        The rotated defect, centroid at the origin [m]; the ring is closed implicitly.
    radius : float
        Hexagon side = patch radius R [m].
    step_x, n_x, step_y, n_y : grid of the translations ``dx = k step_x`` (k < n_x),
        ``dy = l step_y`` (l < n_y) [m].
    counts : (n_y, n_x) int64 array, overwritten with the hexagon count of each pose.

    Returns
    -------
    int
        Status code: OK, ERR_TOO_FEW_VERTICES or ERR_NOT_FINITE.
    """
    n = vx.shape[0]
    if n < 3:
        return ERR_TOO_FEW_VERTICES
    for i in range(n):
        if not (math.isfinite(vx[i]) and math.isfinite(vy[i])):
            return ERR_NOT_FINITE
    counts[:, :] = 0
    h = 0.5 * _SQRT3 * radius
    row = 0.5 * _SQRT3 * radius  # spacing of lattice rows
    period = 3.0 * radius  # spacing of points within a row
    x_span = (n_x - 1) * step_x
    ymin = vy.min() - h
    ymax = vy.max() + h
    lo = np.empty(2 * n + 2)
    hi = np.empty(2 * n + 2)
    mlo = np.empty(2 * n + 2)
    mhi = np.empty(2 * n + 2)
    cr = np.empty(n + 2)
    ylo, yhi, ex, ey = _edge_ranges(vx, vy, h)
    diff = np.zeros(n_x + 1, dtype=np.int64)  # a row's counts as differences along dx
    for iy in range(n_y):
        dy = iy * step_y
        # rows k with ymin < k row - dy < ymax
        k0 = int(math.floor((ymin + dy) / row))
        k1 = int(math.ceil((ymax + dy) / row))
        for kr in range(k0, k1 + 1):
            y = kr * row - dy
            if y <= ymin or y >= ymax:
                continue
            m = _slice_intervals(vx, vy, y, radius, lo, hi, ylo, yhi, ex, ey, cr)
            m = _merge(lo, hi, m, mlo, mhi)
            off = 1.5 * radius * (kr % 2)
            for t in range(m):
                a = mlo[t]
                b = mhi[t]
                # points c_x - dx in (a, b) with c_x = off + period * q, dx in [0, x_span]
                q0 = int(math.ceil((a - off) / period))
                q1 = int(math.floor((b + x_span - off) / period))
                for q in range(q0, q1 + 1):
                    cx = off + period * q
                    k_lo = int(math.floor((cx - b) / step_x)) + 1
                    k_hi = int(math.ceil((cx - a) / step_x)) - 1
                    if k_lo < 0:
                        k_lo = 0
                    if k_hi > n_x - 1:
                        k_hi = n_x - 1
                    if k_lo <= k_hi:  # +1 on k_lo..k_hi, as differences
                        diff[k_lo] += 1
                        diff[k_hi + 1] -= 1
        acc = 0
        for k in range(n_x):
            acc += diff[k]
            diff[k] = 0
            counts[iy, k] = acc
        diff[n_x] = 0
    return OK


@njit(cache=True)
def active_centers(vx, vy, radius, dx, dy, out):
    """Lattice centres whose hexagon meets the defect shifted by ``(dx, dy)``.

    ``vx, vy`` as in :func:`count_rotation`.  Writes the centres in the lattice frame
    (hexagon centre coordinates, before undoing the pose) into ``out`` ((k_max, 2)) and
    returns their number, or ``-1`` when ``out`` is too small.
    """
    n = vx.shape[0]
    h = 0.5 * _SQRT3 * radius
    row = 0.5 * _SQRT3 * radius
    period = 3.0 * radius
    ymin = vy.min() - h
    ymax = vy.max() + h
    lo = np.empty(2 * n + 2)
    hi = np.empty(2 * n + 2)
    mlo = np.empty(2 * n + 2)
    mhi = np.empty(2 * n + 2)
    cr = np.empty(n + 2)
    ylo, yhi, ex, ey = _edge_ranges(vx, vy, h)
    cnt = 0
    k0 = int(math.floor((ymin + dy) / row))
    k1 = int(math.ceil((ymax + dy) / row))
    for kr in range(k0, k1 + 1):
        y = kr * row - dy
        if y <= ymin or y >= ymax:
            continue
        m = _slice_intervals(vx, vy, y, radius, lo, hi, ylo, yhi, ex, ey, cr)
        m = _merge(lo, hi, m, mlo, mhi)
        off = 1.5 * radius * (kr % 2)
        for t in range(m):
            a = mlo[t]
            b = mhi[t]
            # c_x - dx in (a, b)
            q0 = int(math.ceil((a + dx - off) / period))
            q1 = int(math.floor((b + dx - off) / period))
            for q in range(q0, q1 + 1):
                cx = off + period * q
                if cx - dx > a and cx - dx < b:
                    if cnt >= out.shape[0]:
                        return -1
                    out[cnt, 0] = cx
                    out[cnt, 1] = kr * row
                    cnt += 1
    return cnt


@njit(cache=True)
def _clip_area(vx, vy, cx, cy, radius, buf):
    """Area of the defect (vx, vy) inside the flat-topped hexagon at (cx, cy).

    Sutherland-Hodgman against the six half-planes of the convex hexagon; for a non-convex
    subject polygon the result may have degenerate edges, but its signed area is exactly the
    area of the intersection.  ``buf`` is (4, >= 2 n + 2) scratch (two ping-pong polygons),
    grown when a clip stage needs more room; returns ``(area, buf)``.
    """
    m = vx.shape[0]
    if buf.shape[1] < 2 * m + 2:
        buf = np.empty((4, 2 * m + 2))
    buf[0, :m] = vx
    buf[1, :m] = vy
    src = 0
    for e in range(6):
        a0 = e * math.pi / 3.0
        a1 = a0 + math.pi / 3.0
        x0 = cx + radius * math.cos(a0)
        y0 = cy + radius * math.sin(a0)
        ex = cx + radius * math.cos(a1) - x0
        ey = cy + radius * math.sin(a1) - y0
        if buf.shape[1] < 2 * m + 2:
            grown = np.empty((4, 2 * m + 2))
            grown[src : src + 2, :m] = buf[src : src + 2, :m]
            buf = grown
        bx = buf[src]
        by = buf[src + 1]
        nx = buf[2 - src]
        ny = buf[3 - src]
        k = 0
        for i in range(m):
            j = i + 1 if i + 1 < m else 0
            si = ex * (by[i] - y0) - ey * (bx[i] - x0)  # >= 0: inside (left of the edge)
            sj = ex * (by[j] - y0) - ey * (bx[j] - x0)
            if si >= 0.0:
                nx[k] = bx[i]
                ny[k] = by[i]
                k += 1
            if (si >= 0.0) != (sj >= 0.0):
                t = si / (si - sj)
                nx[k] = bx[i] + t * (bx[j] - bx[i])
                ny[k] = by[i] + t * (by[j] - by[i])
                k += 1
        m = k
        if m == 0:
            return 0.0, buf
        src = 2 - src
    bx = buf[src]
    by = buf[src + 1]
    s = 0.0
    for i in range(m):
        j = i + 1 if i + 1 < m else 0
        s += bx[i] * by[j] - bx[j] * by[i]
    return abs(0.5 * s), buf


@njit(cache=True)
def solid_upper_bounds(vx, vy, centers, radius, out):
    """Upper bound of each patch's solid-wood fraction for a lattice patch set.

    ``vx, vy``: the posed defect in the lattice frame; ``centers``: (k, 2) lattice centres
    (same frame).  The solid wood of patch i lies in ``(hex_i - D)`` plus the circular
    segments of its circle beyond the hexagon edges that face no other patch (a segment that
    faces a neighbour patch lies inside that neighbour's circle, since both circles pass
    through the shared hexagon vertices).  So
    ``solid_i <= (A_hex - area(hex_i & D) + n_free_i A_seg) / (pi R^2)``.
    Writes the bounds into ``out`` and returns OK.
    """
    k = centers.shape[0]
    a_hex = 1.5 * _SQRT3 * radius * radius
    a_circle = math.pi * radius * radius
    a_seg = (a_circle - a_hex) / 6.0
    nb = _SQRT3 * radius
    buf = np.empty((4, 4 * vx.shape[0] + 8))
    for i in range(k):
        occupied = 0
        for j in range(k):
            if j != i:
                d = math.hypot(centers[i, 0] - centers[j, 0], centers[i, 1] - centers[j, 1])
                if abs(d - nb) < 1e-6 * radius:
                    occupied += 1
        inter, buf = _clip_area(vx, vy, centers[i, 0], centers[i, 1], radius, buf)
        out[i] = (a_hex - inter + (6 - occupied) * a_seg) / a_circle
    return OK


@njit(cache=True)
def _pose_bound(rx, ry, f, n_y, n_x, step_x, step_y, radius, cnt, centers, bounds, threshold,
                early, buf):
    """Solid-wood upper bounds of pose ``f`` (flat (phi, dy, dx) index); returns their number.

    The same arithmetic as ``active_centers`` + ``solid_upper_bounds`` on the posed defect
    ``(vx + dx, vy + dy)`` (so the bounds are bit for bit those of one call each).  With
    ``early`` it returns -1 as soon as one patch's bound fails ``threshold`` (the pose is
    skipped whatever the other bounds are: rounding is monotone, so the minimum fails too).
    """
    i = f // (n_y * n_x)
    iy = (f // n_x) % n_y
    k = f % n_x
    dx = k * step_x
    dy = iy * step_y
    vx = rx[i]
    vy = ry[i]
    out = centers[: cnt + 4]
    n = active_centers(vx, vy, radius, dx, dy, out)
    px = vx + dx
    py = vy + dy
    a_hex = 1.5 * _SQRT3 * radius * radius
    a_circle = math.pi * radius * radius
    a_seg = (a_circle - a_hex) / 6.0
    nb = _SQRT3 * radius
    if early:
        # Only whether some bound fails matters here, which does not depend on the order in
        # which the patches are measured: the most surrounded patches first, and none whose
        # free circular segments alone keep its bound above the threshold (the clipped area
        # is at most the hexagon's, so the bound is at least (6 - occupied) a_seg / a_circle;
        # margin 1e-6 of a hexagon for rounding).  Their bounds are left infinite: a pose
        # that no patch fails passes either way.
        occ = _occupied(out, n, nb, radius)
        for level in range(6, -1, -1):
            low = ((6 - level) * a_seg - 1e-6 * a_hex) / a_circle
            sure = low * (1 + 1e-3) >= threshold
            for q in range(n):
                if occ[q] != level:
                    continue
                if sure:
                    bounds[q] = np.inf
                    continue
                inter, buf = _clip_area(px, py, out[q, 0], out[q, 1], radius, buf)
                bounds[q] = (a_hex - inter + (6 - level) * a_seg) / a_circle
                if bounds[q] * (1 + 1e-3) < threshold:
                    return -1
        return n
    # the loop of ``solid_upper_bounds``, patch by patch
    for q in range(n):
        occupied = 0
        for j in range(n):
            if j != q:
                d = math.hypot(out[q, 0] - out[j, 0], out[q, 1] - out[j, 1])
                if abs(d - nb) < 1e-6 * radius:
                    occupied += 1
        inter, buf = _clip_area(px, py, out[q, 0], out[q, 1], radius, buf)
        bounds[q] = (a_hex - inter + (6 - occupied) * a_seg) / a_circle
    return n


@njit(cache=True)
def _occupied(centers, n, nb, radius):
    """Lattice neighbours (centre distance sqrt(3) R) of each of the first ``n`` centres
    among them, as ``solid_upper_bounds`` counts them."""
    occ = np.zeros(n, dtype=np.int64)
    for q in range(n):
        for j in range(n):
            if j != q:
                d = math.hypot(centers[q, 0] - centers[j, 0], centers[q, 1] - centers[j, 1])
                if abs(d - nb) < 1e-6 * radius:
                    occ[q] += 1
    return occ


@njit(cache=True)
def scan_solid_bounds(rx, ry, order, flat, j0, j1, n_y, n_x, step_x, step_y, radius,
                      cnt_limit, threshold, first):
    """First pose of ``order[j0:j1]`` whose solid-wood upper bounds may meet ``threshold``.

    The cheap pre-check of the constrained lattice search (``placement._best_lattice``) for
    a run of poses in ascending count: pose ``order[j]`` (flat index into the count grid
    ``flat``, rotations ``rx[i], ry[i]``) is skipped when ``min(bounds) (1 + 1e-3) <
    threshold``.  The scan stops at the first pose that is not skipped or whose count exceeds
    ``cnt_limit`` (the caller decides about it).  ``first`` (3,) is set on the first skipped
    pose when ``first[2] == 0``: ``(min bound, its patch index, 1)``.

    Returns
    -------
    (j, passed) : the index where the scan stopped (``j1`` when every pose was skipped) and
    whether the bound check passed there (False when it stopped on the count).
    """
    nmax = 0
    for j in range(j0, j1):
        c = flat[order[j]]
        if c > nmax:
            nmax = c
    centers = np.empty((nmax + 4, 2))
    bounds = np.empty(nmax + 4)
    buf = np.empty((4, 4 * rx.shape[1] + 8))
    for j in range(j0, j1):
        f = order[j]
        cnt = flat[f]
        if cnt > cnt_limit:
            return j, False
        early = first[2] != 0.0  # the first skipped pose is measured in full, for the reason
        n = _pose_bound(rx, ry, f, n_y, n_x, step_x, step_y, radius, cnt, centers, bounds,
                        threshold, early, buf)
        if n < 0:
            continue
        mn = np.inf
        am = 0
        for q in range(n):
            if bounds[q] < mn:
                mn = bounds[q]
                am = q
        if mn * (1 + 1e-3) < threshold:
            if first[2] == 0.0:
                first[0] = mn
                first[1] = am
                first[2] = 1.0
            continue
        return j, True
    return j1, False


# ----------------------------------------------------------------------------------------
# Exact areas of a polygon inside the inscribed patch polygons (check_constraints)
#
# The solid wood of a patch (3.1b) is measured on the regular polygon inscribed in its circle
# (``placement.CIRCLE_VERTICES``-gon).  Clipping a simple polygon (the defect or the panel
# outline, non-convex allowed) by a convex one with Sutherland-Hodgman gives a polygon that
# may have degenerate edges, but whose area is exactly the area of the intersection; the
# lens of two patches is convex, so "clip by one, then by the other" measures the polygon
# inside both.  These replace GEOS overlays (the same areas up to rounding, ~1e-19 m^2).


@njit(cache=True)
def _clip_edges(buf, src, m, kx, ky, ox, oy, mask):
    """Clip the polygon in ``buf[src], buf[src + 1]`` (its first ``m`` vertices) by the
    half-planes left of the edges of the closed convex CCW ring ``(kx + ox, ky + oy)`` whose
    ``mask`` is set; returns ``(m, src, buf)`` (``buf`` (4, *) is grown when needed)."""
    ne = kx.shape[0] - 1
    for e in range(ne):
        if not mask[e]:
            continue
        if buf.shape[1] < 2 * m + 2:
            grown = np.empty((4, 4 * m + 8))
            grown[src : src + 2, :m] = buf[src : src + 2, :m]
            buf = grown
        x0 = kx[e] + ox
        y0 = ky[e] + oy
        ex = kx[e + 1] + ox - x0
        ey = ky[e + 1] + oy - y0
        bx = buf[src]
        by = buf[src + 1]
        nx = buf[2 - src]
        ny = buf[3 - src]
        k = 0
        sj = ex * (by[0] - y0) - ey * (bx[0] - x0)  # >= 0: inside (left of the edge)
        for i in range(m):
            j = i + 1 if i + 1 < m else 0
            si = sj
            sj = ex * (by[j] - y0) - ey * (bx[j] - x0)
            if si >= 0.0:
                nx[k] = bx[i]
                ny[k] = by[i]
                k += 1
            if (si >= 0.0) != (sj >= 0.0):
                t = si / (si - sj)
                nx[k] = bx[i] + t * (bx[j] - bx[i])
                ny[k] = by[i] + t * (by[j] - by[i])
                k += 1
        m = k
        src = 2 - src
        if m == 0:
            break
    return m, src, buf


@njit(cache=True)
def _ring_area(bx, by, m):
    """Area of the polygon of the first ``m`` vertices (shoelace, either orientation)."""
    if m < 3:
        return 0.0
    s = 0.0
    for i in range(m):
        j = i + 1 if i + 1 < m else 0
        s += bx[i] * by[j] - bx[j] * by[i]
    return abs(0.5 * s)


@njit(cache=True)
def _ring_box(kx, ky, ox, oy):
    """Bounding box (x_lo, y_lo, x_hi, y_hi) of the closed ring ``(kx + ox, ky + oy)``."""
    x_lo = np.inf
    x_hi = -np.inf
    y_lo = np.inf
    y_hi = -np.inf
    for e in range(kx.shape[0] - 1):
        x_lo = min(x_lo, kx[e])
        x_hi = max(x_hi, kx[e])
        y_lo = min(y_lo, ky[e])
        y_hi = max(y_hi, ky[e])
    return x_lo + ox, y_lo + oy, x_hi + ox, y_hi + oy


@njit(cache=True)
def _clip_box(buf, src, m, x_lo, y_lo, x_hi, y_hi):
    """Clip by an axis-parallel box (a convex polygon that contains the ring to clip by)."""
    box_x = np.array([x_lo, x_hi, x_hi, x_lo, x_lo])
    box_y = np.array([y_lo, y_lo, y_hi, y_hi, y_lo])
    return _clip_edges(buf, src, m, box_x, box_y, 0.0, 0.0, np.ones(4, np.bool_))


@njit(cache=True)
def _clip_violated(buf, src, m, kx, ky, ox, oy, apothem, mask):
    """Clip by the edges of the convex ring ``(kx + ox, ky + oy)`` (about ``(ox, oy)``, its
    edges at distance >= ``apothem`` from there) that some vertex violates: a half-plane that
    holds every vertex holds the polygon and every point that clipping creates (they lie on
    its edges).  A vertex within ``apothem`` of the centre violates none."""
    ne = kx.shape[0] - 1
    mask[:] = False
    bx = buf[src]
    by = buf[src + 1]
    a2 = apothem * apothem * (1.0 - 1e-12)
    for i in range(m):
        px = bx[i] - ox
        py = by[i] - oy
        if px * px + py * py <= a2:
            continue
        for e in range(ne):
            if not mask[e]:
                ex = kx[e + 1] - kx[e]
                ey = ky[e + 1] - ky[e]
                if ex * (py - ky[e]) - ey * (px - kx[e]) < 0.0:
                    mask[e] = True
    return _clip_edges(buf, src, m, kx, ky, ox, oy, mask)


@njit(cache=True)
def _area_inside(sx, sy, cx, cy, kx, ky, ox2, oy2, two, buf, mask):
    """Area of the polygon ``(sx, sy)`` inside the ring ``(kx, ky)`` at ``(cx, cy)`` and, when
    ``two``, also inside the same ring at ``(cx + ox2, cy + oy2)``; coordinates relative to
    ``(cx, cy)`` for accuracy.  The ring is convex, CCW and about the origin.  Returns
    ``(area, buf)``."""
    m = sx.shape[0]
    if buf.shape[1] < 2 * m + 8:
        buf = np.empty((4, 4 * m + 8))
    for i in range(m):
        buf[0, i] = sx[i] - cx
        buf[1, i] = sy[i] - cy
    x_lo, y_lo, x_hi, y_hi = _ring_box(kx, ky, 0.0, 0.0)
    if two:  # the box around the lens: both boxes' intersection
        u_lo, v_lo, u_hi, v_hi = _ring_box(kx, ky, ox2, oy2)
        x_lo = max(x_lo, u_lo)
        y_lo = max(y_lo, v_lo)
        x_hi = min(x_hi, u_hi)
        y_hi = min(y_hi, v_hi)
        if x_lo >= x_hi or y_lo >= y_hi:
            return 0.0, buf
    m, src, buf = _clip_box(buf, 0, m, x_lo, y_lo, x_hi, y_hi)
    if m == 0:
        return 0.0, buf
    apothem = np.inf  # the ring's smallest distance from the origin to an edge line
    ne = kx.shape[0] - 1
    for e in range(ne):
        ex = kx[e + 1] - kx[e]
        ey = ky[e + 1] - ky[e]
        apothem = min(apothem, (kx[e] * ey - ky[e] * ex) / math.hypot(ex, ey))
    m, src, buf = _clip_violated(buf, src, m, kx, ky, 0.0, 0.0, apothem, mask)
    if two and m > 0:
        m, src, buf = _clip_violated(buf, src, m, kx, ky, ox2, oy2, apothem, mask)
    return _ring_area(buf[src], buf[src + 1], m), buf


@njit(cache=True)
def _box_inside(sx, sy, x_lo, y_lo, x_hi, y_hi):
    """The box lies inside the simple polygon ``(sx, sy)``: no edge of the polygon meets the
    closed box (Liang-Barsky) and the box's centre is inside (crossing parity)."""
    m = sx.shape[0]
    for i in range(m):
        j = i + 1 if i + 1 < m else 0
        x0 = sx[i]
        y0 = sy[i]
        ddx = sx[j] - x0
        ddy = sy[j] - y0
        t0 = 0.0
        t1 = 1.0
        meets = True
        for p, q in ((-ddx, x0 - x_lo), (ddx, x_hi - x0), (-ddy, y0 - y_lo), (ddy, y_hi - y0)):
            if p == 0.0:
                if q < 0.0:
                    meets = False
                    break
            else:
                t = q / p
                if p < 0.0:
                    t0 = max(t0, t)
                else:
                    t1 = min(t1, t)
                if t0 > t1:
                    meets = False
                    break
        if meets:
            return False
    cx = 0.5 * (x_lo + x_hi)
    cy = 0.5 * (y_lo + y_hi)
    inside = False
    for i in range(m):
        j = i + 1 if i + 1 < m else 0
        if (sy[i] > cy) != (sy[j] > cy):
            if cx < sx[i] + (cy - sy[i]) * (sx[j] - sx[i]) / (sy[j] - sy[i]):
                inside = not inside
    return inside


@njit(cache=True)
def patch_solid_areas(centers, kx, ky, dx, dy, olx, oly, pi, pj, out):
    """Solid-wood area [m^2] of every patch on the lattice fast path of (3.1b).

    ``centers`` (n, 2); ``kx, ky`` the closed CCW inscribed polygon of a patch about the
    origin; ``dx, dy`` the defect ring and ``olx, oly`` the outline ring (open, any
    orientation; the defect lies inside the outline).  With ``wood(X) = area(X & outline) -
    area(X & defect)``: ``out[k] = wood(P_k) - sum of wood(P_i & P_j)`` over the listed pairs
    ``(pi, pj)`` that contain k (the caller lists the overlapping pairs; on this path their
    lenses are disjoint).  Returns the area of one patch polygon.
    """
    n = centers.shape[0]
    ne = kx.shape[0] - 1
    mask = np.empty(ne, np.bool_)
    buf = np.empty((4, 4 * max(dx.shape[0], olx.shape[0]) + 8))
    a_patch = _ring_area(kx, ky, ne)
    k_lo, l_lo, k_hi, l_hi = _ring_box(kx, ky, 0.0, 0.0)
    inside = np.empty(n, np.bool_)  # the patch's bounding box lies inside the outline
    for k in range(n):
        inside[k] = _box_inside(olx, oly, centers[k, 0] + k_lo, centers[k, 1] + l_lo,
                                centers[k, 0] + k_hi, centers[k, 1] + l_hi)
        if inside[k]:
            a_out = a_patch
        else:
            a_out, buf = _area_inside(olx, oly, centers[k, 0], centers[k, 1], kx, ky, 0.0,
                                      0.0, False, buf, mask)
        a_def, buf = _area_inside(dx, dy, centers[k, 0], centers[k, 1], kx, ky, 0.0, 0.0,
                                  False, buf, mask)
        out[k] = a_out - a_def
    for q in range(pi.shape[0]):
        i = pi[q]
        j = pj[q]
        ox = centers[j, 0] - centers[i, 0]
        oy = centers[j, 1] - centers[i, 1]
        if inside[i] or inside[j]:  # the lens lies inside the outline: its whole area
            a_out, buf = _area_inside(kx[:ne] + ox, ky[:ne] + oy, 0.0, 0.0, kx, ky, 0.0, 0.0,
                                      False, buf, mask)
        else:
            a_out, buf = _area_inside(olx, oly, centers[i, 0], centers[i, 1], kx, ky, ox, oy,
                                      True, buf, mask)
        a_def, buf = _area_inside(dx, dy, centers[i, 0], centers[i, 1], kx, ky, ox, oy,
                                  True, buf, mask)
        lens = a_out - a_def
        out[i] -= lens
        out[j] -= lens
    return a_patch


@njit(cache=True)
def patch_defect_areas(centers, kx, ky, dx, dy, out):
    """Area [m^2] of the defect ring ``(dx, dy)`` inside each patch polygon ``(kx, ky)``
    (closed CCW, about the origin) at ``centers``; writes ``out`` and returns OK."""
    ne = kx.shape[0] - 1
    mask = np.empty(ne, np.bool_)
    buf = np.empty((4, 4 * dx.shape[0] + 8))
    for k in range(centers.shape[0]):
        out[k], buf = _area_inside(dx, dy, centers[k, 0], centers[k, 1], kx, ky, 0.0, 0.0,
                                   False, buf, mask)
    return OK


# ----------------------------------------------------------------------------------------
# Minimum enclosing circles of point clusters (the refinement's one-centre step)


@njit(cache=True)
def _circle2(ax, ay, bx, by):
    cx = 0.5 * (ax + bx)
    cy = 0.5 * (ay + by)
    return cx, cy, (ax - cx) ** 2 + (ay - cy) ** 2


@njit(cache=True)
def _circle3(ax, ay, bx, by, qx, qy):
    """Circle through three points (the circumcircle; for (nearly) collinear points the
    circle on the farthest pair)."""
    bxr = bx - ax
    byr = by - ay
    qxr = qx - ax
    qyr = qy - ay
    d = 2.0 * (bxr * qyr - byr * qxr)
    b2 = bxr * bxr + byr * byr
    q2 = qxr * qxr + qyr * qyr
    if abs(d) <= 1e-14 * (b2 + q2):
        best = _circle2(ax, ay, bx, by)
        for cand in (_circle2(ax, ay, qx, qy), _circle2(bx, by, qx, qy)):
            if cand[2] > best[2]:
                best = cand
        return best
    ux = (qyr * b2 - byr * q2) / d
    uy = (bxr * q2 - qxr * b2) / d
    return ax + ux, ay + uy, ux * ux + uy * uy


@njit(cache=True)
def _outside(x, y, cx, cy, r2):
    return (x - cx) ** 2 + (y - cy) ** 2 > r2 * (1.0 + 1e-12) + 1e-30


@njit(cache=True)
def min_enclosing_circles(px, py, starts, out):
    """Centre of the minimum enclosing circle of each cluster of points.

    Cluster ``q`` is the points ``starts[q]:starts[q + 1]`` of ``(px, py)`` (an empty cluster
    gets NaN).  The incremental
    algorithm of Welzl (1991) in its iterative form, the points taken in a fixed scrambled
    order (so the expected work is linear and the result deterministic).  Writes the centres
    into ``out`` (k, 2) and returns OK.
    """
    nmax = 0
    for q in range(starts.shape[0] - 1):
        nmax = max(nmax, starts[q + 1] - starts[q])
    xs = np.empty(nmax)
    ys = np.empty(nmax)
    for q in range(starts.shape[0] - 1):
        n = starts[q + 1] - starts[q]
        if n <= 0:
            out[q, 0] = np.nan
            out[q, 1] = np.nan
            continue
        for i in range(n):
            xs[i] = px[starts[q] + i]
            ys[i] = py[starts[q] + i]
        state = np.uint64(88172645463325252)
        for i in range(n - 1, 0, -1):  # Fisher-Yates with xorshift64
            state ^= state << np.uint64(13)
            state ^= state >> np.uint64(7)
            state ^= state << np.uint64(17)
            j = int(state % np.uint64(i + 1))
            xs[i], xs[j] = xs[j], xs[i]
            ys[i], ys[j] = ys[j], ys[i]
        cx = xs[0]
        cy = ys[0]
        r2 = 0.0
        for i in range(1, n):
            if not _outside(xs[i], ys[i], cx, cy, r2):
                continue
            cx, cy, r2 = xs[i], ys[i], 0.0
            for j in range(i):
                if not _outside(xs[j], ys[j], cx, cy, r2):
                    continue
                cx, cy, r2 = _circle2(xs[i], ys[i], xs[j], ys[j])
                for k in range(j):
                    if _outside(xs[k], ys[k], cx, cy, r2):
                        cx, cy, r2 = _circle3(xs[i], ys[i], xs[j], ys[j], xs[k], ys[k])
        out[q, 0] = cx
        out[q, 1] = cy
    return OK


# ----------------------------------------------------------------------------------------
# The continuous refinement's k-centre descent (placement._refine), compiled

#: :func:`refine_assign`'s answers: every point is within R of its centre (the caller asks
#: whether the circles cover the defect, then calls again to go on), a centre lost all its
#: points, or the clusters' one-centres were moved (the caller pushes them apart).
REFINE_CHECK = 0
REFINE_LOST = 1
REFINE_MOVED = 2


@njit(cache=True)
def refine_assign(px, py, c, one, prev_a, state, radius):
    """One iteration of the projected k-centre descent of ``placement._refine`` up to the
    push: the sample points ``(px, py)`` assigned to their nearest centre of ``c`` (k, 2)
    (the first of equals), and the one-centres ``one`` (k, 2) of the clusters whose points
    changed moved to their minimum enclosing circle's centre.

    Returns :data:`REFINE_CHECK` when every point is within ``radius`` of its centre and this
    iteration's check is not done yet (``state[0]``: set on return; the caller checks
    coverage exactly and calls again), :data:`REFINE_LOST` when a centre has no point, else
    :data:`REFINE_MOVED`.  ``state`` (2,) int64: (the check is done, ``prev_a`` holds the
    previous iteration's assignment).  The same arithmetic, point by point, as the NumPy code
    it replaces (``np.hypot`` is the C library's ``hypot``, as here).
    """
    n_pts = px.shape[0]
    k = c.shape[0]
    a = np.empty(n_pts, np.int64)
    worst = -np.inf
    for p in range(n_pts):
        best = np.inf
        bi = 0
        for q in range(k):
            d = math.hypot(px[p] - c[q, 0], py[p] - c[q, 1])
            if d < best:
                best = d
                bi = q
        a[p] = bi
        if best > worst:
            worst = best
    if state[0] == 0 and worst <= radius:
        state[0] = 1
        return REFINE_CHECK
    state[0] = 0
    count = np.zeros(k, np.int64)
    for p in range(n_pts):
        count[a[p]] += 1
    for q in range(k):
        if count[q] == 0:
            return REFINE_LOST
    changed = np.zeros(k, np.bool_)
    if state[1] == 0:
        changed[:] = True
    else:
        for p in range(n_pts):
            if a[p] != prev_a[p]:
                changed[a[p]] = True
                changed[prev_a[p]] = True
    label = np.empty(k, np.int64)
    n_todo = 0
    for q in range(k):
        if changed[q]:
            label[n_todo] = q
            n_todo += 1
    if n_todo:
        # the points of the changed clusters, cluster by cluster in ascending order, each in
        # the points' order (what a stable sort by cluster gives)
        qx = np.empty(n_pts)
        qy = np.empty(n_pts)
        starts = np.empty(n_todo + 1, np.int64)
        m = 0
        for t in range(n_todo):
            starts[t] = m
            q = label[t]
            for p in range(n_pts):
                if a[p] == q:
                    qx[m] = px[p]
                    qy[m] = py[p]
                    m += 1
        starts[n_todo] = m
        centres = np.empty((n_todo, 2))
        min_enclosing_circles(qx[:m], qy[:m], starts, centres)
        for t in range(n_todo):
            one[label[t], 0] = centres[t, 0]
            one[label[t], 1] = centres[t, 1]
    prev_a[:] = a
    state[1] = 1
    return REFINE_MOVED
