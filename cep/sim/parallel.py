"""The confinement escape game for several agents: a PettingZoo ``ParallelEnv`` over the same simulator.

    env = cep.parallel_env(n_pursuers=10)                 # the evader and pursuer_0..9 all act
    env = cep.parallel_env(learners=[], evader="agent")   # the evader alone acts: the single-agent game
    env = cep.parallel_env(evader=PotentialField())       # the pursuers act against a planner

Agents: ``evader`` (unless ``evader`` is a planner, which then drives it) and ``pursuer_i`` for each i in
``learners`` (default: every pursuer); the other pursuers follow ``pursuit`` (any strategy of
:mod:`cep.sim.pursuit`, the paper's by default). ``residual=True``: a learner's command is added to what ``pursuit``
commands it (residual learning: zero actions play ``pursuit`` itself). Every other keyword is
:class:`cep.sim.env.ConfinementEscapeEnv`'s, and reset options are its own (``evader``, ``pursuers``).

The evader's observation, action and reward are the single-agent env's. A pursuer acts with a velocity command in
``[-1, 1]^2`` times Vp_max (the norm clipped to 1) and observes what it senses, ``3 * pursuer_rays + 3`` values in the
world frame, ray k at ``2 pi k / pursuer_rays``: along each ray over its own R_p, the range to the evader (a disc of
the pursuer radius) and to the nearest other pursuer, each as range / R_p (1: nothing there); the boundary levels
``1 - b_k / R_b`` clipped to [0, 1]; its velocity / Vp_max; and t_f. Its reward each step: ``capture_reward`` when
the evader is captured, ``-escape_penalty`` when it escapes, and ``closing_weight * (d_t - d_t+1) / (Vp_max dt)``
while it senses the evader at d_t (how much of its top speed it closed), 0 otherwise.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Sequence

import numpy as np
from gymnasium import spaces
from numba import njit

from cep.sim import checks
from cep.sim.env import ConfinementEscapeEnv
from cep.sim.extras import require
from cep.sim.geometry import ray_directions, ray_ranges
from cep.sim.pursuit import Commanded, pursuit_strategy

ParallelEnv = require("pettingzoo", "cep.parallel_env (the PettingZoo game)").ParallelEnv

EVADER = "evader"


def pursuer_observation_size(rays: int) -> int:
    """A pursuer's observation: three values a ray (:func:`pursuer_observations`), then the evader's bearing (two) and
    the time left."""
    return 3 * rays + 3


def pursuer_name(i: int) -> str:
    return f"pursuer_{i}"


class ConfinementEscapeParallelEnv(ParallelEnv):
    """The evader and the pursuers as PettingZoo agents (the module docstring)."""

    metadata = {"name": "cep_confinement_escape_v0", "render_modes": ["rgb_array"], "is_parallelizable": True}

    def __init__(self, learners: Sequence[int] | str = "all", evader: Any = "agent", pursuit: Any = None,
                 pursuer_rays: int = 16, capture_reward: float = 1.0, escape_penalty: float = 1.0,
                 closing_weight: float = 0.1, residual: bool = False, **env_kwargs):
        self._made_with = dict(learners=learners, evader=evader, pursuit=pursuit, pursuer_rays=pursuer_rays,
                               capture_reward=capture_reward, escape_penalty=escape_penalty,
                               closing_weight=closing_weight, residual=residual, **env_kwargs)
        n = int(env_kwargs.get("n_pursuers", 30))
        self.learners = tuple(range(n)) if learners == "all" else tuple(int(i) for i in learners)
        for i in self.learners:
            checks.integer("learners", i, low=0, high=max(n - 1, 0))
        checks.require(evader == "agent" or callable(getattr(evader, "action", None)) or
                       callable(getattr(evader, "act", None)), "evader", evader,
                       "must be 'agent' (it acts), a planner (action(sensed)) or a policy (act(obs, envs)) that "
                       "drives it")
        checks.integer("pursuer_rays", pursuer_rays, low=1, high=3600)
        for name, value in dict(capture_reward=capture_reward, escape_penalty=escape_penalty,
                                closing_weight=closing_weight).items():
            checks.number(name, value, low=0.0)
        base = pursuit_strategy(pursuit)
        # with no learner the base strategy itself: the paper's then plays its compiled fast path
        strategy = Commanded(base, self.learners, residual=bool(residual)) if self.learners else base
        self.env = ConfinementEscapeEnv(pursuit=strategy, **env_kwargs)
        self.evader_driver = None if evader == "agent" else evader
        self.pursuer_rays, self.capture_reward, self.escape_penalty = int(pursuer_rays), capture_reward, escape_penalty
        self.closing_weight = closing_weight
        self.possible_agents = ([EVADER] if self.evader_driver is None else []) + [pursuer_name(i)
                                                                                   for i in self.learners]
        self.agents: list[str] = []
        self.render_mode = self.env.render_mode
        self._directions = ray_directions(self.pursuer_rays)
        self._observation_spaces: dict[str, spaces.Space] = {}
        self._action_spaces: dict[str, spaces.Space] = {}
        self._chase_speed = self.env.pursuer_speed_range[1]

    # -- spaces ---------------------------------------------------------------------------------------------------
    def observation_space(self, agent: str) -> spaces.Space:
        """The agent's observation space: the same object at every call (PettingZoo seeds it)."""
        if agent not in self._observation_spaces:
            n = self.pursuer_rays  # pursuer_observation_size(n) values
            low = np.concatenate([np.zeros(3 * n), [-1.0, -1.0, 0.0]]).astype(np.float32)
            high = np.concatenate([np.ones(3 * n), [1.0, 1.0, 0.5]]).astype(np.float32)
            self._observation_spaces[agent] = self.env.observation_space if agent == EVADER else spaces.Box(
                low, high, dtype=np.float32)
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        """The agent's velocity command: the same object at every call (PettingZoo seeds it)."""
        if agent not in self._action_spaces:
            self._action_spaces[agent] = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        return self._action_spaces[agent]

    # -- episode --------------------------------------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: dict | None = None):
        options = dict(options or {})
        foreign = sorted(set(options) - {"evader", "pursuers"})
        if foreign:
            warnings.warn(f"reset option(s) {foreign} are not the env's (evader, pursuers): not used", stacklevel=2)
        evader_obs, info = self.env.reset(seed=seed, options={k: v for k, v in options.items() if k not in foreign})
        self.agents = list(self.possible_agents)
        self._evader_obs = evader_obs
        observations = self._observations(evader_obs)
        return observations, {agent: dict(info) for agent in self.agents}

    def step(self, actions: dict):
        env = self.env
        if self.learners:
            external = env.pursuit.external
            for i in self.learners:
                a = np.asarray(actions[pursuer_name(i)], dtype=np.float64)
                norm = math.hypot(a[0], a[1])
                external[i] = (a / norm if norm > 1.0 else a) * self._chase_speed
        before = env.pursuer_positions.copy(), env.evader_position.copy(), env.sensing_radii.copy()
        evader_action = actions[EVADER] if self.evader_driver is None else self._driven_evader_action()
        evader_obs, reward, terminated, truncated, info = env.step(evader_action)
        self._evader_obs = evader_obs
        rewards = self._pursuer_rewards(*before, info)
        if self.evader_driver is None:
            rewards[EVADER] = float(reward)
        observations = self._observations(evader_obs)
        done = terminated or truncated
        agents = list(self.agents)
        if done:
            self.agents = []
        return (observations, {a: rewards[a] for a in agents}, {a: bool(terminated) for a in agents},
                {a: bool(truncated) for a in agents}, {a: dict(info) for a in agents})

    def _driven_evader_action(self) -> np.ndarray:
        driver = self.evader_driver
        if callable(getattr(driver, "act", None)):  # a policy of cep.agents.policies, on its own observation
            return driver.act(self._evader_obs[None], [self.env])[0][0]
        return driver.action(self.env.sensed)

    def _pursuer_rewards(self, positions, evader, radii, info) -> dict:
        env = self.env
        gap_before = np.hypot(*(positions - evader).T)
        gap_after = np.hypot(*(env.pursuer_positions - env.evader_position).T)
        closing = np.where(gap_before <= radii, (gap_before - gap_after) / (self._chase_speed * env.dt), 0.0)
        ending = self.capture_reward if info["captured"] else -self.escape_penalty if info["is_success"] else 0.0
        return {pursuer_name(i): float(ending + self.closing_weight * closing[i]) for i in self.learners}

    def _observations(self, evader_obs: np.ndarray) -> dict:
        out = {EVADER: evader_obs} if self.evader_driver is None else {}
        if not self.learners:
            return out
        env = self.env
        observed = pursuer_observations(env.pursuer_positions, env.pursuer_velocities, env.sensing_radii,
                                        env.evader_position, env.pursuer_radius, self._chase_speed, self._directions,
                                        env.boundary.a, env.boundary.e, env.max_boundary_distance,
                                        float(env.t), float(env.t_max), np.array(self.learners, dtype=np.int64))
        for row, i in enumerate(self.learners):
            out[pursuer_name(i)] = observed[row]
        return out

    def __reduce__(self):
        """A copy is a fresh game made with the same arguments (the physics' C objects do not pickle): what
        SuperSuit's vector envs make of the env they are given."""
        return _remade, (self._made_with,)

    def render(self):
        return self.env.render()

    def close(self):
        self.env.close()

    @property
    def unwrapped(self):
        return self


