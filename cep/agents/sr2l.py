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

import time
import warnings
from dataclasses import dataclass, replace
from typing import Callable, Optional, Sequence

import numpy as np
import torch as th
from stable_baselines3 import SAC
from stable_baselines3.common.vec_env import DummyVecEnv

from cep.agents.buffers import buffer_seed, seeded_buffer
from cep.agents.counterfactual import (Estimate, SideNStepReplayBuffer, SideReplayBuffer, counterfactual_actions,
                                       counterfactual_label)
from cep.agents.lookahead import compare_with_planner
from cep.agents.planner import Planner, PotentialField
from cep.sim import checks
from cep.sim.env import ConfinementEscapeEnv
from cep.sim.reward import predict_step

STORE_ACTIONS = ("actor", "executed", "both")
PLANNER_REWARDS = ("penalised", "actual")
COMPARATORS = ("estimator", "critic")
FADES = ("hard", "linear", "jump_start")
REWARDS = ("estimate", "env")
IMITATION_TARGETS = ("takeovers", "every_step")
MAX_COUNTERFACTUALS = 32  # extra actions per visited state (each ~16 us a step here: an estimate and a side transition)
MAX_IMITATE = 100.0
MAX_LOOKAHEAD = 100  # steps; a rollout costs ~10 us a call plus ~2-3 us a step here (two a step, under load)
MAX_CAPTURE_COST = 1e6
#: SAC's settings where cep's runs differ from stable-baselines3's own defaults, the same for IAC and SR2L (the run
#: config takes its defaults from here, so SR2L built in Python and python -m cep.train agree): the paper's discount
#: for a per-step regret, a replay buffer of 100,000 transitions, 1000 warm-up steps
SAC_DEFAULTS = {"gamma": 0.001, "buffer_size": 100_000, "learning_starts": 1000}


@dataclass
class Scaffold:
    """SR2L's scaffold (Algorithm 1) and its ablations (docs/spec.md §3); :meth:`check` validates it."""

    # percent; the planner acts when D_f < -beta. 0 (default): whenever it predicts better; the paper gives no value
    beta: float = 0.0
    epsilon: float = 1e-6  # the eps of Eq. (diff)
    # actor: the buffer keeps the actor's own action with the (penalised) reward, which is a statement about
    # that action; executed: Algorithm 1 read literally (docs/spec.md). The default deviates: executed + penalised
    # labels the planner's good action with a reward below the actor's bad one, and the actor never learns
    # (docs/deviations.md).
    store_action: str = "actor"  # actor | executed | both (beyond the paper: also the planner's action with r_p)
    # penalised: r_r - |r_p - r_r| (Eq. scaf_reward) | actual: the env's reward of the planner's action
    planner_reward: str = "penalised"
    comparator: str = "estimator"  # estimator: one-step reward estimates | critic: min twin Q(s, a)
    fade_steps: Optional[int] = None  # null: scaffold for the whole run; N: gone after N env steps
    # hard: on until fade_steps | linear: consulted with probability 1 - t / fade_steps | jump_start (beyond the
    # paper, jump-start RL): on for the first t_max * (1 - t / fade_steps) steps of each episode, the actor after
    # them; the imitation copies only those steps' take-overs, so scaffold and imitation fade out together
    fade: str = "hard"
    # estimate: Algorithm 1's rewards (r_r, or the penalised r_r on a take-over), the one-step estimator's |
    # env (beyond the paper, for a long horizon): true transitions, the executed action with the env's own reward,
    # terminal step included; needs store_action=executed
    reward: str = "estimate"
    # counterfactual reflection (beyond the paper, cep.agents.counterfactual): K extra estimator-labelled actions
    # per visited state in a side buffer; 0: none
    counterfactuals: int = 0
    counterfactual_noise: float = 0.3  # std of the perturbation of the actor's action (actions in [-1, 1])
    # distil the scaffold (beyond the paper): after each SAC update, one actor step on
    # imitate * mean |mu(s) - a_p|^2 over states where the planner took over (mu: the deterministic actor); 0: off,
    # as in the paper (docs/deviations.md: the actor alone copies its scaffold far better with it)
    imitate: float = 1.0
    # DAgger for the distillation (beyond the paper): the fraction of training steps (drawn per env and step) on
    # which the actor's own action is executed although the comparator chose the planner's; the planner's action
    # is still remembered for the imitation there, so the memory covers states the actor alone reaches. 0: off
    dagger: float = 0.0
    # what the distillation copies (beyond the paper): takeovers: the planner's action where it took over |
    # every_step: the comparator's choice on every step, the actor's own (sampled) action where it won, so the
    # actor is also pulled towards its samples that beat the planner
    imitate_on: str = "takeovers"
    # the comparator over a horizon (beyond the paper, cep.agents.lookahead): each action scored by its predicted
    # return over this many steps (the action, then the planner's), in [1, 100]; 1: the paper's one-step reward
    # (experiment=paper/algorithm1; why 2: docs/deviations.md)
    lookahead: int = 2
    lookahead_capture_cost: float = 10.0  # what a capture predicted within the lookahead costs (a step's regret < 1)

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
        checks.integer("counterfactuals", self.counterfactuals, low=0, high=MAX_COUNTERFACTUALS)
        checks.positive("counterfactual_noise", self.counterfactual_noise, high=2.0)
        checks.number("imitate", self.imitate, low=0.0, high=MAX_IMITATE)
        checks.number("dagger", self.dagger, low=0.0, high=1.0)
        checks.require(self.dagger == 0 or self.imitate > 0, "dagger", self.dagger,
                       "labels take-overs for the distillation: it needs imitate > 0")
        checks.choice("imitate_on", self.imitate_on, IMITATION_TARGETS)
        checks.require(self.imitate_on == "takeovers" or self.imitate > 0, "imitate_on", self.imitate_on,
                       "chooses what the distillation copies: it needs imitate > 0")
        checks.integer("lookahead", self.lookahead, low=1, high=MAX_LOOKAHEAD)
        checks.number("lookahead_capture_cost", self.lookahead_capture_cost, low=0.0, high=MAX_CAPTURE_COST)
        checks.require(self.lookahead == 1 or self.comparator == "estimator", "lookahead", self.lookahead,
                       "a lookahead scores actions with the reward estimator: it needs comparator=estimator "
                       "(the critic compares one step: set lookahead=1)")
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


