"""Checkpoints are complete sets or absent: a damaged newest one falls back to the one before, else a refusal."""

import json
import shutil

import pytest

from cep.runs.checkpoints import (CHECKPOINT_DIR, FILES, IMITATION_MEMORY, MANIFEST, RANDOM_STATE, has_checkpoint,
                                  latest_checkpoint, verify)
from cep.runs.config import ConfigError
from cep.runs.records import read_rows
from cep.runs.train import train


@pytest.fixture(scope="module")
def run(tmp_path_factory, smoke):
    """A smoke run with a checkpoint after every episode (3 episodes; the last two checkpoints are kept)."""
    folder = tmp_path_factory.mktemp("ckpt") / "run"
    train(smoke("train.episodes=3", "train.checkpoint_every=1", "train.eval_every=1", "train.eval_episodes=2"),
          folder)
    return folder


@pytest.fixture
def copy(run, tmp_path):
    target = tmp_path / "run"
    shutil.copytree(run, target)
    return target


def checkpoints(folder):
    return sorted((p for p in (folder / CHECKPOINT_DIR).iterdir() if p.name.isdigit()), key=lambda p: int(p.name))


def test_the_last_two_checkpoints_are_kept_each_a_complete_verified_set(run):
    older, newest = checkpoints(run)
    for ckpt, episodes in ((older, 2), (newest, 3)):
        manifest = json.loads((ckpt / MANIFEST).read_text())
        assert set(manifest["files"]) == {*FILES, RANDOM_STATE, IMITATION_MEMORY} and manifest["episodes"] == episodes
        assert all(entry["bytes"] == (ckpt / name).stat().st_size for name, entry in manifest["files"].items())
        assert verify(ckpt)["episodes"] == episodes
        assert len(read_rows(ckpt / "evals.csv")) == episodes  # an evaluation after every episode
    assert latest_checkpoint(run)[0] == newest
    assert not list((run / CHECKPOINT_DIR).glob(".*"))  # no partial writes left behind


@pytest.mark.parametrize("damage", ["truncate", "empty"])
@pytest.mark.parametrize("name", [*FILES, MANIFEST])
def test_a_damaged_file_of_the_newest_checkpoint_falls_back_to_the_one_before(copy, name, damage):
    older, newest = checkpoints(copy)
    path = newest / name
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2] if damage == "truncate" else b"")
    ckpt, state = latest_checkpoint(copy)
    assert ckpt == older and state["episodes"] == 2


@pytest.mark.parametrize("name", FILES)
def test_with_both_damaged_resume_is_refused_with_each_reason(copy, name):
    for ckpt in checkpoints(copy):
        (ckpt / name).write_bytes(b"")
    with pytest.raises(ConfigError) as err:
        latest_checkpoint(copy)
    message = str(err.value)
    assert err.value.name == "resume" and "no complete checkpoint" in message and message.count(name) >= 2
    with pytest.raises(ConfigError, match="no complete checkpoint"):
        train(_smoke_cfg(copy), copy)  # a sweep's resubmission refuses too, rather than restart silently


def _smoke_cfg(folder):
    from cep.runs.run_files import load_run_config
    from dataclasses import replace

    cfg = load_run_config(folder)
    return replace(cfg, train=replace(cfg.train, episodes=5))


def test_an_interrupted_write_is_ignored(copy):
    older, newest = checkpoints(copy)
    partial = copy / CHECKPOINT_DIR / "99999"  # renamed into place without its manifest: not a checkpoint
    shutil.copytree(newest, partial)
    (partial / MANIFEST).unlink()
    (copy / CHECKPOINT_DIR / ".100000.partial").mkdir()  # a write still in its temporary folder
    assert latest_checkpoint(copy)[0] == newest


def test_a_folder_with_only_a_partial_write_has_no_checkpoint(tmp_path):
    (tmp_path / CHECKPOINT_DIR / ".5.partial").mkdir(parents=True)
    assert not has_checkpoint(tmp_path)


def test_a_checkpoint_of_an_older_cep_without_manifest_is_refused(tmp_path):
    (tmp_path / CHECKPOINT_DIR).mkdir()
    (tmp_path / CHECKPOINT_DIR / "state.json").write_text('{"episodes": 2, "num_timesteps": 100}')
    assert has_checkpoint(tmp_path)
    with pytest.raises(ConfigError, match="no MANIFEST.json"):
        latest_checkpoint(tmp_path)


def test_resume_from_the_checkpoint_before_a_damaged_one_continues_from_there(copy, smoke):
    older, newest = checkpoints(copy)
    older_steps = json.loads((older / "state.json").read_text())["num_timesteps"]
    (newest / "replay_buffer.pkl").write_bytes(b"")
    (copy / "episodes.csv").write_text("episode,steps\n1,")  # the run's own table is not what resume reads
    (copy / "metrics.json").unlink()
    done = train(smoke("train.episodes=4", "train.checkpoint_every=1", "train.eval_every=1",
                       "train.eval_episodes=2"), copy)
    rows = read_rows(copy / "episodes.csv")
    assert [r["episode"] for r in rows] == [1, 2, 3, 4] and done["train"]["episodes"] == 4
    assert rows[1]["num_timesteps"] == older_steps
    assert done["train"]["resumed"] and len(done["train"]["segments_wall_s"]) == 2
    assert [int(c.name) for c in checkpoints(copy)][-1] == done["train"]["num_timesteps"]


def test_a_truncated_table_reads_without_a_type_error(tmp_path):
    path = tmp_path / "episodes.csv"
    path.write_text("episode,steps,reward\n1,10,-1.5\n2,")
    assert read_rows(path) == [{"episode": 1, "steps": 10, "reward": -1.5}, {"episode": 2}]


def test_init_from_starts_a_run_from_a_trained_models_networks_not_its_buffer(run, smoke):
    import torch

    from cep.agents.policies import load_policy
    from cep.runs.train import build_model, make_vec_env

    cfg = smoke("agent=iac", f"train.init_from={run}")
    model = build_model(cfg, make_vec_env(cfg, cfg.env_kwargs()))
    saved = load_policy(run).model  # the SR2L run's final model: its actor and critics start the IAC run
    for name in ("actor", "critic", "critic_target"):
        ours, theirs = getattr(model, name).state_dict(), getattr(saved, name).state_dict()
        assert all(torch.equal(ours[k], theirs[k]) for k in theirs)
    assert torch.equal(model.log_ent_coef, saved.log_ent_coef) and model.replay_buffer.size() == 0
    fresh = build_model(smoke("agent=iac"), make_vec_env(cfg, cfg.env_kwargs()))
    assert not torch.equal(fresh.actor.mu.weight, model.actor.mu.weight)


def test_init_from_refuses_a_missing_model_and_other_nets(run, smoke, tmp_path):
    from cep.runs.train import build_model, make_vec_env

    cfg = smoke("agent=iac", f"train.init_from={tmp_path}")
    with pytest.raises(ConfigError, match=r"train\.init_from=.*neither a run folder holding model\.zip"):
        build_model(cfg, make_vec_env(cfg, cfg.env_kwargs()))
    cfg = smoke("agent=iac", f"train.init_from={run}", "agent.sac.net_arch=[4]")
    nets = r"train\.init_from=.*has nets \[16, 16\], this run agent\.sac\.net_arch=\[4\]"
    with pytest.raises(ConfigError, match=nets):
        build_model(cfg, make_vec_env(cfg, cfg.env_kwargs()))
