import json
import subprocess
import sys

import numpy as np
import pytest

from cep.runs import evaluate as evaluate_mod
from cep.runs.config import ConfigError
from cep.runs.episodes import Episode
from cep.runs.evaluate import evaluate, summarise
from cep.runs.stats import wilson_interval
from cep.runs.train import train


def test_summary_by_hand():
    episodes = [Episode(0, 80, True, False, False, -8.0), Episode(1, 100, True, False, False, -20.0),
                Episode(2, 30, False, True, False, -9.0), Episode(3, 300, False, False, True, -30.0)]
    s = summarise(episodes)
    assert (s["escape_rate"], s["capture_rate"], s["timeout_rate"]) == (0.5, 0.25, 0.25)
    assert s["mean_escape_steps"] == 90.0
    assert s["mean_reward_per_step"] == pytest.approx(np.mean([-0.1, -0.2, -0.3, -0.1]))
    assert s["escape_rate_ci95"] == list(wilson_interval(2, 4)) and s["mean_takeover_rate"] is None
    with_planner = summarise([Episode(0, 80, True, False, False, -8.0, planner_steps=8),
                              Episode(1, 40, False, True, False, -4.0, planner_steps=20)])
    assert with_planner["mean_takeover_rate"] == pytest.approx((0.1 + 0.5) / 2)  # per episode, then averaged


def test_a_finished_cell_is_not_recomputed(tmp_path, monkeypatch, compose):
    cfg = compose("agent=planner", "eval.episodes=3", "pursuers=5", entry="evaluate")
    first = evaluate(cfg, tmp_path)
    assert first["metrics"]["episodes"] == 3 and (tmp_path / "episodes.csv").is_file()
    assert first["policy"] == "pfm" and first["metrics"]["mean_takeover_rate"] is None

    def fail(*args, **kwargs):
        raise AssertionError("a finished cell was recomputed")

    monkeypatch.setattr(evaluate_mod, "run_episodes", fail)
    again = evaluate(cfg, tmp_path)
    assert again == json.loads((tmp_path / "evaluation.json").read_text()) == json.loads(json.dumps(first))


def test_a_saved_cell_of_another_bank_or_episode_count_is_evaluated_again(tmp_path, compose, caplog):
    evaluate(compose("agent=planner", "eval.episodes=3", "pursuers=5", entry="evaluate"), tmp_path)
    more = evaluate(compose("agent=planner", "eval.episodes=4", "pursuers=5", entry="evaluate"), tmp_path)
    assert more["metrics"]["episodes"] == 4 and "holds another evaluation" in caplog.text
    test = evaluate(compose("agent=planner", "eval.episodes=4", "pursuers=5", "eval.bank=test", entry="evaluate"),
                    tmp_path)
    assert test["seed_bank"]["name"] == "test"
    assert json.loads((tmp_path / "evaluation.json").read_text())["seed_bank"]["first_seed"] == 7_000_000


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory, smoke):
    """One trained SR2L smoke run for the evaluation tests (36 rays in the heading frame)."""
    run = tmp_path_factory.mktemp("smoke") / "run"
    train(smoke("env.n_rays=36", "env.ray_frame=heading"), run)
    return run


def test_an_sr2l_run_is_evaluated_deployed_by_default_or_as_its_actor_alone(tmp_path, compose, smoke_run):
    deployed = evaluate(compose(f"model={smoke_run}", "eval.episodes=4", "pursuers=50", "ratios=v1_r1",
                                entry="evaluate"), tmp_path / "deployed")
    assert deployed["agent"] == "sr2l" and deployed["policy"] == "sr2l" and deployed["cell"]["pursuers"] == 50
    assert deployed["env"]["pursuer_max_speed"] == 15.0 and deployed["env"]["evader_sensing_radius"] == 10.0
    assert 0.0 <= deployed["metrics"]["mean_takeover_rate"] <= 1.0
    assert "planner_steps" in (tmp_path / "deployed" / "episodes.csv").read_text().splitlines()[0]
    actor = evaluate(compose(f"model={smoke_run}", "eval.episodes=4", "pursuers=50", "ratios=v1_r1",
                             "eval.policy=actor", entry="evaluate"), tmp_path / "actor")
    assert actor["policy"] == "sr2l_actor" and actor["metrics"]["mean_takeover_rate"] is None


def test_a_mislabelled_or_missing_model_is_refused(tmp_path, compose, smoke_run):
    with pytest.raises(ConfigError, match="trained as agent=sr2l"):
        evaluate(compose("agent=iac", f"model={smoke_run}", entry="evaluate"), tmp_path / "eval2")
    with pytest.raises(ConfigError, match="needs model="):
        evaluate(compose("agent=iac", entry="evaluate"), tmp_path / "eval3")
    with pytest.raises(ConfigError, match="neither a run folder holding model.zip"):
        evaluate(compose("agent=iac", f"model={tmp_path / 'nothing'}", entry="evaluate"), tmp_path / "eval4")


def test_a_run_is_evaluated_with_its_own_observation_model(tmp_path, compose, smoke_run):
    result = evaluate(compose(f"model={smoke_run}", "eval.episodes=3", "pursuers=10", entry="evaluate"),
                      tmp_path / "eval")
    assert result["env"]["n_rays"] == 36 and result["env"]["ray_frame"] == "heading"
    assert result["env"]["n_pursuers"] == 10 and result["metrics"]["episodes"] == 3


