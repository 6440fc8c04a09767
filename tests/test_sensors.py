import math

import numpy as np
import pytest

import pymunk

from cep.sim.arena import Arena
from cep.sim.geometry import Boundary, ray_directions
from cep.sim.sensors import lidar_ranges
from cep.sim.world import PURSUER_QUERY_FILTER, World


def boundary(name, n_rays=8):
    return Boundary(Arena.build(name).edges, ray_directions(n_rays))


def test_ray_directions_are_counter_clockwise_from_plus_x():
    d = ray_directions(4)
    np.testing.assert_allclose(d, [[1, 0], [0, 1], [-1, 0], [0, -1]], atol=1e-15)
    np.testing.assert_allclose(ray_directions(4, math.pi / 2)[0], [0, 1], atol=1e-15)


def test_boundary_ranges_in_the_rectangle():
    b = boundary("rect200")
    r2 = 100 * math.sqrt(2)
    np.testing.assert_allclose(b.ranges(np.array([0.0, 0.0])), [100, r2, 100, r2, 100, r2, 100, r2], rtol=1e-12)
    # from (50, 0): +x 50, 45 deg hits x = 100 after 50*sqrt2, -x 150, 135 deg hits y = 100 after 100*sqrt2
    np.testing.assert_allclose(b.ranges(np.array([50.0, 0.0])),
                               [50, 50 * math.sqrt(2), 100, r2, 150, r2, 100, 50 * math.sqrt(2)], rtol=1e-12)


def test_boundary_ranges_in_the_non_convex_l():
    b = boundary("l_shape", n_rays=4)
    # the notch is x > 20, y > 20: from (50, 0) the +y ray meets its floor after 20 m
    np.testing.assert_allclose(b.ranges(np.array([50.0, 0.0])), [50, 20, 150, 100], rtol=1e-12)
    # from (0, 50) the +x ray meets the notch's wall at x = 20
    np.testing.assert_allclose(b.ranges(np.array([0.0, 50.0])), [20, 50, 100, 150], rtol=1e-12)


def test_boundary_ranges_with_custom_directions_and_from_outside():
    b = boundary("rect200")
    np.testing.assert_allclose(b.ranges(np.array([0.0, 0.0]), np.array([[0.6, 0.8]])), [125.0], rtol=1e-12)
    # from outside, rays pointing away meet nothing: they read 0
    np.testing.assert_allclose(b.ranges(np.array([110.0, 0.0]), ray_directions(4)), [0, 0, 10, 0], atol=1e-12)


def test_signed_distance_and_nearest_point():
    b = boundary("rect200")
    d, p = b.nearest(np.array([50.0, 20.0]))
    assert d == pytest.approx(50.0) and p == pytest.approx([100.0, 20.0])
    d, p = b.nearest(np.array([110.0, 0.0]))
    assert d == pytest.approx(-10.0) and p == pytest.approx([100.0, 0.0])
    d, p = b.nearest(np.array([105.0, 105.0]))  # outside, past the corner
    assert d == pytest.approx(-5 * math.sqrt(2)) and p == pytest.approx([100.0, 100.0])
    lb = boundary("l_shape")
    d, p = lb.nearest(np.array([30.0, 25.0]))  # inside the notch: outside the arena
    assert d == pytest.approx(-5.0) and p == pytest.approx([30.0, 20.0])
    assert lb.contains(np.array([0.0, 0.0])) and not lb.contains(np.array([50.0, 50.0]))


def _world_with(pursuers):
    arena = Arena.build("rect200")
    p = np.array(pursuers, dtype=float).reshape(-1, 2)
    world = World(arena.edges, len(p), 1.0, 0.1)
    world.place(p, np.zeros_like(p), np.zeros(2), 10.0)
    return world, p


def _lidar(pursuers, n_rays=72, max_range=15.0):
    world, p = _world_with(pursuers)
    origin = np.zeros(2)
    offsets = p - origin
    return lidar_ranges(world, origin, ray_directions(n_rays), max_range, offsets,
                        np.hypot(offsets[:, 0], offsets[:, 1]), 1.0)


def test_lidar_hits_a_circle_at_the_analytic_range():
    z, cast = _lidar([[10.0, 0.0]])
    # ray 0 meets the 1 m circle at x = 9; the 5-degree ray at t = 10 cos a - sqrt(100 cos^2 a - 99)
    a = math.radians(5)
    expected_5 = 10 * math.cos(a) - math.sqrt(100 * math.cos(a) ** 2 - 99)
    assert z[0] == pytest.approx(9.0, abs=1e-9)
    assert z[1] == pytest.approx(expected_5, abs=1e-9) and z[71] == pytest.approx(expected_5, abs=1e-9)
    assert np.all(z[2:71] == 15.0)  # the 10-degree ray passes (100 cos^2 10deg < 99)
    assert cast == 3  # culling: only rays within asin(1/10) = 5.74 degrees of the centre are cast


def test_lidar_casts_nothing_without_a_pursuer_in_range():
    z, cast = _lidar([[17.0, 0.0], [0.0, -40.0]])
    assert cast == 0 and np.all(z == 15.0)


def test_lidar_sees_the_nearest_of_two_pursuers_on_a_ray():
    z, _ = _lidar([[12.0, 0.0], [6.0, 0.0]])
    assert z[0] == pytest.approx(5.0, abs=1e-9)


def test_lidar_query_ignores_the_boundary_walls():
    # a ray from inside, through the wall, with the LIDAR's filter meets nothing; without it, the wall
    arena = Arena.build("rect200")
    world = World(arena.edges, 0, 1.0, 0.1)
    assert world.space.segment_query_first((95, 0), (110, 0), 0.0, PURSUER_QUERY_FILTER) is None
    hit = world.space.segment_query_first((95, 0), (110, 0), 0.0, pymunk.ShapeFilter())
    assert hit is not None and hit.point.x == pytest.approx(100.0)  # the wall is the edge
