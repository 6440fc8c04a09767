"""Counterfactual reflection and distilling the scaffold (cep.agents.counterfactual, Scaffold.imitate)."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

import cep
from cep.agents.counterfactual import (Estimate, SideNStepReplayBuffer, SideReplayBuffer, counterfactual_actions,
                                       counterfactual_label)
from cep.agents.sr2l import SR2L, Scaffold, ScaffoldChoice, actor_acts
from cep.runs.config import ConfigError
from cep.sim.checks import ParameterError


def test_the_counterfactual_actions_cycle_other_perturbed_uniform():
    actor, planner = np.array([0.5, -0.5], np.float32), np.array([1.0, 0.0], np.float32)
    rng = np.random.default_rng(3)
    out = counterfactual_actions(5, actor, planner, stored=actor, rng=rng, noise=0.3)
    expected_rng = np.random.default_rng(3)
    perturbed_1 = np.clip(actor + expected_rng.normal(0, 0.3, 2), -1, 1)
    uniform = expected_rng.uniform(-1, 1, 2)
    perturbed_2 = np.clip(actor + expected_rng.normal(0, 0.3, 2), -1, 1)
    np.testing.assert_allclose(out, np.array([planner, perturbed_1, uniform, planner, perturbed_2]), rtol=1e-6)
    # the main buffer gets the planner's action (store_action=executed on a take-over): the actor's is the other
    out = counterfactual_actions(1, actor, planner, stored=planner, rng=rng, noise=0.3)
    np.testing.assert_array_equal(out, [actor])
    assert counterfactual_actions(0, actor, planner, actor, rng, 0.3).shape == (0, 2)


@pytest.mark.parametrize("estimate, terminal, expected", [
    (Estimate(-0.2, False, False), False, (-0.2, False)),
    (Estimate(-0.2, False, True), False, (-0.2, True)),
    (Estimate(5.0, True, False), True, (5.0, True)),
])
def test_estimate_labels_are_the_estimates(estimate, terminal, expected):
    assert counterfactual_label("estimate", estimate, -0.1, -0.05, terminal, capture_penalty=7.0) == expected


def test_env_labels_correct_the_executed_transition_or_end_it():
    label = counterfactual_label
    # not predicted to end: the executed step's reward corrected by the estimators' difference
    assert label("env", Estimate(-0.3, False, False), -0.1, -0.12, False, 7.0) == pytest.approx((-0.32, False))
    # a predicted capture ends the episode and carries the training capture penalty
    assert label("env", Estimate(-0.3, False, True), -0.1, -0.12, False, 7.0) == (pytest.approx(-7.3), True)
    assert label("env", Estimate(0.0, True, False), -0.1, -0.12, True, 7.0) == (0.0, True)
    # the executed step ended the episode, this action would not have: nothing true to say
    assert label("env", Estimate(-0.3, False, False), -0.1, -0.12, True, 7.0) is None


def side_buffer(cls, **kwargs):
    obs_space = spaces.Box(-1, 1, (3,), np.float32)
    act_space = spaces.Box(-1, 1, (2,), np.float32)
    buf = cls(500, obs_space, act_space, device="cpu", n_envs=1, side_size=500, side_gamma=0.9, **kwargs)
    for i in range(300):  # main transitions: reward 0; side: reward 1
        buf.add(np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 2)), np.zeros(1), np.zeros(1),
                [{"TimeLimit.truncated": False}])
    for i in range(100):
        buf.add_side(np.ones(3), np.ones(3), np.ones(2), 1.0, i % 2 == 0, timeout=False)
    return buf


def test_the_side_buffer_is_sampled_in_proportion_to_its_share():
    np.random.seed(0)
    buf = side_buffer(SideReplayBuffer)
    batch = buf.sample(4000)
    share = float(batch.rewards.mean())  # the side rows are the reward-1 rows
    assert abs(share - 0.25) < 4 * np.sqrt(0.25 * 0.75 / 4000)
    side = batch.rewards[:, 0] == 1
    assert th.all(batch.observations[side] == 1) and th.all(batch.observations[~side] == 0)
    assert batch.discounts is None  # one-step main buffer: SAC's gamma for every row
    assert set(batch.dones[side, 0].tolist()) == {0.0, 1.0}


def test_with_an_n_step_main_buffer_the_side_rows_are_one_step():
    np.random.seed(1)
    batch = side_buffer(SideNStepReplayBuffer, n_steps=3, gamma=0.9).sample(1000)
    side = batch.rewards[:, 0] == 1
    assert side.any() and (~side).any()
    np.testing.assert_allclose(batch.discounts[side].numpy(), 0.9, rtol=1e-6)
    main = np.round(batch.discounts[~side].numpy()[:, 0].astype(np.float64), 4)
    # no episode ends in the main buffer: n-step discounts, shorter only at the newest rows (no future yet)
    assert set(main.tolist()) <= {0.729, 0.81, 0.9} and np.mean(main == 0.729) > 0.95


def small_sr2l(scaffold: Scaffold, pursuers: int = 10, cls=SR2L, **kwargs):
    venv = DummyVecEnv([lambda: Monitor(gym.make(cep.ENV_ID, n_pursuers=pursuers, t_max=60))])
    venv.seed(0)
    settings = dict(learning_starts=50, batch_size=32, buffer_size=2000, policy_kwargs={"net_arch": [16]}, seed=0)
    return cls("MlpPolicy", venv, scaffold=scaffold, **{**settings, **kwargs})


def test_sr2l_stores_k_counterfactuals_per_step_labelled_by_the_estimator():
    seen = []

    class Recording(SR2L):
        def _store_counterfactuals(self, replay_buffer, new_obs, reward, dones, infos):
            seen.extend(e.reward for _, estimates, _, _ in self._pending for e in estimates)
            super()._store_counterfactuals(replay_buffer, new_obs, reward, dones, infos)

    model = small_sr2l(Scaffold(counterfactuals=3), cls=Recording)
    model.learn(total_timesteps=200)
    side = model.replay_buffer.side
    assert side.size() == 3 * 200 == model.counterfactuals_stored == len(seen)
    np.testing.assert_allclose(side.rewards[:600, 0], np.asarray(seen, np.float32))
    assert model.replay_buffer.size() == 200  # the executed transitions are untouched
    assert model.counterfactual_seconds > 0


def test_the_first_counterfactual_is_the_action_the_main_buffer_does_not_get():
    planner_actions = []

    class Recording(SR2L):
        def _prepare_counterfactuals(self, actor_action, choice):
            planner_actions.append(choice.planner_action[0].copy())
            super()._prepare_counterfactuals(actor_action, choice)

    model = small_sr2l(Scaffold(counterfactuals=1), cls=Recording)  # store_action=actor: the planner's is the other
    model.learn(total_timesteps=150)
    stats = model.pop_scaffold_stats()
    assert 0 < stats["takeover_rate"] < 1  # both cases occur
    np.testing.assert_allclose(model.replay_buffer.side.actions[:150, 0],
                               model.policy.scale_action(np.array(planner_actions)), atol=1e-6)


def test_counterfactuals_are_reproducible_with_the_seed():
    runs = []
    for _ in range(2):  # built and trained one after the other: SB3 seeds the global generators at construction
        runs.append(small_sr2l(Scaffold(counterfactuals=2)))
        runs[-1].learn(total_timesteps=120)
    np.testing.assert_array_equal(runs[0].replay_buffer.side.actions, runs[1].replay_buffer.side.actions)
    np.testing.assert_array_equal(runs[0].replay_buffer.side.rewards, runs[1].replay_buffer.side.rewards)


def test_without_counterfactuals_the_buffer_is_sb3s_own_sampling_with_the_runs_generator():
    from stable_baselines3.common.buffers import ReplayBuffer

    model = small_sr2l(Scaffold())
    assert type(model.replay_buffer).__name__ == "SeededReplayBuffer"
    assert type(model.replay_buffer).__mro__[2] is ReplayBuffer and not hasattr(model.replay_buffer, "side")


def test_imitation_remembers_every_takeover_and_pulls_the_actor_towards_the_planner():
    model = small_sr2l(Scaffold(imitate=1.0), learning_starts=10_000, learning_rate=3e-3)  # no SAC update
    model.learn(total_timesteps=300)
    stats = model.pop_scaffold_stats()
    n = model._imitation_count
    assert n == round(stats["takeover_rate"] * stats["consulted_steps"]) > 100
    obs = th.as_tensor(model._imitation_obs[:n])
    target = th.as_tensor(model.policy.scale_action(model._imitation_actions[:n]))

    def distance():
        with th.no_grad():
            return float(((model.actor(obs, deterministic=True) - target) ** 2).sum(dim=1).mean())

    before = distance()
    losses = [model.imitation_step(64) for _ in range(500)]
    assert distance() < 0.3 * before and np.mean(losses[-30:]) < 0.3 * np.mean(losses[:30])


def test_actor_acts_swaps_only_the_chosen_envs():
    choice = ScaffoldChoice(executed=np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]),
                            takeover=np.array([True, True, False]), r_r=np.array([-0.3, -0.2, -0.1]),
                            r_p=np.array([-0.1, -0.1, -0.2]), d_f=np.array([-200.0, -100.0, 50.0]),
                            planner_action=np.array([[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]]))
    actor = np.array([[0.1, 0.2], [0.3, 0.4], [-1.0, 0.0]])
    out = actor_acts(choice, actor, alone=np.array([True, False, True]))
    np.testing.assert_array_equal(out.executed, [[0.1, 0.2], [0.0, 1.0], [-1.0, 0.0]])
    np.testing.assert_array_equal(out.takeover, [False, True, False])
    for field in ("r_r", "r_p", "d_f", "planner_action"):
        np.testing.assert_array_equal(getattr(out, field), getattr(choice, field))


@pytest.mark.parametrize("dagger", [1.0, 0.5])
def test_dagger_executes_the_actor_yet_remembers_the_planner_where_it_would_have_taken_over(dagger):
    steps = []

    class Recording(SR2L):
        def choose(self, actor_action):
            steps.append([actor_action.copy()])
            return super().choose(actor_action)

        def _sample_action(self, *args, **kwargs):
            action, buffer_action = super()._sample_action(*args, **kwargs)
            steps[-1] += [action.copy(), self._labels]
            return action, buffer_action

    model = small_sr2l(Scaffold(imitate=1.0, dagger=dagger), cls=Recording, learning_starts=10_000)
    model.learn(total_timesteps=200)
    alone_rng = np.random.default_rng([0, 2])  # the model's own stream for Scaffold.dagger (seed 0)
    executed_takeovers = 0
    for actor, executed, labels in steps:
        alone = alone_rng.random(1) < dagger
        np.testing.assert_array_equal(executed, np.where(alone[:, None], actor, labels.executed))
        executed_takeovers += int((labels.takeover & ~alone).sum())
    comparator_takeovers = sum(int(labels.takeover.sum()) for _, _, labels in steps)
    assert model._imitation_count == comparator_takeovers > 50  # every comparator take-over is remembered
    assert model.pop_scaffold_stats()["takeover_rate"] * len(steps) == pytest.approx(executed_takeovers)
    if dagger == 1.0:
        assert executed_takeovers == 0
    remembered = model._imitation_actions[:model._imitation_count]
    np.testing.assert_array_equal(remembered, np.concatenate([labels.planner_action[labels.takeover]
                                                              for _, _, labels in steps]))


def test_imitation_on_every_step_remembers_the_comparators_choice_for_each_env_and_step():
    steps = []

    class Recording(SR2L):
        def _sample_action(self, *args, **kwargs):
            obs = self._last_obs.copy()
            action, buffer_action = super()._sample_action(*args, **kwargs)
            steps.append((obs, self._labels))
            return action, buffer_action

    model = small_sr2l(Scaffold(imitate=1.0, imitate_on="every_step"), cls=Recording, learning_starts=10_000)
    model.learn(total_timesteps=200)
    assert model._imitation_count == 200 == len(steps)
    takeovers = np.concatenate([labels.takeover for _, labels in steps])
    assert 0 < takeovers.mean() < 1  # both the planner's and the actor's actions are copied
    targets = np.concatenate([labels.executed for _, labels in steps])
    np.testing.assert_array_equal(model._imitation_actions[:200], targets)
    np.testing.assert_array_equal(targets[takeovers],
                                  np.concatenate([labels.planner_action[labels.takeover] for _, labels in steps]))
    np.testing.assert_array_equal(model._imitation_obs[:200], np.concatenate([obs for obs, _ in steps]))


def test_without_imitation_nothing_is_remembered():
    model = small_sr2l(Scaffold(imitate=0.0))
    model.learn(total_timesteps=100)
    assert model._imitation_count == 0 and model._imitation_obs.shape[0] == 1


@pytest.mark.parametrize("field, value, message", [
    ("counterfactuals", -1, r"counterfactuals=-1: must be an integer in \[0, 32\]"),
    ("counterfactuals", 2.5, r"counterfactuals=2.5: must be an integer"),
    ("counterfactual_noise", 0.0, r"counterfactual_noise=0.0: must be a finite number in \(0, 2\]"),
    ("imitate", -1.0, r"imitate=-1.0: must be a finite number in \[0, 100\]"),
    ("dagger", 1.5, r"dagger=1.5: must be a finite number in \[0, 1\]"),
    ("imitate_on", "all", r"imitate_on='all': must be one of takeovers, every_step"),
])
def test_bad_counterfactual_and_imitation_settings_are_refused_by_name(field, value, message):
    with pytest.raises(ParameterError, match=message):
        Scaffold(**{field: value}).check()


def test_imitation_target_without_imitation_is_refused():
    with pytest.raises(ParameterError,
                       match=r"imitate_on=.every_step.: chooses what the distillation copies: it needs imitate > 0"):
        Scaffold(imitate=0.0, imitate_on="every_step").check()


def test_dagger_without_imitation_is_refused():
    # the actor would just act alone on some steps, and the labels it exists for would go nowhere
    with pytest.raises(ParameterError,
                       match=r"dagger=0.5: labels take-overs for the distillation: it needs imitate > 0"):
        Scaffold(imitate=0.0, dagger=0.5).check()


def test_the_config_names_the_key_and_refuses_it_for_iac(compose):
    with pytest.raises(ConfigError, match=r"agent.scaffold.counterfactuals=40"):
        compose("agent.scaffold.counterfactuals=40").check()
    # the default imitate = 1 is SR2L's; any other value with IAC would be ignored, so it is refused
    with pytest.raises(ConfigError, match=r"agent.scaffold.imitate=2.0: SR2L's scaffold; agent=iac has none"):
        compose("agent=iac", "agent.scaffold.imitate=2.0").check()
    with pytest.raises(ConfigError, match=r"agent.scaffold.dagger=0.5: SR2L's scaffold; agent=iac has none"):
        compose("agent=iac", "agent.scaffold.dagger=0.5").check()
    with pytest.raises(ConfigError, match=r"agent.scaffold.dagger=0.5: labels take-overs .* needs imitate > 0"):
        compose("agent.scaffold.dagger=0.5", "agent.scaffold.imitate=0").check()
    assert compose("agent.scaffold.dagger=0.5").check().agent.scaffold.dagger == 0.5
