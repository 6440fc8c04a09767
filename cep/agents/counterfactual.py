"""Counterfactual reflection (beyond the paper; issue 8): teach the critic about actions not taken.

SR2L's one-step estimator (:func:`cep.sim.reward.predict_step`) labels any action without
stepping the simulation, so every visited state can carry K extra transitions besides the one
stored: the one of {actor's, planner's} action that the main buffer does not get (with the default
``store_action=actor`` the planner's, labelled with its own estimate r_p), a Gaussian perturbation
of the actor's, and a uniform sample, cycling in that order. They live in a side buffer that the
replay buffer samples in proportion to its share of all stored transitions, so the main buffer's
sequences (and n-step returns) stay intact; side transitions are always one-step.

Labels (:func:`counterfactual_label`), by the scaffold's ``reward`` mode:

* ``estimate``: the estimated reward, terminal where the estimator predicts a capture or an escape;
* ``env``: a predicted capture is terminal with the estimate minus the training capture penalty,
  a predicted escape terminal with the estimate; otherwise the executed transition corrected by the
  estimator's one-step difference, ``r_env + (r_est(a_k) - r_est(a_exec))``, with the executed
  step's next state and done flag (skipped when the executed step ended the episode and ``a_k`` is
  not predicted to).

The non-terminal next state is the executed action's, an approximation for ``a_k``.
"""

from __future__ import annotations

from typing import NamedTuple, Optional

import numpy as np
import torch as th
from stable_baselines3.common.type_aliases import ReplayBufferSamples

from cep.agents.buffers import SeededNStepReplayBuffer, SeededReplayBuffer

#: streams of the buffer's seed: the draw of each batch's share of side samples, and the side buffer's own draws
SPLIT_STREAM, SIDE_STREAM = 1, 2


def counterfactual_actions(k: int, actor_action: np.ndarray, planner_action: np.ndarray, stored: np.ndarray,
                           rng: np.random.Generator, noise: float) -> np.ndarray:
    """K actions in [-1, 1]^2, cycling through: the one of {actor's, planner's} that the main buffer does not get
    this step (``stored`` is the one it gets; the planner's when both coincide), the actor's plus N(0, noise^2) per
    component (clipped), a uniform sample."""
    other = planner_action if np.array_equal(stored, actor_action) else actor_action
    out = np.empty((k, 2), dtype=np.float32)
    for j in range(k):
        kind = j % 3
        if kind == 0:
            out[j] = other
        elif kind == 1:
            out[j] = np.clip(actor_action + rng.normal(0.0, noise, 2), -1.0, 1.0)
        else:
            out[j] = rng.uniform(-1.0, 1.0, 2)
    return out


class Estimate(NamedTuple):
    """The one-step estimator's verdict on one action (:func:`cep.sim.reward.predict_step`)."""

    reward: float
    escaped: bool
    captured: bool


def counterfactual_label(mode: str, estimate: Estimate, executed_estimate: float, env_reward: float,
                         terminal: bool, capture_penalty: float) -> Optional[tuple[float, bool]]:
    """(reward, done) of a counterfactual transition, or None to store none (module docstring).

    :param mode: the scaffold's reward mode, ``estimate`` or ``env``
    :param estimate: the counterfactual action's estimate
    :param executed_estimate: the executed action's estimated reward
    :param env_reward: the reward the executed step received (training penalty included)
    :param terminal: the executed step ended the episode (a time-out is not terminal)
    :param capture_penalty: the training capture penalty at the next step (``env`` mode, predicted captures)
    """
    predicted_end = estimate.escaped or estimate.captured
    if mode == "estimate":
        return estimate.reward, predicted_end
    if estimate.captured:
        return estimate.reward - capture_penalty, True
    if estimate.escaped:
        return estimate.reward, True
    if terminal:
        return None
    return env_reward + (estimate.reward - executed_estimate), False


class SideBuffer:
    """Mixin for a seeded SB3 replay buffer (:mod:`cep.agents.buffers`): a one-step side buffer (``self.side``)
    sampled with the main one.

    ``sample`` draws ``Binomial(batch, side share)`` of the batch from the side (at most batch - 1) with the buffer's
    own generator; with an n-step main buffer the side samples get the one-step discount ``side_gamma``.
    """

    def __init__(self, *args, side_size: int = 1, side_gamma: float = 0.99, seed=None, **kwargs):
        super().__init__(*args, seed=seed, **kwargs)
        stream = (lambda k: None) if seed is None else (lambda k: [*np.atleast_1d(seed).tolist(), k])
        self.split_rng = np.random.default_rng(stream(SPLIT_STREAM))
        self.side = SeededReplayBuffer(side_size, self.observation_space, self.action_space, device=self.device,
                                       n_envs=1, handle_timeout_termination=self.handle_timeout_termination,
                                       seed=stream(SIDE_STREAM))
        self.side_gamma = side_gamma

    def sample(self, batch_size: int, env=None) -> ReplayBufferSamples:
        n_main, n_side = self.size() * self.n_envs, self.side.size()
        k = int(self.split_rng.binomial(batch_size, n_side / (n_main + n_side))) if n_side else 0
        k = min(k, batch_size - 1)
        main = super().sample(batch_size - k, env)
        if k == 0:
            return main
        side = self.side.sample(k, env)
        discounts = None if main.discounts is None else th.cat(
            [main.discounts, th.full_like(side.rewards, self.side_gamma)])
        return ReplayBufferSamples(*(th.cat([getattr(main, f), getattr(side, f)]) for f in
                                     ("observations", "actions", "next_observations", "dones", "rewards")),
                                   discounts)

    def add_side(self, obs: np.ndarray, next_obs: np.ndarray, action: np.ndarray, reward: float, done: bool,
                 timeout: bool) -> None:
        """One counterfactual transition (one env's obs, next obs and scaled action)."""
        self.side.add(obs[None], next_obs[None], action[None], np.array([reward], dtype=np.float32),
                      np.array([done]), [{"TimeLimit.truncated": timeout and not done}])


class SideReplayBuffer(SideBuffer, SeededReplayBuffer):
    """The run's one-step replay buffer with a counterfactual side buffer."""


class SideNStepReplayBuffer(SideBuffer, SeededNStepReplayBuffer):
    """The run's n-step replay buffer with a (one-step) counterfactual side buffer."""
