"""Pursuers that learned: a pursuit strategy (:mod:`cep.sim.pursuit`) that commands every pursuer with one shared
policy trained by ``python -m cep.train_pursuers`` (SB3 PPO over the pursuers of :func:`cep.parallel_env`, parameters
shared). ``pursuit=learned pursuit.model=<run folder>`` plays it in any cep command."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from cep.agents.policies import file_version
from cep.sim.geometry import ray_directions
from cep.sim.parallel import pursuer_observations


@functools.lru_cache(maxsize=4)
def _load(path: str, *version) -> object:
    from stable_baselines3 import PPO

    return PPO.load(path, device="cpu")


class LearnedPursuit:
    """Every pursuer observes what it senses (as in the PettingZoo game, ``pursuer_rays`` rays) and commands the
    velocity the shared policy gives it, deterministic, times Vp_max (the norm clipped to 1); chasing means sensing
    the evader. ``model``: a run folder of ``cep.train_pursuers`` or its model.zip."""

    def __init__(self, model: str, pursuer_rays: int = 16, name: str = "learned"):
        path = Path(model)
        self.zip = path / "model.zip" if path.is_dir() else path
        if not self.zip.is_file():
            raise ValueError(f"model={model}: neither a run folder of cep.train_pursuers nor its model.zip")
        self.pursuer_rays, self.name = int(pursuer_rays), name
        self._directions = ray_directions(self.pursuer_rays)

    def __deepcopy__(self, memo):  # the env keeps its own copy of a strategy: the policy is only read, so shared
        return self

    @property
    def policy(self):
        return _load(str(self.zip.resolve()), *file_version(self.zip))

    def start(self, arena, n_pursuers: int) -> None:
        pass

    def commands(self, s) -> tuple[np.ndarray, np.ndarray]:
        m = len(s.positions)
        obs = pursuer_observations(s.positions, s.velocities, s.sensing_radii, s.evader_position, s.pursuer_radius,
                                   s.chase_speed, self._directions, s.boundary.a, s.boundary.e,
                                   s.max_boundary_distance, float(s.t), float(s.t_max), np.arange(m))
        actions = self.policy.predict(obs, deterministic=True)[0] if m else np.zeros((0, 2))
        norm = np.maximum(np.hypot(actions[:, 0], actions[:, 1]), 1.0)
        return actions / norm[:, None] * s.chase_speed, s.sees()
