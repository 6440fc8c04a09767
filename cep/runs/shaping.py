"""What a training run changes about the env it learns in, and only there: the start state of each episode (the
run's training bank), capture penalties tied to the horizon, and the Table 1 cells drawn per episode. Evaluations
always play the plain env and report its own reward.

Why a capture penalty tied to the horizon: every reward is a regret (<= 0), so with a discount near 1 an early
capture, which ends the stream of regrets, looks better than a long escape (IAC at gamma = 0.99 learned to be
caught). ``horizon`` charges a capture at step t the discounted regret of standing still until the time-out,

    P(t) = sum_{k=t+1}^{t_max} gamma^(k-t-1) * t_f(k) * Ve_max * dt,    t_f = Eq. (timefactor),

so a capture is never better than timing out, and an escape (no regret to come) is best.
"""

from __future__ import annotations

from typing import Callable, Sequence

import gymnasium as gym
import numpy as np

import cep
from cep.runs.banks import training_start
from cep.sim.observation import time_factor

#: the stream of a reset seed that draws a cell of a CellMixture (the env's own start state uses the seed itself)
CELL_DRAW_STREAM = 1


def horizon_penalty(t: int, gamma: float, t_max: int, evader_max_speed: float, dt: float) -> float:
    """P(t): the discounted regret of standing still from step t to the time-out (the module docstring)."""
    return float(sum(gamma ** (k - t - 1) * time_factor(float(k), float(t_max))
                     for k in range(t + 1, t_max + 1)) * evader_max_speed * dt)


def capture_penalty_function(setting: str, gamma: float, t_max: int, evader_max_speed: float,
                             dt: float) -> Callable[[int], float] | None:
    """The penalty of a capture at step t for ``train.capture_penalty``: ``"0"`` none, a number, or ``"horizon"``."""
    if setting == "horizon":
        table = [horizon_penalty(t, gamma, t_max, evader_max_speed, dt) for t in range(t_max + 1)]
        return lambda t: table[min(t, t_max)]
    value = float(setting)
    return (lambda t: value) if value else None


class CapturePenalty(gym.Wrapper):
    """A training env whose reward, on capture at step t (``info['step']``), is lowered by ``penalty(t)``."""

    def __init__(self, env: gym.Env, penalty: Callable[[int], float]):
        super().__init__(env)
        self.penalty = penalty

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if info.get("captured"):
            reward -= self.penalty(int(info["step"]))
        return obs, reward, terminated, truncated, info


class CellMixture(gym.Wrapper):
    """One env per cell; each reset draws a cell, so ``unwrapped`` is the current cell's simulator (SR2L's scaffold
    reads it) and one policy learns from the whole table. A seeded reset draws its cell from that seed (its stream
    :data:`CELL_DRAW_STREAM`) and starts the cell's env from ``reset(seed=seed)``: the start state an evaluation on
    that seed meets in that cell. Later unseeded resets go on from that seed's stream, cells and starts alike."""

    def __init__(self, cell_kwargs: Sequence[dict], seed: int | None = None):
        self.cells = [gym.make(cep.ENV_ID, **kw) for kw in cell_kwargs]
        shapes = {c.observation_space.shape for c in self.cells}
        if len(shapes) != 1:
            raise ValueError(f"the cells disagree on the observation shape: {sorted(shapes)}")
        super().__init__(self.cells[0])
        self._rng = np.random.default_rng(seed)
        self.cell_index = 0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._rng = np.random.default_rng((seed, CELL_DRAW_STREAM))
        self.cell_index = int(self._rng.integers(len(self.cells)))
        self.env = self.cells[self.cell_index]
        start = seed if seed is not None else int(self._rng.integers(2**63))
        return self.env.reset(seed=start, options=options)


class EpisodeStarts:
    """The next training episode of a run, shared by its envs: episode k starts from
    ``reset(seed=training_start(seed, k))`` (cep.runs.banks), k counted in the order the envs reset."""

    def __init__(self, seed: int, next_episode: int = 0):
        self.seed, self.next_episode = seed, next_episode

    def take(self) -> int:
        start = training_start(self.seed, self.next_episode)
        self.next_episode += 1
        return start


class TrainingStarts(gym.Wrapper):
    """Every reset starts the run's next training episode (:class:`EpisodeStarts`), whatever seed the vector env
    passes: SB3 seeds it with the run's seed, which has chosen the bank already. So episode k of a run always starts
    from the same state, and a resumed run replays the episode its checkpoint was about to play."""

    def __init__(self, env: gym.Env, starts: EpisodeStarts):
        super().__init__(env)
        self.starts = starts

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        return self.env.reset(seed=self.starts.take(), options=options)
