"""The compiled planners and the rollout model they share with the lookahead.

One function, :func:`planner_direction`, computes any shipped planner's action inside compiled code from its
:class:`cep.agents.planner.base.PlannerKernel` (a kind and a parameter array), so the lookahead's rollouts call no
Python. Its inputs are one :class:`Situation` (what the evader senses, as plain arrays) and one :class:`RolloutModel`
(what it knows: its reward's constants and the boundary). The estimator's model of a step is the env's own
(:func:`cep.sim.reward.predicted_transition`): the evader moves by its action, each sensed pursuer at its sensed
velocity.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from cep.agents.planner.potential_field import direction
from cep.sim.geometry import Boundary
from cep.sim.reward import predicted_transition, step_reward
from cep.sim.types import RewardParams, Sensed

#: the compiled planners
POTENTIAL_FIELD, STRAIGHT, HEADING_SEARCH, NOISY = 0, 1, 2, 3


class Situation(NamedTuple):
    """What the evader senses, as a rollout starts from it (:class:`cep.sim.types.Sensed` in plain arrays)."""

    t: float
    evader: np.ndarray  # (2,)
    pursuers: np.ndarray  # (k, 2), contiguous float64
    velocities: np.ndarray  # (k, 2)
    boundary_distance: float  # signed
    boundary_point: np.ndarray  # (2,), the nearest


class RolloutModel(NamedTuple):
    """What a rollout knows: the evader's and the reward's constants, the cost of a predicted capture, the
    boundary's edges."""

    t_max: float
    evader_max_speed: float
    max_range: float  # R_e: pursuers beyond it drop out of a rollout
    dt: float
    capture_radius: float
    sign: float
    escape_bonus: float
    capture_penalty: float
    capture_cost: float  # what a capture predicted within a rollout costs on top of that step's reward
    edge_starts: np.ndarray
    edge_vectors: np.ndarray
    inv_edge_sq: np.ndarray


def situation(sensed: Sensed) -> Situation:
    return Situation(float(sensed.t), np.asarray(sensed.evader_position, dtype=np.float64),
                     np.ascontiguousarray(sensed.pursuer_positions, dtype=np.float64),
                     np.ascontiguousarray(sensed.pursuer_velocities, dtype=np.float64),
                     float(sensed.boundary_distance), np.asarray(sensed.nearest_boundary_point, dtype=np.float64))


def rollout_model(params: RewardParams, boundary: Boundary, capture_cost: float) -> RolloutModel:
    return RolloutModel(float(params.t_max), params.evader_max_speed, params.evader_sensing_radius, params.dt,
                        params.capture_radius, params.sign, params.escape_bonus, params.capture_penalty,
                        float(capture_cost), boundary.a, boundary.e, boundary.inv_ee)


@njit(cache=True)
def predicted_step(t, evader, pursuers, velocities, boundary_distance, action, model):
    """One step of the estimator's model from step ``t``: (reward, escaped, captured, evader, pursuers, signed d_b,
    nearest boundary x, y)."""
    r, escaped, captured, evader, pursuers, boundary_next, bx, by = predicted_transition(
        t + 1.0, model.t_max, evader, pursuers, velocities, boundary_distance, action, model.evader_max_speed,
        model.max_range, model.dt, model.capture_radius, model.edge_starts, model.edge_vectors, model.inv_edge_sq)
    reward = step_reward(r, escaped, captured, model.sign, model.escape_bonus, model.capture_penalty)
    return reward, escaped, captured, evader, pursuers, boundary_next, bx, by


@njit(cache=True)
def still_sensed(evader, pursuers, velocities, max_range):
    """The predicted pursuers still within R_e of the predicted evader (the others drop out of the rollout)."""
    dx, dy = pursuers[:, 0] - evader[0], pursuers[:, 1] - evader[1]
    sensed = np.sqrt(dx * dx + dy * dy) <= max_range
    return pursuers[sensed], velocities[sensed]


