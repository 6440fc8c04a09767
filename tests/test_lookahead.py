"""The scaffold's comparator over a horizon (agent.scaffold.lookahead, cep.agents.lookahead)."""

import numpy as np
import pytest

from cep.agents.lookahead import compare_with_planner, predicted_return
from cep.agents.planner import PotentialField
from cep.agents.sr2l import Scaffold, percentage_difference, scaffold_step
from cep.sim.checks import ParameterError
from cep.sim.observation import time_factor
from cep.sim.reward import predict_reward, predict_step

PLANNER = PotentialField()


def test_one_step_lookahead_is_the_one_step_estimate_on_random_play(make_env):
    """H = 1 returns the estimator's reward exactly; less the capture cost where it predicts a capture."""
    env = make_env(n_pursuers=40, pursuer_max_speed=15.0).unwrapped
    rng = np.random.default_rng(3)
    captures = 0
    for seed in range(60):
        env.reset(seed=seed)
        for _ in range(40):
            action = rng.uniform(-1, 1, 2)
            reward, _, captured = predict_step(env.sensed, action, env.boundary, env.reward_params)
            captures += captured
            got = predicted_return(env.sensed, action, PLANNER, env.boundary, env.reward_params, 1, 7.0)
            assert got == reward - (7.0 if captured else 0.0)
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
    assert captures > 0  # both branches were exercised


@pytest.mark.parametrize("horizon", [1, 2, 5])
def test_the_compiled_comparison_is_the_planner_and_the_estimator_call_by_call(horizon, make_env):
    """compare_with_planner gives, bit for bit, planner.action, both predict_reward values and (H > 1) both
    predicted_return values; at H = 1 the scores are the estimates, with no capture cost."""
    env = make_env(n_pursuers=40, pursuer_max_speed=15.0).unwrapped
    rng = np.random.default_rng(5)
    captures = sensed = 0
    for seed in range(40):
        env.reset(seed=seed)
        for _ in range(40):
            actor = rng.uniform(-1, 1, 2).astype(np.float32)
            a_p = PLANNER.action(env.sensed)
            got = compare_with_planner(env.sensed, actor, PLANNER, env.boundary, env.reward_params, horizon, 7.0)
            assert got.planner_action.dtype == np.float32
            np.testing.assert_array_equal(got.planner_action, a_p)
            r_r = predict_reward(env.sensed, actor, env.boundary, env.reward_params)
            assert (got.r_r, got.r_p) == (r_r, predict_reward(env.sensed, a_p, env.boundary, env.reward_params))
            if horizon == 1:
                assert (got.score_r, got.score_p) == (got.r_r, got.r_p)
            else:
                assert (got.score_r, got.score_p) == tuple(
                    predicted_return(env.sensed, a, PLANNER, env.boundary, env.reward_params, horizon, 7.0)
                    for a in (actor, a_p))
            captures += predict_step(env.sensed, actor, env.boundary, env.reward_params)[2]
            sensed += len(env.sensed.pursuer_positions) > 0
            _, _, terminated, truncated, _ = env.step(actor)
            if terminated or truncated:
                break
    assert captures > 0 and sensed > 100  # predicted captures and sensed pursuers were exercised


def test_without_pursuers_the_planner_loses_nothing_and_a_sideways_step_costs_one_step(make_env):
    """No pursuer sensed: the planner runs straight at the nearest wall (regret 0 on every step), so its return
    is 0 at any horizon; a first step along the wall makes no progress, regret Ve dt t_f(1), and the planner's
    steps after it cost nothing."""
    env = make_env(n_pursuers=0).unwrapped
    env.reset(seed=0, options={"evader": [50.0, 0.0]})  # nearest wall: east, 50 m
    params = env.reward_params
    for horizon in (1, 5, 20):
        assert predicted_return(env.sensed, PLANNER.action(env.sensed), PLANNER, env.boundary, params, horizon,
                                10.0) == pytest.approx(0.0, abs=1e-12)
        sideways = predicted_return(env.sensed, np.array([0.0, 1.0]), PLANNER, env.boundary, params, horizon, 10.0)
        assert sideways == pytest.approx(-time_factor(1.0, params.t_max) * params.evader_max_speed * params.dt,
                                         rel=1e-9)


