"""The scaffold's comparator over a horizon (beyond the paper; ``agent.scaffold.lookahead``).

Algorithm 1 scores the actor's and the planner's action by their predicted one-step rewards. With
``lookahead = H > 1`` each action is scored by its predicted return over H steps instead: the action
first, then the planner's action from each predicted state, with the one-step estimator's own model
(:func:`cep.sim.reward.predicted_transition`: every pursuer sensed now moves at its sensed velocity;
those that leave the evader's range drop out, and none that it does not sense now appear). The
rollout ends at a predicted escape, at a predicted capture (which costs ``capture_cost`` on top of
the step's reward: without it a capture would end the regret and look attractive) or at the
time-out. With ``H = 1`` it is the one-step estimate, less ``capture_cost`` where that predicts a capture.
:func:`compare_with_planner` gives the scaffold all it compares for one env in one compiled call.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from cep.agents.planner import PotentialField, direction
from cep.sim.geometry import Boundary
from cep.sim.reward import predicted_transition, step_reward
from cep.sim.types import RewardParams, Sensed


class Comparison(NamedTuple):
    """The scaffold's inputs for one env and step (:func:`compare_with_planner`)."""

    planner_action: np.ndarray  # (2,) float32, PotentialField.action
    r_r: float  # the actor action's one-step estimate (cep.sim.reward.predict_reward)
    r_p: float  # the planner action's
    score_r: float  # the actor action's predicted return over the horizon (predicted_return); r_r at horizon 1
    score_p: float  # the planner action's


def predicted_return(sensed: Sensed, action: np.ndarray, planner: PotentialField, boundary: Boundary,
                     params: RewardParams, horizon: int, capture_cost: float) -> float:
    """The predicted (undiscounted) return of ``action`` then the planner's actions, over ``horizon`` steps."""
    return _rollout(float(sensed.t), float(params.t_max), np.asarray(sensed.evader_position, dtype=np.float64),
                    np.ascontiguousarray(sensed.pursuer_positions, dtype=np.float64),
                    np.ascontiguousarray(sensed.pursuer_velocities, dtype=np.float64),
                    float(sensed.boundary_distance), np.asarray(action, dtype=np.float64), int(horizon),
                    float(planner.k_p), float(planner.k_b), params.evader_max_speed, params.evader_sensing_radius,
                    params.dt, params.capture_radius, params.sign, params.escape_bonus, params.capture_penalty,
                    float(capture_cost), boundary.a, boundary.e, boundary.inv_ee)


def compare_with_planner(sensed: Sensed, actor_action: np.ndarray, planner: PotentialField, boundary: Boundary,
                         params: RewardParams, horizon: int, capture_cost: float) -> Comparison:
    """The planner's action, both one-step estimates and (``horizon > 1``) both predicted returns in one compiled
    call: the same numbers as ``planner.action``, ``predict_reward`` and :func:`predicted_return` one by one, which
    cost SR2L's scaffold ~5 Python calls an env and step (a quarter of a deployed policy's evaluation time)."""
    ax, ay, r_r, r_p, score_r, score_p = _compare(
        float(sensed.t), float(params.t_max), np.asarray(sensed.evader_position, dtype=np.float64),
        np.ascontiguousarray(sensed.pursuer_positions, dtype=np.float64),
        np.ascontiguousarray(sensed.pursuer_velocities, dtype=np.float64), float(sensed.boundary_distance),
        np.asarray(sensed.nearest_boundary_point, dtype=np.float64), np.asarray(actor_action, dtype=np.float64),
        int(horizon), float(planner.k_p), float(planner.k_b), params.evader_max_speed, params.evader_sensing_radius,
        params.dt, params.capture_radius, params.sign, params.escape_bonus, params.capture_penalty,
        float(capture_cost), boundary.a, boundary.e, boundary.inv_ee)
    return Comparison(np.array((ax, ay), dtype=np.float32), r_r, r_p, score_r, score_p)


@njit(cache=True)
def _compare(t, t_max, evader, pursuers, velocities, boundary_distance, boundary_point, actor_action, horizon, k_p,
             k_b, evader_max_speed, max_range, dt, capture_radius, sign, escape_bonus, capture_penalty, capture_cost,
             edge_starts, edge_vectors, inv_edge_sq):
    ax, ay = direction(evader, pursuers, boundary_point, k_p, k_b)
    ax, ay = np.float32(ax), np.float32(ay)  # the planner's action is float32 (the env's action space)
    r_r, score_r = _estimate_and_return(t, t_max, evader, pursuers, velocities, boundary_distance,
                                        np.ascontiguousarray(actor_action), horizon, k_p, k_b, evader_max_speed,
                                        max_range, dt, capture_radius, sign, escape_bonus, capture_penalty,
                                        capture_cost, edge_starts, edge_vectors, inv_edge_sq)
    r_p, score_p = _estimate_and_return(t, t_max, evader, pursuers, velocities, boundary_distance,
                                        np.array((np.float64(ax), np.float64(ay))), horizon, k_p, k_b,
                                        evader_max_speed, max_range, dt, capture_radius, sign, escape_bonus,
                                        capture_penalty, capture_cost, edge_starts, edge_vectors, inv_edge_sq)
    if horizon <= 1:  # the paper's comparator: the one-step estimates themselves
        score_r, score_p = r_r, r_p
    return ax, ay, r_r, r_p, score_r, score_p


@njit(cache=True)
def _rollout(t, t_max, evader, pursuers, velocities, boundary_distance, action, horizon, k_p, k_b, evader_max_speed,
             max_range, dt, capture_radius, sign, escape_bonus, capture_penalty, capture_cost, edge_starts,
             edge_vectors, inv_edge_sq):
    return _estimate_and_return(t, t_max, evader, pursuers, velocities, boundary_distance, action, horizon, k_p, k_b,
                                evader_max_speed, max_range, dt, capture_radius, sign, escape_bonus, capture_penalty,
                                capture_cost, edge_starts, edge_vectors, inv_edge_sq)[1]


@njit(cache=True)
def _estimate_and_return(t, t_max, evader, pursuers, velocities, boundary_distance, action, horizon, k_p, k_b,
                         evader_max_speed, max_range, dt, capture_radius, sign, escape_bonus, capture_penalty,
                         capture_cost, edge_starts, edge_vectors, inv_edge_sq):
    """``action``'s one-step estimate (its first step's reward) and its predicted return over ``horizon`` steps."""
    total, estimate = 0.0, 0.0
    for step in range(horizon):
        r, escaped, captured, evader, pursuers, boundary_next, bx, by = predicted_transition(
            t + 1.0, t_max, evader, pursuers, velocities, boundary_distance, action, evader_max_speed, max_range, dt,
            capture_radius, edge_starts, edge_vectors, inv_edge_sq)
        reward = step_reward(r, escaped, captured, sign, escape_bonus, capture_penalty)
        if step == 0:
            estimate = reward
        total += reward
        if captured:
            return estimate, total - capture_cost
        t += 1.0
        if escaped or t >= t_max:
            return estimate, total
        boundary_distance = boundary_next
        dx, dy = pursuers[:, 0] - evader[0], pursuers[:, 1] - evader[1]
        sensed = np.sqrt(dx * dx + dy * dy) <= max_range
        pursuers, velocities = pursuers[sensed], velocities[sensed]
        ax, ay = direction(evader, pursuers, np.array((bx, by)), k_p, k_b)
        action = np.array((ax, ay))
    return estimate, total
