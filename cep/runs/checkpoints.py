"""Checkpoints of a training run, each a complete set or absent: ``checkpoints/<num_timesteps>/``.

A checkpoint holds ``model.zip`` (the networks, their optimizers, the entropy coefficient, SR2L's own generators),
``replay_buffer.pkl`` (with its generator and any counterfactual side buffer), ``random_state.json`` (torch's global
generator, which SB3 samples actions and losses with, and the action space's), ``episodes.csv``, ``evals.csv``,
``state.json``, with ``agent.scaffold.imitate`` also ``imitation.npz`` (SR2L's memory of take-overs), with
``train.select_every`` also ``selection.csv`` and ``model_selected.zip`` (:mod:`cep.runs.selection`), and
``MANIFEST.json`` (each file's size and sha256). A checkpoint is taken between two env steps, after the update of
the first: with one env, a run resumed from it goes on exactly as the uninterrupted run (its next episode starts
from the same seed, :class:`cep.runs.shaping.TrainingStarts`). Every file is written into a
temporary folder, flushed to disk, the manifest written last, and the folder renamed into place; a
checkpoint counts only when its manifest is complete and every file matches it, so a crash at any
moment leaves either the new set or none of it. Resume reads the newest valid checkpoint, else the
one before (the last :data:`KEEP` are kept), else refuses with a :class:`ConfigError`.
"""

from __future__ import annotations

import base64
import hashlib
import json
import logging
import shutil
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from cep.runs.config import ConfigError
from cep.runs.records import MANIFEST, BrokenFolder, read_manifest, read_rows, seal_folder, write_rows
from cep.runs.selection import SELECTED_MODEL, SELECTION_FILE

log = logging.getLogger("cep.train")

CHECKPOINT_DIR = "checkpoints"
#: the files of a checkpoint, all named by its manifest
FILES = ("model.zip", "replay_buffer.pkl", "episodes.csv", "evals.csv", "state.json")
RANDOM_STATE, IMITATION_MEMORY = "random_state.json", "imitation.npz"
#: the files a checkpoint holds besides, where the run has them (SR2L's imitation memory, a run choosing its model by
#: validation; a checkpoint of an earlier cep lacks the random state)
OPTIONAL_FILES = (RANDOM_STATE, IMITATION_MEMORY, SELECTION_FILE, SELECTED_MODEL)
#: complete checkpoints kept: the newest and the one before it, to fall back on
KEEP = 2
FORMAT = 1
EPISODE_FIELDS = ["episode", "steps", "reward", "reward_per_step", "escaped", "captured", "timed_out",
                  "num_timesteps", "wall_s"]


class BadCheckpoint(Exception):
    """A checkpoint folder that is not a complete, intact set (the message says why)."""


def write_episodes(rows: list[dict], path: Path) -> None:
    write_rows(rows, path, EPISODE_FIELDS)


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
    (tmp / RANDOM_STATE).write_text(json.dumps(random_state(model)))
    if getattr(model, "scaffold", None) is not None and model.scaffold.imitate:
        model.save_imitation_memory(tmp / IMITATION_MEMORY)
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
    # the same step count saved again (an interrupt right after a checkpoint): the newer wins
    final = seal_folder(tmp, root / str(steps), FILES + tuple(n for n in OPTIONAL_FILES if (tmp / n).is_file()),
                        format=FORMAT, episodes=len(rows), num_timesteps=steps)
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


def verify(ckpt: Path) -> dict:
    """The state of a complete, intact checkpoint; :class:`BadCheckpoint` saying what is wrong otherwise."""
    try:
        manifest = read_manifest(ckpt, FILES, FILES + OPTIONAL_FILES)
    except BrokenFolder as err:
        raise BadCheckpoint(str(err)) from None
    if manifest.get("format") != FORMAT:
        raise BadCheckpoint(f"{MANIFEST} is of format {manifest.get('format')!r}, not {FORMAT}")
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
    """The checkpoint's model on ``env``, with its replay buffer, imitation memory and random state."""
    model = cls.load(ckpt / "model.zip", env=env, **load_kwargs)
    model.load_replay_buffer(ckpt / "replay_buffer.pkl")
    if (ckpt / IMITATION_MEMORY).is_file():
        model.load_imitation_memory(ckpt / IMITATION_MEMORY)
    if (ckpt / RANDOM_STATE).is_file():  # last: SB3's load re-seeds the generators with the run's seed
        restore_random_state(model, json.loads((ckpt / RANDOM_STATE).read_text()))
    return model


