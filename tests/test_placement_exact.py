"""The exact placement (``method="exact"``, linesim.optimize.exact) against independent
references: published optimal coverings of squares and discs by n equal circles, a brute
force over point partitions, and exact coverage checked on dense points (not by the code
under test)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import scipy.spatial
import shapely
import shapely.affinity
from coverings import R, disc, square  # the published reference (tests/coverings.py)
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from linesim.config import PlacementConfig
from linesim.optimize import place_patches
from linesim.optimize.exact import cover_lower_bound
from linesim.optimize.placement import packing_bound, solid_depth_bound
from linesim.panels import rectangle_outline

OUTLINE = rectangle_outline(3.0, 0.5)
#: Constraints lifted: any overlap, no solid-wood minimum, centres anywhere, no count limit.
FREE = {"max_overlap_fraction": 1.0, "min_solid_fraction": 0.0, "max_patches": 1000,
        "centers_on_panel": False}


@pytest.fixture(autouse=True, scope="module")
def _compiled():
    """Compile (or load) the kernels first: a time budget counts the wall clock, and the
    first call in a process after a change of the optimisation code compiles them."""
    place_patches(square(3), OUTLINE, method="exact", **FREE)


def covered_on_dense_points(defect: Polygon, centres: np.ndarray, spacing=2e-4) -> bool:
    """Every point of a dense grid in the defect and of its boundary within R of a centre."""
    x0, y0, x1, y1 = defect.bounds
    gx, gy = np.meshgrid(np.arange(x0, x1, spacing), np.arange(y0, y1, spacing))
    inside = shapely.contains_xy(defect, gx.ravel(), gy.ravel())
    pts = np.c_[gx.ravel()[inside], gy.ravel()[inside]]
    edge = shapely.get_coordinates(shapely.segmentize(defect.exterior, spacing))
    pts = np.concatenate([pts, edge])
    d = np.sqrt(((pts[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
    return bool((d <= R * (1 + 1e-9)).all())


@pytest.mark.parametrize(("shape", "n"), [("square", 2), ("square", 3), ("square", 4),
                                          ("square", 5), ("disc", 3), ("disc", 4)])
def test_exact_reaches_and_proves_the_published_optimum(shape, n):
    d = square(n) if shape == "square" else disc(n)
    pl = place_patches(d, OUTLINE, method="exact", time_budget=60.0, **FREE)
    assert pl.feasible and pl.covered
    assert pl.count == n
    assert pl.lower_bound == n and pl.optimal
    assert covered_on_dense_points(d, pl.centers)


@pytest.mark.parametrize(("shape", "n"), [("square", 6), ("square", 7), ("square", 8),
                                          ("disc", 5), ("disc", 6), ("disc", 7), ("disc", 8)])
def test_exact_is_near_the_published_optimum_and_its_bound_is_valid(shape, n):
    d = square(n) if shape == "square" else disc(n)
    pl = place_patches(d, OUTLINE, method="exact", time_budget=60.0, **FREE)
    hexed = place_patches(d, OUTLINE, method="hex", **FREE)
    assert pl.feasible and pl.count <= min(n + 1, hexed.count)
    assert 1 <= pl.lower_bound <= n  # a bound above the published optimum would be false
    assert covered_on_dense_points(d, pl.centers)


def _brute_force_cover(points: np.ndarray) -> int:
    """Fewest groups of the points that one circle of radius R covers (set partitions)."""
    n = len(points)

    def fits(idx) -> bool:
        # (snapped to a 1e-12 m grid: GEOS's minimum bounding circle of points two of
        # which are 1e-86 m apart comes out wrong, 7.8 mm for a set 44 mm across)
        sub = np.round(points[list(idx)], 12)
        return shapely.minimum_bounding_radius(shapely.multipoints(sub)) <= R

    best = n
    def rec(rest: tuple[int, ...], groups: int) -> None:
        nonlocal best
        if groups >= best:
            return
        if not rest:
            best = groups
            return
        first, others = rest[0], rest[1:]
        for r in range(len(others), -1, -1):
            for comb in itertools.combinations(others, r):
                if fits((first, *comb)):
                    rec(tuple(i for i in others if i not in comb), groups + 1)
    rec(tuple(range(n)), 0)
    return best


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.floats(0, 0.06), st.floats(0, 0.06)), min_size=1, max_size=7),)
@example(xy=[(0.0, 0.0), (0.0, 0.015625), (0.03125, 0.03125), (2.98e-86, 0.0)])
def test_lower_bound_of_points_equals_brute_force(xy):
    pts = np.array(xy, dtype=float)
    lb, cover = cover_lower_bound(pts, R)
    assert lb == _brute_force_cover(pts)
    assert cover is not None and len(cover) == lb
    d = np.sqrt(((pts[:, None, :] - cover[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
    assert (d <= R * (1 + 1e-6)).all()


_defects = st.builds(
    lambda a, b, phi, k: shapely.affinity.rotate(
        shapely.box(0, 0, a, b).buffer(0.004 * k, quad_segs=2), phi, use_radians=True),
    st.floats(0.01, 0.06), st.floats(0.005, 0.04), st.floats(0, math.pi), st.integers(0, 2))


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_defects)
def test_exact_never_worse_than_hex_and_its_bound_holds(d):
    d = shapely.affinity.translate(d, 1.0, 0.2)
    hexed = place_patches(d, OUTLINE, method="hex")
    pl = place_patches(d, OUTLINE, method="exact", time_budget=0.5)
    if hexed.feasible:
        assert pl.feasible and pl.count <= hexed.count
    if pl.feasible:
        assert pl.lower_bound <= pl.count
        assert covered_on_dense_points(d, pl.centers, spacing=5e-4)
    free = place_patches(d, OUTLINE, method="exact", time_budget=0.5, **FREE)
    assert free.feasible and free.lower_bound <= free.count
    # the bound without constraints holds for every covering within them (the bound under
    # them may exceed the unconstrained optimum: the overlap limit costs patches)
    assert free.lower_bound <= pl.count or not pl.feasible


def test_rescue_before_reject_patches_what_the_lattice_cannot():
    d = square(4)
    cfg = PlacementConfig(**{**FREE, "max_patches": 5})
    hexed = place_patches(d, OUTLINE, config=cfg.model_copy(update={"method": "hex"}))
    assert not hexed.feasible and "max_patches=5" in hexed.reason  # the lattice needs 7
    pl = place_patches(d, OUTLINE, config=cfg, method="exact", time_budget=60.0)
    assert pl.feasible and pl.count == 4


def test_a_rejected_defect_names_the_constraint_that_failed():
    pl = place_patches(square(5), OUTLINE, method="exact", time_budget=60.0,
                       **{**FREE, "max_patches": 3})
    assert not pl.feasible
    assert pl.reason.startswith(f"needs at least {pl.lower_bound} patches (proved")
    assert pl.reason.endswith("more than max_patches=3")
    assert 3 < pl.lower_bound <= 5  # proved above the limit, never above the published optimum
    # no covering leaves a patch 90 % of its area on solid wood
    pl = place_patches(square(3), OUTLINE, method="exact", time_budget=60.0,
                       **{**FREE, "min_solid_fraction": 0.9})
    assert not pl.feasible
    assert pl.reason.startswith("every patch covering the point (1.0000, 0.2500) of the defect")
    assert pl.reason.endswith("(proved), less than min_solid_fraction=90.0%")
    # 60 %: not excluded by the proof; the search runs, and the reason still names the
    # constraint (the coverings it found broke it, or the lattice's did)
    pl = place_patches(square(3), OUTLINE, method="exact", time_budget=1.0,
                       **{**FREE, "min_solid_fraction": 0.6})
    assert not pl.feasible
    assert "min_solid_fraction=60.0%; exact search: " in pl.reason or \
        "exact search: every covering of 3..1000 patches it found broke min_solid_fraction" \
        in pl.reason


def test_hex_is_untouched_by_the_exact_method():
    d = square(6)
    a = place_patches(d, OUTLINE, method="hex")
    b = place_patches(d, OUTLINE, config=PlacementConfig(method="hex", exact_starts=0))
    assert a.count == b.count and np.array_equal(a.centers, b.centers) and a.lower_bound == 0


# ----------------------------------------------------------------------------------------
# Rescue before reject in the default method ("reduce")


def test_reduce_rescues_a_defect_the_lattice_cannot_patch_within_the_count_limit():
    # square(4): four circles cover it (published optimum); the lattice needs 7, more than
    # max_patches + 2, so the lattice and its reduction reject it
    d = square(4)
    cfg = PlacementConfig(**{**FREE, "max_patches": 4})
    hexed = place_patches(d, OUTLINE, config=cfg.model_copy(update={"method": "hex"}))
    assert not hexed.feasible and "max_patches=4" in hexed.reason
    off = place_patches(d, OUTLINE, config=cfg.model_copy(update={"rescue": False}))
    assert not off.feasible
    pl = place_patches(d, OUTLINE, config=cfg, time_budget=60.0)
    assert pl.method == "reduce" and pl.feasible and pl.covered and pl.count == 4
    assert covered_on_dense_points(d, pl.centers)


def test_rescued_placements_meet_the_default_constraints_checked_independently():
    # a defect near the lattice's limit: a 5-patch ellipse with max_patches = 4 or 5
    d = shapely.affinity.scale(shapely.Point(1.0, 0.25).buffer(2.0 * R, quad_segs=32), 1.4, 0.8)
    for m in (3, 4, 5, 6):
        pl = place_patches(d, OUTLINE, max_patches=m, time_budget=5.0)
        hexed = place_patches(d, OUTLINE, max_patches=m, method="hex")
        assert pl.feasible or not hexed.feasible  # never rejects what the lattice patches
        if pl.feasible:
            assert pl.count <= m and covered_on_dense_points(d, pl.centers)
            c = pl.centers
            dist = np.hypot(*(c[:, None, :] - c[None, :, :]).transpose(2, 0, 1))
            lens = _lens(dist[np.triu_indices(len(c), 1)])
            assert (lens <= PlacementConfig().max_overlap_fraction * math.pi * R**2 + 1e-12).all()
            circles = [shapely.Point(x, y).buffer(R, quad_segs=64) for x, y in c]
            for k, circle in enumerate(circles):
                others = shapely.union_all([o for q, o in enumerate(circles) if q != k])
                solid = circle.intersection(OUTLINE).difference(d).difference(others).area
                assert solid / circle.area >= 0.10 * (1 - 2e-3)


def _lens(dist):
    dist = np.minimum(dist, 2 * R)
    return 2 * R**2 * np.arccos(dist / (2 * R)) - 0.5 * dist * np.sqrt(4 * R**2 - dist**2)


def test_packing_bound_points_are_in_the_defect_and_pairwise_beyond_2r():
    for n in (2, 3, 5, 8, 10):
        d = square(n)
        k, pts = packing_bound(d, R)
        assert k == len(pts) <= n  # never above the published optimum
        assert shapely.covers(d, shapely.points(pts)).all() or \
            (shapely.distance(d, shapely.points(pts)) < 1e-12).all()
        if k > 1:
            assert scipy.spatial.distance.pdist(pts).min() > 2 * R


def test_a_long_defect_is_rejected_for_its_count_with_the_packing_proof():
    d = shapely.box(0.5, 0.24, 0.5 + 20 * R, 0.26)  # 300 mm x 20 mm: the lattice needs ~12
    pl = place_patches(d, OUTLINE)
    assert not pl.feasible
    assert pl.reason.startswith("needs at least ") and "(proved" in pl.reason
    assert "more than max_patches=8" in pl.reason
    # the bound is valid: a chain of circles covers the strip with about 20 / 1.49 patches
    assert pl.lower_bound <= math.ceil((20 * R) / (2 * math.sqrt(R**2 - (0.01) ** 2))) + 1


@pytest.mark.parametrize("depth", [1.2, 1.5, 1.8, 2.2, 3.0])
def test_solid_depth_bound_is_the_largest_solid_share_of_a_patch_covering_the_centre(depth):
    # a disc defect of radius depth * R: the centre is its deepest point
    q = np.array([1.0, 0.25])
    d = shapely.Point(*q).buffer(depth * R, quad_segs=256)
    most, centre = solid_depth_bound(d, PlacementConfig())
    assert np.hypot(*(centre - q)) < 0.01 * R
    # independent: shapely's area of patch circles covering the centre, outside the defect
    worst = 0.0
    for rr in np.linspace(0.0, R, 6):
        for a in np.linspace(0.0, 2 * math.pi, 12, endpoint=False):
            c = shapely.Point(q[0] + rr * math.cos(a), q[1] + rr * math.sin(a)).buffer(
                R, quad_segs=64)
            worst = max(worst, c.difference(d).area / c.area)
    assert worst <= most + 1e-3  # a bound: no patch covering the centre has more
    assert most <= worst + 0.01  # and tight (at the centre distance R)
    if depth >= 2.0:
        assert most < 1e-9


def test_a_deep_defect_is_rejected_for_solid_wood_with_the_proof():
    d = shapely.Point(1.0, 0.25).buffer(2.6 * R)  # the disc of radius 1.6 R around the
    pl = place_patches(d, OUTLINE, max_patches=50)  # centre lies in the defect
    assert not pl.feasible
    assert "(proved), less than min_solid_fraction=10.0%" in pl.reason
    # with less asked, the same defect is patched
    ok = place_patches(d, OUTLINE, max_patches=50, min_solid_fraction=0.0)
    assert ok.feasible and covered_on_dense_points(d, ok.centers)


def test_hex_has_no_rescue():
    d = square(4)
    pl = place_patches(d, OUTLINE, method="hex", **{**FREE, "max_patches": 4})
    assert not pl.feasible and pl.lower_bound == 0


def test_exact_is_bounded_by_work_not_by_the_clock(monkeypatch):
    # The same defect on a machine whose clock runs a second per reading (as if every step
    # took that long): without a time_budget the exact method does the same work, so it
    # gives the same placement, bit for bit.
    import time as _time

    import linesim.optimize.exact as ex
    import linesim.optimize.placement as pm

    d = square(7)
    fast = place_patches(d, OUTLINE, method="exact", **FREE)

    class SlowClock:
        t = 0.0

        def perf_counter(self) -> float:
            self.t += 1.0
            return self.t

        def __getattr__(self, name):
            return getattr(_time, name)

    monkeypatch.setattr(ex, "time", SlowClock())
    monkeypatch.setattr(pm, "time", SlowClock())
    slow = place_patches(d, OUTLINE, method="exact", **FREE)
    assert slow.count == fast.count and slow.lower_bound == fast.lower_bound
    assert np.array_equal(slow.centers, fast.centers)
    assert not slow.stopped_early
    # with a time budget the clock does stop it (anytime): the incumbent or better
    capped = place_patches(d, OUTLINE, method="exact", time_budget=5.0, **FREE)
    assert capped.feasible and capped.count >= fast.count


def _dmin() -> float:
    from linesim.optimize.placement import _min_distance_of

    return _min_distance_of(R, PlacementConfig().max_overlap_fraction)


def _rotated_box_points(rng: np.random.Generator) -> np.ndarray:
    """The points the exact method draws from (boundary and interior) of a random box of
    1-4 R by 1-3 R, rotated."""
    from linesim.optimize.exact import defect_points

    d = shapely.affinity.rotate(shapely.box(1.0, 0.2, 1.0 + rng.uniform(1, 4) * R,
                                            0.2 + rng.uniform(1, 3) * R), rng.uniform(0, 180))
    return defect_points(d, R)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000), st.integers(2, 6))
def test_separated_descent_keeps_the_overlap_limit_and_reports_its_radius(seed, k):
    from linesim.optimize.exact import separated_descent
    from linesim.optimize.placement import _push_apart

    rng = np.random.default_rng(seed)
    pts = _rotated_box_points(rng)
    dmin = _dmin()
    c, rho = separated_descent(pts, pts[rng.choice(len(pts), k)], 40, dmin, _push_apart)
    assert c.shape == (k, 2)
    if not math.isfinite(rho):  # no iterate met the limit: nothing claimed
        return
    assert scipy.spatial.distance.pdist(c).min() >= dmin * (1 - 1e-9)
    # the radius is the points' distance to their nearest centre (scipy, independently)
    assert rho == pytest.approx(scipy.spatial.distance.cdist(pts, c).min(axis=1).max(),
                                rel=1e-12)


# ----------------------------------------------------------------------------------------
# The lower bound under the overlap limit (centres at least dmin apart)

def _disc_region(points: np.ndarray, radius: float, circumscribed: bool) -> Polygon:
    """The centres within ``radius`` of every point, as a shapely polygon: the disks are
    inscribed 1024-gons (inside the true region) or circumscribed ones (around it)."""
    n = 1024
    r = radius / math.cos(math.pi / n) if circumscribed else radius
    out = None
    for x, y in points:
        t = np.linspace(0, 2 * math.pi, n, endpoint=False)
        disk = Polygon(np.c_[x + r * np.cos(t), y + r * np.sin(t)])
        out = disk if out is None else out.intersection(disk)
    return out


def _max_distance(a: Polygon, b: Polygon) -> float:
    """Largest distance between two convex polygons (at their vertices)."""
    pa = shapely.get_coordinates(a)
    pb = shapely.get_coordinates(b)
    return float(scipy.spatial.distance.cdist(pa, pb).max())


def _two_separated_circles_cover(points: np.ndarray, dmin: float, circumscribed: bool) -> bool:
    """Brute force over the splits of the points into two groups: the centre regions of
    both non-empty and two of their points dmin apart (shapely polygons, not the code under
    test).  Inscribed disks: True proves a covering; circumscribed: False proves none."""
    n = len(points)
    if shapely.minimum_bounding_radius(shapely.multipoints(points)) <= R:
        return True  # one circle
    for mask in range(1, 2 ** (n - 1)):
        a = [i for i in range(n) if mask >> i & 1]
        b = [i for i in range(n) if not mask >> i & 1]
        fa = _disc_region(points[a], R, circumscribed)
        fb = _disc_region(points[b], R, circumscribed)
        if fa.is_empty or fb.is_empty or fa.area == 0 or fb.area == 0:
            continue
        if _max_distance(fa, fb) >= dmin:
            return True
    return False


def test_separated_split_agrees_with_brute_force_on_two_circles():
    # Two groups: the pairwise condition is the whole condition, so the search is exact
    # up to its sampling slack (0.01 R), and a brute force with shapely decides the same
    # wherever the answer holds with a margin of 2 % of dmin either way.
    from linesim.optimize.exact import split_separated

    dmin = _dmin()
    rng = np.random.default_rng(3)
    seen = {0: 0, 1: 0}
    for _ in range(60):
        n = int(rng.integers(3, 6))
        pts = np.array([1.0, 0.25]) + rng.uniform(-1.6 * R, 1.6 * R, size=(n, 2))
        status, assign, _ = split_separated(pts, 2, R, dmin)
        assert status in (0, 1)
        if _two_separated_circles_cover(pts, dmin * 1.02, circumscribed=False):
            assert status == 1  # a covering exists: no proof may say otherwise
            seen[1] += 1
        elif not _two_separated_circles_cover(pts, dmin * 0.98, circumscribed=True):
            assert status == 0  # none exists, with margin: the search must prove it
            seen[0] += 1
        if status == 1:
            assert set(assign.tolist()) <= {0, 1}
    assert seen[0] >= 5 and seen[1] >= 5  # both answers were exercised


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10_000), st.integers(2, 5))
def test_separated_bound_never_refutes_an_existing_covering(seed, k):
    # k circles with centres at least dmin apart, points (or a defect) inside their union:
    # neither k nor k + 1 circles may be refuted.
    from linesim.optimize.exact import push_apart, separated_infeasible, split_separated

    dmin = _dmin()
    rng = np.random.default_rng(seed)
    c = push_apart(np.array([1.0, 0.25]) + rng.normal(size=(k, 2)) * R, dmin * 1.001)
    assert scipy.spatial.distance.pdist(c).min() >= dmin
    which = rng.integers(0, k, size=12)
    ang = rng.uniform(0, 2 * math.pi, size=12)
    rad = R * np.sqrt(rng.uniform(0, 1, size=12)) * 0.999
    pts = c[which] + np.c_[rad * np.cos(ang), rad * np.sin(ang)]
    assert split_separated(pts, k, R, dmin)[0] != 0
    defect = shapely.union_all([shapely.Point(*q).buffer(0.98 * R) for q in c])
    if isinstance(defect, Polygon) and not defect.interiors:
        assert not separated_infeasible(defect, R, k, dmin)[0]
        assert not separated_infeasible(defect, R, k + 1, dmin)[0]


def test_push_apart_reaches_the_minimum_distance():
    # The lattice refinement's few passes leave chains of close centres; the exact method's
    # projection goes on until every pair is dmin apart (scipy, independently).
    from linesim.optimize.exact import push_apart

    dmin = _dmin()
    rng = np.random.default_rng(5)
    for _ in range(300):
        k = int(rng.integers(2, 9))
        c = rng.normal(size=(k, 2)) * R * rng.uniform(0.1, 2.0)
        out = push_apart(c, dmin)
        assert out.shape == c.shape
        assert scipy.spatial.distance.pdist(out).min() >= dmin * (1 - 1e-9)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.integers(2, 6))
def test_compiled_separated_descent_is_the_python_iteration(seed, k):
    # The compiled descent (push_apart) against the same iteration in numpy with the same
    # projection passed as an ordinary function.
    from linesim.optimize.exact import push_apart, separated_descent

    rng = np.random.default_rng(seed)
    pts = _rotated_box_points(rng)
    dmin = _dmin()
    c0 = pts[rng.choice(len(pts), k)]
    c1, rho1 = separated_descent(pts, c0, 40, dmin, push_apart)
    c2, rho2 = separated_descent(pts, c0, 40, dmin, lambda c, m: push_apart(c, m))
    assert rho1 == pytest.approx(rho2, rel=1e-9)
    if math.isfinite(rho1):
        np.testing.assert_allclose(c1, c2, rtol=0, atol=1e-12)


def test_exact_proves_the_lattice_count_under_the_default_overlap_limit():
    # A 2.2 R x 1.4 R rectangle: two circles cover it (centres on its long axis at +-x with
    # 0.39 R <= x <= 0.71 R: its corners and the middle of its long sides), but not with
    # centres sqrt(3) R apart (x >= 0.87 R); the exact placement proves the
    # lattice's three optimal under the limit with eight rounds of the proof (one, the
    # default, proves less).
    d = shapely.box(1.0, 0.2, 1.0 + 2.2 * R, 0.2 + 1.4 * R)
    pl = place_patches(d, OUTLINE, method="exact", exact_proof_rounds=8)
    hexed = place_patches(d, OUTLINE, method="hex")
    assert pl.feasible and pl.count <= hexed.count
    assert pl.lower_bound == pl.count and pl.optimal
    assert pl.count == 3
    quick = place_patches(d, OUTLINE, method="exact")
    assert quick.count == 3 and 2 <= quick.lower_bound <= 3
    free = place_patches(d, OUTLINE, method="exact", **FREE)
    assert free.count == free.lower_bound == 2


def test_importing_the_exact_method_does_not_load_scipy_optimize():
    import subprocess
    import sys

    code = ("import sys, linesim.optimize.exact; "
            "sys.exit(1 if 'scipy.optimize' in sys.modules else 0)")
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def test_candidate_centres_of_near_coincident_points_stay_finite():
    import warnings

    from linesim.optimize.exact import candidate_centres

    p = np.array([[0.0, 0.0], [5e-324, 0.0], [0.01, 0.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        c = candidate_centres(p, R)
    assert np.isfinite(c).all()
    # the circles about the two coincident points meet the third's where each does
    d = np.sqrt(((c[3:, None, :] - p[None, :, :]) ** 2).sum(axis=2))
    assert (np.isclose(d, R, rtol=1e-9).sum(axis=1) >= 2).all()


def test_exact_saves_the_patch_that_pushed_descents_miss_on_a_generated_panel():
    # bench_placement's panel 11 (seed 2024), top side: a merged defect the lattice and its
    # reduction cover with three patches; two patches 1.74-1.84 R apart (beyond the
    # lattice's sqrt(3) R) cover it within every constraint, one behind the other along
    # the panel, where the minimax descents with pushes keep their starts side by side.
    from linesim.optimize import sanity_check
    from linesim.panels import generate_panels

    panel = generate_panels(20, np.random.default_rng(2024))[11]
    d = next(x for x in sanity_check(list(panel.side("top")))
             if x.id == "P000011-t000+P000011-t001").polygon
    red = place_patches(d, panel.outline)
    assert red.feasible and red.count == 3
    pl = place_patches(d, panel.outline, method="exact")
    assert pl.feasible and pl.count == 2 and pl.optimal  # (the defect's enclosing circle > R)
    assert covered_on_dense_points(d, pl.centers, spacing=2e-4)
    c = pl.centers
    assert math.hypot(*(c[0] - c[1])) >= _dmin() * (1 - 1e-9)
    assert panel.outline.contains(shapely.multipoints(c))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.floats(0.0, 1.0), st.floats(0.0, math.pi), st.floats(0.90, 0.97))
def test_split_search_finds_two_separated_circles_where_they_exist(t, phi, shrink):
    # the defect: two overlapping disks of radius shrink R about centres at least dmin
    # apart (so two circles of radius R with centres at least dmin apart cover it, with
    # 0.03-0.1 R to spare: the construction is the reference); the split search must find
    # a pair, and each pair it returns must keep the limit and cover the defect's boundary
    from linesim.optimize.exact import two_separated_circles

    dmin = _dmin()
    dist = dmin + t * ((2.0 * shrink - 0.05) * R - dmin)
    u = np.array([math.cos(phi), math.sin(phi)])
    a, b = np.array([1.0, 0.2]), np.array([1.0, 0.2]) + dist * u
    d = shapely.union(shapely.Point(*a).buffer(shrink * R, quad_segs=16),
                      shapely.Point(*b).buffer(shrink * R, quad_segs=16))
    pairs = two_separated_circles(d, R, dmin)
    assert pairs
    edge = shapely.get_coordinates(d.exterior)
    for c in pairs:
        assert math.hypot(*(c[0] - c[1])) >= dmin
        dd = np.sqrt(((edge[:, None, :] - c[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
        assert (dd <= R * (1 + 1e-9)).all()
