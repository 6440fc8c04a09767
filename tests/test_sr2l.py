import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

import cep
from cep.agents.planner import PotentialField
from cep.agents.sr2l import SR2L, Scaffold, percentage_difference, planner_takes_over, scaffold_reward
from cep.sim.checks import ParameterError
from cep.sim.reward import predict_reward

T_F1 = (1 - 1 / 300) / 2


def test_percentage_difference_and_the_beta_test():
    d_f = percentage_difference(np.array([-0.19, -0.105, -0.1, -0.05]), np.array([-0.1] * 4), 1e-12)
    np.testing.assert_allclose(d_f, [-90.0, -5.0, 0.0, 50.0])
    np.testing.assert_array_equal(planner_takes_over(d_f, beta=10), [True, False, False, False])
    np.testing.assert_array_equal(planner_takes_over(d_f, beta=0), [True, True, False, False])
    np.testing.assert_array_equal(planner_takes_over(d_f, beta=100), [False, False, False, False])


def test_scaffold_reward_penalised_and_true():
    r_r, r_p, env_r = np.array([-0.2, -0.2]), np.array([-0.1, -0.1]), np.array([-0.09, -0.3])
    takeover = np.array([True, False])
    np.testing.assert_allclose(scaffold_reward(r_r, r_p, takeover, env_r, "penalised"), [-0.3, -0.2])
    np.testing.assert_allclose(scaffold_reward(r_r, r_p, takeover, env_r, "actual"), [-0.09, -0.2])


def empty_venv():
    """One env without pursuers, as SR2L trains on it."""
    return DummyVecEnv([lambda: Monitor(gym.make(cep.ENV_ID, n_pursuers=0))])


def one_step(fixed_actor, scaffold: Scaffold, actor_action, evader=(50.0, 0.0)):
    """One SR2L training step from a known start: the evader 50 m from the east wall, no pursuers."""
    venv = empty_venv()
    venv.set_options({"evader": list(evader)})
    venv.seed(0)
    model = fixed_actor(actor_action)("MlpPolicy", venv, scaffold=scaffold, learning_starts=0, batch_size=1,
                                      buffer_size=10, gradient_steps=0, policy_kwargs={"net_arch": [8]}, seed=0)
    model.learn(total_timesteps=1)
    buf = model.replay_buffer
    return buf.actions[0, 0], float(buf.rewards[0, 0]), model


def test_a_worse_actor_is_replaced_by_the_planner_and_the_penalised_reward_stored(fixed_actor):
    # actor: flee west (r_r = -3 T_F1); planner: straight east to the wall (r_p = 0) -> D_f << -beta
    action, reward, model = one_step(fixed_actor, Scaffold(lookahead=1, beta=10, store_action="executed"), [-1.0, 0.0])
    np.testing.assert_allclose(action, [1.0, 0.0], atol=1e-6)  # the executed planner action
    r_r, r_p = -3 * T_F1, 0.0
    assert reward == pytest.approx(r_r - abs(r_p - r_r), abs=1e-6)
    stats = model.pop_scaffold_stats()
    assert stats["takeover_rate"] == 1.0 and stats["consulted_steps"] == 1


def test_store_the_actors_action_ablation(fixed_actor):
    action, reward, _ = one_step(fixed_actor, Scaffold(lookahead=1, beta=10, store_action="actor"), [-1.0, 0.0])
    np.testing.assert_allclose(action, [-1.0, 0.0], atol=1e-6)
    assert reward == pytest.approx(-6 * T_F1, abs=1e-6)


def test_actual_reward_of_the_planner_ablation(fixed_actor):
    scaffold = Scaffold(lookahead=1, beta=10, store_action="executed", planner_reward="actual")
    action, reward, _ = one_step(fixed_actor, scaffold, [-1.0, 0.0])
    np.testing.assert_allclose(action, [1.0, 0.0], atol=1e-6)
    assert reward == pytest.approx(0.0, abs=1e-6)  # the env's reward of the planner's (best) move