def start_from(model, source: str | Path) -> None:
    """``model``'s networks (actor, critics and their targets), their optimisers and its entropy coefficient set to
    those of the model saved at ``source`` (a run folder or its model.zip), its replay buffer left empty:
    fine-tuning (``train.init_from``). A ConfigError names the key where there is no model or its observation or
    nets differ."""
    from stable_baselines3.common.save_util import load_from_zip_file
    from stable_baselines3.common.utils import get_device

    from cep.agents.policies import model_path

    try:
        source = model_path(source)
    except FileNotFoundError as err:
        raise ConfigError("train.init_from", str(source), str(err).split(": ", 1)[-1]) from None
    data, params, variables = load_from_zip_file(source, device=get_device(model.device))
    saved = tuple(data["observation_space"].shape)
    if saved != tuple(model.observation_space.shape):
        raise ConfigError("train.init_from", str(source), f"observes {saved}, this run {model.observation_space.shape}")
    theirs = data.get("policy_kwargs", {}).get("net_arch")
    ours = model.policy_kwargs.get("net_arch")
    if theirs != ours:
        raise ConfigError("train.init_from", str(source), f"has nets {theirs}, this run agent.sac.net_arch={ours}")
    model.set_parameters(params, exact_match=True, device=model.device)
    for name, value in variables.items():  # the entropy coefficient is a variable, not a module's state
        getattr(model, name).data.copy_(value.data)


def random_state(model) -> dict:
    """The generators of a training run that live outside the model's own attributes: torch's global one (SB3 draws
    SAC's sampled actions and its losses' actions there) and the action space's (the warm-up's uniform actions)."""
    import torch

    return {"torch": base64.b64encode(torch.get_rng_state().numpy().tobytes()).decode(),
            "action_space": model.action_space.np_random.bit_generator.state}


def restore_random_state(model, state: dict) -> None:
    import torch

    torch.set_rng_state(torch.from_numpy(np.frombuffer(base64.b64decode(state["torch"]), dtype=np.uint8).copy()))
    model.action_space.np_random.bit_generator.state = state["action_space"]


def fingerprint(model) -> dict[str, str]:
    """A sha256 of everything a training run learns with, by name: every tensor of every network and optimizer
    state dict, the replay buffer's arrays and generator, SR2L's imitation memory and generators, the counters. Two
    runs whose fingerprints are equal have learned, and would go on learning, the same."""
    import torch

    def digest(*parts) -> str:
        h = hashlib.sha256()
        for part in parts:
            if isinstance(part, torch.Tensor):
                part = part.detach().cpu().numpy()
            h.update(np.ascontiguousarray(part).tobytes() if isinstance(part, np.ndarray) else repr(part).encode())
        return h.hexdigest()

    def state_dict(sd, prefix=""):
        out = []
        for key, value in sd.items():
            if isinstance(value, dict):
                out += state_dict(value, f"{prefix}{key}.")
            elif isinstance(value, (list, tuple)) and key == "param_groups":
                out.append(repr([{k: v for k, v in g.items()} for g in value]))
            else:
                out.append(value)
        return out

    prints = {"policy": digest(*state_dict(model.policy.state_dict())),
              "actor.optimizer": digest(*state_dict(model.actor.optimizer.state_dict())),
              "critic.optimizer": digest(*state_dict(model.critic.optimizer.state_dict())),
              "counters": digest(model.num_timesteps, model._n_updates, model._episode_num)}
    if getattr(model, "log_ent_coef", None) is not None:
        prints["ent_coef"] = digest(model.log_ent_coef, *state_dict(model.ent_coef_optimizer.state_dict()))
    buffer = model.replay_buffer
    if buffer is not None:
        arrays = [getattr(buffer, name) for name in ("observations", "next_observations", "actions", "rewards",
                                                     "dones", "timeouts") if getattr(buffer, name, None) is not None]
        prints["replay_buffer"] = digest(buffer.pos, buffer.full, *arrays)
        if hasattr(buffer, "sampling_state"):
            prints["replay_buffer.generator"] = digest(*buffer.sampling_state.get_state())
        if hasattr(buffer, "side"):
            side = buffer.side
            prints["side_buffer"] = digest(side.pos, side.full, side.observations, side.next_observations,
                                           side.actions, side.rewards, side.dones,
                                           repr(buffer.split_rng.bit_generator.state))
    if getattr(model, "scaffold", None) is not None:
        n = model._imitation_count
        prints["imitation_memory"] = digest(n, model._imitation_next, model._imitation_obs[:n],
                                            model._imitation_actions[:n])
        prints["sr2l.generators"] = digest(*(repr(getattr(model, name).bit_generator.state) for name in
                                             ("_fade_rng", "_counterfactual_rng", "_dagger_rng", "_imitation_rng")))
    return prints