def test_the_rollout_ends_at_a_predicted_escape(make_env):
    """1 m from the east wall, a step east escapes: its return over any horizon is that step's reward alone."""
    env = make_env(n_pursuers=0).unwrapped
    env.reset(seed=0, options={"evader": [99.0, 0.0]})
    reward, escaped, _ = predict_step(env.sensed, np.array([1.0, 0.0]), env.boundary, env.reward_params)
    assert escaped
    assert predicted_return(env.sensed, np.array([1.0, 0.0]), PLANNER, env.boundary, env.reward_params, 10,
                            10.0) == reward


def test_a_capture_predicted_later_in_the_horizon_costs_the_capture_cost(make_env, still_pursuer):
    """A pursuer 3 m east coming west at 10 m/s: a step east (1.5 m) meets it within the step (0.5 m apart at
    its end), so the return over 5 steps is that step's reward less the capture cost, and no more steps."""
    env = make_env(n_pursuers=0).unwrapped
    env.reset(seed=0, options={"evader": [0.0, 0.0], "pursuers": [still_pursuer(3.0, 0.0, np.pi, 10.0)]})
    params = env.reward_params
    east = np.array([1.0, 0.0])
    reward, _, captured = predict_step(env.sensed, east, env.boundary, params)
    assert captured
    assert predicted_return(env.sensed, east, PLANNER, env.boundary, params, 5, 10.0) == reward - 10.0
    assert predicted_return(env.sensed, east, PLANNER, env.boundary, params, 5, 0.0) == reward


@pytest.mark.parametrize("beta", [0.0, 10.0])
def test_the_scaffold_compares_lookahead_returns_and_stores_one_step_estimates(beta, make_env, still_pursuer):
    """With lookahead = 3 the planner takes over exactly where D_f of the two 3-step returns is below -beta;
    r_r and r_p (what the buffer stores) stay the one-step estimates."""
    envs = [make_env(n_pursuers=30).unwrapped for _ in range(16)]
    for k, env in enumerate(envs):
        env.reset(seed=k)
        for _ in range(10):  # a few steps in, so that pursuers are sensed in some envs
            env.step(PLANNER.action(env.sensed))
    rng = np.random.default_rng(0)
    actor = np.empty((len(envs), 2), dtype=np.float32)
    for i, env in enumerate(envs):  # the planner's direction turned by up to 0.3 rad: some better, some worse
        angle = np.arctan2(*PLANNER.action(env.sensed)[::-1]) + rng.uniform(-0.3, 0.3)
        actor[i] = np.cos(angle), np.sin(angle)
    scaffold = Scaffold(beta=beta, lookahead=3).check()
    choice = scaffold_step(envs, actor, PLANNER, scaffold)
    for i, env in enumerate(envs):
        a_p = PLANNER.action(env.sensed)
        s_r = predicted_return(env.sensed, actor[i], PLANNER, env.boundary, env.reward_params, 3, 10.0)
        s_p = predicted_return(env.sensed, a_p, PLANNER, env.boundary, env.reward_params, 3, 10.0)
        assert choice.takeover[i] == (percentage_difference(s_r, s_p, scaffold.epsilon) < -beta)
        np.testing.assert_array_equal(choice.executed[i], a_p if choice.takeover[i] else actor[i])
        assert choice.r_r[i] == predict_reward(env.sensed, actor[i], env.boundary, env.reward_params)
        assert choice.r_p[i] == predict_reward(env.sensed, a_p, env.boundary, env.reward_params)
    assert 0 < choice.takeover.sum() < len(envs)


@pytest.mark.parametrize("fields, message", [
    ({"lookahead": 0}, r"lookahead=0: must be an integer in \[1, 100\]"),
    ({"lookahead": 101}, r"lookahead=101: must be an integer in \[1, 100\]"),
    ({"lookahead_capture_cost": -1.0}, r"lookahead_capture_cost=-1.0: must be a finite number in \[0"),
    ({"lookahead": 3, "comparator": "critic"}, "lookahead=3: a lookahead scores actions with the reward estimator"),
])
def test_a_bad_lookahead_is_refused_by_name(fields, message):
    with pytest.raises(ParameterError, match=message):
        Scaffold(**fields).check()