@njit(cache=True)
def _held_return(t, evader, pursuers, velocities, boundary_distance, action, steps, capture_cost, model):
    """The predicted return of holding ``action`` for ``steps`` steps, ending at a predicted escape, capture (which
    costs ``capture_cost`` more) or the time-out."""
    total = 0.0
    for _ in range(steps):
        reward, escaped, captured, evader, pursuers, boundary_distance, bx, by = predicted_step(
            t, evader, pursuers, velocities, boundary_distance, action, model)
        total += reward
        if captured:
            return total - capture_cost
        t += 1.0
        if escaped or t >= model.t_max:
            return total
        pursuers, velocities = still_sensed(evader, pursuers, velocities, model.max_range)
    return total


@njit(cache=True)
def _search_direction(params, t, evader, pursuers, velocities, boundary_distance, boundary_point, model):
    """Heading search: of ``params[0]`` headings evenly spaced from +x and the potential field's own direction
    (gains ``params[2:4]``), the one whose predicted return over ``params[1]`` steps, held, is the highest (a
    predicted capture costing ``params[4]`` more; the potential field's wins a tie)."""
    best_x, best_y = direction(evader, pursuers, boundary_point, params[2], params[3])
    if best_x == 0.0 and best_y == 0.0:
        best_x = 1.0
    steps, cost = int(params[1]), params[4]
    best = _held_return(t, evader, pursuers, velocities, boundary_distance, np.array((best_x, best_y)), steps, cost,
                        model)
    headings = int(params[0])
    for k in range(headings):
        angle = 2.0 * math.pi * k / headings
        ax, ay = math.cos(angle), math.sin(angle)
        score = _held_return(t, evader, pursuers, velocities, boundary_distance, np.array((ax, ay)), steps, cost,
                             model)
        if score > best:
            best, best_x, best_y = score, ax, ay
    return best_x, best_y


@njit(cache=True)
def _mix(h):
    """splitmix64's finaliser: a well-mixed 64-bit hash of a 64-bit integer."""
    h = (h ^ (h >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    h = (h ^ (h >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return h ^ (h >> np.uint64(31))


@njit(cache=True)
def state_uniforms(seed, t, x, y):
    """Three uniforms in [0, 1) that are a fixed function of (seed, t, the evader's position): the same state always
    draws the same, whichever episode, batch or rollout asks (what :class:`cep.agents.planner.Noisy` draws)."""
    bits = np.empty(3, dtype=np.float64)
    bits[0], bits[1], bits[2] = t, x, y
    words = bits.view(np.uint64)
    h = _mix(np.uint64(seed) + np.uint64(0x9E3779B97F4A7C15))
    for i in range(3):
        h = _mix(h ^ words[i])
    out = np.empty(3)
    for i in range(3):  # the top 53 bits of three further mixes, as doubles in [0, 1)
        out[i] = (_mix(h + np.uint64(i + 1)) >> np.uint64(11)) * (1.0 / 9007199254740992.0)
    return out


@njit(cache=True)
def _base_direction(kind, params, t, evader, pursuers, velocities, boundary_distance, boundary_point, model):
    if kind == POTENTIAL_FIELD:
        return direction(evader, pursuers, boundary_point, params[0], params[1])
    if kind == STRAIGHT:
        bx, by = boundary_point[0] - evader[0], boundary_point[1] - evader[1]
        norm = math.hypot(bx, by)
        return (bx / norm, by / norm) if norm > 0.0 else (0.0, 0.0)
    return _search_direction(params, t, evader, pursuers, velocities, boundary_distance, boundary_point, model)


@njit(cache=True)
def planner_direction(kind, params, t, evader, pursuers, velocities, boundary_distance, boundary_point, model):
    """The action (float64) of the compiled planner ``kind`` with ``params`` in the situation given. NOISY's params:
    the probability of a uniform action, the seed, the base planner's kind, then the base planner's params."""
    if kind == NOISY:
        u = state_uniforms(int(params[1]), t, evader[0], evader[1])
        if u[0] < params[0]:
            return 2.0 * u[1] - 1.0, 2.0 * u[2] - 1.0
        return _base_direction(int(params[2]), params[3:], t, evader, pursuers, velocities, boundary_distance,
                               boundary_point, model)
    return _base_direction(kind, params, t, evader, pursuers, velocities, boundary_distance, boundary_point, model)
