"""Panels: synthetic generator (2.1, 3.1) and GeoJSON / JSON Lines I/O."""

from __future__ import annotations

import copy
import json
import math
import os

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from linesim.config import PanelGeneratorConfig
from linesim.panels import (
    SIDES,
    Defect,
    DefectKind,
    Panel,
    PanelDataError,
    PanelDataWarning,
    generate_panels,
    read_geojson,
    read_jsonl,
    rectangle_outline,
    side_from_geojson,
    side_to_geojson,
    write_geojson,
    write_jsonl,
)
from linesim.panels.io import panel_to_dict

N_PANELS = 40 * int(os.environ.get("LINESIM_TEST_CASES", "6"))
# the fast lane writes and reads back these many of them, the whole suite all
FAST_ROUND_TRIP = 40
R = 0.015


@pytest.fixture(scope="module")
def panels() -> list[Panel]:
    return generate_panels(N_PANELS, np.random.default_rng(123))


def same_panel(p: Panel, q: Panel) -> bool:
    if (p.id, p.length, p.width, p.thickness, p.mass) != (q.id, q.length, q.width,
                                                          q.thickness, q.mass):
        return False
    if not np.array_equal(shapely.get_coordinates(p.outline), shapely.get_coordinates(q.outline)):
        return False
    for s in SIDES:
        a, b = p.side(s), q.side(s)
        if len(a) != len(b):
            return False
        for x, y in zip(a, b, strict=True):
            if x.id != y.id or x.kind != y.kind:
                return False
            if not np.array_equal(shapely.get_coordinates(x.polygon),
                                  shapely.get_coordinates(y.polygon)):
                return False
    return True


# ------------------------------------------------------------------------------------------
# generator


def test_same_seed_same_panels_and_different_seed_differs(panels):
    again = generate_panels(N_PANELS, np.random.default_rng(123))
    assert all(same_panel(p, q) for p, q in zip(panels, again, strict=True))
    other = generate_panels(5, np.random.default_rng(124))
    assert not all(same_panel(p, q) for p, q in zip(panels[:5], other, strict=True))


def test_dimensions_follow_section_2_1(panels):
    cfg = PanelGeneratorConfig()
    lengths = [p.length for p in panels]
    assert set(lengths) <= {1.015, 1.515, 2.015, 2.515, 3.015}
    counts = {v: lengths.count(v) for v in set(lengths)}
    assert max(counts, key=counts.get) == 2.015  # "the 2m-panel being the most common"
    for p in panels:
        assert 0.510 <= p.width <= 0.520 and 0.021 <= p.thickness <= 0.026
        assert 4.0 <= p.mass <= 20.0
        rho = p.mass / (p.length * p.width * p.thickness)
        if 4.0 < p.mass < 20.0:  # not clipped: mass consistent with size
            assert cfg.density_range[0] - 1e-9 <= rho <= cfg.density_range[1] + 1e-9
        assert p.outline.is_valid
        np.testing.assert_allclose(p.outline.bounds, (0, 0, p.length, p.width), atol=1e-12)


def test_defects_are_valid_single_contours_inside_the_panel(panels):
    nonconvex = 0
    total = 0
    for p in panels:
        for s in SIDES:
            for d in p.side(s):
                total += 1
                assert isinstance(d.polygon, Polygon) and d.polygon.is_valid
                assert len(d.polygon.interiors) == 0
                assert p.outline.contains(d.polygon)
                assert isinstance(d.kind, DefectKind)
                nonconvex += d.polygon.convex_hull.area > d.polygon.area * (1 + 1e-6)
    assert total > 0 and nonconvex / total > 0.9


def test_defect_density_and_patch_shares_follow_3_1(panels):
    per_m2 = [len(p.side(s)) / p.outline.area for p in panels for s in SIDES]
    assert 5.5 < np.mean(per_m2) < 9.0  # "approximately seven"
    assert np.percentile(per_m2, 99) > 14  # "frequently goes up to twenty"
    mbr = np.array([shapely.minimum_bounding_radius(d.polygon)
                    for p in panels for s in SIDES for d in p.side(s)])
    share_one = (mbr <= R).mean()
    assert 0.80 < share_one < 0.89  # ~85 % fit one patch (duplicates vary the size a little)
    assert 0.0 < (mbr > 3.4 * R).mean() < 0.06  # a small share far too big
    verts = [len(d.polygon.exterior.coords) - 1 for p in panels for s in SIDES
             for d in p.side(s)]
    assert min(verts) >= 3 and max(verts) > 60  # tens to hundreds of vertices


