"""The scaffold's comparator over a horizon (beyond the paper; ``agent.scaffold.lookahead``).

Algorithm 1 scores the actor's and the planner's action by their predicted one-step rewards. With
``lookahead = H > 1`` each action is scored by its predicted return over H steps instead: the action
first, then the planner's action from each predicted state, with the one-step estimator's own model
(:func:`cep.sim.reward.predicted_transition`: every pursuer sensed now moves at its sensed velocity;
those that leave the evader's range drop out, and none that it does not sense now appear). The
rollout ends at a predicted escape, at a predicted capture (which costs ``capture_cost`` on top of
the step's reward: without it a capture would end the regret and look attractive) or at the
time-out. With ``H = 1`` it is the one-step estimate, less ``capture_cost`` where that predicts a capture.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from cep.agents.planner import PotentialField, direction
from cep.sim.geometry import Boundary
from cep.sim.reward import predicted_transition, step_reward
from cep.sim.types import RewardParams, Sensed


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


@njit(cache=True)
def _rollout(t, t_max, evader, pursuers, velocities, boundary_distance, action, horizon, k_p, k_b, evader_max_speed,
             max_range, dt, capture_radius, sign, escape_bonus, capture_penalty, capture_cost, edge_starts,
             edge_vectors, inv_edge_sq):
    total = 0.0
    for _ in range(horizon):
        r, escaped, captured, evader, pursuers, boundary_next, bx, by = predicted_transition(
            t + 1.0, t_max, evader, pursuers, velocities, boundary_distance, action, evader_max_speed, max_range, dt,
            capture_radius, edge_starts, edge_vectors, inv_edge_sq)
        total += step_reward(r, escaped, captured, sign, escape_bonus, capture_penalty)
        if captured:
            return total - capture_cost
        t += 1.0
        if escaped or t >= t_max:
            return total
        boundary_distance = boundary_next
        dx, dy = pursuers[:, 0] - evader[0], pursuers[:, 1] - evader[1]
        sensed = np.sqrt(dx * dx + dy * dy) <= max_range
        pursuers, velocities = pursuers[sensed], velocities[sensed]
        ax, ay = direction(evader, pursuers, np.array((bx, by)), k_p, k_b)
        action = np.array((ax, ay))
    return total
