"""The scaffold's comparator over a horizon (beyond the paper; ``agent.scaffold.lookahead``), for any planner.

Algorithm 1 scores the actor's and the planner's action by their predicted one-step rewards. With
``lookahead = H > 1`` each action is scored by its predicted return over H steps instead: the action
first, then the planner's action from each predicted state, with the one-step estimator's own model
(:func:`cep.sim.reward.predicted_transition`: every pursuer sensed now moves at its sensed velocity;
those that leave the evader's range drop out, and none that it does not sense now appear). The
rollout ends at a predicted escape, at a predicted capture (which costs ``capture_cost`` on top of
the step's reward: without it a capture would end the regret and look attractive) or at the
time-out. With ``H = 1`` it is the one-step estimate, less ``capture_cost`` where that predicts a capture.

:func:`compare_with_planner` gives the scaffold all it compares for one env. A planner with a compiled kernel
(:mod:`cep.agents.planner.kernels`) is compared in one compiled call; any other planner through the same steps in
Python, its ``action`` called on each predicted state (the same numbers, at the planner's own speed).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from cep.agents.planner import kernel_of
from cep.agents.planner.kernels import (RolloutModel, model_of, planner_direction, predicted_step, rollout_arrays,
                                        rollout_model, situation, still_sensed)
from cep.sim.geometry import Boundary
from cep.sim.types import RewardParams, Sensed

# The kernels' planners are inlined into this file's compiled functions, whose numba cache is keyed on this file
# alone: a change to a kernel's code or its params' layout (NOISY's seed in two words, kernels.seed_words) must
# also change this file, or an installed cache keeps playing the old kernels.


class Comparison(NamedTuple):
    """The scaffold's inputs for one env and step (:func:`compare_with_planner`)."""

    planner_action: np.ndarray  # (2,) float32, the planner's action
    r_r: float  # the actor action's one-step estimate (cep.sim.reward.predict_reward)
    r_p: float  # the planner action's
    score_r: float  # the actor action's predicted return over the horizon (predicted_return); r_r at horizon 1
    score_p: float  # the planner action's


def predicted_return(sensed: Sensed, action: np.ndarray, planner, boundary: Boundary, params: RewardParams,
                     horizon: int, capture_cost: float) -> float:
    """The predicted (undiscounted) return of ``action`` then the planner's actions, over ``horizon`` steps."""
    kernel = kernel_of(planner)
    action = np.asarray(action, dtype=np.float64)
    if kernel is not None:
        return _predicted_return(*situation(sensed), action, int(horizon), kernel.kind, kernel.params,
                                 *rollout_arrays(params, boundary, capture_cost))
    return _estimate_and_return_py(sensed, action, int(horizon), rollout_model(params, boundary, capture_cost),
                                   planner)[1]


def compare_with_planner(sensed: Sensed, actor_action: np.ndarray, planner, boundary: Boundary,
                         params: RewardParams, horizon: int, capture_cost: float,
                         out: np.ndarray | None = None) -> Comparison:
    """The planner's action, both one-step estimates and (``horizon > 1``) both predicted returns: the same numbers
    as ``planner.action``, ``predict_reward`` and :func:`predicted_return` one by one, in one compiled call where the
    planner has a kernel (~5 Python calls an env and step fewer for SR2L's scaffold). The planner's action is written
    into ``out`` (a float32 (2,) array, e.g. a row of the batch's actions) where given."""
    planner_action = np.empty(2, dtype=np.float32) if out is None else out
    kernel = kernel_of(planner)
    if kernel is not None:  # filled in place: returning a new array from compiled code costs more
        return Comparison(planner_action, *_compare(*situation(sensed), np.asarray(actor_action), int(horizon),
                                                    kernel.kind, kernel.params,
                                                    *rollout_arrays(params, boundary, capture_cost), planner_action))
    actor_action = np.asarray(actor_action, dtype=np.float64)
    model = rollout_model(params, boundary, capture_cost)
    planner_action[:] = planner.action(sensed)
    r_r, score_r = _estimate_and_return_py(sensed, actor_action, int(horizon), model, planner)
    r_p, score_p = _estimate_and_return_py(sensed, planner_action.astype(np.float64), int(horizon), model, planner)
    if horizon <= 1:
        score_r, score_p = r_r, r_p
    return Comparison(planner_action, r_r, r_p, score_r, score_p)


