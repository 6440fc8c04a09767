"""SR2L: scaffolding reflection in RL (paper Algorithm 1) as a small subclass of SB3's SAC.

Each step the actor's action ``a_r`` and the planner's ``a_p`` are scored by their predicted
one-step rewards ``r_r``, ``r_p`` (:func:`cep.sim.reward.predict_reward`, which never steps the
simulation). ``D_f = (r_r - r_p) / |r_p + eps| * 100`` (Eq. diff); when ``D_f < -beta`` the
planner's action is executed and the transition is stored with ``r_r - |r_p - r_r|`` (Eqs.
scaf_action, scaf_reward), otherwise the actor's with ``r_r``. :func:`scaffold_step` is that
decision for a batch of envs; training (:class:`SR2L`) and deployment
(:class:`cep.agents.policies.DeployedSR2L`) both call it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional, Sequence

import numpy as np
import torch as th
from stable_baselines3 import SAC
from stable_baselines3.common.vec_env import DummyVecEnv

from cep.agents.planner import PotentialField
from cep.sim import checks
from cep.sim.env import ConfinementEscapeEnv
from cep.sim.reward import predict_reward

STORE_ACTIONS = ("actor", "executed", "both")
PLANNER_REWARDS = ("penalised", "actual")
COMPARATORS = ("estimator", "critic")
FADES = ("hard", "linear")
REWARDS = ("estimate", "env")


@dataclass
class Scaffold:
    """SR2L's scaffold (Algorithm 1) and its ablations (SPEC 3); :meth:`check` validates it."""

    beta: float = 10.0  # percent; the planner acts when D_f < -beta (0: whenever it predicts better)
    epsilon: float = 1e-6  # the eps of Eq. (diff)
    # actor: the buffer keeps the actor's own action with the (penalised) reward, which is a statement about
    # that action; executed: Algorithm 1 read literally (SPEC 3). Default deviates: executed + penalised
    # labels the planner's good action with a reward below the actor's bad one, and the actor never learns
    # (0.0% escape after 100 episodes vs 90.5% with actor; see the README).
    store_action: str = "actor"  # actor | executed | both (beyond the paper: also the planner's action with r_p)
    # penalised: r_r - |r_p - r_r| (Eq. scaf_reward) | actual: the env's reward of the planner's action
    planner_reward: str = "penalised"
    comparator: str = "estimator"  # estimator: one-step reward estimates | critic: min twin Q(s, a)
    fade_steps: Optional[int] = None  # null: scaffold for the whole run; N: gone after N env steps
    fade: str = "hard"  # hard: on until fade_steps | linear: consulted with probability 1 - t / fade_steps
    # estimate: Algorithm 1's rewards (r_r, or the penalised r_r on a take-over), the one-step estimator's |
    # env (beyond the paper, for a long horizon): true transitions, the executed action with the env's own reward,
    # terminal step included; needs store_action=executed
    reward: str = "estimate"

    def check(self) -> "Scaffold":
        """Raise :class:`cep.sim.checks.ParameterError` naming the first bad field; return self."""
        checks.number("beta", self.beta, low=0.0, high=100.0)
        checks.positive("epsilon", self.epsilon)
        checks.choice("store_action", self.store_action, STORE_ACTIONS)
        checks.choice("planner_reward", self.planner_reward, PLANNER_REWARDS)
        checks.choice("comparator", self.comparator, COMPARATORS)
        checks.choice("fade", self.fade, FADES)
        if self.fade_steps is not None:
            checks.integer("fade_steps", self.fade_steps, low=1)
        checks.require(self.planner_reward != "actual" or self.store_action == "executed", "planner_reward",
                       self.planner_reward, "'actual' is the reward of the executed planner action: it needs "
                       "store_action=executed")
        checks.choice("reward", self.reward, REWARDS)
        checks.require(self.reward != "env" or self.store_action == "executed", "reward", self.reward,
                       "'env' stores true transitions, the executed action with its reward: it needs "
                       "store_action=executed")
        return self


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
    """What the scaffold decided for one step of a batch of envs (one entry per env)."""

    executed: np.ndarray  # (n, 2) the actions to execute
    takeover: np.ndarray  # (n,) bool: the planner acts
    r_r: np.ndarray  # (n,) the actor's predicted reward
    r_p: np.ndarray  # (n,) the planner's predicted reward
    d_f: np.ndarray  # (n,) Eq. (diff) on the comparator's scores
    planner_action: np.ndarray  # (n, 2)


#: min twin Q of a batch of (unscaled) actions for each batch given, in one call: (obs, *actions) -> [q, ...]
CriticValues = Callable[..., list]


