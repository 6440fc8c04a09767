"""The one episode runner: any :class:`cep.agents.policies.Policy`, one episode per seed, in lockstep batches.

Evaluation, rollouts (GIFs) and figures all play their episodes here and get the same
:class:`Episode` records. ``observe(k, env, obs)`` runs after the reset and after every step of
episode ``k`` (the k-th seed), for frames (``env.render()``) or sensor snapshots.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Callable, Optional, Sequence

import gymnasium as gym
import numpy as np

import cep
from cep.agents.policies import Policy
from cep.runs.records import read_rows
from cep.sim.env import ConfinementEscapeEnv

Observer = Callable[[int, ConfinementEscapeEnv, np.ndarray], None]


@dataclass(frozen=True)
class Episode:
    """One played episode: its seed, length, outcome, total reward and, where the policy tells, the
    number of steps on which the planner chose the action."""

    seed: int
    steps: int
    escaped: bool
    captured: bool
    timed_out: bool
    total_reward: float
    planner_steps: Optional[int] = None

    @property
    def reward_per_step(self) -> float:
        return self.total_reward / self.steps

    @property
    def takeover_rate(self) -> float | None:
        return None if self.planner_steps is None else self.planner_steps / self.steps


def seed_bank(base: int, n: int) -> list[int]:
    """The paired seed bank: episode k starts from ``reset(seed=base + k)``, for every policy."""
    return list(range(base, base + n))


#: episodes in lockstep for a policy that acts env by env (a planner): more envs only crowd the caches
PER_ENV_BATCH = 8
#: episodes in lockstep for a policy with one network call per step for the whole batch
NETWORK_BATCH = 32


def lockstep_batch(policy: Policy) -> int:
    """How many episodes ``policy`` plays in lockstep by default: its own ``batch`` attribute, else
    :data:`NETWORK_BATCH` for a policy that calls a network, :data:`PER_ENV_BATCH` for one that does not."""
    own = getattr(policy, "batch", None)
    if own is not None:
        return own
    return NETWORK_BATCH if getattr(policy, "model", None) is not None else PER_ENV_BATCH


def run_episodes(env_kwargs: dict, policy: Policy, seeds: Sequence[int], batch: int | None = None,
                 observe: Observer | None = None, progress: Callable[[int], None] | None = None) -> list[Episode]:
    """Play one episode per seed (results in seed order), ``batch`` envs at a time (None: :func:`lockstep_batch`),
    one policy call per step. Each episode is the same whatever the batch."""
    batch = lockstep_batch(policy) if batch is None else batch
    envs = [gym.make(cep.ENV_ID, **env_kwargs) for _ in range(min(batch, len(seeds)))]
    sims = [env.unwrapped for env in envs]
    obs = np.zeros((len(envs),) + envs[0].observation_space.shape, dtype=np.float32)
    results: dict[int, Episode] = {}
    queue = list(enumerate(seeds))
    slot_job: list[tuple[int, int] | None] = [None] * len(envs)
    totals = np.zeros(len(envs))
    steps = np.zeros(len(envs), dtype=int)
    planner_steps = np.zeros(len(envs), dtype=int)
    tells_planner = True  # does the policy say when the planner acted? (it does on every call or never)

    def start(slot: int) -> None:
        if not queue:
            slot_job[slot] = None
            return
        k, seed = queue.pop(0)
        slot_job[slot] = (k, int(seed))
        obs[slot], _ = envs[slot].reset(seed=int(seed))
        totals[slot], steps[slot], planner_steps[slot] = 0.0, 0, 0
        if observe:
            observe(k, sims[slot], obs[slot])

    for slot in range(len(envs)):
        start(slot)
    while any(job is not None for job in slot_job):
        live = [s for s, job in enumerate(slot_job) if job is not None]
        actions, planner_acted = policy.act(obs[live], [sims[s] for s in live])
        tells_planner = planner_acted is not None
        for j, (s, action) in enumerate(zip(live, actions)):
            obs[s], reward, terminated, truncated, info = envs[s].step(action)
            totals[s] += reward
            steps[s] += 1
            if tells_planner:
                planner_steps[s] += bool(planner_acted[j])
            k, seed = slot_job[s]
            if observe:
                observe(k, sims[s], obs[s])
            if terminated or truncated:
                results[k] = Episode(seed, int(steps[s]), info["is_success"], info["captured"], info["timed_out"],
                                     float(totals[s]), int(planner_steps[s]) if tells_planner else None)
                if progress:
                    progress(1)
                start(s)
    for env in envs:
        env.close()
    return [results[k] for k in range(len(seeds))]


def read_episodes(path) -> list[Episode]:
    """The episodes of an ``episodes.csv`` written by an evaluation."""
    return [Episode(**row) for row in read_rows(path)]


class EpisodeDigest:
    """An ``observe`` hook that hashes everything an episode shows: after the reset and every step, the evader's and
    every pursuer's position and velocity and the observation, bit for bit, per episode (``digests[k]``, sha256
    hex). Two runs that play the same episodes give the same digests; any change to a start state, the physics,
    the sensors or the policy's actions changes them."""

    def __init__(self):
        self._hashes: dict[int, "hashlib._Hash"] = {}

    def __call__(self, k: int, env: ConfinementEscapeEnv, obs: np.ndarray) -> None:
        h = self._hashes.setdefault(k, hashlib.sha256())
        for array in (env.evader_position, env.pursuer_positions, env.pursuer_velocities, obs):
            h.update(np.ascontiguousarray(array).tobytes())

    @property
    def digests(self) -> list[str]:
        return [self._hashes[k].hexdigest() for k in sorted(self._hashes)]

    def combined(self) -> str:
        """One sha256 over every episode's digest, in seed order."""
        return hashlib.sha256("".join(self.digests).encode()).hexdigest()


def episodes_digest(env_kwargs: dict, policy: Policy, seeds: Sequence[int], batch: int = 64) -> str:
    """The combined :class:`EpisodeDigest` of ``policy`` playing one episode per seed: equal digests, equal
    episodes."""
    digest = EpisodeDigest()
    run_episodes(env_kwargs, policy, seeds, batch, observe=digest)
    return digest.combined()
