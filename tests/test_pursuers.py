import math

import numpy as np
import pytest

from cep.sim.pursuers import min_distance_during_step, pursuer_velocities


def test_a_pursuer_that_senses_the_evader_heads_at_it_at_the_chase_speed():
    positions = np.array([[3.0, 4.0], [50.0, 0.0]])
    velocities = np.array([[0.0, 2.0], [-6.0, 8.0]])  # the second patrols at |v| = 10
    commanded, chasing = pursuer_velocities(positions, velocities, np.array([5.0, 7.0]), np.array([10.0, 10.0]),
                                            15.0, np.zeros(2))
    np.testing.assert_allclose(commanded[0], [-9.0, -12.0], rtol=1e-12)  # 15 m/s along (-3, -4) / 5
    np.testing.assert_allclose(commanded[1], [-4.2, 5.6], rtol=1e-12)  # its own speed 7 on its heading
    assert chasing.tolist() == [True, False]


def test_the_sensing_radius_is_inclusive_and_a_pursuer_at_rest_stays_at_rest():
    positions = np.array([[10.0, 0.0], [0.0, 30.0]])
    commanded, chasing = pursuer_velocities(positions, np.zeros((2, 2)), np.array([5.0, 5.0]),
                                            np.array([10.0, 10.0]), 12.0, np.zeros(2))
    assert chasing.tolist() == [True, False]
    np.testing.assert_allclose(commanded, [[-12.0, 0.0], [0.0, 0.0]], atol=1e-12)


def test_closest_approach_within_a_step_by_hand():
    # a pursuer passes the still evader at x = 0 with y = 0.5: the ends are 2.55 m away, the middle 0.5 m
    d = min_distance_during_step(np.array([[-2.5, 0.5]]), np.array([[2.5, 0.5]]), np.zeros(2), np.zeros(2))
    assert d == pytest.approx(0.5, abs=1e-12)
    # both move: relative motion from (3, 4) to (0, 8) never comes closer than its start
    d = min_distance_during_step(np.array([[3.0, 4.0]]), np.array([[1.0, 9.0]]), np.zeros(2), np.array([1.0, 1.0]))
    assert d == pytest.approx(5.0, abs=1e-12)
    assert math.isinf(min_distance_during_step(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(2), np.zeros(2)))
