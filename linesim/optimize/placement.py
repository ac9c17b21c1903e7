"""Minimum-patch placement: hexagonal-tessellation search (thesis 3.1.2, Algorithm 1).

``place_patches(defect, outline)`` covers one defect polygon with the fewest circles of
radius R (3.1a) that meet the constraints (3.1b), in panel coordinates [m] (2.4).

Two methods, selectable for comparison on the same defects:

``"hex"``
    The thesis's Algorithm 1 as it is: the defect (centroid at the origin) is shifted and
    rotated against a tessellation of hexagons of side R over the pose grid of 3.1.2 (by
    default 1 mm x 1 mm x pi/36 over 2R x sqrt(3)R x pi/3: 9360 poses); each pose needs the
    hexagons it touches with positive area, and the pose with the fewest, among those that
    meet the constraints, wins.  Exhaustive over the grid, so the count is the global minimum
    on that grid (3.1.2), and anytime: with a time budget it returns the best found so far
    (3.1.3).  Instead of the thesis's intersection/difference loop over hexagons, every pose's
    count comes from one vectorised pass per rotation (see ``_placement_kernels``); it is the
    same count, exactly.  Each pose is evaluated on its own, so the thesis's "smooth"
    moveList order (needed there to reuse the previous covering) does not matter here, and
    the tessellation is unbounded (the thesis's 11 x 11 hexagons limit the defect size).
``"reduce"`` (default, beyond the thesis)
    First the exact one-circle test (the defect's minimum enclosing circle has radius <= R)
    settles the ~85 % of defects that one patch covers (3.1).  For the rest the lattice search
    runs as above; its count is an upper bound, since a circle covers more than its hexagon.
    Then patches whose removal leaves the defect covered are dropped (on the best few lattice
    poses), and a continuous local refinement (pattern search on the centres, minimising the
    uncovered area under the overlap and on-panel constraints) tries to remove one more,
    repeatedly.  A lattice optimum one or two above ``max_patches`` goes through the same
    reduction, which may make the defect patchable.  It never returns more patches than the
    lattice optimum, and every result is checked for coverage and constraints exactly with
    shapely.

``"exact"`` (beyond the thesis; 3.1.3: "worth computing the global minimum of patches")
    The ``"reduce"`` placement is the incumbent; :mod:`linesim.optimize.exact` then searches
    for fewer patches over all centres (set covering with HiGHS, adaptive refinement of the
    defect's points, a continuous polish) and proves a lower bound (``lower_bound``;
    ``optimal`` when the count meets it).  Bounded by work (``exact_rounds`` set-covering
    rounds, ``exact_starts`` random starts per count, ``exact_improve`` further attempts), so
    the same on every machine, and by ``time_budget`` too when one is given (anytime); never
    more patches than the lattice.  A defect that
    no lattice pose patches within (3.1b) is searched again (rescue before reject), and a
    defect that stays unpatchable gets a reason naming the constraint its coverings broke.

Coverage is checked with shapely on regular 96-gons inscribed in the circles: an inscribed
polygon lies inside its circle, so "the polygons cover the defect" implies "the circles do"
(``covered`` is a proof, never an approximation from outside).  The polygon vertices are
aligned with the hexagon vertices of the pose, so a lattice covering is certified as such.
"""

from __future__ import annotations

import collections
import dataclasses
import functools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Polygon

from linesim.config.overrides import apply_overrides
from linesim.config.placement import LATTICE_OVERLAP_FRACTION, PlacementConfig
from linesim.optimize import _placement_kernels as _k

__all__ = [
    "Placement",
    "place_patches",
    "place_side",
    "lattice_counts",
    "lattice_centers",
    "check_constraints",
]

#: Vertices of the inscribed polygon that stands for a patch circle in exact checks (a
#: multiple of 6 so that it contains the hexagon of its lattice pose).  Its area is
#: 99.93 % of the circle's; the solid-wood fractions are measured on it.
CIRCLE_VERTICES = 96

#: Coverage tolerance [m]: ``covered`` proves that disks of radius R + COVER_TOL cover the
#: defect.  Without it, exact predicates fail on rounding: in a lattice covering three
#: circles pass exactly through every inner hexagon vertex, so the union is only tight there
#: and slivers of 1e-32 m^2 appear.  1 nm is six orders below the positioning accuracy (1 mm).
COVER_TOL = 1e-9

#: Uncovered area [m^2] below which the refinement asks shapely whether coverage is exact.
_AREA_EPS = 1e-14

#: Set-covering rounds of the rescue's lower bound (:func:`linesim.optimize.exact.exact_cover`):
#: one, since the bound there only has to prove a count above ``max_patches``, which the
#: packing bound mostly does already; each further round costs about as much as the first.
RESCUE_BOUND_ROUNDS = 1


@dataclass(frozen=True)
class Placement:
    """Result of :func:`place_patches` for one defect.

    Attributes
    ----------
    centers : (count, 2) float array
        Patch centres [m], panel coordinates.
    count : int
        Number of patches.
    pose : (dx, dy, phi)
        Pose of the defect against the tessellation [m, m, rad] that the result comes from
        (for ``"reduce"`` the lattice pose before refinement; (0, 0, 0) when the one-circle
        test settled the defect).
    evaluated : int
        Poses of the grid whose count was evaluated.
    covered : bool
        The circles provably cover the defect (exact shapely check).
    feasible : bool
        The placement meets every constraint (3.1b) including the maximum count; False when
        no pose does (the panel is then rejected, 3.1.3).
    reason : str or None
        Why the placement is infeasible (None when feasible).
    stopped_early : bool
        The time budget ran out before the grid was exhausted.
    method : str
        ``"hex"`` or ``"reduce"``.
    lattice_count : int
        Count of the lattice optimum (hex method) on the evaluated poses; 1 when the
        one-circle test settled the defect.
    solid_fractions : (count,) float array
        Fraction of each patch's area on solid wood (3.1b).
    lower_bound : int
        Proved: no placement with fewer patches meets (3.1b) (``"exact"`` and the rescue;
        0 when not computed).  Under the overlap limit it accounts for the limit (the
        separated bound of :mod:`linesim.optimize.exact`), so it may exceed the
        unconstrained optimum.  ``count == lower_bound`` proves the placement optimal
        (:attr:`optimal`).
    """

    centers: np.ndarray
    count: int
    pose: tuple[float, float, float]
    evaluated: int
    covered: bool
    feasible: bool
    reason: str | None
    stopped_early: bool
    method: str
    lattice_count: int = 0
    solid_fractions: np.ndarray = field(default_factory=lambda: np.zeros(0))
    lower_bound: int = 0

    @property
    def optimal(self) -> bool:
        """The count is proved minimal: a feasible placement with ``count == lower_bound``."""
        return self.feasible and self.count == self.lower_bound