def test_shares_are_parameters():
    cfg = PanelGeneratorConfig(single_share=0.5, big_share=0.0, duplicate_share=0.0)
    ps = generate_panels(60, np.random.default_rng(5), cfg)
    mbr = np.array([shapely.minimum_bounding_radius(d.polygon)
                    for p in ps for s in SIDES for d in p.side(s)])
    assert 0.4 < (mbr <= R).mean() < 0.6
    assert (mbr <= cfg.few_radius[1] * R * (1 + 1e-9)).all()


def test_duplicate_detections_overlap_their_defect(panels):
    overlapping = 0
    for p in panels:
        for s in SIDES:
            polys = np.array([d.polygon for d in p.side(s)])
            if len(polys) < 2:
                continue
            a, b = shapely.STRtree(polys).query(polys, predicate="intersects")
            overlapping += int((a < b).sum())
    assert overlapping > 0
    none = generate_panels(20, np.random.default_rng(9), PanelGeneratorConfig(duplicate_share=0))
    assert all(len(p.side(s)) >= 0 for p in none for s in SIDES)


def test_stepped_ends():
    cfg = PanelGeneratorConfig(stepped_share=1.0, step_max=0.01)
    for p in generate_panels(10, np.random.default_rng(6), cfg):
        assert p.outline.is_valid and len(p.outline.interiors) == 0
        np.testing.assert_allclose(p.outline.bounds, (0, 0, p.length, p.width), atol=1e-12)
        assert p.outline.area < p.length * p.width
        assert p.outline.area > (p.length - 0.02) * p.width


def test_generator_config_validation():
    with pytest.raises(ValueError, match=r"length_weights: expected 5 weights"):
        PanelGeneratorConfig(length_weights=(1, 2))
    with pytest.raises(ValueError, match=r"width_range: expected 0 < low <= high"):
        PanelGeneratorConfig(width_range=(0.52, 0.51))
    with pytest.raises(ValueError, match=r"single_share \+ big_share = 1.2"):
        PanelGeneratorConfig(single_share=0.9, big_share=0.3)
    with pytest.raises(ValueError, match=r"unknown defect kind\(s\) \['knothole'\]"):
        generate_panels(1, np.random.default_rng(0),
                        PanelGeneratorConfig(kind_weights={"knothole": 1.0}))
    with pytest.raises(ValueError, match=r"number of panels n must be >= 0, got -1"):
        generate_panels(-1, np.random.default_rng(0))


# ------------------------------------------------------------------------------------------
# I/O


@pytest.mark.parametrize("count", [pytest.param(None, marks=pytest.mark.slow), FAST_ROUND_TRIP])
def test_jsonl_round_trip_is_exact(panels, tmp_path, count):
    panels = panels[:count]
    path = tmp_path / "panels.jsonl"
    write_jsonl(panels, path)
    back = read_jsonl(path)
    assert len(back) == len(panels)
    assert all(same_panel(p, q) for p, q in zip(panels, back, strict=True))
    path2 = tmp_path / "again.jsonl"
    write_jsonl(back, path2)
    assert path.read_bytes() == path2.read_bytes()
    assert not list(tmp_path.glob("*.tmp"))


def test_geojson_round_trip_is_exact(panels, tmp_path):
    p = next(q for q in panels if q.top)
    path = tmp_path / "top.geojson"
    write_geojson(p, "top", path)
    data = json.loads(path.read_text())
    assert data["type"] == "FeatureCollection" and data["units"] == "m"
    assert data["panel"] == p.id and data["side"] == "top"
    back = read_geojson(path, outline=p.outline)
    assert [d.id for d in back] == [d.id for d in p.top]
    for a, b in zip(p.top, back, strict=True):
        assert a.kind == b.kind
        assert np.array_equal(shapely.get_coordinates(a.polygon),
                              shapely.get_coordinates(b.polygon))