def test_an_actor_as_good_as_the_planner_keeps_its_action_and_its_estimated_reward(fixed_actor):
    action, reward, model = one_step(fixed_actor, Scaffold(lookahead=1, beta=0), [1.0, 0.0])  # D_f = 0 >= -beta
    np.testing.assert_allclose(action, [1.0, 0.0], atol=1e-6)
    assert reward == pytest.approx(0.0, abs=1e-6)
    assert model.pop_scaffold_stats()["takeover_rate"] == 0.0


@pytest.mark.parametrize("beta, takeover", [(10.0, False), (0.0, True)])
def test_an_actor_slightly_worse_than_the_planner_is_kept_only_within_beta(beta, takeover, make_env, still_pursuer,
                                                                          fixed_actor):
    env = make_env(n_pursuers=0)
    inner = env.unwrapped
    options = {"evader": [50.0, 0.0], "pursuers": [still_pursuer(50.0, 9.0, 0.0, 5.0)]}
    env.reset(seed=0, options=options)
    a_p = PotentialField().action(inner.sensed).astype(np.float64)
    r_p = predict_reward(inner.sensed, a_p, inner.boundary, inner.reward_params)
    for angle in (0.05, -0.05, 0.1, -0.1, 0.2, -0.2):  # a rotation of the planner's action a little worse than it
        a_r = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]]) @ a_p
        r_r = predict_reward(inner.sensed, a_r, inner.boundary, inner.reward_params)
        d_f = percentage_difference(np.array([r_r]), np.array([r_p]), 1e-6)[0]
        if -10 < d_f < 0:
            break
    assert -10 < d_f < 0, "no slightly worse actor action found"

    venv = empty_venv()
    venv.set_options(options)
    venv.seed(0)
    model = fixed_actor(a_r)("MlpPolicy", venv, scaffold=Scaffold(lookahead=1, beta=beta, store_action="executed"),
                       learning_starts=0, batch_size=1,
                       buffer_size=10, gradient_steps=0, policy_kwargs={"net_arch": [8]}, seed=0)
    model.learn(total_timesteps=1)
    stored_action, stored_reward = model.replay_buffer.actions[0, 0], float(model.replay_buffer.rewards[0, 0])
    if takeover:
        np.testing.assert_allclose(stored_action, a_p, atol=1e-6)
        assert stored_reward == pytest.approx(r_r - abs(r_p - r_r), abs=1e-6)
    else:
        np.testing.assert_allclose(stored_action, a_r, atol=1e-6)
        assert stored_reward == pytest.approx(r_r, abs=1e-6)


def test_the_scaffold_fades_out(fixed_actor):
    _, _, model = one_step(fixed_actor, Scaffold(lookahead=1, fade_steps=5, fade="hard"), [-1.0, 0.0])
    model.num_timesteps = 4
    assert model.scaffold_active()
    model.num_timesteps = 5
    assert not model.scaffold_active()
    model.scaffold = Scaffold(lookahead=1, fade_steps=1000, fade="linear")
    model.num_timesteps = 750
    share = np.mean([model.scaffold_active() for _ in range(4000)])
    assert share == pytest.approx(0.25, abs=0.03)


def test_after_the_fade_the_actor_acts_and_the_env_reward_is_stored(fixed_actor):
    scaffold = Scaffold(lookahead=1, fade_steps=1, fade="hard", store_action="executed")
    venv = empty_venv()
    venv.set_options({"evader": [50.0, 0.0]})
    venv.seed(0)
    model = fixed_actor([-1.0, 0.0])("MlpPolicy", venv, scaffold=scaffold, learning_starts=0, batch_size=1,
                                     buffer_size=10, gradient_steps=0, policy_kwargs={"net_arch": [8]}, seed=0)
    model.learn(total_timesteps=2)
    buf = model.replay_buffer
    np.testing.assert_allclose(buf.actions[0, 0], [1.0, 0.0], atol=1e-6)  # step 1: scaffold on
    np.testing.assert_allclose(buf.actions[1, 0], [-1.0, 0.0], atol=1e-6)  # step 2: the actor alone
    # the env's reward: evader at 51.5 after the planner's step... it moved east to 51.5 then west to 50
    t_f2 = (1 - 2 / 300) / 2
    assert float(buf.rewards[1, 0]) == pytest.approx(-t_f2 * 3.0, abs=1e-6)


