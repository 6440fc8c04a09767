import json
import math

import numpy as np
import pytest
from shapely.geometry import Polygon

from cep.sim.arena import PRESETS, Arena, build_polygon, from_file, uniform_in_box


def test_presets_have_their_analytic_areas():
    assert build_polygon("rect200").area == pytest.approx(40000.0)
    assert build_polygon("l_shape").area == pytest.approx(200.0**2 - 80.0**2)
    n, r = 64, 100.0
    assert build_polygon("circle").area == pytest.approx(0.5 * n * r**2 * math.sin(2 * math.pi / n))
    # a star of 5 tips is 10 triangles between consecutive outer/inner vertices
    assert build_polygon("star").area == pytest.approx(10 * 0.5 * 110 * 55 * math.sin(math.pi / 5))


def test_polygons_are_counter_clockwise_whatever_the_input_order():
    clockwise = [(0, 0), (0, 50), (50, 50), (50, 0)]
    poly = build_polygon(clockwise)
    assert poly.exterior.is_ccw
    assert build_polygon({"kind": "vertices", "vertices": clockwise + [(0, 0)]}).area == pytest.approx(2500)


def test_rect200_start_region_and_boundary_distance():
    arena = Arena.build("rect200")
    assert arena.start.bounds == (-10.0, -10.0, 10.0, 10.0)
    assert arena.max_boundary_distance == pytest.approx(100 * math.sqrt(2))
    assert arena.edges.shape == (4, 2, 2)


@pytest.mark.parametrize("vertices, message", [
    ([(0, 0), (10, 10), (10, 0), (0, 10)], "Self-intersection"),
    ([(0, 0), (10, 0)], "at least 3"),
    ([(0, 0), (5, 0), (10, 0)], "zero area|invalid"),
    ([(0, 0), (math.nan, 0), (0, 10)], "non-finite"),
    ([(0, 0), (math.inf, 0), (0, 10)], "non-finite"),
])
def test_invalid_polygons_are_refused_by_name(vertices, message):
    with pytest.raises(ValueError, match=message):
        build_polygon(vertices)


def test_start_region_must_be_wholly_inside():
    with pytest.raises(ValueError, match="start region"):
        Arena.build("rect200", start_center=(95.0, 0.0))
    with pytest.raises(ValueError, match="start region"):
        Arena.build({"kind": "l_shape", "size": 200, "notch": 100})  # the notch corner is at the origin


@pytest.mark.parametrize("spec, message", [
    ("octagon", "unknown arena"),
    ({"kind": "blob"}, "unknown arena kind"),
    ({"kind": "rectangle", "width": -5}, "width=-5: must be a finite number > 0"),
    ({"kind": "rectangle", "depth": 5}, "bad parameters"),
    ({"kind": "l_shape", "size": 100, "notch": 150}, "notch"),
    ({"kind": "star", "inner_radius": 120}, "inner_radius"),
    ({"kind": "regular_polygon", "n_sides": 2, "radius": 10}, r"n_sides=2: must be an integer in \[3, 10000\]"),
    ({"kind": "circle", "resolution": 2}, r"resolution=2: must be an integer in \[3, 10000\]"),
])
def test_bad_arena_parameters_are_named(spec, message):
    with pytest.raises(ValueError, match=message):
        build_polygon(spec)


def test_wkt_and_geojson_files(tmp_path):
    square = Polygon([(-60, -60), (60, -60), (60, 60), (-60, 60)])
    wkt = tmp_path / "arena.wkt"
    wkt.write_text(square.wkt)
    assert from_file(wkt).area == pytest.approx(14400)
    geo = tmp_path / "arena.geojson"
    geo.write_text(json.dumps({"type": "Feature", "geometry": {
        "type": "Polygon", "coordinates": [[[-60, -60], [60, -60], [60, 60], [-60, 60], [-60, -60]]]}}))
    assert build_polygon({"kind": "file", "path": str(geo)}).area == pytest.approx(14400)


def test_bad_files_are_named(tmp_path):
    with pytest.raises(ValueError, match="not found"):
        from_file(tmp_path / "missing.wkt")
    bad = tmp_path / "bad.wkt"
    bad.write_text("POLYGON ((0 0, 1")
    with pytest.raises(ValueError, match="not valid WKT"):
        from_file(bad)
    line = tmp_path / "line.wkt"
    line.write_text("LINESTRING (0 0, 1 1)")
    with pytest.raises(ValueError, match="LineString"):
        from_file(line)
    bowtie = tmp_path / "bowtie.wkt"
    bowtie.write_text("POLYGON ((0 0, 10 10, 10 0, 0 10, 0 0))")
    with pytest.raises(ValueError, match="Self-intersection"):
        from_file(bowtie)


def test_pursuer_samples_avoid_the_start_region_and_the_walls():
    arena = Arena.build("l_shape")
    pts = arena.sample_pursuer_positions(np.random.default_rng(0), 2000, clearance=1.0)
    assert pts.shape == (2000, 2)
    outside_start = (np.abs(pts[:, 0]) > 10) | (np.abs(pts[:, 1]) > 10)
    assert outside_start.all()
    in_notch = (pts[:, 0] > 20 - 1) & (pts[:, 1] > 20 - 1)
    assert not in_notch.any()
    assert (np.abs(pts) <= 99).all()


def test_every_preset_builds_and_holds_the_start_region():
    for name in PRESETS:
        arena = Arena.build(name)
        assert arena.polygon.contains(arena.start), name


def test_a_thin_room_for_pursuers_is_sampled_without_endless_rejection():
    """An L of 1 m wide arms and pursuers nearly as wide leave a sliver: sampled through its triangles, all inside."""
    import shapely
    import time

    from cep.sim.arena import _MIN_ACCEPTANCE

    arena = Arena.build({"kind": "l_shape", "size": 200, "notch": 199}, start_center=(-99.5, -99.5), start_size=0.5)
    region = arena.polygon.buffer(-0.45).difference(arena.start)
    x0, y0, x1, y1 = region.bounds
    assert region.area < _MIN_ACCEPTANCE * (x1 - x0) * (y1 - y0)  # rejection would need over 100 draws a point
    start = time.perf_counter()
    pts = arena.sample_pursuer_positions(np.random.default_rng(0), 1000, clearance=0.45)
    assert time.perf_counter() - start < 2 and pts.shape == (1000, 2)
    assert shapely.contains_xy(region.buffer(1e-9), pts[:, 0], pts[:, 1]).all()


@pytest.mark.parametrize("center", [[0], [0, 1, 2], [math.nan, 0], [0, math.inf], "00", None])
def test_a_centre_is_two_finite_numbers_named_center(center):
    with pytest.raises(ValueError, match=r"center=.*must be two finite numbers \[x, y\]"):
        build_polygon({"kind": "rectangle", "center": center})


@pytest.mark.parametrize("size", [2, (1, 2), (37, 2)])
def test_uniform_in_box_draws_exactly_what_numpys_uniform_draws(size):
    """The reset's start states depend on it: the same generator state gives the same floats, bit for bit."""
    low, high = np.array((-97.3, 12.125)), np.array((41.9, 180.0))
    for seed in range(200):
        expected = np.random.default_rng(seed).uniform(low, high, size=size)
        rng = np.random.default_rng(seed)
        np.testing.assert_array_equal(uniform_in_box(rng, low, high - low, size), expected)
        assert rng.random() == np.random.default_rng(seed).uniform(size=np.size(expected) + 1)[-1]  # same draws used