coord = st.floats(0.0, 0.5, allow_nan=False, allow_infinity=False, width=64)


@settings(max_examples=100, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.lists(st.tuples(coord, coord), min_size=3, max_size=40, unique=True))
def test_any_float_coordinates_round_trip(points):
    hull = shapely.MultiPoint(points).convex_hull
    # a defect is a valid polygon of physical size: hulls of nearly collinear points with
    # subnormal coordinates are degenerate for GEOS (self-intersections at 1e-313 m)
    assume(isinstance(hull, Polygon) and hull.is_valid and hull.area > 1e-12)
    outline = rectangle_outline(1.0, 1.0)
    p = Panel("P1", 1.0, 1.0, 0.02, 8.0, outline, (Defect("d0", hull, DefectKind.ROT),))
    text = json.dumps(side_to_geojson(p, "top"))
    (back,) = side_from_geojson(json.loads(text), outline=outline)
    assert np.array_equal(shapely.get_coordinates(back.polygon), shapely.get_coordinates(hull))


# -- bad data ------------------------------------------------------------------------------


def good_row() -> dict:
    outline = rectangle_outline(2.015, 0.515)
    d = Defect("d1", shapely.box(0.1, 0.1, 0.12, 0.13), DefectKind.RESIN_GALL)
    return panel_to_dict(Panel("P7", 2.015, 0.515, 0.022, 9.5, outline, (d,)))


def write_row(tmp_path, row) -> str:
    path = tmp_path / "bad.jsonl"
    first = {**good_row(), "id": "P6"}  # a good panel on line 1 (ids must be unique)
    path.write_text(json.dumps(first) + "\n" + json.dumps(row) + "\n")
    return str(path)


def set_ring(row, ring):
    row["top"]["features"][0]["geometry"]["coordinates"] = [ring]
    return row


