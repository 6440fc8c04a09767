import math

import numpy as np
import pytest

from cep.sim.arena import Arena
from cep.sim.observation import boundary_levels, lidar_levels, state, time_factor
from cep.sim.reward import predict_reward
from cep.sim.geometry import Boundary, ray_directions
from cep.sim.types import RewardParams, Sensed

T_F1 = (1 - 1 / 300) / 2  # Eq. (timefactor) at the end of the first step


def test_time_factor_and_state_equations():
    assert time_factor(0, 300) == 0.5 and time_factor(150, 300) == 0.25 and time_factor(300, 300) == 0.0
    np.testing.assert_allclose(lidar_levels(np.array([15.0, 7.5]), 15.0, 2.0), [2.0, 1.0])
    np.testing.assert_allclose(boundary_levels(np.array([0.0, 50.0, 100.0, 150.0]), 100.0, 1.0), [1, 0.5, 0, 0])
    np.testing.assert_allclose(state(np.array([1.0]), np.array([0.5]), 0.5, 1.0, 3.0), [0.5 * (1 + 1.5) / 4])


def test_initial_observation_by_hand(make_env):
    env = make_env(n_pursuers=0, observation="state")
    obs, _ = env.reset(seed=0, options={"evader": [0.0, 0.0]})
    r_b = 100 * math.sqrt(2)
    # ray 0: no pursuer (D_l = 1), wall at 100 m (D_b = 1 - 100 / R_b); ray 9 (45 deg): the corner, D_b = 0
    assert obs[0] == pytest.approx(0.5 * (1 + 1 - 100 / r_b) / 2, abs=1e-7)
    assert obs[9] == pytest.approx(0.25, abs=1e-7)
    assert obs.dtype == np.float32 and obs.shape == (72,)


@pytest.mark.parametrize("action, regret", [
    ([1.0, 0.0], 0.0),  # straight at the nearest boundary point at full speed: the best move
    ([0.0, 0.0], T_F1 * 1.5),  # standing still forgoes Ve_max dt = 1.5 m
    ([-1.0, 0.0], T_F1 * 3.0),  # moving away: r_b = 1.5 - (50 - 51.5)
    ([0.0, 1.0], T_F1 * 1.5),  # sideways: d_b unchanged
    ([0.6, 0.8], T_F1 * (1.5 - 0.9)),  # 0.6 * 1.5 m of progress
])
def test_boundary_reward_by_hand(action, regret, make_env):
    env = make_env(n_pursuers=0)
    env.reset(seed=0, options={"evader": [50.0, 0.0]})
    _, reward, *_ = env.step(np.array(action, dtype=np.float64))  # float64: 0.6 is not exact in float32
    assert reward == pytest.approx(-regret, abs=1e-12)


def test_pursuer_reward_by_hand(make_env, still_pursuer):
    # One patrolling pursuer 10 m east, heading west at 5 m/s (straight at the evader); it never chases.
    env = make_env(n_pursuers=0)
    env.reset(seed=0, options={"evader": [0.0, 0.0], "pursuers": [still_pursuer(10.0, 0.0, math.pi, 5.0)]})
    _, reward, *_ = env.step(np.array([0.0, 1.0], dtype=np.float32))
    d_next = math.hypot(9.5, 1.5)
    w = 1 - d_next / 15
    v_rel = 15 - 5 * math.cos(0.0)
    r_d = w * (v_rel * 0.1 - (d_next - 10.0))
    r_b = 1.5 - (100.0 - 98.5)  # the nearest boundary is y = 100
    expected = -T_F1 * ((1 - w) / 2 * r_b + r_d)
    assert reward == pytest.approx(expected, abs=1e-12)
    assert reward < 0


def test_fleeing_straight_away_from_a_charging_pursuer_has_no_pursuer_regret(make_env, still_pursuer):
    env = make_env(n_pursuers=0)
    env.reset(seed=0, options={"evader": [0.0, 0.0], "pursuers": [still_pursuer(10.0, 0.0, math.pi, 5.0)]})
    _, reward, *_ = env.step(np.array([-1.0, 0.0], dtype=np.float32))
    # d grows by (15 - 5) dt = V_rel^max dt and d_b shrinks by Ve_max dt: both terms 0
    assert reward == pytest.approx(0.0, abs=1e-12)


