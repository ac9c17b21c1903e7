"""Patch placement (3.1.2, Algorithm 1) against independent shapely references."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from linesim.config import PlacementConfig
from linesim.optimize import Placement, place_patches
from linesim.optimize.placement import lattice_centers, lattice_counts
from linesim.panels import rectangle_outline
from linesim.panels.generate import random_defect_shape

CASES = int(os.environ.get("LINESIM_TEST_CASES", "6"))
R = 0.015
S3 = math.sqrt(3.0)
OUTLINE = rectangle_outline(2.015, 0.515)


def defect(rng: np.random.Generator, size: float, n: int = 40, at=(1.0, 0.25)) -> Polygon:
    """A random non-convex defect whose minimum enclosing radius is ``size`` x R."""
    xy = random_defect_shape(rng, n, 0.3, rng.uniform(1, 2.2))
    p = Polygon(xy)
    xy = xy * (size * R / shapely.minimum_bounding_radius(p)) + at
    return Polygon(xy)


def brute_count(d: Polygon, pose, origin=None) -> int:
    """Hexagons of the tessellation whose intersection with the posed defect has area > 0,
    by shapely over an explicit 25 x 25 patch of the tessellation (Algorithm 1 lines 15-29)."""
    dx, dy, phi = pose
    g = np.array(d.centroid.coords[0] if origin is None else origin)
    xy = shapely.get_coordinates(d.exterior) - g
    c, s = math.cos(phi), math.sin(phi)
    moved = Polygon(xy @ np.array([[c, s], [-s, c]]) + [dx, dy])
    a = np.arange(6) * math.pi / 3
    i, j = np.meshgrid(np.arange(-12, 13), np.arange(-12, 13))
    cx = 1.5 * R * i.ravel()
    cy = S3 * R * (j.ravel() + i.ravel() / 2)
    hexes = shapely.polygons(np.stack([cx[:, None] + R * np.cos(a), cy[:, None] + R * np.sin(a)],
                                      axis=-1))
    return int((shapely.area(shapely.intersection(hexes, moved)) > 1e-15).sum())


def covered_by_sampling(d: Polygon, centers: np.ndarray, rng, n=4000) -> bool:
    """Every vertex and random interior point lies within R (+1 nm) of some centre."""
    x0, y0, x1, y1 = d.bounds
    pts = np.c_[rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)]
    pts = pts[shapely.contains_xy(d, pts[:, 0], pts[:, 1])]
    pts = np.vstack([pts, shapely.get_coordinates(d.exterior)])
    dist = np.hypot(*(pts[:, None, :] - centers[None, :, :]).transpose(2, 0, 1)).min(axis=1)
    return bool((dist <= R + 1e-9).all())


def test_kernel_count_equals_shapely_reference():
    rng = np.random.default_rng(1)
    cfg = PlacementConfig()
    for _ in range(CASES):
        d = defect(rng, rng.uniform(0.6, 3.5), int(rng.integers(5, 80)))
        counts = lattice_counts(d, cfg)
        assert counts.shape == (12, 26, 30) and (counts > 0).all()
        for _ in range(8):
            i, iy, k = rng.integers(12), rng.integers(26), rng.integers(30)
            pose = (k * 1e-3, iy * 1e-3, i * math.pi / 36)
            assert counts[i, iy, k] == brute_count(d, pose)
            assert len(lattice_centers(d, pose, cfg)) == counts[i, iy, k]


def test_exhaustive_search_finds_the_brute_force_minimum_on_a_coarse_grid():
    # A coarse grid of 5 x 4 x 3 poses, the minimum by shapely over all of them.
    rng = np.random.default_rng(2)
    cfg = PlacementConfig(step_x=0.006, step_y=0.0065, step_phi=math.pi / 9,
                          min_solid_fraction=0.0, max_patches=100)
    assert cfg.grid_shape == (3, 4, 5)
    for _ in range(max(2, CASES // 2)):
        d = defect(rng, rng.uniform(1.2, 2.5))
        ref = min(
            brute_count(d, (k * cfg.step_x, iy * cfg.step_y, i * cfg.step_phi))
            for i in range(3) for iy in range(4) for k in range(5)
        )
        p = place_patches(d, OUTLINE, method="hex", config=cfg)
        assert p.count == ref and p.evaluated == 60 and p.feasible and p.covered


def test_counts_are_periodic_in_a_lattice_vector():
    # Shifting the defect by the lattice vector (1.5 R, sqrt(3) R / 2) repeats every count.
    rng = np.random.default_rng(3)
    cfg = PlacementConfig(step_x=R / 10, step_y=S3 * R / 20, x_period_factor=3.0,
                          step_phi=math.pi / 6)
    assert cfg.grid_shape[1:] == (20, 30)
    for _ in range(CASES):
        c = lattice_counts(defect(rng, rng.uniform(0.5, 3.0)), cfg)
        assert np.array_equal(c[:, 10:, 15:], c[:, :10, :15])


@pytest.mark.parametrize("shift", [(3 * R, 0.0), (1.5 * R, S3 * R / 2), (0.3217, -0.1034)])
def test_count_invariant_to_translating_the_defect(shift):
    rng = np.random.default_rng(4)
    for _ in range(max(2, CASES // 2)):
        d = defect(rng, rng.uniform(1.2, 2.5), at=(0.8, 0.25))
        moved = shapely.transform(d, lambda xy: xy + shift)
        for method in ("hex", "reduce"):
            a = place_patches(d, OUTLINE, method=method)
            b = place_patches(moved, OUTLINE, method=method)
            assert a.lattice_count == b.lattice_count
            if method == "hex":
                assert a.count == b.count
                np.testing.assert_allclose(b.centers, a.centers + shift, atol=1e-9)


def test_contained_defect_never_needs_more_lattice_patches():
    rng = np.random.default_rng(5)
    for _ in range(CASES):
        d = defect(rng, rng.uniform(1.0, 3.5))
        cut = shapely.Point(rng.uniform(*d.bounds[::2]), rng.uniform(*d.bounds[1::2])).buffer(
            rng.uniform(0.5, 2.0) * R)
        inner = d.intersection(cut)
        if not isinstance(inner, Polygon) or inner.area < 1e-8:
            inner = shapely.buffer(d, -0.002)
        if not isinstance(inner, Polygon) or inner.is_empty:
            continue
        g = d.centroid.coords[0]
        cd, ci = lattice_counts(d, origin=g), lattice_counts(inner, origin=g)
        assert (ci <= cd).all()
        assert ci.min() <= cd.min()


def test_tiny_defects_take_one_patch():
    rng = np.random.default_rng(6)
    for _ in range(CASES):
        d = defect(rng, rng.uniform(0.05, 0.4), int(rng.integers(3, 60)))
        for method in ("hex", "reduce"):
            p = place_patches(d, OUTLINE, method=method)
            assert p.count == 1 and p.feasible and p.covered


def _independent_constraint_check(p: Placement, d: Polygon, cfg: PlacementConfig):
    c = p.centers
    assert shapely.intersects_xy(OUTLINE, c[:, 0], c[:, 1]).all()
    if len(c) > 1:
        i, j = np.triu_indices(len(c), 1)
        # overlap no more than lattice neighbours  <=>  centre distance >= sqrt(3) R
        assert np.hypot(*(c[i] - c[j]).T).min() >= S3 * R * (1 - 1e-6)
    disks = [shapely.Point(x, y).buffer(R, quad_segs=128) for x, y in c]
    wood = OUTLINE.difference(d)
    for k, disk in enumerate(disks):
        others = shapely.union_all(disks[:k] + disks[k + 1:]) if len(disks) > 1 else Polygon()
        frac = disk.intersection(wood).difference(others).area / (math.pi * R**2)
        assert frac >= cfg.min_solid_fraction - 2e-3


@pytest.mark.parametrize("method", ["hex", "reduce"])
def test_every_placement_covers_and_meets_the_constraints(method):
    rng = np.random.default_rng(7)
    cfg = PlacementConfig()
    for _ in range(CASES):
        d = defect(rng, rng.uniform(0.3, 2.4), int(rng.integers(8, 90)))
        p = place_patches(d, OUTLINE, method=method)
        assert p.covered
        assert covered_by_sampling(d, p.centers, rng)
        assert p.centers.shape == (p.count, 2)
        assert p.count <= p.lattice_count
        if p.feasible:
            assert p.reason is None
            _independent_constraint_check(p, d, cfg)
        else:
            assert p.reason


def test_reduce_never_uses_more_patches_than_the_lattice_optimum():
    rng = np.random.default_rng(8)
    saved = 0
    for _ in range(CASES * 2):
        d = defect(rng, rng.uniform(1.0, 2.2))
        h = place_patches(d, OUTLINE, method="hex")
        r = place_patches(d, OUTLINE, method="reduce")
        if h.feasible:
            assert r.feasible and r.count <= h.count
            saved += r.count < h.count
        assert r.lattice_count in (1, h.count)
    assert saved >= 0


def test_defect_at_the_panel_edge_keeps_centres_on_the_panel():
    rng = np.random.default_rng(9)
    for _ in range(CASES):
        d = defect(rng, rng.uniform(0.5, 1.8), at=(0.0, 0.0))
        d = d.intersection(OUTLINE)
        if not isinstance(d, Polygon) or d.area < 1e-7:
            continue
        p = place_patches(d, OUTLINE)
        if p.feasible:
            assert shapely.intersects_xy(OUTLINE, p.centers[:, 0], p.centers[:, 1]).all()
            assert p.covered


def test_too_big_defect_is_infeasible_with_the_reason():
    d = shapely.Point(1.0, 0.25).buffer(6 * R)
    p = place_patches(d, OUTLINE, max_patches=8)
    assert not p.feasible and p.count > 8
    assert "more than max_patches=8" in p.reason


def test_interior_patch_without_solid_wood_makes_the_pose_infeasible():
    d = shapely.Point(1.0, 0.25).buffer(2.2 * R)
    p = place_patches(d, OUTLINE, method="hex", max_patches=50)
    if p.feasible:
        _independent_constraint_check(p, d, PlacementConfig())
    else:
        assert "solid wood" in p.reason
    q = place_patches(d, OUTLINE, method="hex", max_patches=50, min_solid_fraction=0.0)
    assert q.feasible and q.covered


def test_time_budget_stops_early_and_returns_a_covering():
    d = defect(np.random.default_rng(10), 2.0)
    p = place_patches(d, OUTLINE, method="hex", time_budget=1e-9)
    assert p.stopped_early and p.evaluated == 26 * 30
    assert p.covered
    full = place_patches(d, OUTLINE, method="hex")
    assert not full.stopped_early and full.evaluated == 9360
    assert full.count <= p.count


def test_time_budget_with_the_default_method():
    d = defect(np.random.default_rng(13), 2.2)
    p = place_patches(d, OUTLINE, time_budget=1e-9)
    assert p.method == "reduce" and p.stopped_early and p.evaluated == 26 * 30
    assert p.covered and p.count <= p.lattice_count


def test_place_side_is_place_patches_per_defect():
    from linesim.optimize.placement import place_side

    rng = np.random.default_rng(14)
    ds = [defect(rng, s, at=(0.3 + 0.2 * i, 0.25)) for i, s in enumerate((0.5, 1.5, 2.0))]
    out = place_side(ds, OUTLINE)
    assert [p.count for p in out] == [place_patches(d, OUTLINE).count for d in ds]


def test_placement_is_a_frozen_dataclass():
    p = place_patches(shapely.Point(1, 0.2).buffer(0.005), OUTLINE)
    with pytest.raises(AttributeError):
        p.count = 3  # type: ignore[misc]


def test_bad_inputs_are_named():
    ring = shapely.Point(1, 0.2).buffer(0.02)
    holed = Polygon(ring.exterior, [shapely.Point(1, 0.2).buffer(0.005).exterior])
    with pytest.raises(ValueError, match=r"one contour without holes, got 1 hole"):
        place_patches(holed, OUTLINE)
    with pytest.raises(ValueError, match=r"positive area"):
        place_patches(Polygon(), OUTLINE)
    bowtie = Polygon([(1.0, 0.1), (1.02, 0.12), (1.02, 0.1), (1.0, 0.12)])
    with pytest.raises(ValueError, match=r"defect polygon is invalid: Self-intersection"):
        place_patches(bowtie, OUTLINE)
    with pytest.raises(ValueError, match=r"radius"):
        place_patches(ring, OUTLINE, radius=-1.0)
    with pytest.raises(ValueError, match=r"method"):
        place_patches(ring, OUTLINE, method="greedy")
    with pytest.raises(ValueError, match=r"outline must be a non-empty"):
        place_patches(ring, shapely.LineString([(0, 0), (1, 1)]))


def test_config_defaults_and_validation():
    cfg = PlacementConfig()
    assert cfg.radius == 0.015 and cfg.n_poses == 9360
    assert cfg.max_overlap_fraction == pytest.approx(
        _lens(S3 * R) / (math.pi * R**2), rel=1e-5)
    with pytest.raises(ValueError, match=r"min_solid_fraction"):
        PlacementConfig(min_solid_fraction=1.5)
    with pytest.raises(ValueError, match=r"pose grid has .* poses"):
        PlacementConfig(step_x=1e-6, step_y=1e-6)
    with pytest.raises(ValueError, match=r"extra"):
        PlacementConfig(radus=0.01)


def _lens(d: float) -> float:
    a = shapely.Point(0, 0).buffer(R, quad_segs=2048)
    b = shapely.Point(d, 0).buffer(R, quad_segs=2048)
    return a.intersection(b).area


def test_solid_bound_is_an_upper_bound_of_the_exact_fraction():
    from linesim.optimize.placement import _pose_centers, _search, _solid_bound, check_constraints

    rng = np.random.default_rng(11)
    cfg = PlacementConfig(min_solid_fraction=0.0, max_patches=100)
    for _ in range(CASES):
        d = defect(rng, rng.uniform(0.8, 2.5))
        s = _search(d, cfg, None)
        for _ in range(5):
            idx = (int(rng.integers(12)), int(rng.integers(26)), int(rng.integers(30)))
            c = _pose_centers(s, cfg, idx)
            ok, _, exact = check_constraints(c, d, OUTLINE, cfg, phase=-idx[0] * cfg.step_phi)
            assert ok
            # independent exact fractions with fine shapely disks
            disks = [shapely.Point(x, y).buffer(R, quad_segs=128) for x, y in c]
            wood = OUTLINE.difference(d)
            ref = []
            for k, disk in enumerate(disks):
                others = shapely.union_all(disks[:k] + disks[k + 1:])
                ref.append(disk.intersection(wood).difference(others).area / (math.pi * R**2))
            ref = np.array(ref)
            np.testing.assert_allclose(exact, ref, atol=2e-3)
            assert (_solid_bound(s, cfg, idx) >= ref - 2e-3).all()


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 100_000), st.floats(0.8, 3.0), st.sampled_from([0.05, 0.10, 0.2]))
def test_scan_skips_exactly_the_poses_whose_full_bounds_fail(seed, size, threshold):
    # the scan's early exit measures only the patches that can fail, most surrounded
    # first; it must skip exactly the poses whose full set of bounds
    # (solid_upper_bounds, patch by patch) fails the threshold
    from linesim.optimize import _placement_kernels as kern
    from linesim.optimize.placement import _search, _solid_bound

    rng = np.random.default_rng(seed)
    cfg = PlacementConfig(min_solid_fraction=threshold, max_patches=100)
    d = defect(rng, size)
    s = _search(d, cfg, None)
    flat = s.counts.reshape(-1)
    shape = s.counts.shape
    for f in rng.choice(flat.size, 12, replace=False):
        order = np.array([f], dtype=np.int64)
        first = np.array([0.0, 0.0, 1.0])  # as after the first skipped pose: early exit on
        j, passed = kern.scan_solid_bounds(s.rx, s.ry, order, flat, 0, 1, shape[1], shape[2],
                                           cfg.step_x, cfg.step_y, cfg.radius, 100,
                                           threshold, first)
        idx = tuple(int(a) for a in np.unravel_index(f, shape))
        full = _solid_bound(s, cfg, idx)
        assert passed == (not (full.min() * (1 + 1e-3) < threshold))
        assert j == (0 if passed else 1)


def test_one_circle_test_saves_the_patch_the_lattice_cannot():
    # A disk of radius 0.95 R fits one patch, but no hexagon of side R holds it (inradius
    # 0.866 R), so the thesis's method needs two; the exact one-circle test gives one.
    d = shapely.Point(1.0, 0.25).buffer(0.95 * R, quad_segs=16)
    h = place_patches(d, OUTLINE, method="hex", min_solid_fraction=0.0)
    r = place_patches(d, OUTLINE, method="reduce", min_solid_fraction=0.0)
    assert h.count >= 2 and r.count == 1 and r.covered and r.feasible
    np.testing.assert_allclose(r.centers[0], [1.0, 0.25], atol=1e-6)


def test_refinement_with_a_relaxed_overlap_limit_saves_patches_and_still_covers():
    rng = np.random.default_rng(12)
    saved = 0
    for _ in range(CASES):
        d = defect(rng, rng.uniform(1.3, 2.2))
        kw = dict(max_overlap_fraction=0.3, min_solid_fraction=0.0)
        h = place_patches(d, OUTLINE, method="hex", **kw)
        r = place_patches(d, OUTLINE, method="reduce", **kw)
        assert r.count <= h.count and r.covered and r.feasible
        assert covered_by_sampling(d, r.centers, rng)
        saved += r.count < h.count
    assert saved >= 1


@settings(max_examples=25)
@given(
    st.integers(0, 2**32 - 1),
    st.floats(0.2, 2.6),
    st.integers(3, 70),
    st.sampled_from(["hex", "reduce"]),
)
def test_property_placement_covers_and_never_exceeds_the_lattice(seed, size, n, method):
    rng = np.random.default_rng(seed)
    d = defect(rng, size, n)
    p = place_patches(d, OUTLINE, method=method)
    assert p.covered and covered_by_sampling(d, p.centers, rng, n=1500)
    assert 1 <= p.count <= p.lattice_count
    assert p.feasible == (p.reason is None)
    if p.feasible:
        _independent_constraint_check(p, d, PlacementConfig())


def _stepped_outline(rng) -> Polygon:
    """A non-convex panel outline: four laths with stepped ends (2.4, Figure 2.5)."""
    start = rng.uniform(0, 0.01, 4)
    end = 2.015 - rng.uniform(0, 0.01, 4)
    boxes = [shapely.box(start[i], i * 0.515 / 4, end[i], (i + 1) * 0.515 / 4) for i in range(4)]
    return shapely.union_all(boxes)


@settings(max_examples=40)
@given(seed=st.integers(0, 2**32 - 1), size=st.floats(0.3, 3.0), n=st.integers(3, 150),
       k=st.integers(1, 6), edge=st.booleans())
def test_compiled_patch_areas_equal_the_shapely_overlays(seed, size, n, k, edge):
    """The compiled clipping areas of check_constraints' fast path against GEOS overlays:
    defect and outline inside each patch polygon and inside each lens of two patches."""
    from linesim.optimize import _placement_kernels as kern
    from linesim.optimize.placement import _circle_ring_xy, _defect_areas, circle_polygons

    rng = np.random.default_rng(seed)
    outline = _stepped_outline(rng)
    at = (rng.uniform(0.004, 0.03), 0.25) if edge else (1.0, rng.uniform(0.02, 0.49))
    d = defect(rng, size, n, at=at)
    centers = np.array(at) + rng.normal(0, size * R, (k, 2))
    phase = rng.uniform(0, 2 * math.pi)
    polys = circle_polygons(centers, R, phase)
    i, j = np.triu_indices(k, 1)
    kx, ky = _circle_ring_xy(R, phase)
    dring = shapely.get_coordinates(d.exterior)[:-1]
    oring = shapely.get_coordinates(outline.exterior)[:-1]
    out = np.empty(k)
    a = kern.patch_solid_areas(centers, kx, ky, dring[:, 0].copy(), dring[:, 1].copy(),
                               oring[:, 0].copy(), oring[:, 1].copy(), i, j, out)
    wood = lambda g: shapely.area(shapely.intersection(g, outline)) - shapely.area(  # noqa: E731
        shapely.intersection(g, d))
    lens = wood(shapely.intersection(polys[i], polys[j])) if k > 1 else np.zeros(0)
    want = wood(polys) - np.bincount(i, lens, minlength=k) - np.bincount(j, lens, minlength=k)
    assert a == pytest.approx(shapely.area(polys[0]), rel=1e-12, abs=0)
    np.testing.assert_allclose(out, want, rtol=0, atol=1e-16)
    np.testing.assert_allclose(_defect_areas(centers, d, R, phase),
                               shapely.area(shapely.intersection(polys, d)), rtol=0, atol=1e-16)


@settings(max_examples=60)
@given(seed=st.integers(0, 2**32 - 1), sizes=st.lists(st.integers(1, 120), min_size=1, max_size=5),
       shape=st.sampled_from(["cloud", "ring", "line", "duplicates"]))
def test_min_enclosing_circles_equal_the_shapely_reference(seed, sizes, shape):
    """The refinement's compiled one-centre step against GEOS's minimum bounding circle:
    the same centre (to 1e-12 m) and every point inside, per cluster."""
    from linesim.optimize import _placement_kernels as kern

    rng = np.random.default_rng(seed)
    clusters = []
    for n in sizes:
        if shape == "cloud":
            p = rng.normal(size=(n, 2)) * 0.01
        elif shape == "ring":  # many points on the circle: the degenerate case
            a = rng.uniform(0, 2 * math.pi, n)
            p = np.c_[np.cos(a), np.sin(a)] * 0.015
        elif shape == "line":
            p = np.outer(rng.uniform(0, 0.03, n), rng.normal(size=2))
        else:
            p = np.repeat(rng.normal(size=(max(1, n // 10), 2)) * 0.01, 10, axis=0)[:n]
        clusters.append(p + rng.uniform(0, 2, 2))
    pts = np.vstack(clusters)
    starts = np.cumsum([0] + [len(c) for c in clusters])
    out = np.empty((len(clusters), 2))
    kern.min_enclosing_circles(pts[:, 0].copy(), pts[:, 1].copy(), starts, out)
    for c, got in zip(clusters, out, strict=True):
        mp = shapely.multipoints(c)
        if shapely.minimum_bounding_radius(mp) == 0:  # one point (GEOS gives an empty circle)
            want = c[0]
        else:
            want = shapely.get_coordinates(shapely.centroid(shapely.minimum_bounding_circle(mp)))[0]
        assert np.hypot(*(got - want)) <= 1e-12
        r_geos = shapely.minimum_bounding_radius(mp)
        assert np.hypot(*(c - got).T).max() <= r_geos * (1 + 1e-9) + 1e-15


def _numpy_descent(centers, points, dmin, radius, iterations, covers):
    """The refinement's k-centre descent as NumPy code (the form the compiled
    ``refine_assign`` replaced), the reference it must equal bit for bit: the centres at each
    coverage check and at the end, or None when a centre loses its points."""
    from linesim.optimize import _placement_kernels as kern
    from linesim.optimize.placement import _push_apart

    c = _push_apart(centers, dmin)
    k = len(c)
    prev_a = None
    one = np.empty((k, 2))
    checks = []
    for _ in range(iterations):
        d = np.hypot(*(points[:, None, :] - c[None, :, :]).transpose(2, 0, 1))
        a = d.argmin(axis=1)
        worst = d[np.arange(len(points)), a].max()
        if worst <= radius:
            checks.append(c.copy())
            if covers(c):
                return checks, c
        if np.bincount(a, minlength=k).min() == 0:
            return checks, None
        if prev_a is None:
            todo = np.arange(k)
            sel = np.ones(len(a), dtype=bool)
        else:
            moved = a != prev_a
            changed = np.zeros(k, dtype=bool)
            changed[a[moved]] = True
            changed[prev_a[moved]] = True
            todo = np.flatnonzero(changed)
            sel = changed[a]
        if len(todo):
            lab = np.searchsorted(todo, a[sel])
            o = np.argsort(lab, kind="stable")
            pts = points[sel][o]
            starts = np.searchsorted(lab[o], np.arange(len(todo) + 1))
            centres = np.empty((len(todo), 2))
            kern.min_enclosing_circles(np.ascontiguousarray(pts[:, 0]),
                                       np.ascontiguousarray(pts[:, 1]), starts, centres)
            one[todo] = centres
        prev_a = a
        new = _push_apart(one, dmin)
        if np.abs(new - c).max() < 1e-6:
            break
        c = new
    return checks, c


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), size=st.floats(1.2, 3.5), n=st.integers(5, 120),
       k=st.integers(2, 9), dmin_factor=st.sampled_from([0.0, 1.0, 1.5, S3]),
       fail_checks=st.integers(0, 3))
def test_compiled_descent_equals_the_numpy_descent(seed, size, n, k, dmin_factor, fail_checks):
    """``refine_assign`` (with the caller's loop of ``placement._refine``) gives the same
    centres, bit for bit, at every coverage check and at the end as the NumPy descent, and
    loses a centre exactly when it does; coverage answers are scripted (the first
    ``fail_checks`` say no), so the resumption after a failed check is exercised too."""
    from linesim.optimize import _placement_kernels as kern
    from linesim.optimize.placement import _sample_points

    rng = np.random.default_rng(seed)
    d = defect(rng, size, n)
    points = _sample_points(d, 0.001)
    x0, y0, x1, y1 = d.bounds
    centers = np.c_[rng.uniform(x0, x1, k), rng.uniform(y0, y1, k)]
    dmin = dmin_factor * R

    def script():
        answers = iter([False] * fail_checks + [True] * 1000)
        return lambda c: next(answers)

    want_checks, want = _numpy_descent(centers, points, dmin, R, 15, script())
    from linesim.optimize.placement import _push_apart

    covers = script()
    c = _push_apart(centers, dmin)
    one = np.empty_like(c)
    prev_a = np.empty(len(points), dtype=np.int64)
    state = np.zeros(2, dtype=np.int64)
    got_checks = []
    got = c
    it = 0
    while it < 15:
        status = kern.refine_assign(points[:, 0].copy(), points[:, 1].copy(), c, one, prev_a,
                                    state, R)
        if status == kern.REFINE_CHECK:
            got_checks.append(c.copy())
            if covers(c):
                break
            continue
        if status == kern.REFINE_LOST:
            got = None
            break
        it += 1
        new = _push_apart(one, dmin)
        if np.abs(new - c).max() < 1e-6:
            break
        c = got = new
    assert len(got_checks) == len(want_checks)
    for g, w in zip(got_checks, want_checks, strict=True):
        assert g.tobytes() == w.tobytes()
    assert (got is None) == (want is None)
    if want is not None:
        assert got.tobytes() == want.tobytes()
