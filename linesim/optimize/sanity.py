"""Sanity check of the defect data (thesis 3.1.4, Algorithm 2).

The scanner's several detectors "might yield overlapping defect polygons"; the placement
treats every defect on its own, so overlapping ones are merged first: until no two defects
overlap with positive area, overlapping defects are replaced by their union with its holes
dropped (Algorithm 2, lines 5-10), so that every defect is one contour without holes.

Algorithm 2 looks for one overlapping pair with nested loops and restarts recursively after
each merge, O(N^3) intersections in the worst case.  Here an STRtree finds all candidate
pairs at once; the pairs that overlap with positive area form a graph whose connected
components (union-find) are merged with one ``union_all`` each.  Dropping holes can make a
merged contour swallow a defect that sat in its hole, so the pass repeats until nothing
changes (each pass reduces the number of defects, so it ends).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import Polygon

from linesim.panels.model import Defect

__all__ = ["sanity_check", "OVERLAP_AREA_TOL"]

#: Two defects overlap when their intersection has more than this area [m^2] (Algorithm 2,
#: line 6: area(pIS) > 0).  1e-12 m^2 = 1 um^2 lets touching contours, whose intersection
#: is a line but may come out as a sliver of ~1e-20 m^2 from rounding, stay apart.
OVERLAP_AREA_TOL = 1e-12


def _find(parent: np.ndarray, i: int) -> int:
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


def _outer(geom) -> list[Polygon]:
    """The exterior contour(s) of a union, holes dropped (Algorithm 2, line 8)."""
    return [Polygon(g.exterior) for g in shapely.get_parts(geom) if isinstance(g, Polygon)
            and not g.is_empty]


def _merge_pass(defects: list[Defect]) -> tuple[list[Defect], bool]:
    polys = np.array([d.polygon for d in defects], dtype=object)
    tree = shapely.STRtree(polys)
    a, b = tree.query(polys, predicate="intersects")
    keep = a < b
    a, b = a[keep], b[keep]
    if len(a):
        area = shapely.area(shapely.intersection(polys[a], polys[b]))
        over = area > OVERLAP_AREA_TOL
        a, b = a[over], b[over]
    if not len(a):
        return defects, False
    parent = np.arange(len(defects))
    for i, j in zip(a.tolist(), b.tolist(), strict=True):
        ri, rj = _find(parent, i), _find(parent, j)
        if ri != rj:
            parent[max(ri, rj)] = min(ri, rj)
    roots = np.array([_find(parent, i) for i in range(len(defects))])
    out: list[Defect] = []
    for r in np.unique(roots):
        members = np.flatnonzero(roots == r)
        if len(members) == 1:
            out.append(defects[members[0]])
            continue
        group = [defects[m] for m in members]
        union = shapely.union_all(polys[members])
        parts = _outer(union)
        # The defect with the largest area gives the merged one its kind; the id lists all.
        main = max(group, key=lambda d: d.polygon.area)
        ident = "+".join(d.id for d in group)
        for k, p in enumerate(parts):
            out.append(Defect(ident if len(parts) == 1 else f"{ident}.{k + 1}", p, main.kind))
    return out, True


def sanity_check(defects: Sequence[Defect]) -> list[Defect]:
    """Merge overlapping defects until no two overlap with positive area (3.1.4).

    Parameters
    ----------
    defects : sequence of Defect
        One panel side's defects (any number, non-convex, overlapping in any way).

    Returns
    -------
    list of Defect
        Pairwise non-overlapping defects, each one contour without holes, covering at least
        the area of the input (holes of unions are filled).  A merged defect's id joins the
        ids of its members with "+", its kind is that of its largest member; defects that
        overlap nothing are returned unchanged; the order follows each group's first member.
    """
    out = list(defects)
    for d in out:
        if len(d.polygon.interiors):
            # A defect polygon is one contour (3.1.2); drop holes of the input as well.
            out = [Defect(x.id, Polygon(x.polygon.exterior), x.kind) for x in out]
            break
    changed = True
    while changed and len(out) > 1:
        out, changed = _merge_pass(out)
    return out
