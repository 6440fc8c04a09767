"""SR2L: scaffolding reflection in RL (paper Algorithm 1) as a small subclass of SB3's SAC.

Each training step the actor's action ``a_r`` and the planner's ``a_p`` are scored by their
predicted one-step rewards ``r_r``, ``r_p`` (:func:`cep.reward.predict_reward`, which never steps
the simulation). ``D_f = (r_r - r_p) / |r_p + eps| * 100`` (Eq. diff); when ``D_f < -beta`` the
planner's action is executed and the transition is stored with ``r_r - |r_p - r_r|`` (Eqs.
scaf_action, scaf_reward), otherwise the actor's with ``r_r``. Which action a take-over
transition carries is ``scaffold.store_action``: the actor's by default (the penalised reward
describes it), the executed planner's for Algorithm 1 read literally. Only two SAC hooks change:
``_sample_action`` (what is executed and stored) and ``_store_transition`` (the stored reward).
Buffer, losses, logging and saving stay SB3's; evaluation uses the actor alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch as th
from stable_baselines3 import SAC
from stable_baselines3.common.vec_env import DummyVecEnv

from cep.config import ScaffoldConfig
from cep.planner import PotentialField
from cep.reward import predict_reward


def percentage_difference(r_r, r_p, epsilon: float):
    """Eq. (diff): D_f = (r_r - r_p) / |r_p + eps| * 100 (floats or arrays)."""
    return (r_r - r_p) / abs(r_p + epsilon) * 100.0


def planner_takes_over(d_f, beta: float):
    """Eqs. (scaf_action, scaf_reward): the planner acts where D_f < -beta."""
    return d_f < -beta


def scaffold_reward(r_r: np.ndarray, r_p: np.ndarray, takeover: np.ndarray, env_reward: np.ndarray,
                    planner_reward: str = "penalised") -> np.ndarray:
    """Eq. (scaf_reward): r_r where the actor acted; where the planner did, r_r - |r_p - r_r| ("penalised",
    the paper) or the env's actual reward of the planner's action ("actual", an ablation)."""
    when_planner = r_r - np.abs(r_p - r_r) if planner_reward == "penalised" else env_reward
    return np.where(takeover, when_planner, r_r)


@dataclass
class ScaffoldChoice:
    """What the scaffold decided for the step in flight (one entry per env)."""

    takeover: np.ndarray
    r_r: np.ndarray
    r_p: np.ndarray
    d_f: np.ndarray
    planner_action: np.ndarray


class SR2L(SAC):
    """SAC with the potential-field scaffold. ``scaffold`` holds beta and the ablation switches."""

    def __init__(self, policy, env, scaffold: ScaffoldConfig | None = None, planner: PotentialField | None = None,
                 **kwargs):
        self.scaffold = scaffold or ScaffoldConfig()
        self.planner = planner or PotentialField()
        self._choice: ScaffoldChoice | None = None
        self._fade_rng = np.random.default_rng(kwargs.get("seed"))
        self.reset_scaffold_stats()
        super().__init__(policy, env, **kwargs)

    # -- the scaffold ------------------------------------------------------------------------
    def scaffold_active(self) -> bool:
        """Is the scaffold consulted this step? (``fade_steps``: gone after N env steps, hard or linear.)"""
        n = self.scaffold.fade_steps
        if n is None:
            return True
        if self.scaffold.fade == "hard":
            return self.num_timesteps < n
        return bool(self._fade_rng.random() < 1.0 - self.num_timesteps / n)

    def _inner_envs(self):
        if not isinstance(self.env, DummyVecEnv):
            raise TypeError("SR2L reads each env's sensed state directly: train it on a DummyVecEnv")
        cached = getattr(self, "_inner_cache", None)
        if cached is None or cached[0] is not self.env:  # walking the wrappers every step costs ~1 us an env
            self._inner_cache = cached = (self.env, [env.unwrapped for env in self.env.envs])
        return cached[1]

    def _critic_values(self, *actions: np.ndarray) -> list[np.ndarray]:
        """min twin Q(s, a) of the current observations for each batch of (unscaled) actions, in one critic call."""
        obs, _ = self.policy.obs_to_tensor(self._last_obs)
        scaled = np.concatenate([self.policy.scale_action(a) for a in actions])
        with th.no_grad():
            q = th.cat(self.critic(obs.repeat(len(actions), 1),
                                   th.as_tensor(scaled, dtype=th.float32, device=self.device)), dim=1)
        return list(q.min(dim=1).values.cpu().numpy().reshape(len(actions), -1))

    def choose(self, actor_action: np.ndarray) -> tuple[np.ndarray, ScaffoldChoice]:
        """Algorithm 1 for one batch of actor actions: the executed actions and the decision.

        Per env with plain floats: with one or a few envs, numpy's per-call overhead on length-1
        arrays would cost more than the planner and both estimates together.
        """
        envs = self._inner_envs()
        n = len(envs)
        planner_action = np.empty_like(actor_action)
        r_r, r_p = np.empty(n), np.empty(n)
        for i, env in enumerate(envs):
            sensed = env.sensed
            planner_action[i] = self.planner.action(sensed)
            r_r[i] = predict_reward(sensed, actor_action[i], env.boundary, env.reward_params)
            r_p[i] = predict_reward(sensed, planner_action[i], env.boundary, env.reward_params)
        if self.scaffold.comparator == "critic":
            score_r, score_p = self._critic_values(actor_action, planner_action)
        else:
            score_r, score_p = r_r, r_p
        eps, beta = self.scaffold.epsilon, self.scaffold.beta
        executed, takeover, d_f = actor_action.copy(), np.zeros(n, dtype=bool), np.empty(n)
        for i in range(n):
            d_f[i] = percentage_difference(float(score_r[i]), float(score_p[i]), eps)
            if planner_takes_over(d_f[i], beta):
                takeover[i] = True
                executed[i] = planner_action[i]
        return executed, ScaffoldChoice(takeover, r_r, r_p, d_f, planner_action)

    # -- the two SAC hooks ---------------------------------------------------------------------
    def _sample_action(self, learning_starts, action_noise=None, n_envs=1):
        action, buffer_action = super()._sample_action(learning_starts, action_noise, n_envs)
        self._choice = None
        if not self.scaffold_active():
            return action, buffer_action
        executed, self._choice = self.choose(action)
        self._record(self._choice)
        if self.scaffold.store_action == "executed":
            buffer_action = self.policy.scale_action(executed)
        return executed, buffer_action

    def _store_transition(self, replay_buffer, buffer_action, new_obs, reward, dones, infos):
        if self._choice is not None and self.scaffold.store_action == "both":
            self._store_planner_transition(replay_buffer, new_obs, dones, infos)
        if self._choice is not None:
            c = self._choice
            reward = scaffold_reward(c.r_r, c.r_p, c.takeover, reward, self.scaffold.planner_reward).astype(
                np.float32)
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)

    def _store_planner_transition(self, replay_buffer, new_obs, dones, infos) -> None:
        """``store_action=both`` (beyond the paper): also the planner's action with its estimated reward r_p.

        Its next state is the one actually reached, an approximation when the actor's action was
        executed; with the paper's gamma = 0.001 the target hardly depends on it.
        """
        next_obs = np.array(new_obs, copy=True)
        for i, done in enumerate(dones):
            if done and infos[i].get("terminal_observation") is not None:
                next_obs[i] = infos[i]["terminal_observation"]
        c = self._choice
        replay_buffer.add(self._last_obs, next_obs, self.policy.scale_action(c.planner_action),
                          c.r_p.astype(np.float32), dones, infos)

    # -- statistics for logging ------------------------------------------------------------------
    def _record(self, choice: ScaffoldChoice) -> None:
        self._stats_steps += len(choice.takeover)
        self._stats_takeovers += int(choice.takeover.sum())
        self._stats_d_f.extend(choice.d_f.tolist())

    def reset_scaffold_stats(self) -> None:
        self._stats_steps, self._stats_takeovers, self._stats_d_f = 0, 0, []

    def pop_scaffold_stats(self) -> dict:
        """Planner take-over rate and D_f statistics since the last call (then reset)."""
        if not self._stats_steps:
            out = {"takeover_rate": 0.0, "consulted_steps": 0}
        else:
            d_f = np.asarray(self._stats_d_f)
            out = {"takeover_rate": self._stats_takeovers / self._stats_steps, "consulted_steps": self._stats_steps,
                   "d_f_median": float(np.median(d_f)), "d_f_mean_clipped": float(np.clip(d_f, -1000, 1000).mean())}
        self.reset_scaffold_stats()
        return out

    def _excluded_save_params(self) -> list[str]:
        return super()._excluded_save_params() + ["_choice", "_stats_steps", "_stats_takeovers", "_stats_d_f",
                                                  "_inner_cache"]
