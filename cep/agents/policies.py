"""One policy protocol for everything that acts: the planner, a trained actor alone, SR2L as deployed.

A :class:`Policy` acts for a batch of envs at once (one batched network call per step) and says,
per env, whether the planner chose the action (``None`` where the question does not apply).
:func:`load_policy` turns a run folder or a ``model.zip`` into the right policy.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Protocol, Sequence

import numpy as np

from cep.agents.planner import Planner
from cep.agents.sr2l import SR2L, Scaffold, scaffold_step
from cep.sim.env import ConfinementEscapeEnv
from cep.sim.files import file_version

#: how a trained SR2L run acts: ``deployed`` (actor + scaffold, docs/spec.md §3) or ``actor`` (the actor alone)
SR2L_MODES = ("deployed", "actor")


class Policy(Protocol):
    """Maps a batch of observations and their (unwrapped) envs to actions.

    ``label`` names the policy in results (a planner's name such as ``pfm``, ``iac``, ``sr2l`` deployed,
    ``sr2l_actor``).
    """

    label: str

    def act(self, obs: np.ndarray, envs: Sequence[ConfinementEscapeEnv]) -> tuple[np.ndarray, np.ndarray | None]:
        """Actions ``(n, 2)`` and, per env, whether the planner chose it (or None)."""
        ...


class PlannerPolicy:
    """A planner alone (``agent=planner``), from what each evader senses; labelled by the planner's name."""

    def __init__(self, planner: Planner, label: str | None = None):
        self.planner, self.label = planner, label or getattr(planner, "name", "planner")

    def act(self, obs, envs):
        plan = getattr(self.planner, "plan", None)  # a planner on the true simulator (the oracle) takes the env
        if plan is not None:
            return np.stack([plan(env) for env in envs]), None
        return np.stack([self.planner.action(env.sensed) for env in envs]), None


#: a batch of observations is padded to at least this many rows before the actor's forward pass: torch's matrix
#: products round differently for 1-3 rows than for 4 or more, so without it an episode's actions would depend on how
#: many other episodes happen to share its step (a sweep's last few, eval.batch); with it, and one torch thread (the
#: default torch_threads), they never do (tested)
MIN_FORWARD_ROWS = 4


def deterministic_actions(model, obs: np.ndarray) -> np.ndarray:
    """``model.predict(obs, deterministic=True)[0]`` for a batch of observations of a SAC model, without the Gaussian
    SB3 builds only to take its mode: tanh(mu) of the actor's features, unscaled to the action space (~1.0 ms instead
    of ~1.7-2.4 ms for a batch of 64 with [256, 256] nets here). Each row's action is the same in any batch
    (:data:`MIN_FORWARD_ROWS`)."""
    import torch
    from stable_baselines3.common.base_class import BaseAlgorithm

    actor = model.policy.actor
    if actor.use_sde or type(model).predict is not BaseAlgorithm.predict:  # gSDE, or a model's own predict
        return model.predict(obs, deterministic=True)[0]
    n = len(obs)
    if n < MIN_FORWARD_ROWS:
        obs = np.concatenate([obs, np.repeat(obs[:1], MIN_FORWARD_ROWS - n, axis=0)])
    with torch.no_grad():  # SB3's obs_to_tensor: a float tensor
        features = actor.extract_features(torch.as_tensor(obs, dtype=torch.float32, device=model.device),
                                          actor.features_extractor)
        squashed = torch.tanh(actor.mu(actor.latent_pi(features)))
    return model.policy.unscale_action(squashed.cpu().numpy())[:n]


class ActorPolicy:
    """A trained actor alone, deterministic: no scaffold at test time."""

    def __init__(self, model, label: str):
        self.model, self.label = model, label

    def act(self, obs, envs):
        return deterministic_actions(self.model, obs), None


class DeployedSR2L:
    """SR2L as Algorithm 1 executes it, without learning: the actor's deterministic action, replaced by the planner's
    where D_f < -beta (the run's own beta, comparator and planner; ``scaffold``: another test-time scaffold for the
    same actor)."""

    label = "sr2l"

    def __init__(self, model: SR2L, scaffold: Scaffold | None = None):
        self.model, self.scaffold = model, scaffold or model.scaffold

    def act(self, obs, envs):
        actor = deterministic_actions(self.model, obs)
        choice = scaffold_step(envs, actor, self.model.planner, self.scaffold, obs, self.model.critic_values)
        return choice.executed, choice.takeover


def model_path(path: str | Path) -> Path:
    """A run folder's ``model.zip``, or the zip itself; ``FileNotFoundError`` naming the path otherwise."""
    path = Path(path)
    zip_path = path / "model.zip" if path.is_dir() else path
    if not zip_path.is_file() or zip_path.suffix != ".zip":
        raise FileNotFoundError(f"{path}: neither a run folder holding model.zip nor a model .zip file")
    return zip_path


def saved_agent(zip_path: str | Path) -> str:
    """``sr2l`` for a model saved by :class:`SR2L` (it carries its scaffold), ``iac`` for plain SAC (read once per
    process and file version: a sweep asks it of every cell)."""
    return _saved_agent(*file_version(zip_path))


@functools.lru_cache(maxsize=32)
def _saved_agent(path: str, *version: int) -> str:
    from stable_baselines3.common.save_util import load_from_zip_file

    data, _, _ = load_from_zip_file(path, load_data=True, device="cpu")
    return "sr2l" if "scaffold" in data else "iac"


def trained_policy(model, mode: str = "deployed") -> Policy:
    """The policy of a trained model in memory: an :class:`SR2L` model ``deployed`` (actor + its scaffold,
    as at the end of its training: a completed fade leaves the actor alone) or its ``actor`` alone;
    a plain SAC model (IAC) as its actor."""
    if mode not in SR2L_MODES:
        raise ValueError(f"mode={mode!r}: must be one of {', '.join(SR2L_MODES)}")
    if not isinstance(model, SR2L):
        return ActorPolicy(model, "iac")
    if mode == "actor":
        return ActorPolicy(model, "sr2l_actor")
    return DeployedSR2L(model) if model.scaffold_after_training() else ActorPolicy(model, "sr2l")


def load_policy(path: str | Path, mode: str = "deployed", device: str = "cpu") -> Policy:
    """The policy of a trained run folder or ``model.zip`` (see :func:`trained_policy`). The model is loaded once per
    process and file version (a sweep plays one model in every cell); policies only read it."""
    zip_path = model_path(path)
    return trained_policy(_load_model(*file_version(zip_path), device), mode)


@functools.lru_cache(maxsize=4)
def _load_model(path: str, *version_and_device):
    from stable_baselines3 import SAC

    device = version_and_device[-1]
    cls = SR2L if saved_agent(path) == "sr2l" else SAC
    return cls.load(path, device=device)
