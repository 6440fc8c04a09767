import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import SAC
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

import cep
from cep.agents.planner import PotentialField
from cep.agents.policies import (ActorPolicy, DeployedSR2L, PlannerPolicy, deterministic_actions, load_policy,
                                 model_path, saved_agent, trained_policy)
from cep.agents.sr2l import SR2L, Scaffold, percentage_difference
from cep.sim.reward import predict_reward


def venv():
    return DummyVecEnv([lambda: Monitor(gym.make(cep.ENV_ID, n_pursuers=0))])


def test_deployed_sr2l_executes_the_planner_exactly_where_d_f_is_below_minus_beta(make_env, still_pursuer,
                                                                                  fixed_actor):
    FixedActor = fixed_actor([-1.0, 0.0])
    # three evaders 50 m west of the east wall; the actor always flees west (regret 3 t_f), the planner
    # heads east. Env 0: no pursuer, the planner is far better -> planner. Env 1: a pursuer 5 m east
    # makes fleeing west good. Env 2: the same pursuer 12 m east, a case near the threshold.
    envs = [make_env(n_pursuers=0).unwrapped for _ in range(3)]
    setups = [[], [still_pursuer(55.0, 0.0, np.pi, 10.0)], [still_pursuer(62.0, 0.0, np.pi, 10.0)]]
    obs = np.stack([env.reset(seed=0, options={"evader": [50.0, 0.0], "pursuers": p})[0]
                    for env, p in zip(envs, setups)])
    for beta in (0.0, 10.0, 100.0):
        model = FixedActor("MlpPolicy", venv(), scaffold=Scaffold(lookahead=1, beta=beta),  # the paper's comparator
                           policy_kwargs={"net_arch": [8]})
        actions, planner_acted = DeployedSR2L(model).act(obs, envs)
        expected = []
        for env in envs:
            a_p = PotentialField().action(env.sensed)
            r_r = predict_reward(env.sensed, FixedActor.actor_action, env.boundary, env.reward_params)
            r_p = predict_reward(env.sensed, a_p, env.boundary, env.reward_params)
            takes_over = percentage_difference(r_r, r_p, 1e-6) < -beta
            expected.append(takes_over)
            np.testing.assert_array_equal(actions[len(expected) - 1], a_p if takes_over else FixedActor.actor_action)
        assert planner_acted.tolist() == expected
        if beta == 10.0:
            assert expected[0] and not expected[1]  # both branches are exercised
    # the hand-computed case of env 0: r_r = -3 t_f(1), r_p = 0 -> D_f = -3 t_f / 1e-6 * 100, far below -100
    assert planner_acted[0]


def test_the_planner_and_an_actor_alone_never_report_a_planner_choice(make_env, fixed_actor):
    env = make_env(n_pursuers=0).unwrapped
    obs, _ = env.reset(seed=0, options={"evader": [50.0, 0.0]})
    actions, acted = PlannerPolicy(PotentialField()).act(obs[None], [env])
    np.testing.assert_allclose(actions, [[1.0, 0.0]], atol=1e-7)
    assert acted is None
    model = fixed_actor([-1.0, 0.0])("MlpPolicy", venv(), policy_kwargs={"net_arch": [8]})
    actions, acted = trained_policy(model, "actor").act(obs[None], [env])
    np.testing.assert_array_equal(actions, [[-1.0, 0.0]])
    assert acted is None


@pytest.mark.parametrize("algorithm", [SR2L, SAC])
def test_the_lean_deterministic_actions_equal_sb3_predict_bit_for_bit(algorithm):
    model = algorithm("MlpPolicy", venv(), policy_kwargs={"net_arch": [32, 32]}, seed=3)
    obs = np.random.default_rng(0).uniform(-2, 2, (64,) + model.observation_space.shape)
    for batch in (obs[:4], obs.astype(np.float32)):  # float64 and float32 observations, batches of 4 rows or more
        expected = model.predict(batch, deterministic=True)[0]
        np.testing.assert_array_equal(deterministic_actions(model, batch), expected)
    assert np.abs(expected).max() < 1 and len(np.unique(expected)) > 100  # real, unsaturated actions compared


