"""The run's model chosen by validation (train.select_every): the training itself unchanged, the best validated
snapshot as model.zip, the validation's seeds apart from the evaluation's, a resume that keeps the choice."""

import json

import pytest
import torch

from cep.agents.policies import load_policy
from cep.runs.checkpoints import FILES, IMITATION_MEMORY, MANIFEST, RANDOM_STATE, latest_checkpoint, verify
from cep.runs.config import ConfigError
from cep.runs.episodes import run_episodes, seed_bank
from cep.runs.evaluate import evaluate_policy
from cep.runs.records import read_rows
from cep.runs.selection import LAST_MODEL, SELECTED_MODEL, SELECTION_FILE, Selection, selection_cells
from cep.runs.train import train

SELECT = ("train.select_every=1", "train.select_episodes=3", "train.select_cells=table1_v1")


def _actor_weights(path):
    return load_policy(path, "actor").model.policy.actor.state_dict()


def _same_weights(a, b):
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def _score(path, cfg):
    """The validation's figures, played again by a saved actor on the selection's cells and seeds."""
    policy = load_policy(path, "actor")
    played = [e for kw in selection_cells(cfg) for e in run_episodes(kw, policy, seed_bank(cfg.train.select_seed, 3))]
    return (sum(e.escaped for e in played) / len(played),
            sum(e.reward_per_step for e in played) / len(played))


@pytest.fixture(scope="module")
def runs(tmp_path_factory, smoke):
    """The same smoke run (4 episodes) with and without the model selection."""
    root = tmp_path_factory.mktemp("select")
    plain = train(smoke("train.episodes=4"), root / "plain")
    chosen = train(smoke("train.episodes=4", *SELECT), root / "chosen")
    return root, plain, chosen


def test_the_selection_leaves_the_training_itself_unchanged(runs):
    root, plain, chosen = runs
    drop = ("wall_s",)
    rows = [[{k: v for k, v in r.items() if k not in drop} for r in read_rows(root / run / "episodes.csv")]
            for run in ("plain", "chosen")]
    assert rows[0] == rows[1]
    assert _same_weights(_actor_weights(root / "plain" / "model.zip"), _actor_weights(root / "chosen" / LAST_MODEL))
    assert chosen["train"]["num_timesteps"] == plain["train"]["num_timesteps"]


def test_model_zip_is_the_best_validated_snapshot_and_its_score_replays(runs, smoke):
    root, _, chosen = runs
    cfg = smoke("train.episodes=4", *SELECT)
    rows = read_rows(root / "chosen" / SELECTION_FILE)
    assert [r["episode"] for r in rows] == [1, 2, 3, 4]
    chosen_rows = read_rows(root / "chosen" / "episodes.csv")
    assert [r["num_timesteps"] for r in rows] == [r["num_timesteps"] for r in chosen_rows]
    best = max(rows, key=lambda r: (r["escape_rate"], r["mean_reward_per_step"]))
    first_best = next(r for r in rows if (r["escape_rate"], r["mean_reward_per_step"]) ==
                      (best["escape_rate"], best["mean_reward_per_step"]))
    assert [r["selected"] for r in rows] == [r is rows[0] or (r["escape_rate"], r["mean_reward_per_step"]) > max(
        (p["escape_rate"], p["mean_reward_per_step"]) for p in rows[:i]) for i, r in enumerate(rows)]
    assert chosen["train"]["selected"]["episode"] == first_best["episode"]
    assert _score(root / "chosen" / "model.zip", cfg) == pytest.approx(
        (first_best["escape_rate"], first_best["mean_reward_per_step"]), abs=1e-12)
    assert _score(root / "chosen" / LAST_MODEL, cfg) == pytest.approx(
        (rows[-1]["escape_rate"], rows[-1]["mean_reward_per_step"]), abs=1e-12)
    assert not (root / "chosen" / SELECTED_MODEL).exists()  # renamed to model.zip
    # the final evaluation (metrics.json) is the selected model's, an earlier snapshot than the last here
    assert first_best["episode"] < rows[-1]["episode"]
    final, _ = evaluate_policy(load_policy(root / "chosen" / "model.zip", cfg.eval.policy), cfg, cfg.env_kwargs())
    last, _ = evaluate_policy(load_policy(root / "chosen" / LAST_MODEL, cfg.eval.policy), cfg, cfg.env_kwargs())
    assert chosen["metrics"] == final["metrics"] != last["metrics"]