BAD = {
    "self-intersecting": (lambda r: set_ring(r, [[0.1, 0.1], [0.2, 0.2], [0.2, 0.1], [0.1, 0.2],
                                                 [0.1, 0.1]]), r"Self-intersection"),
    "empty": (lambda r: set_ring(r, [[0.1, 0.1], [0.2, 0.1], [0.3, 0.1], [0.1, 0.1]]),
              r"defect polygon is empty"),
    "two vertices": (lambda r: set_ring(r, [[0.1, 0.1], [0.2, 0.1], [0.1, 0.1]]),
                     r"2 distinct vertices; expected at least 3"),
    "nan": (lambda r: set_ring(r, [[0.1, 0.1], [math.nan, 0.1], [0.1, 0.2], [0.1, 0.1]]),
            r"vertex 1 is not finite"),
    "outside": (lambda r: set_ring(r, [[2.0, 0.1], [2.1, 0.1], [2.1, 0.2], [2.0, 0.1]]),
                r"outside the panel outline"),
    "kind": (lambda r: r["top"]["features"][0]["properties"].update(kind="knothole") or r,
             r"unknown defect kind 'knothole'"),
    "mm coordinates": (lambda r: set_ring(r, [[100, 100], [120, 100], [120, 130], [100, 100]]),
                       r"wrong units\? expected metres"),
    "hole": (lambda r: r["top"]["features"][0]["geometry"].update(coordinates=[
        [[0.1, 0.1], [0.2, 0.1], [0.2, 0.2], [0.1, 0.2], [0.1, 0.1]],
        [[0.12, 0.12], [0.13, 0.12], [0.13, 0.13], [0.12, 0.12]]]) or r,
        r"1 hole\(s\); expected one contour"),
    "multipolygon": (lambda r: r["top"]["features"][0]["geometry"].update(type="MultiPolygon")
                     or r, r"geometry must be a Polygon"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_defect_names_file_panel_side_defect(tmp_path, case):
    mutate, match = BAD[case]
    path = write_row(tmp_path, mutate(copy.deepcopy(good_row())))
    with pytest.raises(PanelDataError, match=match) as info:
        read_jsonl(path)
    e = info.value
    assert isinstance(e, ValueError)
    assert (e.file, e.panel, e.side, e.defect, e.line) == (path, "P7", "top", "d1", 2)
    assert str(e).startswith(f"file {path} line 2, panel P7, side top, defect d1: ")


@pytest.mark.parametrize(
    "field,value,match",
    [("length", 2015.0, r"length = 2015 outside \(0, 20\] m: wrong units\?"),
     ("mass", -1.0, r"mass = -1 kg outside \(0, 200\] kg"),
     ("width", "wide", r"width must be a number, got 'wide'"),
     ("units", "mm", r"units must be 'm'")],
)
def test_bad_panel_fields(tmp_path, field, value, match):
    row = good_row()
    row[field] = value
    path = write_row(tmp_path, row)
    with pytest.raises(PanelDataError, match=match) as info:
        read_jsonl(path)
    assert info.value.panel == "P7" and info.value.line == 2 and info.value.defect is None


def test_side_in_wrong_units(tmp_path):
    row = good_row()
    row["bottom"]["units"] = "mm"
    path = write_row(tmp_path, row)
    with pytest.raises(PanelDataError, match=r"panel P7, side bottom: units must be 'm'") as e:
        read_jsonl(path)
    assert e.value.side == "bottom" and e.value.defect is None


def test_invalid_json_line(tmp_path):
    path = tmp_path / "x.jsonl"
    path.write_text('{"id": "P1", \n')
    with pytest.raises(PanelDataError, match=r"line 1: not valid JSON"):
        read_jsonl(path)


def test_self_touching_ring_is_repaired_with_a_warning(tmp_path):
    # two lobes that touch in one point: unambiguous, split into two defects
    ring = [[0.1, 0.1], [0.2, 0.2], [0.3, 0.1], [0.3, 0.3], [0.2, 0.2], [0.1, 0.3], [0.1, 0.1]]
    path = write_row(tmp_path, set_ring(good_row(), ring))
    with pytest.warns(PanelDataWarning, match=r"panel P7, side top, defect d1: self-touching"):
        back = read_jsonl(path)
    top = back[1].top
    assert [d.id for d in top] == ["d1.1", "d1.2"]
    assert all(d.polygon.is_valid for d in top)
    assert math.isclose(sum(d.polygon.area for d in top), Polygon(ring).area, rel_tol=1e-12)


def test_self_touching_ring_with_a_hole_is_an_error(tmp_path):
    ring = [[0.1, 0.1], [0.5, 0.1], [0.5, 0.4], [0.1, 0.4], [0.1, 0.1], [0.2, 0.2], [0.2, 0.3],
            [0.3, 0.3], [0.1, 0.1]]
    path = write_row(tmp_path, set_ring(good_row(), ring))
    with pytest.raises(PanelDataError, match=r"hole, so the repair is ambiguous"):
        read_jsonl(path)


def test_side_name_is_checked():
    p = Panel("P1", 1.0, 0.5, 0.02, 5.0, rectangle_outline(1.0, 0.5))
    with pytest.raises(ValueError, match=r"side must be 'top' or 'bottom', got 'left'"):
        side_to_geojson(p, "left")


def test_place_defect_puts_a_defect_of_the_class_inside_the_margin():
    from linesim.panels import PanelGenerator

    gen = PanelGenerator(np.random.default_rng(4))
    outline = rectangle_outline(2.015, 0.515)
    inner = outline.buffer(-gen.cfg.edge_margin)
    placed = [gen.place_defect(outline, 2.015, 0.515, "single") for _ in range(30)]
    assert all(p is not None and inner.contains(p) for p in placed)
    r = gen.cfg.radius_unit
    lo, hi = gen.cfg.single_radius
    radii = [shapely.minimum_bounding_radius(p) / r for p in placed]
    assert all(lo - 1e-9 <= x <= hi + 1e-9 for x in radii)
    assert gen.place_defect(rectangle_outline(0.03, 0.03), 0.03, 0.03, "big") is None