def _remade(kwargs: dict) -> "ConfinementEscapeParallelEnv":
    return ConfinementEscapeParallelEnv(**kwargs)


def parallel_env(**kwargs) -> ConfinementEscapeParallelEnv:
    """The multi-agent game (:class:`ConfinementEscapeParallelEnv`); every keyword is its own or the env's."""
    return ConfinementEscapeParallelEnv(**kwargs)


@njit(cache=True)
def _ray_circle(ox, oy, dx, dy, cx, cy, r):
    """The distance along the unit ray (ox, oy) + s (dx, dy), s >= 0, to the circle of centre (cx, cy) and radius r
    (inf if it misses; 0 from inside)."""
    fx, fy = ox - cx, oy - cy
    c = fx * fx + fy * fy - r * r
    if c <= 0.0:
        return 0.0
    b = fx * dx + fy * dy
    disc = b * b - c
    if b > 0.0 or disc < 0.0:
        return np.inf
    return -b - math.sqrt(disc)


@njit(cache=True)
def pursuer_observations(positions, velocities, radii, evader, body_radius, chase_speed, directions, edge_starts,
                         edge_vectors, max_boundary_distance, t, t_max, which):
    """Each pursuer of ``which``'s observation (the module docstring): per ray its range to the evader and to the
    nearest other pursuer over its R_p, its boundary levels, its velocity / Vp_max, t_f."""
    n_rays = directions.shape[0]
    out = np.empty((which.shape[0], 3 * n_rays + 3), dtype=np.float32)
    ranges = np.empty(n_rays)
    t_f = (1.0 - t / t_max) / 2.0
    for row in range(which.shape[0]):
        i = which[row]
        ox, oy, reach = positions[i, 0], positions[i, 1], radii[i]
        for k in range(n_rays):
            dx, dy = directions[k, 0], directions[k, 1]
            to_evader = min(_ray_circle(ox, oy, dx, dy, evader[0], evader[1], body_radius), reach)
            to_pursuer = reach
            for j in range(positions.shape[0]):
                if j != i:
                    to_pursuer = min(to_pursuer, _ray_circle(ox, oy, dx, dy, positions[j, 0], positions[j, 1],
                                                             body_radius))
            out[row, k] = to_evader / reach if reach > 0 else 1.0
            out[row, n_rays + k] = to_pursuer / reach if reach > 0 else 1.0
        ray_ranges(ox, oy, directions, edge_starts, edge_vectors, ranges)
        for k in range(n_rays):
            out[row, 2 * n_rays + k] = min(max(1.0 - ranges[k] / max_boundary_distance, 0.0), 1.0)
        out[row, 3 * n_rays] = max(-1.0, min(1.0, velocities[i, 0] / chase_speed))
        out[row, 3 * n_rays + 1] = max(-1.0, min(1.0, velocities[i, 1] / chase_speed))
        out[row, 3 * n_rays + 2] = t_f
    return out
