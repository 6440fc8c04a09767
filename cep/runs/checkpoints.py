"""Checkpoints of a training run, each a complete set or absent: ``checkpoints/<num_timesteps>/``.

A checkpoint holds ``model.zip``, ``replay_buffer.pkl``, ``episodes.csv``, ``evals.csv``,
``state.json`` (with ``train.select_every`` also ``selection.csv`` and ``model_selected.zip``,
:mod:`cep.runs.selection`) and ``MANIFEST.json`` (each file's size and sha256). Every file is written into a
temporary folder, flushed to disk, the manifest written last, and the folder renamed into place; a
checkpoint counts only when its manifest is complete and every file matches it, so a crash at any
moment leaves either the new set or none of it. Resume reads the newest valid checkpoint, else the
one before (the last :data:`KEEP` are kept), else refuses with a :class:`ConfigError`.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shutil
from pathlib import Path
from typing import Callable, Sequence

from cep.runs.config import ConfigError
from cep.runs.records import read_rows, write_rows
from cep.runs.selection import SELECTED_MODEL, SELECTION_FILE

log = logging.getLogger("cep.train")

CHECKPOINT_DIR = "checkpoints"
MANIFEST = "MANIFEST.json"
#: the files of a checkpoint, all named by its manifest
FILES = ("model.zip", "replay_buffer.pkl", "episodes.csv", "evals.csv", "state.json")
#: the files a checkpoint holds besides, where the run has them (a run choosing its model by validation)
OPTIONAL_FILES = (SELECTION_FILE, SELECTED_MODEL)
#: complete checkpoints kept: the newest and the one before it, to fall back on
KEEP = 2
FORMAT = 1
EPISODE_FIELDS = ["episode", "steps", "reward", "reward_per_step", "escaped", "captured", "timed_out",
                  "num_timesteps", "wall_s"]


class BadCheckpoint(Exception):
    """A checkpoint folder that is not a complete, intact set (the message says why)."""


def write_episodes(rows: list[dict], path: Path) -> None:
    write_rows(rows, path, EPISODE_FIELDS)


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def save_checkpoint(model, run_dir: Path, rows: list[dict], evals: Sequence[dict] = (),
                    segments_wall_s: Sequence[float] = (), extra: Callable[[Path], None] | None = None) -> Path:
    """Write a checkpoint of ``model`` (with its replay buffer) and the run's progress; returns its folder.

    ``segments_wall_s``: the training wall time of each segment of the run so far (a resume starts a segment);
    ``extra(folder)`` writes some of :data:`OPTIONAL_FILES` into the checkpoint (the model selection's).
    """
    root = Path(run_dir) / CHECKPOINT_DIR
    root.mkdir(parents=True, exist_ok=True)
    steps = int(model.num_timesteps)
    tmp = root / f".{steps}.partial"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    model.save(tmp / "model.zip")
    model.save_replay_buffer(tmp / "replay_buffer.pkl")
    write_episodes(rows, tmp / "episodes.csv")
    (tmp / "episodes.csv").touch()  # no rows yet: an empty table
    write_rows(list(evals), tmp / "evals.csv")
    (tmp / "evals.csv").touch()
    segments = [round(float(s), 2) for s in segments_wall_s]
    state = {"episodes": len(rows), "num_timesteps": steps, "wall_s": round(sum(segments), 2),
             "segments_wall_s": segments}
    (tmp / "state.json").write_text(json.dumps(state))
    if extra is not None:
        extra(tmp)
    files = {}
    for name in FILES + tuple(n for n in OPTIONAL_FILES if (tmp / n).is_file()):
        _fsync(tmp / name)
        files[name] = {"bytes": (tmp / name).stat().st_size, "sha256": _sha256(tmp / name)}
    manifest = {"format": FORMAT, "episodes": len(rows), "num_timesteps": steps, "files": files}
    (tmp / (MANIFEST + ".tmp")).write_text(json.dumps(manifest, indent=2))
    _fsync(tmp / (MANIFEST + ".tmp"))
    os.replace(tmp / (MANIFEST + ".tmp"), tmp / MANIFEST)  # last: from here on the set is complete
    final = root / str(steps)
    if final.exists():  # the same step count saved again (an interrupt right after a checkpoint): the newer wins
        shutil.rmtree(final)
    os.replace(tmp, final)
    _prune(root, keep=final)
    write_episodes(rows, Path(run_dir) / "episodes.csv")
    log.info("checkpoint: %d episodes, %d steps -> %s", len(rows), steps, final)
    return final


def _numbered(root: Path) -> list[Path]:
    """Checkpoint folders, newest (most steps) first."""
    if not root.is_dir():
        return []
    return sorted((p for p in root.iterdir() if p.is_dir() and p.name.isdigit()), key=lambda p: -int(p.name))


def _prune(root: Path, keep: Path) -> None:
    """Keep the newest :data:`KEEP` checkpoints (``keep`` among them); drop older ones and stale partial writes."""
    for ckpt in [c for c in _numbered(root) if c != keep][KEEP - 1:]:
        shutil.rmtree(ckpt, ignore_errors=True)
    for part in root.glob(".*.partial"):
        shutil.rmtree(part, ignore_errors=True)


def _valid(ckpt: Path) -> bool:
    try:
        verify(ckpt)
        return True
    except BadCheckpoint:
        return False


def verify(ckpt: Path) -> dict:
    """The state of a complete, intact checkpoint; :class:`BadCheckpoint` saying what is wrong otherwise."""
    try:
        manifest = json.loads((ckpt / MANIFEST).read_text())
    except FileNotFoundError:
        raise BadCheckpoint(f"{MANIFEST} missing (an interrupted write)") from None
    except (OSError, ValueError) as err:
        raise BadCheckpoint(f"{MANIFEST} unreadable: {err}") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT or \
            not isinstance(manifest.get("files"), dict) or \
            not set(FILES) <= set(manifest["files"]) <= set(FILES + OPTIONAL_FILES):
        raise BadCheckpoint(f"{MANIFEST} is not a complete manifest of {', '.join(FILES)}")
    for name, entry in manifest["files"].items():
        path = ckpt / name
        if not path.is_file():
            raise BadCheckpoint(f"{name} missing")
        if not isinstance(entry, dict) or path.stat().st_size != entry.get("bytes"):
            raise BadCheckpoint(f"{name} has {path.stat().st_size} bytes, the manifest says {entry.get('bytes')}")
        if _sha256(path) != entry.get("sha256"):
            raise BadCheckpoint(f"{name} differs from the manifest's sha256")
    try:
        state = json.loads((ckpt / "state.json").read_text())
        rows = read_rows(ckpt / "episodes.csv")
    except (OSError, ValueError) as err:
        raise BadCheckpoint(f"unreadable progress: {err}") from None
    if state.get("episodes") != manifest.get("episodes") or len(rows) != state.get("episodes") or \
            state.get("num_timesteps") != manifest.get("num_timesteps"):
        raise BadCheckpoint("state.json, episodes.csv and the manifest disagree")
    return state


def has_checkpoint(run_dir: Path) -> bool:
    """Does ``run_dir`` hold any checkpoint (complete or not; a partial write in progress does not count)?"""
    root = Path(run_dir) / CHECKPOINT_DIR
    return bool(_numbered(root)) or (root / "state.json").is_file()


def latest_checkpoint(run_dir: Path) -> tuple[Path, dict]:
    """(folder, state) of the newest complete, intact checkpoint of ``run_dir``, falling back to older ones.

    Raises ConfigError naming the run folder, with each checkpoint's problem, when none is usable.
    """
    root = Path(run_dir) / CHECKPOINT_DIR
    problems = []
    for ckpt in _numbered(root):
        try:
            state = verify(ckpt)
        except BadCheckpoint as err:
            problems.append(f"{ckpt.name}: {err}")
            log.warning("checkpoint %s is not usable (%s); trying the one before", ckpt, err)
            continue
        return ckpt, state
    if (root / "state.json").is_file() and not problems:
        problems.append("a checkpoint of an older cep (no MANIFEST.json), which cannot be verified")
    raise ConfigError("resume", str(run_dir), f"no complete checkpoint in {root}: " +
                      ("; ".join(problems) or "none written") + "; start a new run")


def load_progress(ckpt: Path) -> tuple[list[dict], list[dict]]:
    """(episode rows, evaluation rows) of a checkpoint."""
    return read_rows(ckpt / "episodes.csv"), read_rows(ckpt / "evals.csv")


def load_model(cls, ckpt: Path, env, **load_kwargs):
    """The checkpoint's model on ``env``, with its replay buffer."""
    model = cls.load(ckpt / "model.zip", env=env, **load_kwargs)
    model.load_replay_buffer(ckpt / "replay_buffer.pkl")
    return model