def scaffold_step(envs: Sequence[ConfinementEscapeEnv], actor_action: np.ndarray, planner: PotentialField,
                  scaffold: Scaffold, obs: np.ndarray | None = None,
                  critic_values: CriticValues | None = None) -> ScaffoldChoice:
    """Algorithm 1's decision for one batch of actor actions, one per (unwrapped) env.

    Per env with plain floats: with one or a few envs, numpy's per-call overhead on length-1
    arrays would cost more than the planner and both estimates together. The critic comparator
    scores ``obs`` with ``critic_values``.
    """
    n = len(envs)
    planner_action = np.empty_like(actor_action)
    r_r, r_p = np.empty(n), np.empty(n)
    for i, env in enumerate(envs):
        sensed = env.sensed
        planner_action[i] = planner.action(sensed)
        r_r[i] = predict_reward(sensed, actor_action[i], env.boundary, env.reward_params)
        r_p[i] = predict_reward(sensed, planner_action[i], env.boundary, env.reward_params)
    if scaffold.comparator == "critic":
        score_r, score_p = critic_values(obs, actor_action, planner_action)
    else:
        score_r, score_p = r_r, r_p
    eps, beta = scaffold.epsilon, scaffold.beta
    executed, takeover, d_f = actor_action.copy(), np.zeros(n, dtype=bool), np.empty(n)
    for i in range(n):
        d_f[i] = percentage_difference(float(score_r[i]), float(score_p[i]), eps)
        if planner_takes_over(d_f[i], beta):
            takeover[i] = True
            executed[i] = planner_action[i]
    return ScaffoldChoice(executed, takeover, r_r, r_p, d_f, planner_action)


class SR2L(SAC):
    """Soft Actor-Critic with the potential-field scaffold of Algorithm 1 (SR2L).

    Paper: "Scaffolding Reflection in Reinforcement Learning Framework for Confinement Escape
    Problem" (the SR2L paper; SPEC.md section 3 for the readings we chose).

    Only two SAC hooks change: ``_sample_action`` (the scaffold decides what is executed and
    stored) and ``_store_transition`` (the stored reward). Buffer, losses, logging and saving
    stay SB3's. Train it on a ``DummyVecEnv`` of ``cep/ConfinementEscape-v0`` envs: the scaffold
    reads each env's sensed state.

    :param policy: the SAC policy (``"MlpPolicy"``)
    :param env: the training environment, a ``DummyVecEnv``
    :param scaffold: beta and the ablation switches (:class:`Scaffold`); the defaults when None
    :param planner: the scaffold's planner; ``PotentialField()`` when None
    :param kwargs: every other argument of :class:`stable_baselines3.SAC`
    """

    def __init__(self, policy, env, scaffold: Scaffold | None = None, planner: PotentialField | None = None,
                 **kwargs):
        self.scaffold = (scaffold or Scaffold()).check()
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

    def scaffold_after_training(self) -> bool:
        """Does the scaffold still act once training has ended (no fade, or a fade not yet complete)?"""
        n = self.scaffold.fade_steps
        return n is None or self.num_timesteps < n

    def _inner_envs(self) -> list[ConfinementEscapeEnv]:
        if not isinstance(self.env, DummyVecEnv):
            raise TypeError("SR2L reads each env's sensed state directly: train it on a DummyVecEnv")
        cached = getattr(self, "_inner_cache", None)
        if cached is None or cached[0] is not self.env:  # walking the wrappers every step costs ~1 us an env
            self._inner_cache = cached = (self.env, [env.unwrapped for env in self.env.envs])
        return cached[1]

    def critic_values(self, obs: np.ndarray, *actions: np.ndarray) -> list[np.ndarray]:
        """min twin Q(obs, a) for each batch of (unscaled) actions, in one critic call."""
        obs_tensor, _ = self.policy.obs_to_tensor(obs)
        scaled = np.concatenate([self.policy.scale_action(a) for a in actions])
        with th.no_grad():
            q = th.cat(self.critic(obs_tensor.repeat(len(actions), 1),
                                   th.as_tensor(scaled, dtype=th.float32, device=self.device)), dim=1)
        return list(q.min(dim=1).values.cpu().numpy().reshape(len(actions), -1))

    def choose(self, actor_action: np.ndarray) -> ScaffoldChoice:
        """Algorithm 1 for the batch of actor actions of the step in flight (the training envs)."""
        return scaffold_step(self._inner_envs(), actor_action, self.planner, self.scaffold, self._last_obs,
                             self.critic_values)

    # -- the two SAC hooks ---------------------------------------------------------------------
    def _sample_action(self, learning_starts, action_noise=None, n_envs=1):
        action, buffer_action = super()._sample_action(learning_starts, action_noise, n_envs)
        self._choice = None
        if not self.scaffold_active():
            return action, buffer_action
        self._choice = self.choose(action)
        self._record(self._choice)
        if self.scaffold.store_action == "executed":
            buffer_action = self.policy.scale_action(self._choice.executed)
        return self._choice.executed, buffer_action

    def _store_transition(self, replay_buffer, buffer_action, new_obs, reward, dones, infos):
        if np.any(dones):  # a new episode may live in another env object (a cell mixture): look them up again
            self._inner_cache = None
        c = self._choice
        if c is not None and self.scaffold.store_action == "both":
            # beyond the paper: the planner's action with its estimated reward r_p. Its next state is the one
            # actually reached, an approximation when the actor's action was executed; with the paper's
            # gamma = 0.001 the target hardly depends on it.
            self._store_extra_transition(replay_buffer, self.policy.scale_action(c.planner_action), new_obs,
                                         c.r_p.astype(np.float32), dones, infos)
        if c is not None and self.scaffold.reward == "estimate":
            reward = scaffold_reward(c.r_r, c.r_p, c.takeover, reward, self.scaffold.planner_reward).astype(
                np.float32)
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)

    def _store_extra_transition(self, replay_buffer, buffer_action, new_obs, reward, dones, infos) -> None:
        """One more transition from the same state, through SB3's own handling of terminal observations."""
        last_obs, last_original_obs = self._last_obs, getattr(self, "_last_original_obs", None)
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)
        self._last_obs, self._last_original_obs = last_obs, last_original_obs  # the step's own transition follows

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