@pytest.fixture
def one_torch_thread():
    """One torch thread, as every run and evaluation uses by default (``torch_threads``)."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.mark.parametrize("net_arch", [[256, 256], [64, 64], [16]])
def test_each_rows_action_is_the_same_in_a_batch_of_any_size(net_arch, one_torch_thread):
    model = SR2L("MlpPolicy", venv(), policy_kwargs={"net_arch": net_arch}, seed=3)
    rng = np.random.default_rng(1)
    obs = rng.uniform(0, 1, (128,) + model.observation_space.shape).astype(np.float32)
    whole = deterministic_actions(model, obs)
    for size in (1, 2, 3, 4, 5, 17, 64, 127):
        rows = rng.choice(len(obs), size, replace=False)
        np.testing.assert_array_equal(deterministic_actions(model, obs[rows]), whole[rows])
    # unpadded, torch's products for 1-3 rows round differently from those for more (the default nets here): what the
    # padding removes
    import torch

    with torch.no_grad():
        one = model.policy.actor(torch.as_tensor(obs[:1]), deterministic=True).numpy()
        many = model.policy.actor(torch.as_tensor(obs[:8]), deterministic=True).numpy()[:1]
    assert net_arch != [256, 256] or not np.array_equal(one, many)


def test_the_lean_deterministic_actions_honour_a_models_own_predict(fixed_actor):
    model = fixed_actor([0.25, -0.5])("MlpPolicy", venv(), policy_kwargs={"net_arch": [8]})
    np.testing.assert_array_equal(deterministic_actions(model, np.zeros((3,) + model.observation_space.shape)),
                                  [[0.25, -0.5]] * 3)


def test_trained_policy_labels_and_a_completed_fade(tmp_path):
    sr2l = SR2L("MlpPolicy", venv(), policy_kwargs={"net_arch": [8]})
    assert isinstance(trained_policy(sr2l), DeployedSR2L) and trained_policy(sr2l).label == "sr2l"
    assert trained_policy(sr2l, "actor").label == "sr2l_actor"
    faded = SR2L("MlpPolicy", venv(), scaffold=Scaffold(fade_steps=10), policy_kwargs={"net_arch": [8]})
    faded.num_timesteps = 10  # the scaffold was gone at the end of training: deployed is the actor alone
    policy = trained_policy(faded)
    assert isinstance(policy, ActorPolicy) and policy.label == "sr2l"
    iac = SAC("MlpPolicy", venv(), policy_kwargs={"net_arch": [8]})
    assert trained_policy(iac).label == "iac" and trained_policy(iac, "actor").label == "iac"
    with pytest.raises(ValueError, match="mode='both'"):
        trained_policy(sr2l, "both")


def test_the_saved_agent_is_read_again_when_the_zip_is_replaced(tmp_path):
    SR2L("MlpPolicy", venv(), policy_kwargs={"net_arch": [8]}).save(tmp_path / "model.zip")
    assert saved_agent(tmp_path / "model.zip") == "sr2l"
    SAC("MlpPolicy", venv(), policy_kwargs={"net_arch": [8]}).save(tmp_path / "model.zip")
    assert saved_agent(tmp_path / "model.zip") == "iac"


def test_load_policy_from_a_run_folder_or_a_zip(tmp_path):
    (tmp_path / "run").mkdir()
    SR2L("MlpPolicy", venv(), scaffold=Scaffold(beta=20.0), policy_kwargs={"net_arch": [8]}).save(
        tmp_path / "run" / "model.zip")
    SAC("MlpPolicy", venv(), policy_kwargs={"net_arch": [8]}).save(tmp_path / "iac.zip")
    deployed = load_policy(tmp_path / "run")
    assert isinstance(deployed, DeployedSR2L) and deployed.model.scaffold.beta == 20.0
    assert load_policy(tmp_path / "run" / "model.zip", "actor").label == "sr2l_actor"
    assert load_policy(tmp_path / "iac.zip").label == "iac"
    assert model_path(tmp_path / "run") == tmp_path / "run" / "model.zip"
    for missing in (tmp_path / "nowhere", tmp_path, tmp_path / "run" / "config.yaml"):
        with pytest.raises(FileNotFoundError, match="neither a run folder holding model.zip nor a model .zip"):
            model_path(missing)