def test_the_critic_comparator_uses_q_values(fixed_actor):
    _, _, model = one_step(fixed_actor, Scaffold(lookahead=1, comparator="critic", beta=0), [-1.0, 0.0])
    model.env.set_options({"evader": [50.0, 0.0]})  # options hold for one reset only
    model._last_obs = model.env.reset()
    actor = np.array([[-1.0, 0.0]], dtype=np.float32)
    obs = model._last_obs
    q_actor, = model.critic_values(obs, actor)
    planner_action = np.array([[1.0, 0.0]], dtype=np.float32)  # straight at the east wall
    q_planner, = model.critic_values(obs, planner_action)
    both = model.critic_values(obs, actor, planner_action)  # one batched call gives the same values
    np.testing.assert_allclose(both[0], q_actor, rtol=1e-6)
    np.testing.assert_allclose(both[1], q_planner, rtol=1e-6)
    choice = model.choose(actor)
    assert choice.takeover[0] == (q_actor[0] < q_planner[0])
    np.testing.assert_allclose(choice.d_f, percentage_difference(q_actor, q_planner, 1e-6), rtol=1e-5)
    # the stored rewards are still the estimator's
    assert choice.r_r[0] == pytest.approx(-3 * T_F1) and choice.r_p[0] == pytest.approx(0.0, abs=1e-12)


def test_sr2l_needs_a_dummy_vec_env():
    venv = empty_venv()
    model = SR2L("MlpPolicy", venv, policy_kwargs={"net_arch": [8]})
    model.env = object()
    with pytest.raises(TypeError, match="DummyVecEnv"):
        model._inner_envs()


def test_store_both_adds_the_planners_action_with_its_estimate(fixed_actor):
    _, _, model = one_step(fixed_actor, Scaffold(lookahead=1, beta=10, store_action="both"), [-1.0, 0.0])
    buf = model.replay_buffer
    assert buf.pos == 2  # two transitions from one env step
    np.testing.assert_allclose(buf.actions[0, 0], [1.0, 0.0], atol=1e-6)  # the planner's, with r_p = 0
    assert float(buf.rewards[0, 0]) == pytest.approx(0.0, abs=1e-6)
    np.testing.assert_allclose(buf.actions[1, 0], [-1.0, 0.0], atol=1e-6)  # the actor's, penalised
    assert float(buf.rewards[1, 0]) == pytest.approx(-6 * T_F1, abs=1e-6)
    np.testing.assert_array_equal(buf.observations[0], buf.observations[1])


@pytest.mark.parametrize("field, value, message", [
    ("beta", 150.0, r"beta=150.0: must be a finite number in \[0, 100\]"),
    ("store_action", "planner", "store_action='planner': must be one of actor, executed, both"),
    ("comparator", "oracle", "comparator='oracle'"),
    ("fade_steps", 0, "fade_steps=0: must be an integer >= 1"),
    ("planner_reward", "actual", "needs store_action=executed"),
])
def test_a_bad_scaffold_is_refused_by_name(field, value, message):
    with pytest.raises(ParameterError, match=message):
        Scaffold(**{field: value}).check()
    with pytest.raises(ParameterError, match=message):
        SR2L("MlpPolicy", empty_venv(), scaffold=Scaffold(**{field: value}), policy_kwargs={"net_arch": [8]})


