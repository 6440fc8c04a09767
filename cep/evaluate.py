"""Monte-Carlo evaluation on a paired seed bank: episode k starts from ``reset(seed=seed + k)`` for every agent.

Episodes run in lockstep batches so a neural policy makes one batched forward pass per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Protocol, Sequence

import gymnasium as gym
import numpy as np

import cep
from cep.planner import PotentialField


class Policy(Protocol):
    """Maps a batch of observations (and the envs, for what the evader senses) to a batch of actions."""

    def __call__(self, obs: np.ndarray, envs: Sequence[gym.Env]) -> np.ndarray: ...


def planner_policy(planner: PotentialField) -> Policy:
    return lambda obs, envs: np.stack([planner.action(env.unwrapped.sensed) for env in envs])


def sb3_policy(model) -> Policy:
    """The actor alone, deterministic (no scaffold at evaluation time)."""
    return lambda obs, envs: model.predict(obs, deterministic=True)[0]


@dataclass(frozen=True)
class Episode:
    seed: int
    steps: int
    escaped: bool
    captured: bool
    timed_out: bool
    total_reward: float

    @property
    def reward_per_step(self) -> float:
        return self.total_reward / self.steps


def run_episodes(env_kwargs: dict, policy: Policy, seeds: Sequence[int], batch: int = 64,
                 progress: Callable[[int], None] | None = None) -> list[Episode]:
    """Play one episode per seed (in seed order in the result), ``batch`` envs at a time."""
    envs = [gym.make(cep.ENV_ID, **env_kwargs) for _ in range(min(batch, len(seeds)))]
    obs = np.zeros((len(envs),) + envs[0].observation_space.shape, dtype=np.float32)
    results: dict[int, Episode] = {}
    queue = list(enumerate(seeds))
    slot_job: list[tuple[int, int] | None] = [None] * len(envs)
    totals = np.zeros(len(envs))
    steps = np.zeros(len(envs), dtype=int)

    def start(slot: int) -> None:
        if not queue:
            slot_job[slot] = None
            return
        k, seed = queue.pop(0)
        slot_job[slot] = (k, int(seed))
        obs[slot], _ = envs[slot].reset(seed=int(seed))
        totals[slot], steps[slot] = 0.0, 0

    for slot in range(len(envs)):
        start(slot)
    while any(job is not None for job in slot_job):
        live = [s for s, job in enumerate(slot_job) if job is not None]
        actions = policy(obs[live], [envs[s] for s in live])
        for s, action in zip(live, actions):
            obs[s], reward, terminated, truncated, info = envs[s].step(action)
            totals[s] += reward
            steps[s] += 1
            if terminated or truncated:
                k, seed = slot_job[s]
                results[k] = Episode(seed, int(steps[s]), info["is_success"], info["captured"], info["timed_out"],
                                     float(totals[s]))
                if progress:
                    progress(1)
                start(s)
    for env in envs:
        env.close()
    return [results[k] for k in range(len(seeds))]


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95% Wilson score interval of a proportion (sensible at 0% and 100%, unlike the normal one)."""
    if n == 0:
        return (math.nan, math.nan)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def summarise(episodes: Sequence[Episode]) -> dict:
    """Escape / capture / time-out rates with 95% intervals, mean escape time (steps), mean reward per step."""
    n = len(episodes)
    out: dict = {"episodes": n}
    for name, flag in (("escape", "escaped"), ("capture", "captured"), ("timeout", "timed_out")):
        k = sum(getattr(e, flag) for e in episodes)
        lo, hi = wilson_interval(k, n)
        out[f"{name}_rate"] = k / n
        out[f"{name}_rate_ci95"] = [lo, hi]
    escape_steps = [e.steps for e in episodes if e.escaped]
    out["mean_escape_steps"] = float(np.mean(escape_steps)) if escape_steps else None
    out["std_escape_steps"] = float(np.std(escape_steps)) if escape_steps else None
    out["mean_reward_per_step"] = float(np.mean([e.reward_per_step for e in episodes]))
    out["mean_episode_steps"] = float(np.mean([e.steps for e in episodes]))
    return out


def seed_bank(base: int, n: int) -> list[int]:
    return list(range(base, base + n))