def test_a_start_region_without_room_for_pursuers_fails_at_start_up(tmp_path, compose):
    with pytest.raises(ConfigError, match="no room for pursuers"):
        evaluate(compose("agent=planner", "env.start_size=199", entry="evaluate"), tmp_path)


@pytest.mark.slow
def test_multirun_of_two_cells_on_the_cluster_launcher_and_its_resubmission(tmp_path, root):
    cmd = [sys.executable, "-m", "cep.evaluate", "-m", "sweep=table1", "agent=planner",
           "hydra/launcher=local_cluster", "pursuers=10", "ratios=v1_r1,v2_r2", "eval.episodes=4",
           f"hydra.sweep.dir={tmp_path}"]
    proc = subprocess.run(cmd, cwd=root, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    cells = sorted(p.parent.name for p in tmp_path.glob("*/evaluation.json"))
    assert cells == ["V1.0_R1.0_m10", "V2.0_R2.0_m10"]
    env = json.loads((tmp_path / "V2.0_R2.0_m10" / "evaluation.json").read_text())["env"]
    assert env["pursuer_max_speed"] == 7.5 and env["evader_sensing_radius"] == 20.0
    stamp = (tmp_path / "V1.0_R1.0_m10" / "evaluation.json").stat().st_mtime_ns
    again = subprocess.run(cmd, cwd=root, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0
    assert (tmp_path / "V1.0_R1.0_m10" / "evaluation.json").stat().st_mtime_ns == stamp  # skipped, not redone


def test_deploy_changes_only_the_test_time_scaffold_and_is_recorded(tmp_path, compose, smoke_run):
    """deploy.beta / deploy.lookahead: the same episodes as the trained model with its scaffold replaced by hand."""
    from dataclasses import replace

    from cep.agents.policies import DeployedSR2L
    from cep.agents.sr2l import SR2L
    from cep.runs.episodes import read_episodes, run_episodes, seed_bank

    cfg = compose(f"model={smoke_run}", "eval.episodes=6", "pursuers=40", "deploy.lookahead=3", "deploy.beta=10",
                  entry="evaluate")
    result = evaluate(cfg, tmp_path / "redeployed")
    assert result["deploy"] == {"beta": 10.0, "lookahead": 3}
    model = SR2L.load(smoke_run / "model.zip", device="cpu")
    assert (model.scaffold.beta, model.scaffold.lookahead) == (0.0, 2)  # the run itself is untouched
    model.scaffold = replace(model.scaffold, beta=10.0, lookahead=3)
    by_hand = run_episodes(result["env"], DeployedSR2L(model), seed_bank(cfg.eval.first_seed, 6))
    assert [(e.steps, e.total_reward, e.planner_steps) for e in read_episodes(
        tmp_path / "redeployed" / "episodes.csv")] == [(e.steps, e.total_reward, e.planner_steps) for e in by_hand]
    plain = evaluate(compose(f"model={smoke_run}", "eval.episodes=2", entry="evaluate"), tmp_path / "plain")
    assert "deploy" not in plain


@pytest.mark.parametrize("overrides, message", [
    (["eval.policy=actor", "deploy.beta=5"], r"deploy.beta=5.0: changes the scaffold of an SR2L run deployed .* "
                                              r"this policy is sr2l_actor"),
    (["deploy.lookahead=0"], r"deploy.lookahead=0: must be an integer in \[1, 100\]"),
    (["deploy.beta=101"], r"deploy.beta=101.0: must be a finite number in \[0, 100\]"),
])
def test_a_deploy_value_the_run_cannot_take_is_refused_before_any_job(overrides, message, smoke_run):
    with pytest.raises(ConfigError, match=message):
        evaluate_mod.check_command([f"model={smoke_run}", *overrides])


def test_deploy_needs_an_sr2l_run(tmp_path, compose):
    with pytest.raises(ConfigError, match="deploy.beta=5.0: changes the scaffold .* this policy is pfm"):
        evaluate(compose("agent=planner", "deploy.beta=5", entry="evaluate"), tmp_path / "pfm")


def test_a_sweep_composes_each_job_twice_not_three_times(tmp_path, monkeypatch):
    """precheck composes and checks every job, the launcher composes it to run it; the basic sweeper's own
    validation pass (a third composition of each) is skipped, and both cells are still evaluated."""
    from hydra._internal.config_loader_impl import ConfigLoaderImpl
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

    from cep.runs import evaluate as entry

    composed = []
    original = ConfigLoaderImpl.load_sweep_config

    def counting(self, master_config, sweep_overrides):
        composed.append(tuple(sweep_overrides))
        return original(self, master_config, sweep_overrides)

    monkeypatch.setattr(ConfigLoaderImpl, "load_sweep_config", counting)
    monkeypatch.setattr(BasicSweeper, "validate_batch_is_legal", BasicSweeper.validate_batch_is_legal)  # restored
    monkeypatch.setattr(sys, "argv", ["cep.evaluate", "-m", "agent=planner", "pursuers=10", "ratios=v1_r1,v2_r2",
                                      "eval.episodes=2", "hydra/launcher=basic", f"hydra.sweep.dir={tmp_path}"])
    entry.main()
    assert len(list(tmp_path.glob("*/evaluation.json"))) == 2
    assert len(composed) == 4 and len(set(composed)) == 2  # each of the two jobs twice
