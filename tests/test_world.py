import numpy as np
import pytest

from cep.sim.arena import Arena
from cep.sim.world import World, evader_velocity, wall_segments


def test_wall_cores_sit_outside_the_edges_and_are_trimmed_at_reflex_vertices():
    segs = wall_segments(Arena.build("l_shape").edges, 2.0)
    np.testing.assert_allclose(segs[0], [[-100, -102], [100, -102]])  # bottom edge, shifted down
    # the reflex vertex (20, 20): both walls end at (22, 22), their caps tangent to x = 20 and y = 20
    np.testing.assert_allclose(segs[2], [[100, 22], [22, 22]])
    np.testing.assert_allclose(segs[3], [[22, 22], [22, 100]])


def test_substeps_keep_a_fast_pursuer_from_tunnelling():
    arena = Arena.build("rect200")
    p = np.array([[90.0, 0.0]])
    assert World(arena.edges, p, p, np.zeros(2), 1.0, 10.0, 0.1).substeps == 1
    fast = World(arena.edges, p, np.array([[40.0, 0.0]]), np.zeros(2), 1.0, 40.0, 0.1)
    assert fast.substeps == 3  # 4 m per step over a budget of (1 + WALL_RADIUS) / 2 per substep
    for _ in range(10):
        fast.step(np.array([[40.0, 0.0]]) if _ == 0 else fast.state()[1], np.zeros(2))
        assert fast.state()[0][0, 0] < 100.0
    assert fast.state()[1][0, 0] == pytest.approx(-40.0)


def test_evader_velocity_clips_the_norm_not_the_components():
    np.testing.assert_allclose(evader_velocity(np.array([1.0, 1.0]), 15.0), [15 / np.sqrt(2)] * 2)
    np.testing.assert_allclose(evader_velocity(np.array([0.3, -0.4]), 15.0), [4.5, -6.0])
    np.testing.assert_allclose(evader_velocity(np.array([0.0, 0.0]), 15.0), [0.0, 0.0])


def test_a_non_finite_body_state_stops_the_episode():
    arena = Arena.build("rect200")
    p = np.array([[50.0, 0.0]])
    world = World(arena.edges, p, np.zeros_like(p), np.zeros(2), 1.0, 10.0, 0.1)
    world.step(np.array([[np.nan, 0.0]]), np.zeros(2))  # pymunk itself would carry the NaN on silently
    with pytest.raises(RuntimeError, match="non-finite"):
        world.state()


def test_walls_are_never_reversed_in_a_narrow_notch():
    # a 2 m wide, 80 m deep notch: its edges are shorter to trim than their reflex trims ask
    edges = Arena.build([(-100, -100), (100, -100), (100, 100), (1, 100), (0, 20), (-1, 100), (-100, 100)]).edges
    segs = wall_segments(edges, 2.0)
    for (a, b), (core_a, core_b) in zip(edges, segs):
        along = np.dot(core_b - core_a, b - a)
        assert along >= -1e-9  # each wall core runs the same way as its edge (possibly a point)
        assert max(np.linalg.norm(core_a - a), np.linalg.norm(core_b - b)) < np.linalg.norm(b - a) + 2.0 + 1e-9
