"""Checkpoints of a training run: model, replay buffer, episode records and progress, in ``checkpoints/``."""

from __future__ import annotations

import json
import logging
from pathlib import Path

from cep.runs.records import read_rows, write_rows

log = logging.getLogger("cep.train")

CHECKPOINT_DIR = "checkpoints"
EPISODE_FIELDS = ["episode", "steps", "reward", "reward_per_step", "escaped", "captured", "timed_out",
                  "num_timesteps", "wall_s"]


def write_episodes(rows: list[dict], path: Path) -> None:
    write_rows(rows, path, EPISODE_FIELDS)


def save_checkpoint(model, run_dir: Path, rows: list[dict]) -> Path:
    """Model, replay buffer and progress, written to temporary names first so a crash never leaves half a file."""
    ckpt = run_dir / CHECKPOINT_DIR
    ckpt.mkdir(parents=True, exist_ok=True)
    model.save(ckpt / "model.tmp.zip")
    model.save_replay_buffer(ckpt / "replay_buffer.tmp.pkl")
    (ckpt / "model.tmp.zip").replace(ckpt / "model.zip")
    (ckpt / "replay_buffer.tmp.pkl").replace(ckpt / "replay_buffer.pkl")
    write_episodes(rows, run_dir / "episodes.csv")
    (ckpt / "state.json").write_text(json.dumps({"episodes": len(rows), "num_timesteps": int(model.num_timesteps)}))
    log.info("checkpoint: %d episodes, %d steps -> %s", len(rows), model.num_timesteps, ckpt)
    return ckpt


def has_checkpoint(run_dir: Path) -> bool:
    return (run_dir / CHECKPOINT_DIR / "state.json").is_file()


def load_progress(run_dir: Path) -> tuple[list[dict], list[dict]]:
    """(episode rows, evaluation rows) up to the run's checkpoint."""
    state = json.loads((run_dir / CHECKPOINT_DIR / "state.json").read_text())
    rows = read_rows(run_dir / "episodes.csv")[: state["episodes"]]
    evals = read_rows(run_dir / "evals.csv") if (run_dir / "evals.csv").exists() else []
    return rows, [e for e in evals if e["episode"] <= len(rows)]


def load_model(cls, run_dir: Path, env, **load_kwargs):
    """The checkpoint's model on ``env``, with its replay buffer."""
    ckpt = run_dir / CHECKPOINT_DIR
    model = cls.load(ckpt / "model.zip", env=env, **load_kwargs)
    model.load_replay_buffer(ckpt / "replay_buffer.pkl")
    return model
