"""The PettingZoo game: PettingZoo's own API and seed tests, the single-agent game replayed exactly, and what a pursuer
observes and earns, by hand."""

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

import cep
from cep.agents.planner import PotentialField
from cep.sim.checks import ParameterError


def test_pettingzoos_own_api_and_seed_tests_pass():
    with warnings.catch_warnings():  # the API test resets with an option of its own, which is not the env's
        warnings.simplefilter("ignore")
        parallel_api_test(cep.parallel_env(n_pursuers=6, t_max=80), num_cycles=300)
    parallel_seed_test(lambda: cep.parallel_env(n_pursuers=6, t_max=80), num_cycles=200)
    parallel_seed_test(lambda: cep.parallel_env(n_pursuers=6, t_max=80, pursuit="converge", learners=[0, 2]),
                       num_cycles=200)


@pytest.mark.parametrize("pursuit", ["paper", "intercept"])
def test_with_every_pursuer_on_a_strategy_it_is_the_single_agent_game_exactly(pursuit):
    kwargs = dict(n_pursuers=40, pursuer_max_speed=15.0, pursuer_min_speed=7.5, pursuit=pursuit)
    multi = cep.parallel_env(learners=[], **kwargs)
    single = gym.make(cep.ENV_ID, **kwargs)
    planner = PotentialField()
    assert multi.possible_agents == ["evader"]
    for seed in (5, 6, 7):
        obs_m, _ = multi.reset(seed=seed)
        obs_s, _ = single.reset(seed=seed)
        np.testing.assert_array_equal(obs_m["evader"], obs_s)
        while multi.agents:
            action = planner.action(single.unwrapped.sensed)
            obs_m, rew_m, term_m, trunc_m, info_m = multi.step({"evader": action})
            obs_s, rew_s, term_s, trunc_s, info_s = single.step(action)
            np.testing.assert_array_equal(obs_m["evader"], obs_s)
            assert (rew_m["evader"], term_m["evader"], trunc_m["evader"]) == (rew_s, term_s, trunc_s)
            np.testing.assert_array_equal(multi.env.pursuer_positions, single.unwrapped.pursuer_positions)
        assert info_m["evader"]["step"] == info_s["step"]


def test_a_pursuer_observes_what_it_senses_by_hand():
    env = cep.parallel_env(n_pursuers=2, learners=[0, 1], pursuer_rays=4)
    env.reset(seed=0, options={"evader": [5.0, 0.0], "pursuers": [
        {"position": [0.0, 0.0], "heading": 0.0, "speed": 4.0, "sensing_radius": 10.0},
        {"position": [0.0, 6.0], "heading": math.pi / 2, "speed": 5.0, "sensing_radius": 8.0}]})
    obs = env._observations(env._evader_obs)["pursuer_0"]
    r_b = env.env.max_boundary_distance  # rect200 from the origin: 100 sqrt 2
    # rays east, north, west, south: the evader's 1 m disc 4 m east; pursuer_1's disc 5 m north
    np.testing.assert_allclose(obs[0:4], [0.4, 1.0, 1.0, 1.0], atol=1e-6)
    np.testing.assert_allclose(obs[4:8], [1.0, 0.5, 1.0, 1.0], atol=1e-6)
    np.testing.assert_allclose(obs[8:12], [1 - 100 / r_b] * 4, atol=1e-6)
    np.testing.assert_allclose(obs[12:15], [4.0 / 10.0, 0.0, 0.5], atol=1e-6)  # its velocity / Vp_max, t_f
    assert obs.shape == (15,) and env.observation_space("pursuer_0").contains(obs)


def test_a_pursuer_earns_the_capture_and_the_speed_it_closes_while_it_senses():
    env = cep.parallel_env(n_pursuers=2, learners=[0, 1], closing_weight=0.5, capture_reward=2.0)
    env.reset(seed=0, options={"evader": [0.0, 0.0], "pursuers": [
        {"position": [5.0, 0.0], "heading": 0.0, "speed": 0.0, "sensing_radius": 10.0},
        {"position": [50.0, 50.0], "heading": 0.0, "speed": 0.0, "sensing_radius": 10.0}]})
    # pursuer_0 runs west at 10 m/s (1 m a step) at a standing evader: closes its top speed exactly
    _, rewards, term, _, info = env.step({"evader": np.zeros(2, np.float32),
                                          "pursuer_0": np.array([-1.0, 0.0], np.float32),
                                          "pursuer_1": np.array([0.0, -1.0], np.float32)})
    assert rewards["pursuer_0"] == pytest.approx(0.5 * 1.0) and rewards["pursuer_1"] == 0.0  # 1 senses nothing
    for _ in range(6):  # 4 m to go, caught once within the 1 m capture radius
        _, rewards, term, _, info = env.step({"evader": np.zeros(2, np.float32),
                                              "pursuer_0": np.array([-1.0, 0.0], np.float32),
                                              "pursuer_1": np.zeros(2, np.float32)})
        if term["evader"]:
            break
    assert info["evader"]["captured"] and env.agents == []
    assert rewards["pursuer_1"] == 2.0 and rewards["pursuer_0"] == pytest.approx(2.0 + 0.5)  # a team's capture


def test_the_pursuers_can_play_against_a_planner():
    env = cep.parallel_env(n_pursuers=4, evader=PotentialField(), t_max=50)
    obs, _ = env.reset(seed=1)
    assert env.agents == [f"pursuer_{i}" for i in range(4)] and "evader" not in obs
    while env.agents:
        obs, rewards, *_ = env.step({a: env.action_space(a).sample() for a in env.agents})
    assert set(rewards) == {f"pursuer_{i}" for i in range(4)}


def test_bad_settings_are_refused_by_name():
    with pytest.raises(ParameterError, match=r"learners=7: must be an integer in \[0, 3\]"):
        cep.parallel_env(n_pursuers=4, learners=[7])
    with pytest.raises(ParameterError, match="evader='planner': must be 'agent'"):
        cep.parallel_env(evader="planner")
    with pytest.raises(ParameterError, match="closing_weight=-1"):
        cep.parallel_env(closing_weight=-1)