# ----------------------------------------------------------------------------------------
# Geometry helpers


def _ring(defect: Polygon) -> np.ndarray:
    """Exterior vertices of ``defect`` without the closing repeat, (n, 2)."""
    xy = shapely.get_coordinates(defect.exterior)
    return np.ascontiguousarray(xy[:-1], dtype=np.float64)


def _rot(phi: float) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


@functools.lru_cache(maxsize=256)
def _circle_ring(radius: float, phase: float) -> np.ndarray:
    """The vertices of the inscribed ``CIRCLE_VERTICES``-gon about the origin (read-only)."""
    a = phase + np.arange(CIRCLE_VERTICES) * (2.0 * math.pi / CIRCLE_VERTICES)
    ring = np.c_[np.cos(a), np.sin(a)] * radius
    ring.flags.writeable = False
    return ring


@functools.lru_cache(maxsize=256)
def _circle_ring_xy(radius: float, phase: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_circle_ring` closed (first vertex repeated), as contiguous x and y (CCW)."""
    ring = _circle_ring(radius, phase)
    x = np.append(ring[:, 0], ring[0, 0])
    y = np.append(ring[:, 1], ring[0, 1])
    x.flags.writeable = False
    y.flags.writeable = False
    return x, y


def _xy(ring: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.ascontiguousarray(ring[:, 0]), np.ascontiguousarray(ring[:, 1])


def _defect_areas(centers: np.ndarray, defect: Polygon, radius: float, phase: float
                  ) -> np.ndarray:
    """Area [m^2] of ``defect`` inside each circle's inscribed polygon (exact clipping)."""
    centers = np.ascontiguousarray(centers, dtype=np.float64).reshape(-1, 2)
    kx, ky = _circle_ring_xy(float(radius), float(phase))
    dx, dy = _xy(_ring(defect))
    out = np.empty(len(centers))
    _k.patch_defect_areas(centers, kx, ky, dx, dy, out)
    return out


def circle_polygons(centers: np.ndarray, radius: float, phase: float = 0.0) -> np.ndarray:
    """Regular ``CIRCLE_VERTICES``-gons inscribed in the circles (array of shapely Polygons)."""
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    rings = centers[:, None, :] + _circle_ring(float(radius), float(phase))[None, :, :]
    return shapely.polygons(rings)


def _lens_area(d: np.ndarray, radius: float) -> np.ndarray:
    """Area [m^2] of the intersection of two circles of radius R at centre distance d."""
    d = np.minimum(np.asarray(d, dtype=float), 2.0 * radius)
    u = d / (2.0 * radius)
    return 2.0 * radius**2 * np.arccos(u) - 0.5 * d * np.sqrt(np.maximum(4 * radius**2 - d**2, 0))


@functools.lru_cache(maxsize=64)
def _pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``np.triu_indices(n, 1)``, read-only and made once per ``n`` (numpy builds an n x n
    mask each call, 100 us: more than the rest of a lattice pose's constraint check)."""
    i, j = np.triu_indices(n, 1)
    i.flags.writeable = False
    j.flags.writeable = False
    return i, j


def _pair_distances(centers: np.ndarray) -> np.ndarray:
    if len(centers) < 2:
        return np.zeros(0)
    i, j = _pairs(len(centers))
    return np.hypot(*(centers[i] - centers[j]).T)


class _WoodArea:
    """Area [m^2] of geometries on solid wood: inside the outline, outside the defect.

    ``area(X & outline) - area(X & defect & outline)``: two cheap intersections instead of
    one with the holed polygon ``outline - defect``, and none with the outline for the
    geometries that it contains (most patches).
    """

    def __init__(self, defect: Polygon, outline: Polygon) -> None:
        self.outline = outline
        shapely.prepare(outline)
        inside = outline.contains(defect)
        self.defect = defect if inside else shapely.intersection(defect, outline)
        # The rings for the compiled exact areas (``patch_areas``): both one contour without
        # holes (else the GEOS overlays below measure).
        self.rings = None
        d = self.defect
        if (isinstance(d, Polygon) and not d.is_empty and not d.interiors
                and not outline.interiors):
            self.rings = (*_xy(_ring(d)), *_xy(_ring(outline)))

    def patch_areas(self, centers: np.ndarray, radius: float, phase: float,
                    pi: np.ndarray, pj: np.ndarray) -> tuple[float, np.ndarray] | None:
        """(area of one patch polygon, solid-wood area of each patch) for patch polygons
        whose overlapping pairs ``(pi, pj)`` have disjoint lenses (the lattice fast path of
        :func:`check_constraints`), by exact clipping; None when the rings are not simple."""
        if self.rings is None:
            return None
        kx, ky = _circle_ring_xy(float(radius), float(phase))
        out = np.empty(len(centers))
        a = _k.patch_solid_areas(np.ascontiguousarray(centers, dtype=np.float64), kx, ky,
                                 *self.rings, np.ascontiguousarray(pi, dtype=np.int64),
                                 np.ascontiguousarray(pj, dtype=np.int64), out)
        return a, out

    def area(self, geoms: np.ndarray) -> np.ndarray:
        geoms = np.asarray(geoms, dtype=object)
        a = shapely.area(geoms)
        cut = ~shapely.contains(self.outline, geoms)
        if cut.any():
            a[cut] = shapely.area(shapely.intersection(geoms[cut], self.outline))
        return a - shapely.area(shapely.intersection(geoms, self.defect))


def check_constraints(
    centers: np.ndarray,
    defect: Polygon,
    outline: Polygon,
    cfg: PlacementConfig,
    *,
    phase: float = 0.0,
    wood: _WoodArea | None = None,
) -> tuple[bool, str | None, np.ndarray]:
    """Check the constraints (3.1b) of a patch set; returns ``(ok, reason, solid_fractions)``.

    The constraints, each a field of :class:`PlacementConfig`: at most ``max_patches``
    patches; every centre on the panel (``centers_on_panel``); no two patches overlapping by
    more than ``max_overlap_fraction`` of a patch area; every patch with at least
    ``min_solid_fraction`` of its area on solid wood: inside the outline, outside the defect
    and outside the other patches of the same defect.
    """
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    n = len(centers)
    r = cfg.radius
    if n > cfg.max_patches:
        return False, f"needs {n} patches, more than max_patches={cfg.max_patches}", np.zeros(n)
    if cfg.centers_on_panel and n:
        on = shapely.intersects_xy(outline, centers[:, 0], centers[:, 1])
        if not on.all():
            k = int(np.flatnonzero(~on)[0])
            why = f"patch {k} centre {tuple(centers[k].round(4))} is off the panel"
            return False, why, np.zeros(n)
    if n > 1:
        frac = _lens_area(_pair_distances(centers), r) / (math.pi * r**2)
        worst = float(frac.max())
        if worst > cfg.max_overlap_fraction:
            return (
                False,
                f"two patches overlap by {worst:.4f} of a patch area, more than "
                f"max_overlap_fraction={cfg.max_overlap_fraction:.4f}",
                np.zeros(n),
            )
    if n > 1 and cfg.min_solid_fraction > 0:
        # A patch whose six lattice neighbours are all patches has no solid wood left: the
        # parts of its circle outside its hexagon lie inside the neighbours' circles.
        d = np.hypot(*(centers[:, None, :] - centers[None, :, :]).transpose(2, 0, 1))
        near = (d < math.sqrt(3.0) * r * (1 + 1e-6)) & (d > 0)
        if (near.sum(axis=1) >= 6).any():
            k = int(np.flatnonzero(near.sum(axis=1) >= 6)[0])
            return False, f"patch {k} is surrounded by patches (no solid wood)", np.zeros(n)
    # (the exact areas only after the cheap tests above, which need none of them)
    if wood is None:
        wood = _WoodArea(defect, outline)
    i = j = np.zeros(0, dtype=np.int64)
    if n > 1:
        i, j = _pairs(n)
        close = np.hypot(*(centers[i] - centers[j]).T) < 2 * r
        i, j = i[close], j[close]
    lattice_overlap = cfg.max_overlap_fraction <= LATTICE_OVERLAP_FRACTION * (1 + 1e-5)
    fast = wood.patch_areas(centers, r, phase, i, j) if lattice_overlap or n == 1 else None
    if fast is not None:  # the same areas as below, by compiled clipping
        area, solid_area = fast
    else:
        circles = circle_polygons(centers, r, phase)
        area = shapely.area(circles)
        solid_area = wood.area(circles)
    if n > 1 and fast is None:
        if lattice_overlap:
            # Fast exact path: with every centre distance >= sqrt(3) R (checked above) no
            # point lies in three circles except the lattice triple points (the smallest
            # circle around three such centres has radius >= R), so the lenses of one
            # patch with its neighbours are disjoint and can be subtracted one by one.
            lens_wood = wood.area(shapely.intersection(circles[i], circles[j]))
            solid_area = (
                solid_area
                - np.bincount(i, lens_wood, minlength=n)
                - np.bincount(j, lens_wood, minlength=n)
            )
        else:
            others = np.array(
                [shapely.union_all(np.delete(circles, q)) for q in range(n)], dtype=object
            )
            solid_area = wood.area(shapely.difference(circles, others))
    solid = np.maximum(solid_area, 0.0) / area
    if n and solid.min() < cfg.min_solid_fraction:
        k = int(np.argmin(solid))
        return (
            False,
            f"patch {k} has {solid[k]:.1%} of its area on solid wood, less than "
            f"min_solid_fraction={cfg.min_solid_fraction:.1%}",
            solid,
        )
    return True, None, solid


def _covers(centers: np.ndarray, defect: Polygon, radius: float, phase: float) -> bool:
    if len(centers) == 0:
        return False
    polys = circle_polygons(centers, radius + COVER_TOL, phase)
    return bool(shapely.covers(shapely.union_all(polys), defect))


class _Coverage:
    """:func:`_covers` for one defect, each answer kept by its centres, radius and phase: a
    placement's final check is mostly the one its refinement, dropping or rescue made last
    (the same polygons in the same order, so the same union and the same answer)."""

    def __init__(self, defect: Polygon) -> None:
        self.defect = defect
        self._known: dict[tuple[bytes, float, float], bool] = {}

    @staticmethod
    def _key(centers: np.ndarray, radius: float, phase: float) -> tuple[bytes, float, float]:
        c = np.ascontiguousarray(centers, dtype=np.float64).reshape(-1, 2)
        return c.tobytes(), float(radius), float(phase)

    def __call__(self, centers: np.ndarray, radius: float, phase: float) -> bool:
        key = self._key(centers, radius, phase)
        ok = self._known.get(key)
        if ok is None:
            ok = self._known[key] = _covers(centers, self.defect, radius, phase)
        return ok

    def remember(self, centers: np.ndarray, radius: float, phase: float, ok: bool) -> None:
        """Keep an answer found another way (``shapely.covers`` of the same union)."""
        self._known[self._key(centers, radius, phase)] = ok


# ----------------------------------------------------------------------------------------
# The lattice search (Algorithm 1)


@dataclass(frozen=True)
class _Search:
    counts: np.ndarray  # (n_phi, n_y, n_x) int64, -1 where not evaluated
    rings: list[np.ndarray]  # rotated, centred defect per evaluated rotation
    centroid: np.ndarray
    evaluated: int
    stopped_early: bool
    rx: np.ndarray  # (evaluated rotations, n) contiguous x of ``rings`` (for the kernels)
    ry: np.ndarray


def _search(
    defect: Polygon, cfg: PlacementConfig, deadline: float | None, origin=None
) -> _Search:
    n_phi, n_y, n_x = cfg.grid_shape
    ring = _ring(defect)
    # Algorithm 1 line 5: move the centroid of the defect to the origin.
    g = np.array(defect.centroid.coords[0] if origin is None else origin, dtype=float)
    base = ring - g
    counts = np.full((n_phi, n_y, n_x), -1, dtype=np.int64)
    rings: list[np.ndarray] = []
    rx = np.empty((n_phi, len(base)))
    ry = np.empty((n_phi, len(base)))
    stopped = False
    for i in range(n_phi):
        if i > 0 and deadline is not None and time.perf_counter() > deadline:
            stopped = True
            break
        v = base @ _rot(i * cfg.step_phi).T
        vx = np.ascontiguousarray(v[:, 0])
        vy = np.ascontiguousarray(v[:, 1])
        status = _k.count_rotation(
            vx, vy, cfg.radius, cfg.step_x, n_x, cfg.step_y, n_y, counts[i]
        )
        if status != _k.OK:
            raise ValueError(
                {
                    _k.ERR_TOO_FEW_VERTICES: f"defect has {len(ring)} vertices; expected >= 3",
                    _k.ERR_NOT_FINITE: "defect has non-finite vertex coordinates",
                }.get(status, f"placement kernel failed with status {status}")
            )
        rings.append(v)
        rx[i], ry[i] = vx, vy
    done = len(rings)
    return _Search(counts, rings, g, done * n_y * n_x, stopped, rx[:done], ry[:done])


def lattice_counts(
    defect: Polygon,
    config: PlacementConfig | None = None,
    *,
    origin: tuple[float, float] | None = None,
) -> np.ndarray:
    """Hexagon count of every pose of the grid, shape ``config.grid_shape`` = (phi, dy, dx).

    ``origin`` [m] is the point of the defect put at a lattice point and rotated about
    (default its centroid, Algorithm 1 line 5); two defects searched about the same origin
    see exactly the same poses.
    """
    cfg = config or PlacementConfig()
    _validate_defect(defect)
    return _search(defect, cfg, None, origin).counts


def _pose_centers(s: _Search, cfg: PlacementConfig, idx: tuple[int, int, int]) -> np.ndarray:
    """Panel-coordinate centres of the hexagons of pose ``idx`` = (i_phi, i_y, i_x)."""
    i, iy, k = idx
    v = s.rings[i]
    dx, dy, phi = k * cfg.step_x, iy * cfg.step_y, i * cfg.step_phi
    out = np.empty((max(int(s.counts[i, iy, k]), 1) + 4, 2))
    n = _k.active_centers(
        np.ascontiguousarray(v[:, 0]), np.ascontiguousarray(v[:, 1]), cfg.radius, dx, dy, out
    )
    if n < 0:  # pragma: no cover - the kernels agree by construction
        raise RuntimeError("active_centers disagrees with count_rotation")
    c = out[:n]
    # undo the pose: panel point p = Rot(-phi) (c - t) + centroid
    return (c - [dx, dy]) @ _rot(-phi).T + s.centroid


def _solid_bound(s: _Search, cfg: PlacementConfig, idx: tuple[int, int, int]) -> np.ndarray:
    """Cheap upper bounds of the solid-wood fractions at pose ``idx`` (lattice frame)."""
    i, iy, k = idx
    v = s.rings[i]
    dx, dy = k * cfg.step_x, iy * cfg.step_y
    out = np.empty((int(s.counts[i, iy, k]) + 4, 2))
    vx = np.ascontiguousarray(v[:, 0])
    vy = np.ascontiguousarray(v[:, 1])
    n = _k.active_centers(vx, vy, cfg.radius, dx, dy, out)
    # the lattice frame with the defect posed: shift the defect by t instead of the centres
    bounds = np.empty(n)
    _k.solid_upper_bounds(vx + dx, vy + dy, np.ascontiguousarray(out[:n]), cfg.radius, bounds)
    return bounds


def lattice_centers(
    defect: Polygon,
    pose: tuple[float, float, float],
    config: PlacementConfig | None = None,
    *,
    origin: tuple[float, float] | None = None,
) -> np.ndarray:
    """Centres [m, panel coords] of the hexagons that the defect at ``pose`` touches."""
    cfg = config or PlacementConfig()
    dx, dy, phi = pose
    g = np.array(defect.centroid.coords[0] if origin is None else origin, dtype=float)
    v = (_ring(defect) - g) @ _rot(phi).T
    out = np.empty((4096, 2))
    n = _k.active_centers(
        np.ascontiguousarray(v[:, 0]), np.ascontiguousarray(v[:, 1]), cfg.radius, dx, dy, out
    )
    if n < 0:
        raise ValueError("defect needs more than 4096 hexagons; expected a defect of a panel")
    return (out[:n] - [dx, dy]) @ _rot(-phi).T + g


def _pose_index(flat_index: int, shape: tuple[int, ...]) -> tuple[int, int, int]:
    """The pose (i_phi, i_y, i_x) of a flat index into the pose grid of ``shape`` (C order,
    as ``np.unravel_index``, by integer division: a tenth of its time)."""
    rest, k = divmod(int(flat_index), shape[2])
    i, iy = divmod(rest, shape[1])
    return i, iy, k


@dataclass
class _Best:
    centers: np.ndarray
    idx: tuple[int, int, int]
    feasible: bool
    reason: str | None
    solid: np.ndarray


def _best_lattice(
    s: _Search, defect: Polygon, outline: Polygon, cfg: PlacementConfig, deadline: float | None,
    wood: _WoodArea,
) -> tuple[_Best, bool, list[tuple[int, int, int]]]:
    """Fewest-hexagon pose that meets the constraints (Algorithm 1 lines 40-47).

    Poses are taken in ascending count (ties in grid order), so the first that meets the
    constraints is the constrained optimum on the evaluated grid.  Returns the best, whether
    the deadline stopped the constraint checks, and the feasible poses of the optimal count
    (up to ``reduce_candidates``) for the reduction.
    """
    flat = s.counts.reshape(-1)
    valid = np.flatnonzero(flat >= 0)
    # stable: ties in grid order.  The counts are small, so sort them as int16 (numpy's
    # stable sort is then a radix sort; the same order as on int64, faster)
    keys = flat[valid]
    if len(keys) and keys.max() < 2**15:
        keys = keys.astype(np.int16)
    order = valid[np.argsort(keys, kind="stable")]
    shape = s.counts.shape
    first = _pose_index(order[0], shape)
    best: _Best | None = None
    first_reason: str | None = None
    stopped = False
    pool: list[tuple[int, int, int]] = []
    seen: set[bytes] = set()
    first_skip = np.zeros(3)  # the first pose skipped on its bounds: (bound, patch, 1)
    best_cnt = 0
    j = -1
    while j + 1 < len(order):
        j += 1
        f = order[j]
        cnt = int(flat[f])
        if best is not None and cnt > best_cnt:
            break
        if cnt > cfg.max_patches:
            if first_reason is None:
                first_reason = f"needs {cnt} patches, more than max_patches={cfg.max_patches}"
            break
        if j > 0 and deadline is not None and time.perf_counter() > deadline:
            stopped = True
            break
        if cfg.min_solid_fraction > 0 and cnt <= cfg.max_patches:
            # Cheap upper bounds of the solid-wood fractions (``_solid_bound``): a pose where
            # some patch cannot have enough solid wood needs no exact check.  One kernel
            # call skips the whole run of such poses up to the next one that needs a look
            # (or, with a deadline, one pose at a time so the deadline is checked per pose).
            # (margin: the exact check measures on inscribed 96-gons, 0.07 % smaller)
            limit = cfg.max_patches if best is None else best_cnt
            stop = len(order) if deadline is None else j + 1
            jj, passed = _k.scan_solid_bounds(
                s.rx, s.ry, order, flat, j, stop, shape[1], shape[2], cfg.step_x, cfg.step_y,
                cfg.radius, limit, cfg.min_solid_fraction, first_skip,
            )
            if first_reason is None and first_skip[2]:
                first_reason = (
                    f"patch {int(first_skip[1])} has at most {first_skip[0]:.1%} of its area "
                    f"on solid wood, less than min_solid_fraction={cfg.min_solid_fraction:.1%}"
                )
            if not passed:
                j = jj - 1  # next: the pose where the count exceeds the limit, or the end
                continue
            j = jj
            f = order[j]
            cnt = int(flat[f])
        idx = _pose_index(f, shape)
        c = _pose_centers(s, cfg, idx)
        key = np.round(np.sort(c.view(np.complex128).ravel()).view(np.float64), 6).tobytes()
        if key in seen:  # the same patch set as an already checked pose
            continue
        seen.add(key)
        ok, why, solid = check_constraints(c, defect, outline, cfg, phase=-idx[0] * cfg.step_phi,
                                           wood=wood)
        if first_reason is None and not ok:
            first_reason = why
        if ok:
            if best is None:
                best = _Best(c, idx, True, None, solid)
                best_cnt = cnt
            pool.append(idx)
            if len(pool) >= (cfg.reduce_candidates if cfg.method == "reduce" else 1):
                break
    if best is None:
        c = _pose_centers(s, cfg, first)
        reason = first_reason or "no pose meets the constraints"
        if stopped:
            reason = f"time budget exhausted before a feasible pose was found ({reason})"
        elif int(flat[order[0]]) <= cfg.max_patches:
            reason = f"no pose of the grid meets the constraints; at the best pose: {reason}"
        best = _Best(c, first, False, reason, np.zeros(len(c)))
    return best, stopped, pool


# ----------------------------------------------------------------------------------------
# Reduction beyond the thesis


def _drop_redundant(
    centers: np.ndarray, defect: Polygon, radius: float, phase: float,
    witnesses: np.ndarray | None = None, coverage: _Coverage | None = None,
) -> np.ndarray:
    """Greedily drop circles whose removal leaves the defect covered (least useful first).

    When one was dropped, ``coverage`` keeps that the circles returned cover the defect (the
    last union that covered it is theirs)."""
    c = centers.copy()
    if len(c) <= 1:
        return c
    circles = circle_polygons(c, radius + COVER_TOL, phase)
    # drop the circles that cover the least defect area first
    unique = _defect_areas(c, defect, radius + COVER_TOL, phase)
    keep = np.ones(len(c), dtype=bool)
    # Exact early exit: a point of the defect (its boundary sampled at 1 mm) that is
    # clearly outside every other kept circle's polygon (which lies in the disk of radius
    # R + COVER_TOL) proves that the others do not cover the defect, without the union.
    if witnesses is None:
        witnesses = _sample_points(defect, 0.001)
    far = np.hypot(*(witnesses[:, None, :] - c[None, :, :]).transpose(2, 0, 1)) > (
        (radius + COVER_TOL) * (1 + 1e-9) + 1e-9
    )
    dropped = False
    for i in np.argsort(unique, kind="stable"):
        keep[i] = False
        if keep.any() and not far[:, keep].all(axis=1).any() and shapely.covers(
            shapely.union_all(circles[keep]), defect
        ):
            dropped = True
            continue
        keep[i] = True
    if dropped and coverage is not None:
        coverage.remember(c[keep], radius, phase, True)
    return c[keep]


def _sample_points(defect: Polygon, spacing: float) -> np.ndarray:
    """The defect's boundary: its vertices and points along its edges ``spacing`` apart.

    Circles that cover the boundary of a simply connected defect cover all of it unless
    their union has a hole inside; the exact shapely check that follows decides.
    """
    seg = shapely.segmentize(defect.exterior, spacing)
    return shapely.get_coordinates(seg)[:-1]


def _min_distance(cfg: PlacementConfig) -> float:
    """Smallest centre distance [m] whose lens is within ``max_overlap_fraction``."""
    return _min_distance_of(cfg.radius, cfg.max_overlap_fraction)


@functools.lru_cache(maxsize=64)
def _min_distance_of(r: float, max_overlap_fraction: float) -> float:
    target = max_overlap_fraction * math.pi * r**2
    lo, hi = 0.0, 2.0 * r  # lens area decreases with the distance
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _lens_area(np.array(mid), r) > target:
            lo = mid
        else:
            hi = mid
    return hi


def _push_apart(c: np.ndarray, dmin: float, passes: int = 8) -> np.ndarray:
    """Move pairs of centres closer than ``dmin`` apart symmetrically (projection).

    On Python floats (the same IEEE operations, element by element, as on numpy rows).
    """
    xs = [float(x) for x in c[:, 0]]
    ys = [float(y) for y in c[:, 1]]
    k = len(xs)
    for _ in range(passes):
        moved = False
        for i in range(k):
            for j in range(i + 1, k):
                vx = xs[j] - xs[i]
                vy = ys[j] - ys[i]
                dist = math.hypot(vx, vy)
                if dist < dmin:
                    if dist > 0:
                        ux, uy = vx / dist, vy / dist
                    else:
                        ux, uy = 1.0, 0.0
                    push = 0.5 * (dmin - dist) * (1 + 1e-9) + 1e-12
                    px, py = push * ux, push * uy
                    xs[i] -= px
                    ys[i] -= py
                    xs[j] += px
                    ys[j] += py
                    moved = True
        if not moved:
            break
    return np.array([xs, ys], dtype=np.float64).T.reshape(-1, 2).copy()


def _refine(
    centers: np.ndarray,
    defect: Polygon,
    cfg: PlacementConfig,
    points: np.ndarray,
    coverage: _Coverage | None = None,
) -> np.ndarray | None:
    """Continuous local refinement: move the centres to cover the defect.

    A projected k-centre descent on the defect's sample points: assign every point to its
    nearest centre, move every centre to the centre of the minimum enclosing circle of its
    points (the one-centre of its cluster), then push pairs closer than sqrt(3) R apart (more
    overlap than lattice neighbours is not allowed, 3.1b).  Returns the centres as soon as the
    circles cover the defect exactly (shapely), else None.
    """
    r = cfg.radius
    covers = coverage or _Coverage(defect)
    dmin = _min_distance(cfg)
    c = _push_apart(centers, dmin)
    # each iteration's assignment and one-centres compiled (``_placement_kernels.
    # refine_assign``: the same arithmetic as the NumPy code it replaced); the push (on Python
    # floats) and the exact coverage checks here
    px, py = _xy(points)
    one = np.empty_like(c)  # the one-centres of the clusters (before the push)
    prev_a = np.empty(len(points), dtype=np.int64)
    state = np.zeros(2, dtype=np.int64)
    it = 0
    while it < cfg.refine_iterations:
        status = _k.refine_assign(px, py, c, one, prev_a, state, r)
        if status == _k.REFINE_CHECK:
            if covers(c, r, 0.0):
                return c
            continue
        if status == _k.REFINE_LOST:
            return None
        it += 1
        new = _push_apart(one, dmin)
        if np.abs(new - c).max() < 1e-6:
            break
        c = new
    return c if covers(c, r, 0.0) else None


# ----------------------------------------------------------------------------------------
# Public entry point


def _validate_defect(defect: Polygon) -> None:
    if not isinstance(defect, Polygon):
        raise ValueError(f"defect must be a shapely Polygon, got {type(defect).__name__}")
    if not defect.is_empty and not defect.is_valid:
        raise ValueError(
            f"defect polygon is invalid: {shapely.is_valid_reason(defect)}; expected a simple "
            "contour (see linesim.panels.io for reading and repairing scanner data)"
        )
    if defect.is_empty or defect.area <= 0:
        raise ValueError(f"defect must have positive area, got {defect.area!r} m^2")
    if len(defect.interiors):
        raise ValueError(
            f"defect must be one contour without holes, got {len(defect.interiors)} hole(s)"
        )
    xy = shapely.get_coordinates(defect)
    if not np.isfinite(xy).all():
        raise ValueError("defect has non-finite vertex coordinates (NaN or inf)")



def place_patches(
    defect: Polygon,
    outline: Polygon,
    *,
    radius: float | None = None,
    method: str | None = None,
    time_budget: float | None = None,
    config: PlacementConfig | None = None,
    **overrides: object,
) -> Placement:
    """Cover ``defect`` with the minimum number of patch circles (3.1, Algorithm 1).

    Parameters
    ----------
    defect : shapely Polygon
        One defect contour [m], panel coordinates; non-convex allowed, no holes.
    outline : shapely Polygon
        The panel outline [m], panel coordinates.
    radius : float, optional
        Patch radius R [m]; default ``config.radius`` = 0.015 (Symbols chapter).
    method : {"reduce", "hex", "exact"}, optional
        ``"hex"`` is the thesis's Algorithm 1; ``"reduce"`` (default) adds the one-circle
        test, dropping redundant patches and continuous refinement; ``"exact"`` adds the
        set-covering search with a proved lower bound (:mod:`linesim.optimize.exact`).
    time_budget : float, optional
        Wall-clock limit [s]; the best placement found so far is returned and
        ``stopped_early`` is set.  At least one rotation of the grid is always evaluated.
    config : PlacementConfig, optional
        Grid, constraints and method; keyword ``overrides`` replace its fields (validated),
        e.g. ``min_solid_fraction=0.2``.

    Returns
    -------
    Placement
    """
    t0 = time.perf_counter()
    base = config or PlacementConfig()
    upd = dict(overrides)
    if radius is not None:
        upd["radius"] = radius
    if method is not None:
        upd["method"] = method
    if time_budget is not None:
        upd["time_budget"] = time_budget
    cfg = apply_overrides(base, upd)
    _validate_defect(defect)
    if not isinstance(outline, Polygon) or outline.is_empty:
        raise ValueError(f"outline must be a non-empty shapely Polygon, got {outline!r}")
    deadline = None if cfg.time_budget is None else t0 + cfg.time_budget
    r = cfg.radius
    wood = _WoodArea(defect, outline)
    coverage = _Coverage(defect)

    if cfg.method == "exact":
        return _place_exact(defect, outline, cfg, t0, wood)
    if cfg.method == "reduce":
        # 3.1: ~85 % of the defects fit one patch.  Exact test: the minimum enclosing circle
        # of the vertices (compiled Welzl; the same centre as GEOS's to ~1e-15 m).
        ring = _ring(defect)
        centre = np.empty((1, 2))
        _k.min_enclosing_circles(*_xy(ring), np.array([0, len(ring)]), centre)
        # Exact: a polygon lies in a disk iff all its vertices do.
        if (np.hypot(*(ring - centre[0]).T) <= r).all():
            ok, _, solid = check_constraints(centre, defect, outline, cfg, wood=wood)
            if ok:
                return Placement(
                    centers=centre, count=1, pose=(0.0, 0.0, 0.0), evaluated=0,
                    covered=True, feasible=True, reason=None, stopped_early=False,
                    method="reduce", lattice_count=1, solid_fractions=solid, lower_bound=1,
                )

    s = _search(defect, cfg, deadline)
    best, stopped_checks, pool = _best_lattice(s, defect, outline, cfg, deadline, wood)
    lattice_n = len(best.centers)
    pose = (best.idx[2] * cfg.step_x, best.idx[1] * cfg.step_y, best.idx[0] * cfg.step_phi)
    phase = -best.idx[0] * cfg.step_phi
    centers, feasible, reason, solid = best.centers, best.feasible, best.reason, best.solid
    stopped = s.stopped_early or stopped_checks

    # A lattice optimum just above max_patches may still be rescued by the reduction.
    rescue = not feasible and not stopped and cfg.max_patches < lattice_n <= cfg.max_patches + 2
    if cfg.method == "reduce" and (feasible or rescue):
        # Drop redundant circles on the best lattice poses (never more patches).
        for idx in pool if feasible else [best.idx]:
            if deadline is not None and time.perf_counter() > deadline:
                stopped = True
                break
            ph = -idx[0] * cfg.step_phi
            c = _drop_redundant(_pose_centers(s, cfg, idx), defect, r, ph, coverage=coverage)
            if len(c) < len(centers):
                ok, _, sol = check_constraints(c, defect, outline, cfg, phase=ph, wood=wood)
                if ok:
                    centers, solid, phase = c, sol, ph
                    pose = (idx[2] * cfg.step_x, idx[1] * cfg.step_y, idx[0] * cfg.step_phi)
                    feasible, reason = True, None
        # Continuous refinement: try to do with one patch fewer, repeatedly.
        points: np.ndarray | None = None
        top = max(cfg.refine_max_count, cfg.max_patches + 2 if rescue else 0)
        while 3 <= len(centers) <= top and cfg.refine_starts > 0:
            if deadline is not None and time.perf_counter() > deadline:
                stopped = True
                break
            if points is None:
                points = _sample_points(defect, cfg.refine_spacing)
            useful = _defect_areas(centers, defect, r + COVER_TOL, phase)
            found = None
            for i in np.argsort(useful, kind="stable")[: cfg.refine_starts]:
                if deadline is not None and time.perf_counter() > deadline:
                    break
                cand = _refine(np.delete(centers, i, axis=0), defect, cfg, points, coverage)
                if cand is not None:
                    ok, _, sol = check_constraints(cand, defect, outline, cfg, wood=wood)
                    if ok:
                        found = (cand, sol)
                        break
            if found is None:
                break
            centers, solid = found
            phase = 0.0
            feasible, reason = True, None

    covered = coverage(centers, r, phase)
    if feasible and not covered:  # pragma: no cover - guarded by construction
        feasible, reason = False, "the patches do not provably cover the defect"
    out = Placement(
        centers=np.asarray(centers, dtype=float).reshape(-1, 2),
        count=len(centers),
        pose=pose,
        evaluated=s.evaluated,
        covered=covered,
        feasible=feasible,
        reason=reason,
        stopped_early=stopped,
        method=cfg.method,
        lattice_count=lattice_n,
        solid_fractions=np.asarray(solid, dtype=float),
    )
    if cfg.method == "reduce" and cfg.rescue and not feasible and not stopped:
        return _rescue(defect, outline, cfg, out, wood, t0)
    return out


# ----------------------------------------------------------------------------------------
# Rescue before reject (3.1.3)


def _lens_of(r1: float, r2: float, d: float) -> float:
    """Area [m^2] of the intersection of circles of radii r1, r2 at centre distance d."""
    if d >= r1 + r2:
        return 0.0
    if d <= abs(r1 - r2):
        return math.pi * min(r1, r2) ** 2
    a1 = math.acos(min(1.0, max(-1.0, (d * d + r1 * r1 - r2 * r2) / (2 * d * r1))))
    a2 = math.acos(min(1.0, max(-1.0, (d * d + r2 * r2 - r1 * r1) / (2 * d * r2))))
    k = (-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2)
    return r1 * r1 * a1 + r2 * r2 * a2 - 0.5 * math.sqrt(max(k, 0.0))


def packing_bound(defect: Polygon, radius: float) -> tuple[int, np.ndarray]:
    """A proved lower bound of the patch count: points of the defect pairwise more than 2R
    apart (farthest-point sampling of its points, :func:`linesim.optimize.exact.defect_points`)
    each need a patch of their own, since no circle of radius R covers two of them.

    Returns (number of points, the points).
    """
    from linesim.optimize.exact import defect_points

    pool = defect_points(defect, radius)
    # a patch is checked with radius R + COVER_TOL: points farther apart than twice that
    sep = 2.0 * (radius + COVER_TOL) * (1.0 + 1e-9)
    chosen = [0]
    d = np.hypot(*(pool - pool[0]).T)
    while True:
        i = int(np.argmax(d))
        if d[i] <= sep:
            break
        chosen.append(i)
        d = np.minimum(d, np.hypot(*(pool - pool[i]).T))
    return len(chosen), pool[chosen]


def solid_depth_bound(defect: Polygon, cfg: PlacementConfig) -> tuple[float, np.ndarray]:
    """The most solid wood a patch covering the defect's deepest point can have (3.1b).

    A point q at distance rho from the defect's boundary has the disk of radius rho about it
    inside the defect; a patch that covers q has its centre within R of q, so at most the part
    of its circle outside that disk is solid wood, largest with the centre at R from q.  As a
    fraction of the patch's area (the inscribed polygon's, as :func:`check_constraints`
    measures), it bounds every covering: below ``min_solid_fraction``, no covering of the
    defect meets the constraint.  q is the centre of the defect's maximum inscribed circle
    (shapely); its distance to the boundary is measured exactly.

    Returns (the bound, q).
    """
    r = cfg.radius
    line = shapely.maximum_inscribed_circle(defect, tolerance=1e-3 * r)
    q = np.asarray(line.coords[0], dtype=float)
    if not shapely.contains_xy(defect, q[0], q[1]):  # pragma: no cover - shapely's centre
        return 1.0, q
    rho = float(shapely.distance(shapely.Point(q), defect.exterior))
    reach = (r + COVER_TOL) * (1.0 + 1e-9)  # a patch covers q within R + COVER_TOL
    outside = math.pi * r * r - _lens_of(r, rho, reach)
    poly_area = 0.5 * CIRCLE_VERTICES * r * r * math.sin(2.0 * math.pi / CIRCLE_VERTICES)
    return min(1.0, max(outside, 0.0) / poly_area * (1.0 + 1e-9)), q


def _rescue(defect: Polygon, outline: Polygon, cfg: PlacementConfig, inc: Placement,
            wood: _WoodArea, t0: float) -> Placement:
    """Rescue before reject (3.1.3): a defect that the lattice cannot patch within (3.1b).

    First the cheap proofs that nothing can: more points pairwise 2R apart than
    ``max_patches`` (:func:`packing_bound`), or a point so deep inside the defect that every
    patch covering it lacks solid wood (:func:`solid_depth_bound`).  Otherwise the exact
    search (:mod:`linesim.optimize.exact`: the set-covering programme's coverings and
    ``rescue_starts`` seeded random starts per count, no clock, so every machine gives the
    same placement; within what the lattice search left of ``time_budget`` when one is
    given) looks for any covering of at most ``max_patches`` patches that meets every
    constraint.  The reason of a defect
    that stays unpatchable names the constraint that failed: ``max_patches`` (with the
    proved bound), ``min_solid_fraction``, or the one the exact search's coverings broke.
    """
    import linesim.optimize.exact  # noqa: F401  (loaded before the budget starts)

    # bounded by work (rescue_starts), so the same on every machine; by the clock only
    # within a given time_budget (what the lattice search left of it)
    deadline = None if cfg.time_budget is None else t0 + cfg.time_budget
    r = cfg.radius
    n_pack, _ = packing_bound(defect, r)
    if n_pack > cfg.max_patches:
        return dataclasses.replace(
            inc, lower_bound=n_pack,
            reason=f"needs at least {n_pack} patches (proved: {n_pack} points of the defect "
                   f"more than 2R apart), more than max_patches={cfg.max_patches}")
    if cfg.min_solid_fraction > 0:
        most, q = solid_depth_bound(defect, cfg)
        if most < cfg.min_solid_fraction:
            return dataclasses.replace(
                inc, lower_bound=max(n_pack, inc.lower_bound),
                reason=f"every patch covering the point ({q[0]:.4f}, {q[1]:.4f}) of the defect has "
                       f"at most {most:.1%} of its area on solid wood (proved), less than "
                       f"min_solid_fraction={cfg.min_solid_fraction:.1%}")
    broken: collections.Counter[str] = collections.Counter()
    last: dict[str, str] = {}

    def accept(c: np.ndarray) -> bool:
        ok, why, _ = check_constraints(c, defect, outline, cfg, wood=wood)
        if ok and not _covers(c, defect, r, 0.0):
            ok, why = False, "the patches do not provably cover the defect"
        if not ok:
            kind = _constraint_of(why or "")
            broken[kind] += 1
            last[kind] = why or ""
        return ok

    found, lb, stopped = _search_all_centres(defect, outline, cfg, wood, inc, cfg.max_patches + 1,
                                             accept, deadline, cfg.method, lb_floor=n_pack,
                                             random_starts=cfg.rescue_starts,
                                             bound_rounds=RESCUE_BOUND_ROUNDS)
    if found is not None:
        return found
    if lb > cfg.max_patches:
        reason = f"needs at least {lb} patches (proved), more than max_patches={cfg.max_patches}"
    elif broken:
        kind = broken.most_common(1)[0][0]
        reason = (f"{inc.reason}; exact search: every covering of {lb}..{cfg.max_patches} "
                  f"patches it found broke {kind}, e.g. {last[kind]}")
    else:
        reason = (f"{inc.reason}; exact search: no covering of at most "
                  f"max_patches={cfg.max_patches} found (lower bound {lb})")
    return dataclasses.replace(inc, reason=reason, lower_bound=lb, stopped_early=stopped)


def _place_exact(defect: Polygon, outline: Polygon, cfg: PlacementConfig, t0: float,
                 wood: _WoodArea) -> Placement:
    """``method="exact"``: the ``"reduce"`` placement (with its rescue before reject) as the
    incumbent, then the set-covering search of :mod:`linesim.optimize.exact` for fewer
    patches, with its lower bound."""
    t_import = time.perf_counter()
    import linesim.optimize.exact  # noqa: F401  (loaded at the first use)

    t0 += time.perf_counter() - t_import  # the import is not the defect's time
    # bounded by work (exact_rounds, exact_starts, exact_improve), so the same on every
    # machine; by the clock only within a given time_budget
    deadline = None if cfg.time_budget is None else t0 + cfg.time_budget
    inc = place_patches(defect, outline, config=cfg.model_copy(
        update={"method": "reduce", "time_budget": cfg.time_budget}))
    if not inc.feasible or inc.count == 1 or inc.lower_bound >= inc.count:
        return dataclasses.replace(inc, method="exact", lower_bound=max(inc.lower_bound, 1))
    r = cfg.radius

    def accept(c: np.ndarray) -> bool:
        ok, _, _ = check_constraints(c, defect, outline, cfg, wood=wood)
        return ok and _covers(c, defect, r, 0.0)

    found, lb, stopped = _search_all_centres(defect, outline, cfg, wood, inc, inc.count, accept,
                                             deadline, "exact", incumbent_centres=inc.centers,
                                             bound_rounds=cfg.exact_rounds,
                                             improve_rounds=cfg.exact_improve, separate=True)
    if found is not None:
        return found
    return dataclasses.replace(inc, method="exact", lower_bound=lb, stopped_early=stopped)


def _search_all_centres(
    defect: Polygon, outline: Polygon, cfg: PlacementConfig, wood: _WoodArea, inc: Placement,
    target: int, accept, deadline: float | None, method: str, *,
    incumbent_centres: np.ndarray | None = None, lb_floor: int = 0,
    random_starts: int | None = None, bound_rounds: int = 6, improve_rounds: int = 0,
    separate: bool = False,
) -> tuple[Placement | None, int, bool]:
    """:func:`linesim.optimize.exact.exact_cover` for fewer than ``target`` patches under the
    overlap limit of (3.1b); returns (the placement it found or None, the proved lower bound,
    whether a time budget stopped it)."""
    from linesim.optimize.exact import exact_cover, push_apart

    r = cfg.radius
    dmin = _min_distance(cfg) if cfg.max_overlap_fraction < 1.0 else 0.0
    # the exact method projects onto the overlap limit until it holds; the rescue keeps the
    # lattice refinement's few passes (its placements stay as they were)
    push = (push_apart if separate else _push_apart) if dmin > 0 else None
    res = exact_cover(
        defect, r, target, accept, incumbent_centres=incumbent_centres,
        dmin=dmin, push=push, deadline=deadline,
        random_starts=cfg.exact_starts if random_starts is None else random_starts,
        bound_rounds=bound_rounds, improve_rounds=improve_rounds, separate=separate,
        proof_rounds=cfg.exact_proof_rounds,
    )
    lb = max(res.lower_bound, lb_floor)
    stopped = inc.stopped_early or res.stopped_early
    if res.centers is None:
        return None, lb, stopped
    c = np.asarray(res.centers, dtype=float)
    ok, _, solid = check_constraints(c, defect, outline, cfg, wood=wood)
    return Placement(
        centers=c, count=len(c), pose=inc.pose, evaluated=inc.evaluated,
        covered=_covers(c, defect, r, 0.0), feasible=ok, reason=None, stopped_early=stopped,
        method=method, lattice_count=inc.lattice_count, solid_fractions=solid, lower_bound=lb,
    ), lb, stopped


def _constraint_of(reason: str) -> str:
    """The constraint of (3.1b) that a :func:`check_constraints` reason names."""
    for key, name in (("off the panel", "centers_on_panel"), ("overlap", "max_overlap_fraction"),
                      ("solid wood", "min_solid_fraction"), ("max_patches", "max_patches"),
                      ("cover", "coverage")):
        if key in reason:
            return name
    return "a constraint"


def place_side(
    defects: Sequence[Polygon], outline: Polygon, config: PlacementConfig | None = None
) -> list[Placement]:
    """:func:`place_patches` for every defect of one panel side."""
    return [place_patches(d, outline, config=config) for d in defects]