def test_terminal_bonus_and_penalty_are_added(make_env, still_pursuer):
    env = make_env(n_pursuers=0, escape_bonus=10.0)
    env.reset(seed=0, options={"evader": [99.0, 0.0]})
    _, reward, terminated, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert terminated and info["is_success"] and reward == pytest.approx(10.0, abs=1e-12)
    env = make_env(n_pursuers=0, capture_penalty=5.0)
    env.reset(seed=0, options={"evader": [0.0, 0.0], "pursuers": [still_pursuer(0.5, 0.0)]})
    _, reward, terminated, _, info = env.step(np.zeros(2, dtype=np.float32))
    assert terminated and info["captured"] and reward < -5.0


def _straight_line_pursuers(still_pursuer, rng, n):
    """Pursuers that never turn during the test: no chasing (radius 0), far from the walls."""
    return [still_pursuer(*rng.uniform(-30, 30, 2), rng.uniform(0, 2 * math.pi), rng.uniform(5, 10)) for _ in range(n)]


def test_estimator_equals_the_env_reward_when_no_pursuer_turns(make_env, still_pursuer):
    rng = np.random.default_rng(3)
    env = make_env(n_pursuers=0)
    inner = env.unwrapped
    checked = 0
    for episode in range(5):
        pursuers = _straight_line_pursuers(still_pursuer, rng, 40)
        env.reset(seed=episode, options={"evader": [0.0, 0.0], "pursuers": pursuers})
        for _ in range(30):
            action = rng.uniform(-1, 1, 2).astype(np.float32)
            predicted = predict_reward(inner.sensed, action, inner.boundary, inner.reward_params)
            _, reward, terminated, truncated, _ = env.step(action)
            assert predicted == pytest.approx(reward, abs=1e-9)
            checked += len(inner.sensed.pursuer_positions) > 0
            if terminated or truncated:
                break
    assert checked > 20  # most compared steps had sensed pursuers


def test_estimator_differs_when_a_pursuer_turns_to_chase(make_env, still_pursuer):
    env = make_env(n_pursuers=0)
    inner = env.unwrapped
    # a pursuer 8 m away heading north senses the evader and turns towards it during the step
    env.reset(seed=0, options={"evader": [0.0, 0.0],
                               "pursuers": [still_pursuer(8.0, 0.0, math.pi / 2, 5.0, sensing_radius=10.0)]})
    action = np.array([0.0, 1.0], dtype=np.float32)
    predicted = predict_reward(inner.sensed, action, inner.boundary, inner.reward_params)
    _, reward, *_ = env.step(action)
    assert abs(predicted - reward) > 1e-3


def test_estimator_on_a_hand_built_situation():
    params = RewardParams(evader_max_speed=15.0, evader_sensing_radius=15.0, dt=0.1, t_max=300)
    boundary = Boundary(Arena.build("rect200").edges, ray_directions(8))
    sensed = Sensed(0, np.array([50.0, 0.0]), np.zeros((0, 2)), np.zeros((0, 2)), 50.0, np.array([100.0, 0.0]))
    assert predict_reward(sensed, np.array([1.0, 0.0]), boundary, params) == pytest.approx(0.0, abs=1e-12)
    assert predict_reward(sensed, np.array([-1.0, 0.0]), boundary, params) == pytest.approx(-T_F1 * 3.0)
    # the norm of the command is clipped, not its components: (1, 1) is full speed at 45 degrees
    assert predict_reward(sensed, np.array([1.0, 1.0]), boundary, params) == pytest.approx(
        -T_F1 * (1.5 - 1.5 / math.sqrt(2)))


def test_estimator_agrees_with_the_env_when_a_move_both_escapes_and_is_caught(make_env, still_pursuer):
    # the evader steps out across x = 100 past a still pursuer 0.5 m away (just clear of the wall): capture wins
    env = make_env(n_pursuers=0, escape_bonus=10.0, capture_penalty=5.0)
    inner = env.unwrapped
    env.reset(seed=0, options={"evader": [99.5, 0.0], "pursuers": [still_pursuer(99.0, 0.0)]})
    action = np.array([1.0, 0.0])
    predicted = predict_reward(inner.sensed, action, inner.boundary, inner.reward_params)
    _, reward, terminated, _, info = env.step(action)
    assert terminated and info["captured"] and not info["is_success"]
    assert predicted == pytest.approx(reward, abs=1e-9)
    assert reward == pytest.approx(-5.0, abs=1e-12)  # the penalty; fleeing straight out from behind has no regret
