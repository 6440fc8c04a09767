import math

import numpy as np
import pytest

import pymunk

from cep.sim.arena import Arena
from cep.sim.geometry import ray_directions
from cep.sim.sensors import candidate_rays, cast_rays, ray_ends
from cep.sim.world import PURSUER_QUERY_FILTER, World


def _world_with(pursuers):
    arena = Arena.build("rect200")
    p = np.array(pursuers, dtype=float).reshape(-1, 2)
    world = World(arena.edges, len(p), 1.0, 0.1)
    world.place(p, np.zeros_like(p), np.zeros(2), 10.0)
    return world, p


def _lidar(pursuers, n_rays=72, max_range=15.0):
    """z_k of each ray from the origin and the number of rays cast, as the env senses (culling, then pymunk)."""
    world, p = _world_with(pursuers)
    origin, directions = np.zeros(2), ray_directions(n_rays)
    cast = candidate_rays(directions, p - origin, np.hypot(p[:, 0], p[:, 1]), max_range, 1.0)
    ends = np.empty((len(cast), 2))
    ray_ends(origin, directions, max_range, cast, ends)
    return cast_rays(world, origin, ends, max_range, cast, n_rays), len(cast)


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
