"""Sanity check of the defect data (3.1.4, Algorithm 2)."""

from __future__ import annotations

import os

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from linesim.optimize import sanity_check
from linesim.optimize.sanity import OVERLAP_AREA_TOL
from linesim.panels import Defect, DefectKind
from linesim.panels.generate import random_defect_shape

CASES = int(os.environ.get("LINESIM_TEST_CASES", "6"))


def blob(rng, centre, size, n=None) -> Polygon:
    xy = random_defect_shape(rng, n or int(rng.integers(6, 60)), 0.3, rng.uniform(1, 2))
    return Polygon(xy * size + centre)


def random_defects(rng, n, extent=0.1, size=(0.004, 0.02)) -> list[Defect]:
    return [
        Defect(f"d{i}", blob(rng, rng.uniform(0, extent, 2), rng.uniform(*size)),
               DefectKind.LOOSE_DEAD_KNOT)
        for i in range(n)
    ]


def algorithm2_reference(polys: list[Polygon]) -> list[Polygon]:
    """Algorithm 2 as printed: nested loops, merge the first overlapping pair, restart."""
    polys = list(polys)
    while True:
        for i in range(len(polys) - 1):
            for j in range(i + 1, len(polys)):
                if polys[i].intersection(polys[j]).area > OVERLAP_AREA_TOL:
                    u = polys[i].union(polys[j])
                    parts = [Polygon(g.exterior) for g in shapely.get_parts(u)]
                    polys = [p for k, p in enumerate(polys) if k not in (i, j)] + parts
                    break
            else:
                continue
            break
        else:
            return polys


def check_invariants(inp: list[Defect], out: list[Defect]) -> None:
    polys = [d.polygon for d in out]
    for p in polys:
        assert isinstance(p, Polygon) and p.is_valid and not p.is_empty
        assert len(p.interiors) == 0  # one contour, holes dropped
    for i in range(len(polys)):
        for j in range(i + 1, len(polys)):
            assert polys[i].intersection(polys[j]).area <= OVERLAP_AREA_TOL
    # no defect area is lost: the output covers the input union
    u_in = shapely.union_all([d.polygon for d in inp])
    u_out = shapely.union_all(polys)
    assert u_in.difference(u_out).area <= 1e-12
    assert u_out.area >= u_in.area - 1e-12
    # every input defect ends up inside exactly one output (by area)
    for d in inp:
        owners = [p for p in polys if p.intersection(d.polygon).area > 0.999 * d.polygon.area]
        assert len(owners) == 1


def test_random_overlaps_agree_with_algorithm_2():
    rng = np.random.default_rng(0)
    for _ in range(CASES):
        inp = random_defects(rng, int(rng.integers(2, 25)))
        out = sanity_check(inp)
        check_invariants(inp, out)
        ref = algorithm2_reference([d.polygon for d in inp])
        assert len(ref) == len(out)
        assert abs(sum(p.area for p in ref) - sum(d.polygon.area for d in out)) < 1e-12


@settings(max_examples=40)
@given(st.integers(0, 2**32 - 1), st.integers(1, 30))
def test_sanity_invariants_property(seed, n):
    rng = np.random.default_rng(seed)
    inp = random_defects(rng, n, extent=0.06)
    check_invariants(inp, sanity_check(inp))


def test_many_mutually_overlapping_nonconvex_defects_in_one_place():
    rng = np.random.default_rng(1)
    inp = [Defect(f"d{i}", blob(rng, (0.5, 0.2), rng.uniform(0.005, 0.02)))
           for i in range(200)]
    out = sanity_check(inp)
    assert len(out) == 1
    check_invariants(inp, out)
    assert set(out[0].id.split("+")) == {d.id for d in inp}


def test_ring_of_defects_swallows_the_one_in_its_hole():
    # Four bars around a small square: their union has a hole that holds the square.  After
    # dropping the hole the union overlaps the square, so a second pass merges it too.
    bars = [shapely.box(0, 0, 0.05, 0.01), shapely.box(0.04, 0, 0.05, 0.05),
            shapely.box(0, 0.04, 0.05, 0.05), shapely.box(0, 0, 0.01, 0.05)]
    inner = shapely.box(0.02, 0.02, 0.03, 0.03)
    inp = [Defect(f"b{i}", b) for i, b in enumerate(bars)] + [Defect("in", inner)]
    out = sanity_check(inp)
    assert len(out) == 1
    assert abs(out[0].polygon.area - 0.05**2) < 1e-12
    check_invariants(inp, out)


def test_touching_defects_stay_apart_and_loners_are_unchanged():
    a, b = shapely.box(0, 0, 0.01, 0.01), shapely.box(0.01, 0, 0.02, 0.01)
    c = shapely.box(0.1, 0.1, 0.11, 0.11)
    inp = [Defect("a", a), Defect("b", b, DefectKind.ROT), Defect("c", c)]
    out = sanity_check(inp)
    assert [d.id for d in out] == ["a", "b", "c"]
    assert out[1] is inp[1]


def test_merged_defect_takes_the_kind_of_its_largest_member():
    big = Defect("big", shapely.box(0, 0, 0.02, 0.02), DefectKind.ROT)
    small = Defect("small", shapely.box(0.015, 0.015, 0.025, 0.025), DefectKind.BLUE_STAIN)
    (m,) = sanity_check([small, big])
    assert m.kind == DefectKind.ROT and set(m.id.split("+")) == {"big", "small"}


@pytest.mark.slow
def test_scales_to_thousands_of_defects():
    rng = np.random.default_rng(2)
    inp = random_defects(rng, 3000, extent=2.0, size=(0.003, 0.015))
    out = sanity_check(inp)
    polys = np.array([d.polygon for d in out])
    tree = shapely.STRtree(polys)
    a, b = tree.query(polys, predicate="intersects")
    keep = a < b
    inter = shapely.area(shapely.intersection(polys[a[keep]], polys[b[keep]]))
    assert (inter <= OVERLAP_AREA_TOL).all()
    u_in = shapely.union_all([d.polygon for d in inp])
    assert u_in.difference(shapely.union_all(polys)).area <= 1e-10
