"""The paper's reward (Eq. reward) and the one-step reward estimator (the state: :mod:`cep.sim.observation`).

Each equation is computed here and only here. The environment's step and SR2L's one-step
estimate both call :func:`regret`, :func:`outcome` and :func:`reward_value`, so the estimator
cannot drift from the env.

Conventions (docs/spec.md §2, and the choices the paper leaves open):

* The pursuers of Eq. (reward) are the ``m`` the evader senses (centre within ``R_e``) when it
  chooses its action, at step ``t``; ``V_p^i`` and ``theta_i`` come from the velocity it sensed.
  Their weights ``W_i = 1 - d_i^{t+1} / R_e`` use the distance after the move, floored at 0.
* ``d_b`` is the signed distance to the boundary (positive inside), so crossing it still counts
  as progress; ``t_f`` is taken at the step's end time ``t + 1``.
* The paper's expression is a regret (0 for the best move); ``sign = -1`` (default) returns its
  negative, matching the negative rewards the paper reports.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cep.sim.observation import time_factor
from cep.sim.pursuers import min_distance_during_step
from cep.sim.geometry import Boundary, nearest_point, path_leaves
from cep.sim.types import RewardParams, Sensed
from cep.sim.world import evader_velocity


@njit(cache=True)
def pursuer_weight(distance: float, max_range: float) -> float:
    """W_i = 1 - d_i / R_e, floored at 0 for a pursuer that left the range during the step."""
    return max(1.0 - distance / max_range, 0.0)


@njit(cache=True)
def max_relative_speed(evader_max_speed: float, evader_x: float, evader_y: float, pursuer_x: float,
                       pursuer_y: float, pursuer_vx: float, pursuer_vy: float) -> float:
    """V_rel^max = Ve_max - V_p^i cos(theta_i), theta_i between the pursuer's heading and its line to the evader.

    ``V_p^i cos(theta_i)`` is the pursuer's velocity component towards the evader.
    """
    lx, ly = evader_x - pursuer_x, evader_y - pursuer_y
    norm = math.sqrt(lx * lx + ly * ly)
    towards = (pursuer_vx * lx + pursuer_vy * ly) / norm if norm > 0 else 0.0
    return evader_max_speed - towards


@njit(cache=True)
def regret(t_next: float, t_max: float, evader: np.ndarray, evader_next: np.ndarray, pursuers: np.ndarray,
           pursuers_next: np.ndarray, pursuer_velocities: np.ndarray, boundary_distance: float,
           boundary_distance_next: float, evader_max_speed: float, max_range: float, dt: float) -> float:
    """Eq. (reward), the paper's expression (a regret: 0 for the best move), for one step.

    r_d = sum_i W_i (V_rel^max dt - (d_i^{t+1} - d_i^t));  r_b = Ve_max dt - (d_b^t - d_b^{t+1});
    r = t_f * [ (1 - sum_i W_i) / (1 + m) * r_b + r_d ]  over the m sensed ``pursuers``.
    """
    m = pursuers.shape[0]
    r_b = evader_max_speed * dt - (boundary_distance - boundary_distance_next)
    r_d, w_sum = 0.0, 0.0
    for i in range(m):
        d_prev = math.hypot(pursuers[i, 0] - evader[0], pursuers[i, 1] - evader[1])
        d_next = math.hypot(pursuers_next[i, 0] - evader_next[0], pursuers_next[i, 1] - evader_next[1])
        w = pursuer_weight(d_next, max_range)
        v_rel = max_relative_speed(evader_max_speed, evader[0], evader[1], pursuers[i, 0], pursuers[i, 1],
                                   pursuer_velocities[i, 0], pursuer_velocities[i, 1])
        r_d += w * (v_rel * dt - (d_next - d_prev))
        w_sum += w
    return time_factor(t_next, t_max) * ((1.0 - w_sum) / (1 + m) * r_b + r_d)


@njit(cache=True)
def outcome(closest: float, capture_radius: float, inside_next: bool, evader: np.ndarray, evader_next: np.ndarray,
            edge_starts: np.ndarray, edge_vectors: np.ndarray, inv_edge_sq: np.ndarray) -> tuple[bool, bool]:
    """(escaped, captured) of a step (docs/spec.md §1): caught when a pursuer came within ``capture_radius`` during it;
    escaped when any point of its path is outside; capture wins a tie."""
    captured = closest < capture_radius
    escaped = not captured and (not inside_next or path_leaves(evader[0], evader[1], evader_next[0], evader_next[1],
                                                               edge_starts, edge_vectors, inv_edge_sq))
    return escaped, captured


def reward_value(regret_value: float, escaped: bool, captured: bool, params: RewardParams) -> float:
    """The reward of a step: ``sign * regret`` (Eq. reward), plus the optional terminal terms."""
    return step_reward(regret_value, escaped, captured, params.sign, params.escape_bonus, params.capture_penalty)


@njit(cache=True)
def step_reward(regret_value, escaped, captured, sign, escape_bonus, capture_penalty):
    """:func:`reward_value` on plain numbers, for compiled callers."""
    return sign * regret_value + (escape_bonus if escaped else 0.0) - (capture_penalty if captured else 0.0)


def predict_step(sensed: Sensed, action: np.ndarray, boundary: Boundary,
                 params: RewardParams) -> tuple[float, bool, bool]:
    """SR2L's one-step estimate of ``action`` without stepping the simulation: (reward, escaped, captured).

    The evader moves by the action for ``dt``; each sensed pursuer moves at its sensed velocity.
    It equals the env's step whenever no sensed pursuer turns during the step.
    """
    r, escaped, captured = predicted_transition(
        float(sensed.t + 1), float(params.t_max), sensed.evader_position, sensed.pursuer_positions,
        sensed.pursuer_velocities, sensed.boundary_distance, np.asarray(action, dtype=np.float64),
        params.evader_max_speed, params.evader_sensing_radius, params.dt, params.capture_radius,
        boundary.a, boundary.e, boundary.inv_ee)[:3]
    return reward_value(r, escaped, captured, params), bool(escaped), bool(captured)


def predict_reward(sensed: Sensed, action: np.ndarray, boundary: Boundary, params: RewardParams) -> float:
    """The reward of :func:`predict_step` (the r_r and r_p of SR2L's Eq. diff)."""
    return predict_step(sensed, action, boundary, params)[0]


@njit(cache=True)
def predicted_transition(t_next, t_max, evader, pursuers, pursuer_velocities, boundary_distance, action,
                         evader_max_speed, max_range, dt, capture_radius, edge_starts, edge_vectors, inv_edge_sq):
    """One compiled call for the estimator (it runs twice per SR2L training step): the predicted
    positions, then the same :func:`regret` and :func:`outcome` the env uses.

    Returns (regret, escaped, captured, evader_next, pursuers_next, signed d_b next, nearest x, nearest y):
    the predicted state too, for a planner that looks further ahead (:mod:`cep.agents.lookahead`).
    """
    evader_next = evader + evader_velocity(action, evader_max_speed) * dt
    pursuers_next = pursuers + pursuer_velocities * dt
    dist, bx, by, inside = nearest_point(evader_next[0], evader_next[1], edge_starts, edge_vectors, inv_edge_sq)
    signed = dist if inside else -dist
    r = regret(t_next, t_max, evader, evader_next, pursuers, pursuers_next, pursuer_velocities, boundary_distance,
               signed, evader_max_speed, max_range, dt)
    escaped, captured = outcome(min_distance_during_step(pursuers, pursuers_next, evader, evader_next),
                                capture_radius, inside, evader, evader_next, edge_starts, edge_vectors, inv_edge_sq)
    return r, escaped, captured, evader_next, pursuers_next, signed, bx, by
