"""Pursuers that learn (python -m cep.train_pursuers), the learned strategy, and evaders trained against a strategy."""

import json
import subprocess
import sys

import numpy as np
import pytest

from cep.runs.config import ConfigError

SMALL = ("learn.timesteps=512", "learn.n_steps=64", "learn.batch_size=64", "learn.n_epochs=1", "pursuers=4",
         "eval.episodes=4", "env.t_max=60", "learn.net_arch=[16,16]")


@pytest.fixture(scope="module")
def compose_pursuers():
    from hydra import compose, initialize_config_module

    from cep.runs.groups import CONF_PACKAGE
    from cep.runs.typed_config import register_configs, to_config

    register_configs()

    def composed(*overrides):
        with initialize_config_module(config_module=CONF_PACKAGE, version_base="1.3"):
            return to_config(compose("train_pursuers", overrides=list(overrides)))
    return composed


@pytest.fixture(scope="module")
def learned(tmp_path_factory, compose_pursuers):
    from cep.runs.train_pursuers import train_pursuers

    folder = tmp_path_factory.mktemp("pursuers") / "run"
    return folder, train_pursuers(compose_pursuers(*SMALL), folder)


def test_the_pursuers_learn_and_the_evader_is_evaluated_against_them_and_the_papers(learned):
    folder, metrics = learned
    assert (folder / "model.zip").is_file() and (folder / "config.yaml").is_file()
    assert metrics["against_learned"]["env"]["pursuit"]["_target_"] == "cep.agents.learned_pursuit.LearnedPursuit"
    assert "pursuit" not in metrics["against_paper"]["env"]
    for name in ("against_learned", "against_paper"):
        assert metrics[name]["metrics"]["episodes"] == 4 and metrics[name]["policy"] == "pfm"
        assert metrics[name]["seed_bank"]["first_seed"] == 1_000_000  # the same episodes against both
    assert metrics["train"]["timesteps"] == 512 and json.loads((folder / "metrics.json").read_text()) == metrics


def test_the_same_seed_learns_the_same_pursuers(learned, tmp_path, compose_pursuers):
    from stable_baselines3 import PPO

    from cep.runs.train_pursuers import train_pursuers

    train_pursuers(compose_pursuers(*SMALL), tmp_path / "again")
    first, again = (PPO.load(f / "model.zip").policy.state_dict() for f in (learned[0], tmp_path / "again"))
    assert all(np.array_equal(first[k].numpy(), again[k].numpy()) for k in first)


def test_the_learned_strategy_commands_each_pursuer_within_its_limit(learned, make_env):
    from cep.agents.learned_pursuit import LearnedPursuit

    env = make_env(n_pursuers=6, pursuit=LearnedPursuit(str(learned[0]))).unwrapped
    env.reset(seed=3)
    for _ in range(20):
        env.step(np.zeros(2, np.float32))
        speeds = np.hypot(*env._commanded.T)
        assert np.all(speeds <= env.pursuer_speed_range[1] * (1 + 1e-9)) and np.any(speeds > 0)
    with pytest.raises(ValueError, match="neither a run folder of cep.train_pursuers nor its model.zip"):
        LearnedPursuit("/nowhere")
    rays = LearnedPursuit(str(learned[0])).pursuer_rays
    with pytest.raises(ValueError, match=rf"^pursuer_rays={rays + 1}: the model observes {3 * rays + 3} values, "
                                         rf"which is pursuer_rays={rays} "):
        LearnedPursuit(str(learned[0]), pursuer_rays=rays + 1)  # the policy would read garbage


def test_the_learned_strategy_commands_exactly_what_ppo_predict_gives(learned, make_env, monkeypatch):
    import pickle

    from cep.agents import learned_pursuit
    from cep.agents.learned_pursuit import LearnedPursuit

    strategy = LearnedPursuit(str(learned[0]))
    seen = []
    real = learned_pursuit.pursuer_observations
    monkeypatch.setattr(learned_pursuit, "pursuer_observations", lambda *a: seen.append(real(*a)) or seen[-1])
    env = make_env(n_pursuers=6, pursuit=strategy).unwrapped
    env.reset(seed=5)
    for _ in range(30):
        env.step(np.array([1.0, 0.3], np.float32))
    assert len(seen) == 30
    for obs in seen:
        assert np.array_equal(strategy._actions(obs), strategy.policy.predict(obs, deterministic=True)[0])
    played = env.pursuit  # the env's own copy, which its reset started
    assert played._model is not None and pickle.loads(pickle.dumps(played))._model is None


@pytest.mark.parametrize("override, key", [
    ("pursuers=0", "pursuers"), ("learn.batch_size=100000", "learn.batch_size"), ("learn.gamma=2", "learn.gamma"),
    ("agent.sac.gamma=0.5", "agent.sac.gamma"), ("learn.net_arch=[0]", "learn.net_arch"),
])
def test_bad_values_are_refused_by_name(override, key, compose_pursuers):
    from cep.runs.command_line import precheck

    with pytest.raises(ConfigError) as err:
        precheck("train_pursuers", [override])
    assert err.value.name == key


def test_an_evader_trains_against_a_chosen_strategy(tmp_path, smoke):
    from cep.runs.train import train

    metrics = train(smoke("pursuit=intercept", "train.cells=table1"), tmp_path)
    assert metrics["env"]["pursuit"] == {"_target_": "cep.sim.pursuit.Intercept"} and metrics["train"]["episodes"] == 3
    from cep.runs.run_files import load_run_config

    assert load_run_config(tmp_path).pursuit == {"_target_": "cep.sim.pursuit.Intercept"}