def test_a_saved_model_keeps_its_scaffold_and_planner(tmp_path):
    model = SR2L("MlpPolicy", empty_venv(), scaffold=Scaffold(lookahead=1, beta=33.0, comparator="critic"),
                 planner=PotentialField(k_p=2.0, k_b=3.0), policy_kwargs={"net_arch": [8]})
    model.save(tmp_path / "m.zip")
    loaded = SR2L.load(tmp_path / "m.zip")
    assert loaded.scaffold == Scaffold(lookahead=1, beta=33.0, comparator="critic")
    assert loaded.planner == PotentialField(k_p=2.0, k_b=3.0)


def test_reward_env_stores_the_executed_action_with_the_env_reward(fixed_actor):
    # the planner takes over (actor flees west, planner heads east): stored is its action with the env's reward
    action, reward, model = one_step(fixed_actor, Scaffold(lookahead=1, beta=10, store_action="executed", reward="env"),
                                     [-1.0, 0.0])
    np.testing.assert_allclose(action, [1.0, 0.0], atol=1e-6)
    assert reward == pytest.approx(0.0, abs=1e-6)  # the env's reward of heading straight at the wall


@pytest.mark.parametrize("reward", ["estimate", "env"])
def test_where_the_actor_acts_reward_env_stores_the_envs_reward_not_the_estimate(reward, make_env, still_pursuer,
                                                                               fixed_actor):
    # a pursuer 8 m east heading north turns to chase during the step, which the estimator cannot foresee
    options = {"evader": [0.0, 0.0], "pursuers": [still_pursuer(8.0, 0.0, np.pi / 2, 5.0, sensing_radius=10.0)]}
    env = make_env(n_pursuers=0)
    env.reset(seed=0, options=options)
    inner = env.unwrapped
    a = PotentialField().action(inner.sensed)  # the actor says what the planner says: D_f = 0, the actor acts
    estimate = predict_reward(inner.sensed, a, inner.boundary, inner.reward_params)
    _, env_reward, *_ = env.step(a)
    assert abs(estimate - env_reward) > 1e-3
    venv = empty_venv()
    venv.set_options(options)
    venv.seed(0)
    scaffold = Scaffold(lookahead=1, store_action="executed", reward=reward)
    model = fixed_actor(a)("MlpPolicy", venv, scaffold=scaffold, learning_starts=0, batch_size=1, buffer_size=10,
                           gradient_steps=0, policy_kwargs={"net_arch": [8]}, seed=0)
    model.learn(total_timesteps=1)
    assert not model.pop_scaffold_stats()["takeover_rate"]
    stored = float(model.replay_buffer.rewards[0, 0])
    assert stored == pytest.approx(env_reward if reward == "env" else estimate, abs=1e-6)


def test_reward_env_needs_the_executed_action():
    with pytest.raises(ParameterError, match="reward='env'.*needs store_action=executed"):
        Scaffold(lookahead=1, reward="env").check()


def test_jump_start_the_scaffold_acts_for_a_shrinking_first_part_of_each_episode(fixed_actor):
    # t_max = 4, fade_steps = 4: at env step n (also the episode's step t) the scaffold's horizon is 4 * (1 - n / 4)
    # steps, so the planner (east, to the near wall) acts at n = 0, 1 and the actor (west) at n = 2, 3
    venv = DummyVecEnv([lambda: Monitor(gym.make(cep.ENV_ID, n_pursuers=0, t_max=4))])
    venv.set_options({"evader": [50.0, 0.0]})
    venv.seed(0)
    scaffold = Scaffold(lookahead=1, fade_steps=4, fade="jump_start", store_action="executed")
    model = fixed_actor([-1.0, 0.0])("MlpPolicy", venv, scaffold=scaffold, learning_starts=0, batch_size=1,
                                     buffer_size=10, gradient_steps=0, policy_kwargs={"net_arch": [8]}, seed=0)
    model.learn(total_timesteps=4)
    np.testing.assert_allclose(model.replay_buffer.actions[:4, 0], [[1, 0], [1, 0], [-1, 0], [-1, 0]], atol=1e-6)
    assert model._imitation_count == 2  # only the take-overs within the horizon are copied
    assert not model.scaffold_active() and not model.scaffold_after_training()