# The compiled entry points take a situation's values (kernels.situation) and the model as kernels.rollout_arrays.
@njit(cache=True)
def _compare(t, evader, pursuers, velocities, boundary_distance, boundary_point, actor_action, horizon, kind, params,
             scalars, edge_starts, edge_vectors, inv_edge_sq, planner_action):
    """:class:`Comparison`'s numbers; the planner's action written into ``planner_action`` (float32: the env's
    action space). ``actor_action`` any float array."""
    model = model_of(scalars, edge_starts, edge_vectors, inv_edge_sq)
    ax, ay = planner_direction(kind, params, t, evader, pursuers, velocities, boundary_distance, boundary_point, model)
    planner_action[0], planner_action[1] = ax, ay
    r_r, score_r = _estimate_and_return(t, evader, pursuers, velocities, boundary_distance,
                                        actor_action.astype(np.float64), horizon, kind, params, model)
    r_p, score_p = _estimate_and_return(t, evader, pursuers, velocities, boundary_distance,
                                        planner_action.astype(np.float64), horizon, kind, params, model)
    if horizon <= 1:  # the paper's comparator: the one-step estimates themselves
        score_r, score_p = r_r, r_p
    return r_r, r_p, score_r, score_p


@njit(cache=True)
def _predicted_return(t, evader, pursuers, velocities, boundary_distance, boundary_point, action, horizon, kind, params,
                      scalars, edge_starts, edge_vectors, inv_edge_sq):
    return _estimate_and_return(t, evader, pursuers, velocities, boundary_distance, action, horizon, kind, params,
                                model_of(scalars, edge_starts, edge_vectors, inv_edge_sq))[1]


@njit(cache=True, inline="always")
def _estimate_and_return(t, evader, pursuers, velocities, boundary_distance, action, horizon, kind, params, model):
    """``action``'s one-step estimate (its first step's reward) and its predicted return over ``horizon`` steps,
    the compiled planner ``kind`` acting after the first."""
    total, estimate = 0.0, 0.0
    for step in range(horizon):
        reward, escaped, captured, evader, pursuers, boundary_next, bx, by = predicted_step(
            t, evader, pursuers, velocities, boundary_distance, action, model)
        if step == 0:
            estimate = reward
        total += reward
        if captured:
            return estimate, total - model.capture_cost
        t += 1.0
        if escaped or t >= model.t_max or step == horizon - 1:  # the last step: no planner action after it
            return estimate, total
        boundary_distance = boundary_next
        pursuers, velocities = still_sensed(evader, pursuers, velocities, model.max_range)
        ax, ay = planner_direction(kind, params, t, evader, pursuers, velocities, boundary_distance,
                                   np.array((bx, by)), model)
        action = np.array((ax, ay))
    return estimate, total


def _estimate_and_return_py(sensed: Sensed, action: np.ndarray, horizon: int, m: RolloutModel, planner):
    """:func:`_estimate_and_return` for a planner without a kernel: the same steps, its ``action`` asked in Python on
    each predicted state (a :class:`cep.sim.types.Sensed` of the predicted pursuers, evader and boundary)."""
    t, evader, pursuers, velocities, boundary_distance, _ = situation(sensed)
    total, estimate = 0.0, 0.0
    for step in range(horizon):
        reward, escaped, captured, evader, pursuers, boundary_next, bx, by = predicted_step(
            t, evader, pursuers, velocities, boundary_distance, action, m)
        if step == 0:
            estimate = reward
        total += reward
        if captured:
            return estimate, total - m.capture_cost
        t += 1.0
        if escaped or t >= m.t_max or step == horizon - 1:  # the last step: no planner action after it
            return estimate, total
        boundary_distance = boundary_next
        pursuers, velocities = still_sensed(evader, pursuers, velocities, m.max_range)
        predicted = Sensed(int(t), evader, pursuers, velocities, boundary_distance, np.array((bx, by)),
                           sensed.reward_params, sensed.boundary)
        action = np.asarray(planner.action(predicted), dtype=np.float64)
    return estimate, total