@pytest.mark.slow
def test_the_command_trains_and_evaluates_in_the_debug_budget(tmp_path, root):
    proc = subprocess.run([sys.executable, "-m", "cep.train_pursuers", *SMALL, f"hydra.run.dir={tmp_path}"], cwd=root,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert set(metrics) >= {"against_learned", "against_paper", "train"}
    evaluated = subprocess.run([sys.executable, "-m", "cep.evaluate", "agent=planner", "pursuit=learned",
                                f"pursuit.model={tmp_path}", "pursuers=4", "eval.episodes=4", "env.t_max=60",
                                f"hydra.run.dir={tmp_path / 'eval'}"], cwd=root, capture_output=True, text=True,
                               timeout=300)
    assert evaluated.returncode == 0, evaluated.stderr[-2000:]
    result = json.loads((tmp_path / "eval" / "evaluation.json").read_text())
    assert result["metrics"] == metrics["against_learned"]["metrics"]


@pytest.fixture(scope="module")
def residual(tmp_path_factory, compose_pursuers):
    from cep.runs.train_pursuers import train_pursuers

    folder = tmp_path_factory.mktemp("residual") / "run"
    train_pursuers(compose_pursuers(*SMALL, "learn.base=intercept", "learn.log_std_init=-1"), folder)
    return folder


def test_a_zero_residual_plays_its_base_exactly_in_training_and_in_play(residual, make_env, monkeypatch):
    import cep
    from cep.agents.learned_pursuit import LearnedPursuit
    from cep.agents.planner import PotentialField

    strategy = LearnedPursuit(str(residual))
    assert strategy.base_name == "intercept" and strategy.memoryless
    monkeypatch.setattr(strategy, "_actions", lambda obs: np.zeros((len(obs), 2), np.float32))
    kwargs = dict(n_pursuers=8, t_max=80)
    played, base = make_env(**kwargs, pursuit=strategy).unwrapped, make_env(**kwargs, pursuit="intercept").unwrapped
    game = cep.parallel_env(**kwargs, pursuit="intercept", residual=True, evader=PotentialField())
    planner = PotentialField()
    for seed in (3, 4):
        for env in (played, base):
            env.reset(seed=seed)
        game.reset(seed=seed)
        while game.agents:
            game.step({agent: np.zeros(2, np.float32) for agent in game.agents})
            for env in (played, base):
                env.step(planner.action(env.sensed))
            np.testing.assert_array_equal(played.pursuer_positions, base.pursuer_positions)
            np.testing.assert_array_equal(game.env.pursuer_positions, base.pursuer_positions)
        assert game.env.t == base.t


def test_the_residual_strategy_plays_what_its_training_game_plays(residual, make_env):
    import cep
    from cep.agents.learned_pursuit import LearnedPursuit
    from cep.agents.planner import PotentialField

    strategy = LearnedPursuit(str(residual))
    kwargs = dict(n_pursuers=4, t_max=60)
    env = make_env(**kwargs, pursuit=strategy).unwrapped
    game = cep.parallel_env(**kwargs, pursuit="intercept", residual=True, evader=PotentialField())
    planner, moved = PotentialField(), 0.0
    env.reset(seed=9)
    observations, _ = game.reset(seed=9)
    while game.agents:
        batch = strategy.policy.predict(np.stack([observations[a] for a in game.agents]), deterministic=True)[0]
        moved = max(moved, float(np.abs(batch).max()))  # one batch of every pursuer, as PPO collects in training
        observations, *_ = game.step(dict(zip(game.agents, batch)))
        env.step(planner.action(env.sensed))
        np.testing.assert_array_equal(env.pursuer_positions, game.env.pursuer_positions)
    assert moved > 0  # the residual is not zero: the sum, not the base alone, is what both play


def test_a_residual_base_is_checked_by_name(residual, compose_pursuers):
    from cep.agents.learned_pursuit import LearnedPursuit
    from cep.runs.command_line import precheck

    assert compose_pursuers(*SMALL, "learn.base=guard").learn.base == "guard"
    with pytest.raises(ConfigError) as err:
        precheck("train_pursuers", ["learn.base=mixture"])
    assert err.value.name == "learn.base"
    with pytest.raises(ConfigError) as err:
        precheck("train_pursuers", ["learn.log_std_init=5"])
    assert err.value.name == "learn.log_std_init"
    with pytest.raises(ValueError, match="^base=paper: the model learned a residual on intercept"):
        LearnedPursuit(str(residual), base="paper")
    assert LearnedPursuit(str(residual / "model.zip"), base="intercept").base_name == "intercept"


def test_a_plain_policy_is_not_played_as_a_residual_and_each_env_keeps_its_own_base(learned, residual):
    import copy

    from cep.agents.learned_pursuit import LearnedPursuit

    with pytest.raises(ValueError, match="^base=intercept: the model learned velocities, not a residual"):
        LearnedPursuit(str(learned[0]), base="intercept")
    strategy = LearnedPursuit(str(residual))
    twin = copy.deepcopy(strategy)
    assert twin.base is not strategy.base and twin.zip == strategy.zip and twin.base_name == "intercept"
