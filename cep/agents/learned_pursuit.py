"""Pursuers that learned: a pursuit strategy (:mod:`cep.sim.pursuit`) that commands every pursuer with one shared
policy trained by ``python -m cep.train_pursuers`` (SB3 PPO over the pursuers of :func:`cep.parallel_env`, parameters
shared). ``pursuit=learned pursuit.model=<run folder>`` plays it in any cep command."""

from __future__ import annotations

import copy
import functools
from pathlib import Path

import numpy as np

from cep.sim.files import file_version
from cep.sim.geometry import ray_directions
from cep.sim.parallel import pursuer_observation_size, pursuer_observations
from cep.sim.pursuit import pursuit_strategy


@functools.lru_cache(maxsize=4)
def _load(path: str, *version: int) -> object:
    from stable_baselines3 import PPO

    model = PPO.load(path, device="cpu")
    model.policy.set_training_mode(False)  # as PPO.predict sets it on every call
    return model


def run_config(model: Path) -> Path:
    """The config.yaml of the run folder ``model`` is or holds ``model`` (it may not exist)."""
    return (model if model.is_dir() else model.parent) / "config.yaml"


def trained_base(model: Path) -> str | None:
    """The strategy a run of ``cep.train_pursuers`` learned a residual on (its ``learn.base``), None for a plain
    policy or a model.zip without its run folder."""
    config = run_config(model)
    if not config.is_file():
        return None
    import yaml

    return (yaml.safe_load(config.read_text()).get("learn") or {}).get("base")


class LearnedPursuit:
    """Every pursuer observes what it senses (as in the PettingZoo game, ``pursuer_rays`` rays) and commands the
    velocity the shared policy gives it, deterministic, times Vp_max (the norm clipped to 1); chasing means sensing
    the evader. ``model``: a run folder of ``cep.train_pursuers`` or its model.zip. ``base``: the strategy the
    policy's command is added to (a residual policy, ``learn.base`` of its training); read from the run folder, so it
    is given only with a bare model.zip, and a ``base`` other than the run's is refused."""

    def __init__(self, model: str, pursuer_rays: int = 16, name: str = "learned", base: str | None = None):
        path = Path(model)
        self.zip = path / "model.zip" if path.is_dir() else path
        if not self.zip.is_file():
            raise ValueError(f"model={model}: neither a run folder of cep.train_pursuers nor its model.zip")
        trained_on = trained_base(path)
        if base is not None and run_config(path).is_file() and base != trained_on:
            raise ValueError(f"base={base}: the model learned "
                             f"{'a residual on ' + trained_on if trained_on else 'velocities, not a residual'} "
                             "(its run's learn.base)")
        self.base_name = base if base is not None else trained_on
        self.base = None if self.base_name is None else pursuit_strategy(self.base_name)
        self.pursuer_rays, self.name = int(pursuer_rays), name
        observed = self.policy.observation_space.shape[0]
        if observed != pursuer_observation_size(self.pursuer_rays):  # the policy would read garbage, or fail
            raise ValueError(f"pursuer_rays={pursuer_rays}: the model observes {observed} values, which is "
                             f"pursuer_rays={(observed - 3) // 3} (3 values a ray and 3 more)")
        self._directions = ray_directions(self.pursuer_rays)
        self._model = None

    def __deepcopy__(self, memo):  # the env keeps its own copy of a strategy: the policy is only read, so shared;
        clone = copy.copy(self)      # a base strategy may keep an episode's state (Guard's stations): its own copy
        clone.base = copy.deepcopy(self.base, memo)
        return clone

    def __getstate__(self) -> dict:  # pickled (to a worker process): the file, not the loaded policy
        return {**self.__dict__, "_model": None}

    @property
    def policy(self):
        return _load(*file_version(self.zip))

    @property
    def memoryless(self) -> bool:  # a deterministic policy of what each pursuer senses now (cep.sim.snapshot)
        return self.base is None or getattr(self.base, "memoryless", False)

    def start(self, arena, n_pursuers: int) -> None:
        self._model = self.policy  # looked up once an episode: a file's version costs a stat and a path resolve
        if self.base is not None:
            self.base.start(arena, n_pursuers)

    def _actions(self, obs: np.ndarray) -> np.ndarray:
        """What ``PPO.predict(obs, deterministic=True)`` returns, through the same layers without its per-call
        checks and mode switches (~0.3 ms a step): the actor's mean, clipped to the action space."""
        import torch

        model = self.policy if self._model is None else self._model
        policy = model.policy
        with torch.no_grad():
            features = policy.extract_features(torch.as_tensor(obs), policy.pi_features_extractor)
            mean = policy.action_net(policy.mlp_extractor.forward_actor(features))
        return np.clip(mean.numpy(), model.action_space.low, model.action_space.high)

    def commands(self, s) -> tuple[np.ndarray, np.ndarray]:
        m = len(s.positions)
        obs = pursuer_observations(s.positions, s.velocities, s.sensing_radii, s.evader_position, s.pursuer_radius,
                                   s.chase_speed, self._directions, s.boundary.a, s.boundary.e,
                                   s.max_boundary_distance, float(s.t), float(s.t_max), np.arange(m))
        actions = self._actions(obs) if m else np.zeros((0, 2))
        if self.base is not None:  # in float64, as the training game (cep.sim.parallel) scales the actions
            actions = actions.astype(np.float64)
        norm = np.maximum(np.hypot(actions[:, 0], actions[:, 1]), 1.0)
        learned = actions / norm[:, None] * s.chase_speed
        if self.base is None:
            return learned, s.sees()
        commanded, _ = self.base.commands(s)  # added as cep.sim.pursuit.Commanded adds them in training
        return np.asarray(commanded, dtype=np.float64) + learned, s.sees()