def test_checkpoints_carry_the_selection_and_a_resume_continues_it(tmp_path, smoke):
    first = train(smoke("train.episodes=2", "train.checkpoint_every=1", *SELECT), tmp_path)
    ckpt, _ = latest_checkpoint(tmp_path)
    manifest = json.loads((ckpt / MANIFEST).read_text())
    assert set(manifest["files"]) == set(FILES) | {SELECTION_FILE, SELECTED_MODEL, RANDOM_STATE, IMITATION_MEMORY}
    selected_at_two, rows_at_two = _actor_weights(ckpt / SELECTED_MODEL), read_rows(ckpt / SELECTION_FILE)
    assert _same_weights(selected_at_two, _actor_weights(tmp_path / "model.zip"))
    # a crash after a later validation: its snapshot is replaced by the checkpoint's, its row forgotten
    (tmp_path / SELECTED_MODEL).write_bytes(b"a snapshot of a future the crash lost")
    cfg = smoke("train.episodes=4", "train.checkpoint_every=1", *SELECT)
    restored = Selection.restore(cfg, tmp_path, ckpt)
    assert (tmp_path / SELECTED_MODEL).read_bytes() == (ckpt / SELECTED_MODEL).read_bytes()
    assert restored.rows == rows_at_two and restored.best["episode"] == first["train"]["selected"]["episode"]
    second = train(cfg, tmp_path)
    rows = read_rows(tmp_path / SELECTION_FILE)
    assert second["train"]["resumed"] and [r["episode"] for r in rows] == [1, 2, 3, 4]
    assert rows[:2] == rows_at_two


def test_a_checkpoint_with_a_file_it_may_not_hold_is_refused(tmp_path, smoke):
    train(smoke("train.episodes=1", *SELECT), tmp_path)
    ckpt, _ = latest_checkpoint(tmp_path)
    manifest = json.loads((ckpt / MANIFEST).read_text())
    manifest["files"]["notes.txt"] = manifest["files"][SELECTION_FILE]
    (ckpt / MANIFEST).write_text(json.dumps(manifest))
    with pytest.raises(Exception, match="not a complete manifest"):
        verify(ckpt)


@pytest.mark.parametrize("overrides, message", [
    (("train.select_every=5", "train.select_seed=999990"),
     r"train.select_seed=999990: the validations \(reset seeds train.select_seed \+ k, k < 20: \[999990, 1000010\)\) "
     r"overlaps the evaluation bank \(reset seeds eval.seed \+ k, k < 1000: .*must be <= 999980 or >= 1001000"),
    (("train.select_every=5", "eval.episodes=5000", "train.select_seed=1004000"),
     r"train.select_seed=1004000: .*k < 5000"),
    (("train.select_cells=everywhere",), r"train.select_cells='everywhere'"),
    (("train.select_every=-1",), r"train.select_every=-1"),
    (("train.select_episodes=0",), r"train.select_episodes=0"),
    (("train.select_seed=4294967290", "train.select_episodes=20"), r"train.select_seed=4294967290"),
])
def test_bad_selection_values_are_refused_by_name(smoke, overrides, message):
    with pytest.raises(ConfigError, match=message):
        smoke(*overrides)


def test_validation_seeds_next_to_the_evaluations_are_accepted(smoke):
    cfg = smoke("train.select_every=5", "train.select_seed=999980", "train.select_episodes=20")
    assert cfg.train.select_seed + cfg.train.select_episodes == cfg.eval.first_seed
    assert len(selection_cells(smoke("train.cells=table1"))) == 25
    assert len(selection_cells(smoke("train.select_cells=table1_v1"))) == 10
    assert selection_cells(smoke()) == [smoke().env_kwargs()]
