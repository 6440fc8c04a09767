"""A resumed run is the run it was: a checkpoint holds every array, state dict and generator the learner uses, a run
resumed from one (in a fresh process) ends where the uninterrupted run ends, bit for bit, and so does a distillation
resumed after its last completed round. Every draw comes from the run's own generators."""

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from cep.agents.sr2l import SR2L
from cep.runs.checkpoints import fingerprint, latest_checkpoint, load_model, save_checkpoint
from cep.runs.distil import completed_rounds
from cep.runs.records import read_rows
from cep.runs.train import DISTIL_DIR, build_model, make_vec_env, train

#: imitation, counterfactuals and a cell drawn per episode: every buffer and generator a run can have
FULL = ("agent.scaffold.counterfactuals=2", "agent.scaffold.imitate_on=every_step", "train.cells=table1")


def _without_times(rows):
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


def _interrupted_copy(run, target, keep_checkpoints=1):
    """``run``'s folder as a crash after its ``keep_checkpoints``-th checkpoint would have left it."""
    shutil.copytree(run, target)
    for ckpt in sorted((target / "checkpoints").iterdir(), key=lambda p: int(p.name))[keep_checkpoints:]:
        shutil.rmtree(ckpt)
    for name in ("metrics.json", "model.zip", "model_before_distil.zip", "model_last.zip"):
        (target / name).unlink(missing_ok=True)
    shutil.rmtree(target / DISTIL_DIR, ignore_errors=True)
    return target