def actor_acts(choice: ScaffoldChoice, actor_action: np.ndarray, alone: np.ndarray) -> ScaffoldChoice:
    """``choice`` with the actor's own action executed (and no take-over) where ``alone`` (Scaffold.dagger)."""
    return replace(choice, executed=np.where(alone[:, None], actor_action, choice.executed),
                   takeover=choice.takeover & ~alone)


#: min twin Q of a batch of (unscaled) actions for each batch given, in one call: (obs, *actions) -> [q, ...]
CriticValues = Callable[..., list]


def scaffold_step(envs: Sequence[ConfinementEscapeEnv], actor_action: np.ndarray, planner: Planner,
                  scaffold: Scaffold, obs: np.ndarray | None = None,
                  critic_values: CriticValues | None = None) -> ScaffoldChoice:
    """Algorithm 1's decision for one batch of actor actions, one per (unwrapped) env.

    Per env with plain floats: with one or a few envs, numpy's per-call overhead on length-1
    arrays would cost more than the planner and both estimates together. The critic comparator
    scores ``obs`` with ``critic_values``.
    """
    n = len(envs)
    planner_action = np.empty((n, 2), dtype=np.float32)  # the env's action space
    r_r, r_p, score_r, score_p = np.empty((4, n))
    # the comparator's horizon (1: the estimates themselves); the critic scores one step of its own below
    horizon = scaffold.lookahead if scaffold.comparator == "estimator" else 1
    for i, env in enumerate(envs):
        _, r_r[i], r_p[i], score_r[i], score_p[i] = compare_with_planner(
            env.sensed, actor_action[i], planner, env.boundary, env.reward_params, horizon,
            scaffold.lookahead_capture_cost, out=planner_action[i])
    if scaffold.comparator == "critic":
        score_r, score_p = critic_values(obs, actor_action, planner_action)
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
    Problem" (the SR2L paper; docs/spec.md §3 for the readings we chose).

    Only two SAC hooks change: ``_sample_action`` (the scaffold decides what is executed and
    stored) and ``_store_transition`` (the stored reward). Buffer, losses, logging and saving
    stay SB3's. Train it on a ``DummyVecEnv`` of ``cep/ConfinementEscape-v1`` envs: the scaffold
    reads each env's sensed state.

    :param policy: the SAC policy (``"MlpPolicy"``)
    :param env: the training environment, a ``DummyVecEnv``
    :param scaffold: beta and the ablation switches (:class:`Scaffold`); the defaults when None
    :param planner: the scaffold's planner; ``PotentialField()`` when None
    :param capture_penalty: the training capture penalty at step t (``train.capture_penalty``), which the
        counterfactual labels of predicted captures carry in ``reward=env`` mode; None: none
    :param kwargs: every other argument of :class:`stable_baselines3.SAC`; those of :data:`SAC_DEFAULTS` default to
        cep's values there (a run's defaults), the rest to SB3's
    """

    def __init__(self, policy, env, scaffold: Scaffold | None = None, planner: Planner | None = None,
                 capture_penalty: Callable[[int], float] | None = None, **kwargs):
        kwargs = {**SAC_DEFAULTS, **kwargs}
        self.scaffold = (scaffold or Scaffold()).check()
        self.planner = planner or PotentialField()
        self.capture_penalty = capture_penalty
        self._choice: ScaffoldChoice | None = None
        self._labels: ScaffoldChoice | None = None  # the comparator's own decision, remembered for the imitation
        seed = kwargs.get("seed")
        self._fade_rng = np.random.default_rng(seed)
        self._counterfactual_rng = np.random.default_rng(None if seed is None else [seed, 1])
        self._dagger_rng = np.random.default_rng(None if seed is None else [seed, 2])
        self._imitation_rng = np.random.default_rng(None if seed is None else [seed, 3])  # the imitation's batches
        self._pending: list | None = None
        self.counterfactual_seconds, self.counterfactuals_stored = 0.0, 0
        self.reset_scaffold_stats()
        super().__init__(policy, env, **kwargs)

    def _setup_model(self) -> None:
        if self.replay_buffer_class is None:  # the run's own draws (cep.agents.buffers), counterfactuals beside
            if self.scaffold.counterfactuals:  # the side buffer holds one per K per step: as many as the main one
                self.replay_buffer_class = SideNStepReplayBuffer if self.n_steps > 1 else SideReplayBuffer
                self.replay_buffer_kwargs.update(side_size=self.buffer_size, side_gamma=self.gamma)
                if self.n_steps > 1:
                    self.replay_buffer_kwargs.update(n_steps=self.n_steps, gamma=self.gamma)
                self.replay_buffer_kwargs.update(seed=buffer_seed(self.seed))
            else:
                self.replay_buffer_class, kwargs = seeded_buffer(self.n_steps, self.gamma, self.seed)
                self.replay_buffer_kwargs.update(kwargs)
        with warnings.catch_warnings():  # SB3 warns that n_steps is ignored with a custom buffer: it is passed above
            warnings.filterwarnings("ignore", message=".*n_steps.*is ignored")
            super()._setup_model()
        size = self.buffer_size if self.scaffold.imitate else 1
        self._imitation_obs = np.zeros((size, *self.observation_space.shape), dtype=np.float32)
        self._imitation_actions = np.zeros((size, 2), dtype=np.float32)
        self._imitation_next, self._imitation_count = 0, 0

    # -- the scaffold ------------------------------------------------------------------------
    def scaffold_active(self) -> bool:
        """Is the scaffold consulted this step? (``fade_steps``: gone after N env steps, hard or linear.)"""
        n = self.scaffold.fade_steps
        if n is None:
            return True
        if self.scaffold.fade in ("hard", "jump_start"):
            return self.num_timesteps < n
        return bool(self._fade_rng.random() < 1.0 - self.num_timesteps / n)

    def _beyond_jump_start(self) -> np.ndarray:
        """(n_envs,) bool: which envs are past this stage's jump-start horizon, t_max * (1 - t / fade_steps) steps
        into their episode (``fade=jump_start``)."""
        envs = self._inner_envs()
        share = 1.0 - self.num_timesteps / self.scaffold.fade_steps
        return np.array([env.t >= env.t_max * share for env in envs])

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
        self._choice = self._labels = None
        if not self.scaffold_active():
            return action, buffer_action
        self._choice = self._labels = self.choose(action)
        if self.scaffold.fade == "jump_start":
            self._choice = self._labels = actor_acts(self._labels, action, self._beyond_jump_start())
        if self.scaffold.dagger:
            self._choice = actor_acts(self._labels, action, self._dagger_rng.random(n_envs) < self.scaffold.dagger)
        self._record(self._choice)
        if self.scaffold.counterfactuals:
            self._prepare_counterfactuals(action, self._choice)
        if self.scaffold.store_action == "executed":
            buffer_action = self.policy.scale_action(self._choice.executed)
        return self._choice.executed, buffer_action

    def _store_transition(self, replay_buffer, buffer_action, new_obs, reward, dones, infos):
        if np.any(dones):  # a new episode may live in another env object (a cell mixture): look them up again
            self._inner_cache = None
        c = self._choice
        if self._pending is not None:
            self._store_counterfactuals(replay_buffer, new_obs, reward, dones, infos)
        if c is not None and self.scaffold.imitate:
            self._remember_for_imitation(self._labels)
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

    # -- counterfactual reflection (cep.agents.counterfactual) -----------------------------------------
    def _prepare_counterfactuals(self, actor_action: np.ndarray, choice: ScaffoldChoice) -> None:
        """Before the step: K actions per env and their one-step estimates, from what the evader senses now."""
        start = time.perf_counter()
        self._pending = []
        stored = choice.executed if self.scaffold.store_action == "executed" else actor_action
        for i, env in enumerate(self._inner_envs()):
            sensed = env.sensed
            actions = counterfactual_actions(self.scaffold.counterfactuals, actor_action[i], choice.planner_action[i],
                                             stored[i], self._counterfactual_rng, self.scaffold.counterfactual_noise)
            executed = choice.r_p[i] if choice.takeover[i] else choice.r_r[i]  # the executed action's estimate
            estimates = [Estimate(*predict_step(sensed, a, env.boundary, env.reward_params)) for a in actions]
            self._pending.append((actions, estimates, executed, int(sensed.t)))
        self.counterfactual_seconds += time.perf_counter() - start

    def _store_counterfactuals(self, replay_buffer, new_obs, reward, dones, infos) -> None:
        """After the step: label each pending action (it needs the executed step's reward and end) and store it."""
        start = time.perf_counter()
        for i, (actions, estimates, executed, t) in enumerate(self._pending):
            timeout = bool(infos[i].get("TimeLimit.truncated", False))
            terminal = bool(dones[i]) and not timeout
            next_obs = infos[i].get("terminal_observation", new_obs[i]) if dones[i] else new_obs[i]
            scaled = self.policy.scale_action(actions)
            for action, estimate in zip(scaled, estimates):
                penalty = self.capture_penalty(t + 1) if (self.capture_penalty and estimate.captured) else 0.0
                label = counterfactual_label(self.scaffold.reward, estimate, executed, float(reward[i]), terminal,
                                             penalty)
                if label is not None:
                    replay_buffer.add_side(self._last_obs[i], next_obs, action, label[0], label[1], timeout)
                    self.counterfactuals_stored += 1
        self._pending = None
        self.counterfactual_seconds += time.perf_counter() - start

    # -- distilling the scaffold (Scaffold.imitate) ---------------------------------------------------
    def _remember_for_imitation(self, choice: ScaffoldChoice) -> None:
        """A ring buffer of (state, planner action) where the planner took over, or of (state, the comparator's
        choice) on every step (``imitate_on``)."""
        every_step = self.scaffold.imitate_on == "every_step"
        for i in range(len(choice.takeover)) if every_step else np.flatnonzero(choice.takeover):
            self._imitation_obs[self._imitation_next] = self._last_obs[i]
            self._imitation_actions[self._imitation_next] = choice.executed[i]
            self._imitation_next = (self._imitation_next + 1) % len(self._imitation_obs)
            self._imitation_count = min(self._imitation_count + 1, len(self._imitation_obs))

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        super().train(gradient_steps, batch_size)
        if self.scaffold.imitate and self._imitation_count >= batch_size:
            for _ in range(gradient_steps):
                loss = self.imitation_step(batch_size)
            self.logger.record("train/imitation_loss", loss)

    def imitation_step(self, batch_size: int) -> float:
        """One actor step on ``imitate * mean |mu(s) - a_p|^2`` over a batch of remembered take-overs; the loss."""
        index = self._imitation_rng.integers(0, self._imitation_count, batch_size)
        obs = th.as_tensor(self._imitation_obs[index], device=self.device)
        target = th.as_tensor(self.policy.scale_action(self._imitation_actions[index]), device=self.device)
        loss = self.scaffold.imitate * ((self.actor(obs, deterministic=True) - target) ** 2).sum(dim=1).mean()
        self.actor.optimizer.zero_grad()
        loss.backward()
        self.actor.optimizer.step()
        return float(loss.item())

    def save_imitation_memory(self, path) -> None:
        """The memory of states to imitate (``Scaffold.imitate``), which SB3's ``save`` leaves out as it does the
        replay buffer: a checkpoint carries it so that a resumed run imitates what the uninterrupted one would."""
        n = self._imitation_count
        np.savez(path, obs=self._imitation_obs[:n], actions=self._imitation_actions[:n],
                 next=np.int64(self._imitation_next), count=np.int64(n))

    def load_imitation_memory(self, path) -> None:
        """The memory :meth:`save_imitation_memory` wrote, back in place."""
        with np.load(path) as saved:
            n = int(saved["count"])
            self._imitation_obs[:n], self._imitation_actions[:n] = saved["obs"], saved["actions"]
            self._imitation_next, self._imitation_count = int(saved["next"]), n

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
        return super()._excluded_save_params() + ["_choice", "_labels", "_stats_steps", "_stats_takeovers",
                                                  "_stats_d_f",
                                                  "_inner_cache", "capture_penalty", "_pending", "_imitation_obs",
                                                  "counterfactual_seconds", "counterfactuals_stored",
                                                  "_imitation_actions", "_imitation_next", "_imitation_count"]
