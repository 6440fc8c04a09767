import math

import numpy as np
import pymunk
import pytest

from cep.sim.arena import Arena
from cep.sim.world import MAX_SUBSTEPS, World, evader_velocity, substeps_needed


def world_with(positions, velocities, arena="rect200", max_speed=10.0):
    world = World(Arena.build(arena).edges, len(positions), 1.0, 0.1)
    world.place(np.asarray(positions, float).reshape(-1, 2), np.asarray(velocities, float).reshape(-1, 2),
                np.zeros(2), max_speed)
    return world


def test_the_walls_are_the_edges_themselves():
    arena = Arena.build("l_shape")
    world = World(arena.edges, 0, 1.0, 0.1)
    segments = [s for s in world.space.shapes if isinstance(s, pymunk.Segment)]
    assert len(segments) == len(arena.edges)
    for seg, (a, b) in zip(segments, arena.edges):
        assert (tuple(seg.a), tuple(seg.b), seg.radius) == (tuple(a), tuple(b), 0.0)
        assert (seg.elasticity, seg.friction) == (1.0, 0.0)


def test_substeps_keep_every_pursuer_within_half_its_radius_per_substep():
    assert substeps_needed(10.0, 0.1, 1.0) == 2  # 1 m per step, 0.5 m per substep
    assert substeps_needed(15.0, 0.1, 1.0) == 3
    assert substeps_needed(5.0, 0.1, 1.0) == 1 and substeps_needed(0.0, 0.1, 1.0) == 1
    assert substeps_needed(40.0, 0.1, 2.0) == 4
    assert substeps_needed(320.0, 0.1, 1.0) == MAX_SUBSTEPS


def test_a_fast_pursuer_does_not_tunnel_and_keeps_its_speed():
    fast = world_with([[90.0, 0.0]], [[40.0, 0.0]], max_speed=40.0)
    assert fast.substeps == 8
    for k in range(10):
        fast.step(np.array([[40.0, 0.0]]) if k == 0 else fast.state()[1], np.zeros(2))
        assert fast.state()[0][0, 0] < 100.0 - 0.5  # its centre stays half a radius inside
    assert fast.state()[1][0] == pytest.approx([-40.0, 0.0])


def test_evader_velocity_clips_the_norm_not_the_components():
    np.testing.assert_allclose(evader_velocity(np.array([1.0, 1.0]), 15.0), [15 / np.sqrt(2)] * 2)
    np.testing.assert_allclose(evader_velocity(np.array([0.3, -0.4]), 15.0), [4.5, -6.0])
    np.testing.assert_allclose(evader_velocity(np.array([0.0, 0.0]), 15.0), [0.0, 0.0])


def _trajectory(world, steps=30):
    out = []
    for _ in range(steps):
        world.step(world.state()[1], np.zeros(2))
        out.append(np.concatenate(world.state()[:2], axis=1).copy())
    return np.array(out)


def test_placing_drops_the_contacts_of_the_last_episode():
    # a pursuer grazing the wall at the end of one episode, then the same start as a fresh world's
    start, velocity = [[98.8, 0.0]], [[10.0, 3.0]]  # it meets the wall in its first substep
    fresh = _trajectory(world_with(start, velocity))
    reused = world_with([[98.9, 5.0]], [[10.0, 0.0]])
    for _ in range(3):  # leave it pressed against the wall, contacts cached
        reused.step(np.array([[10.0, 0.0]]), np.zeros(2))
    reused.place(np.array(start), np.array(velocity), np.zeros(2), 10.0)
    np.testing.assert_array_equal(_trajectory(reused), fresh)


def _after_contacts(start, velocity, clear_of_walls):
    """A world that ended its last episode pressed against the east wall (contacts cached), placed at ``start``."""
    world = world_with([[98.9, 5.0]], [[10.0, 0.0]])
    for _ in range(3):
        world.step(np.array([[10.0, 0.0]]), np.zeros(2))
    world.place(np.array(start), np.array(velocity), np.zeros(2), 10.0, clear_of_walls=clear_of_walls)
    return world


def test_the_one_step_placement_plays_what_the_parked_placement_plays():
    # a start clear of the walls that meets the east wall in its first substep
    start, velocity = [[98.8, 0.0]], [[10.0, 3.0]]
    np.testing.assert_array_equal(_trajectory(_after_contacts(start, velocity, clear_of_walls=True)),
                                  _trajectory(_after_contacts(start, velocity, clear_of_walls=False)))


def test_a_start_touching_a_wall_meets_no_contact_of_the_last_episode():
    start, velocity = [[99.5, 5.0]], [[10.0, -3.0]]  # its body overlaps the east wall by half a radius
    fresh = World(Arena.build("rect200").edges, 1, 1.0, 0.1)
    fresh.place(np.array(start), np.array(velocity), np.zeros(2), 10.0, clear_of_walls=False)
    expected = _trajectory(fresh)
    assert expected[0, 0, 2] < 0  # deflected off the wall at once
    np.testing.assert_array_equal(_trajectory(_after_contacts(start, velocity, clear_of_walls=False)), expected)


@pytest.mark.parametrize("corner, heading", [((20.0, 20.0), math.radians(45)), ((20.0, 20.0), math.radians(30))])
def test_a_reflex_corner_is_not_cut(corner, heading):
    # pursuers aimed at the L's reflex corner from inside, at 15 m/s: their centres never enter the notch
    arena = Arena.build("l_shape")
    starts = np.array([[corner[0] - 8 * math.cos(heading) + dy, corner[1] - 8 * math.sin(heading) - dy]
                       for dy in np.linspace(-1.5, 1.5, 7)])
    vel = np.tile([15 * math.cos(heading), 15 * math.sin(heading)], (len(starts), 1))
    world = World(arena.edges, len(starts), 1.0, 0.1)
    world.place(starts, vel, np.zeros(2), 15.0)
    for _ in range(20):
        world.step(world.state()[1], np.zeros(2))
        p = world.state()[0]
        assert not np.any((p[:, 0] > 20.0) & (p[:, 1] > 20.0)), p