def test_a_checkpoint_holds_every_array_state_dict_and_generator_in_a_fresh_process(tmp_path, smoke):
    cfg = smoke(*FULL)
    model = build_model(cfg, make_vec_env(cfg, cfg.env_kwargs()))
    model.learn(total_timesteps=150)  # past the warm-up: the buffers, memory and optimizers all hold something
    assert model._imitation_count > 0 and model.replay_buffer.side.size() > 0 and model._n_updates > 0
    ckpt = save_checkpoint(model, tmp_path, [])
    here = fingerprint(model)
    code = ("import json, sys; from cep.agents.sr2l import SR2L; from cep.runs.checkpoints import fingerprint, "
            "load_model; print(json.dumps(fingerprint(load_model(SR2L, __import__('pathlib').Path(sys.argv[1]), "
            "None))))")
    out = subprocess.run([sys.executable, "-c", code, str(ckpt)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    there = json.loads(out.stdout.strip().splitlines()[-1])
    assert set(here) == {"policy", "actor.optimizer", "critic.optimizer", "counters", "ent_coef", "replay_buffer",
                         "replay_buffer.generator", "side_buffer", "imitation_memory", "sr2l.generators"}
    assert there == here


def test_the_random_state_is_restored_after_sb3_reseeds_on_load(tmp_path, smoke):
    import torch

    cfg = smoke()
    model = build_model(cfg, make_vec_env(cfg, cfg.env_kwargs()))
    model.learn(total_timesteps=60)
    ckpt = save_checkpoint(model, tmp_path, [])
    expected = torch.get_rng_state().clone(), model.action_space.sample()
    torch.manual_seed(123)
    loaded = load_model(SR2L, ckpt, None)
    assert torch.equal(torch.get_rng_state(), expected[0])
    np.testing.assert_array_equal(loaded.action_space.sample(), expected[1])


@pytest.mark.parametrize("extra", [FULL, ("agent=iac",)], ids=["sr2l", "iac"])
def test_a_run_resumed_from_a_mid_run_checkpoint_ends_as_the_uninterrupted_one(tmp_path, smoke, extra):
    cfg = smoke("train.episodes=6", "train.checkpoint_every=3", *extra)
    whole = train(cfg, tmp_path / "whole")
    resumed_dir = _interrupted_copy(tmp_path / "whole", tmp_path / "resumed")  # the checkpoint after 3 episodes
    assert latest_checkpoint(resumed_dir)[1]["episodes"] == 3
    resumed = train(cfg, resumed_dir)
    assert resumed["train"]["resumed"] and resumed["metrics"] == whole["metrics"]
    assert _without_times(read_rows(resumed_dir / "episodes.csv")) == \
        _without_times(read_rows(tmp_path / "whole" / "episodes.csv"))
    cls = SR2L if "agent=iac" not in extra else __import__("stable_baselines3").SAC
    last = [fingerprint(load_model(cls, latest_checkpoint(d)[0], None)) for d in (tmp_path / "whole", resumed_dir)]
    assert last[0] == last[1]


def test_a_raised_budget_continues_as_the_longer_run(tmp_path, smoke):
    train(smoke("train.episodes=2"), tmp_path / "short")
    longer = train(smoke("train.episodes=4"), tmp_path / "short")  # resumed from its final checkpoint
    whole = train(smoke("train.episodes=4"), tmp_path / "whole")
    assert longer["train"]["resumed"] and longer["metrics"] == whole["metrics"]
    assert fingerprint(SR2L.load(tmp_path / "short" / "model.zip")) ["policy"] == \
        fingerprint(SR2L.load(tmp_path / "whole" / "model.zip"))["policy"]


def test_a_distillation_resumed_after_its_last_completed_round_ends_as_the_uninterrupted_one(tmp_path, smoke):
    cfg = smoke("train.distil_rounds=3", "train.distil_episodes=3", "train.distil_epochs=2")
    whole = train(cfg, tmp_path / "whole")
    assert json.loads((tmp_path / "whole" / DISTIL_DIR / "DONE.json").read_text())["info"]["rounds"] == 3
    assert not list((tmp_path / "whole" / DISTIL_DIR).glob("round_*"))  # the labels go once it is done
    # a crash during round 2: rounds 0 and 1 sealed, model.zip not yet written
    crashed = tmp_path / "crashed"
    shutil.copytree(tmp_path / "whole", crashed)
    (crashed / "metrics.json").unlink()
    (crashed / "model.zip").unlink()
    shutil.rmtree(crashed / DISTIL_DIR)
    from cep.runs.distil import distil_deployed

    student, teacher = (SR2L.load(crashed / "model_before_distil.zip") for _ in range(2))
    partial = replace_rounds(cfg, 2)
    distil_deployed(student, teacher, partial, crashed / DISTIL_DIR)
    assert [r.index for r in completed_rounds(crashed / DISTIL_DIR)] == [0, 1]
    (crashed / DISTIL_DIR / ".round_2.partial").mkdir()  # the crash's half-written round
    resumed = train(cfg, crashed)
    assert resumed["metrics"] == whole["metrics"]
    assert resumed["train"]["distil"]["per_round"] == whole["train"]["distil"]["per_round"]
    assert fingerprint(SR2L.load(crashed / "model.zip"))["policy"] == \
        fingerprint(SR2L.load(tmp_path / "whole" / "model.zip"))["policy"]


def test_expert_iteration_resumed_after_its_first_iteration_ends_as_the_uninterrupted_one(tmp_path, smoke):
    from cep.runs.train import DISTIL_SELECTION

    cfg = smoke("train.distil_rounds=1", "train.distil_episodes=2", "train.distil_epochs=1",
                "train.distil_iterations=3", "train.select_episodes=1")
    whole = train(cfg, tmp_path / "whole")
    # a crash during iteration 2: iteration 1 distilled and validated, nothing of iteration 2 kept
    crashed = tmp_path / "crashed"
    shutil.copytree(tmp_path / "whole", crashed)
    for name in ("metrics.json", "model.zip", "model_distil_2.zip", "model_distil_3.zip"):
        (crashed / name).unlink()
    for name in (f"{DISTIL_DIR}_2", f"{DISTIL_DIR}_3"):
        shutil.rmtree(crashed / name)
    rows = (crashed / DISTIL_SELECTION / "selection.csv").read_text().splitlines()
    (crashed / DISTIL_SELECTION / "selection.csv").write_text("\n".join(rows[:2]) + "\n")  # its header, iteration 1
    resumed = train(cfg, crashed)
    assert resumed["metrics"] == whole["metrics"]
    assert resumed["train"]["distil"]["validation"] == whole["train"]["distil"]["validation"]
    for name in ("model.zip", "model_distil_2.zip", "model_distil_3.zip"):
        assert fingerprint(SR2L.load(crashed / name))["policy"] == fingerprint(SR2L.load(tmp_path / "whole" / name))[
            "policy"]


def replace_rounds(cfg, rounds):
    from dataclasses import replace

    return replace(cfg, train=replace(cfg.train, distil_rounds=rounds))


def test_a_run_stopped_during_its_final_evaluation_finishes_without_training_again(tmp_path, smoke):
    cfg = smoke("train.distil_rounds=1", "train.distil_episodes=2", "train.distil_epochs=1")
    whole = train(cfg, tmp_path / "run")
    model_bytes = (tmp_path / "run" / "model.zip").read_bytes()
    (tmp_path / "run" / "metrics.json").unlink()  # stopped before the evaluation's result was written
    again = train(cfg, tmp_path / "run")
    assert again["metrics"] == whole["metrics"] and again["train"]["distil"] == whole["train"]["distil"]
    assert (tmp_path / "run" / "model.zip").read_bytes() == model_bytes  # the distillation was not redone


def _learned(cfg, meddle=None):
    model = build_model(cfg, make_vec_env(cfg, cfg.env_kwargs()))
    if meddle is not None:
        from stable_baselines3.common.callbacks import BaseCallback

        class Meddler(BaseCallback):
            def _on_step(self):
                meddle()
                return True
        model.learn(total_timesteps=200, callback=Meddler())
    else:
        model.learn(total_timesteps=200)
    return fingerprint(model)


def test_the_same_seed_learns_the_same_model_and_the_global_numpy_state_changes_nothing(smoke):
    cfg = smoke(*FULL)
    first = _learned(cfg)
    assert _learned(cfg) == first
    draws = iter(range(10**6))
    assert _learned(cfg, meddle=lambda: np.random.seed(next(draws))) == first  # reseeded at every step
    assert _learned(cfg, meddle=lambda: np.random.random(7)) == first
    assert _learned(smoke(*FULL, "seed=1")) != first


def test_training_episode_k_starts_from_the_runs_bank_and_another_seed_plays_other_starts(smoke):
    from cep.runs.banks import training_start

    cfg = smoke()
    venv = make_vec_env(cfg, cfg.env_kwargs())
    obs = venv.reset()
    env = __import__("gymnasium").make("cep/ConfinementEscape-v1", **cfg.env_kwargs())
    np.testing.assert_array_equal(obs[0], env.reset(seed=training_start(0, 0))[0])
    assert training_start(0, 0) == 2**24 and training_start(1, 0) == 2 * 2**24 and training_start(0, 5) == 2**24 + 5
    later = make_vec_env(cfg, cfg.env_kwargs(), first_episode=7).reset()
    np.testing.assert_array_equal(later[0], env.reset(seed=training_start(0, 7))[0])


def test_evaluations_and_checkpoints_during_training_change_nothing_it_learns(tmp_path, smoke):
    plain = train(smoke("train.episodes=4", *FULL), tmp_path / "plain")
    watched = train(smoke("train.episodes=4", *FULL, "train.eval_every=1", "train.eval_episodes=3", "eval.bank=test",
                          "train.checkpoint_every=1", "train.select_every=2", "train.select_episodes=2"),
                    tmp_path / "watched")
    assert _without_times(read_rows(tmp_path / "plain" / "episodes.csv")) == \
        _without_times(read_rows(tmp_path / "watched" / "episodes.csv"))
    assert len(read_rows(tmp_path / "watched" / "evals.csv")) == 4 and plain["seed_bank"]["name"] == "tuning"
    assert watched["seed_bank"] == {"name": "test", "first_seed": 7_000_000, "episodes": 8}
    last = [fingerprint(load_model(SR2L, latest_checkpoint(tmp_path / d)[0], None)) for d in ("plain", "watched")]
    assert last[0] == last[1]
