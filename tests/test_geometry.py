import math

import numpy as np
import pytest

from cep.sim.arena import Arena
from cep.sim.geometry import Boundary, keep_clear_points, ray_directions

SLIT = [(-100, -100), (100, -100), (100, 100), (0.25, 100), (0.25, 40), (-0.25, 40), (-0.25, 100), (-100, 100)]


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


def test_path_leaves_by_hand():
    b = Boundary(Arena.build(SLIT).edges)
    assert b.path_leaves(np.array([-0.75, 50.0]), np.array([0.75, 50.0]))  # out and back in
    assert not b.path_leaves(np.array([-0.75, 30.0]), np.array([0.75, 30.0]))  # below the slit's end
    assert b.path_leaves(np.array([99.0, 0.0]), np.array([101.0, 0.0]))  # ends outside
    assert not b.path_leaves(np.array([0.0, 0.0]), np.array([0.0, 0.0]))  # standing still inside


def test_clearance_of_points_by_hand():
    b = Boundary(Arena.build("l_shape").edges)
    start_box = np.array([-10.0, -10.0, 10.0, 10.0])
    points = np.array([[0.0, 0.0], [99.5, 0.0], [98.0, 0.0], [30.0, 30.0], [5.0, 5.0], [19.5, 25.0], [18.0, 25.0]])
    # the start box, 0.5 m from the east wall, 2 m from it, in the notch (outside), in the start box again,
    # 0.5 m from the notch's wall x = 20, 2 m from it: the third and the last are kept, in order
    out = np.full((3, 2), np.nan)
    count = keep_clear_points(points, np.zeros(2), np.ones(2), b.a, b.e, b.inv_ee, 1.0, start_box, out, 0)
    assert count == 2 and out[:2].tolist() == [[98.0, 0.0], [18.0, 25.0]]
    # on from the rows filled, and no further than ``out`` holds
    assert keep_clear_points(points, np.zeros(2), np.ones(2), b.a, b.e, b.inv_ee, 1.0, start_box, out, 2) == 3
    assert out.tolist() == [[98.0, 0.0], [18.0, 25.0], [98.0, 0.0]]
    # a draw u is the point low + span * u
    one = np.empty((1, 2))
    assert keep_clear_points(np.array([[0.5, 0.25]]), np.array([90.0, -10.0]), np.array([16.0, 8.0]), b.a, b.e,
                             b.inv_ee, 1.0, start_box, one, 0) == 1
    assert one.tolist() == [[98.0, -8.0]]
