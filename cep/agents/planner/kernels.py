"""The compiled planners and the rollout model they share with the lookahead.

One function, :func:`planner_direction`, computes any shipped planner's action inside compiled code from its
:class:`cep.agents.planner.base.PlannerKernel` (a kind and a parameter array), so the lookahead's rollouts call no
Python. What the evader senses is a :func:`situation` (plain values) and what it knows (its reward's constants and
the boundary) one :class:`RolloutModel`, which the kernels pass on as one argument. A compiled entry point takes the
model as :func:`rollout_arrays` (four arrays, which numba types in C on each call; a NamedTuple argument from Python
costs ~2 us a call) and builds it inside (:func:`model_of`); the kernels of a rollout are inlined into it, so the
structure costs nothing inside (passed from call to call it cost the default scaffold ~15%). The estimator's model
of a step is the env's own (:func:`cep.sim.reward.predicted_transition`): the evader moves by its action, each
sensed pursuer at its sensed velocity.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit

from cep.agents.planner.base import PlannerKind
from cep.agents.planner.force import direction
from cep.sim.geometry import Boundary, nearest_point
from cep.sim.reward import predicted_transition, step_reward
from cep.sim.types import RewardParams, Sensed

#: the compiled planners' kinds as plain ints, the constants numba freezes into the kernels
POTENTIAL_FIELD, STRAIGHT, HEADING_SEARCH, NOISY = (int(kind) for kind in PlannerKind)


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


def situation(sensed: Sensed) -> tuple:
    """What the evader senses, as a rollout starts from it, in plain values: (t, evader (2,), pursuers (k, 2)
    contiguous, their velocities (k, 2), the signed boundary distance, the nearest boundary point (2,)), float64.
    A tuple, not a NamedTuple: it is unpacked into a compiled call on every step, and building one costs more."""
    return (float(sensed.t), np.asarray(sensed.evader_position, dtype=np.float64),
            np.ascontiguousarray(sensed.pursuer_positions, dtype=np.float64),
            np.ascontiguousarray(sensed.pursuer_velocities, dtype=np.float64), float(sensed.boundary_distance),
            np.asarray(sensed.nearest_boundary_point, dtype=np.float64))


@lru_cache(maxsize=256)  # one per env and horizon cost: the scaffold asks on every step, the arena never changes
def rollout_model(params: RewardParams, boundary: Boundary, capture_cost: float) -> RolloutModel:
    return RolloutModel(float(params.t_max), params.evader_max_speed, params.evader_sensing_radius, params.dt,
                        params.capture_radius, params.sign, params.escape_bonus, params.capture_penalty,
                        float(capture_cost), boundary.a, boundary.e, boundary.inv_ee)


_SCALARS = RolloutModel._fields.index("edge_starts")  # its scalar fields, t_max to capture_cost, come first


@lru_cache(maxsize=256)
def rollout_arrays(params: RewardParams, boundary: Boundary, capture_cost: float) -> tuple:
    """:func:`rollout_model` as a compiled entry point takes it: its scalars (field order) in one array, then the
    boundary's three edge arrays."""
    model = rollout_model(params, boundary, capture_cost)
    return np.array(model[:_SCALARS], dtype=np.float64), model.edge_starts, model.edge_vectors, model.inv_edge_sq


@njit(cache=True, inline="always")
def model_of(scalars, edge_starts, edge_vectors, inv_edge_sq):
    """The :class:`RolloutModel` of :func:`rollout_arrays`, built inside compiled code."""
    return RolloutModel(scalars[0], scalars[1], scalars[2], scalars[3], scalars[4], scalars[5], scalars[6],
                        scalars[7], scalars[8], edge_starts, edge_vectors, inv_edge_sq)


@njit(cache=True, inline="always")
def predicted_step(t, evader, pursuers, velocities, boundary_distance, action, model):
    """One step of the estimator's model from step ``t``: (reward, escaped, captured, evader, pursuers, signed d_b,
    nearest boundary x, y)."""
    r, escaped, captured, evader, pursuers, boundary_next, bx, by = predicted_transition(
        t + 1.0, model.t_max, evader, pursuers, velocities, boundary_distance, action, model.evader_max_speed,
        model.max_range, model.dt, model.capture_radius, model.edge_starts, model.edge_vectors, model.inv_edge_sq)
    reward = step_reward(r, escaped, captured, model.sign, model.escape_bonus, model.capture_penalty)
    return reward, escaped, captured, evader, pursuers, boundary_next, bx, by


@njit(cache=True, inline="always")
def still_sensed(evader, pursuers, velocities, max_range):
    """The predicted pursuers still within R_e of the predicted evader (the others drop out of the rollout)."""
    dx, dy = pursuers[:, 0] - evader[0], pursuers[:, 1] - evader[1]
    sensed = np.sqrt(dx * dx + dy * dy) <= max_range
    return pursuers[sensed], velocities[sensed]


@njit(cache=True)
def _closest_pursuit(evader, heading, pursuers, chase, steps, step_length, dt):
    """Where the evader ends after ``steps`` steps along ``heading`` at full speed, and the closest any sensed
    pursuer comes on the way, each assumed to chase it head-on at ``chase`` m/s."""
    ex, ey = evader[0], evader[1]
    q = pursuers.copy()
    closest = np.inf
    for _ in range(steps):
        ex += heading[0] * step_length
        ey += heading[1] * step_length
        for i in range(q.shape[0]):
            ox, oy = ex - q[i, 0], ey - q[i, 1]
            d = math.hypot(ox, oy)
            if d > 0.0:
                move = min(chase * dt, d)
                q[i, 0] += ox / d * move
                q[i, 1] += oy / d * move
            closest = min(closest, math.hypot(ex - q[i, 0], ey - q[i, 1]))
    return ex, ey, closest


@njit(cache=True)
def _search_direction(params, t, evader, pursuers, velocities, boundary_distance, boundary_point, model):
    """Heading search (params: headings, steps, k_p, k_b, margin): of the potential field's direction and
    ``headings`` evenly spaced ones, the one that brings the evader nearest the boundary (signed, past it best) after
    ``steps`` steps at full speed while every sensed pursuer, chasing it head-on at the fastest sensed speed, stays
    ``margin`` metres away; where none does, the one that keeps them farthest. The field's direction wins a tie."""
    fx, fy = direction(evader, pursuers, boundary_point, params[2], params[3])
    if pursuers.shape[0] == 0:
        return fx, fy
    headings, steps, margin = int(params[0]), int(params[1]), params[4]
    chase = 0.0
    for i in range(velocities.shape[0]):
        chase = max(chase, math.hypot(velocities[i, 0], velocities[i, 1]))
    step_length = model.evader_max_speed * model.dt
    best_safe, best_value, best_x, best_y = False, -np.inf, fx, fy
    for k in range(-1, headings):
        if k < 0:  # the field's own direction first: it wins a tie
            hx, hy = (fx, fy) if (fx != 0.0 or fy != 0.0) else (1.0, 0.0)
        else:
            angle = 2.0 * math.pi * k / headings
            hx, hy = math.cos(angle), math.sin(angle)
        ex, ey, closest = _closest_pursuit(evader, np.array((hx, hy)), pursuers, chase, steps, step_length, model.dt)
        dist, _, _, inside = nearest_point(ex, ey, model.edge_starts, model.edge_vectors, model.inv_edge_sq)
        safe = closest >= margin
        value = -(dist if inside else -dist) if safe else closest  # progress where safe, else the safest
        if (safe and not best_safe) or (safe == best_safe and value > best_value):
            best_safe, best_value, best_x, best_y = safe, value, hx, hy
    return best_x, best_y


@njit(cache=True)
def _mix(h):
    """splitmix64's finaliser: a well-mixed 64-bit hash of a 64-bit integer."""
    h = (h ^ (h >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    h = (h ^ (h >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return h ^ (h >> np.uint64(31))


def seed_words(seed: int) -> tuple[float, float]:
    """A seed in [0, 2^63) as two float64 params, its high and low 32 bits: a float64 holds integers exactly only to
    2^53, so one param would round a larger seed and the compiled planner would draw other actions than Python's."""
    return float(seed >> 32), float(seed & 0xFFFFFFFF)


@njit(cache=True, inline="always")
def seed_of_words(high, low):
    """The seed :func:`seed_words` split, exactly."""
    return (np.uint64(high) << np.uint64(32)) | np.uint64(low)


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


# inlined into the lookahead, the default (PFM) tested first: ~0.3 us a predicted step less than a call through the
# other planners' branches
@njit(cache=True, inline="always")
def planner_direction(kind, params, t, evader, pursuers, velocities, boundary_distance, boundary_point, model):
    """The action (float64) of the compiled planner ``kind`` with ``params`` in the situation given. NOISY's params:
    the probability of a uniform action, the seed's high and low 32 bits (:func:`seed_words`), the base planner's
    kind, then the base planner's params."""
    if kind == POTENTIAL_FIELD:
        return direction(evader, pursuers, boundary_point, params[0], params[1])
    if kind == NOISY:
        u = state_uniforms(seed_of_words(params[1], params[2]), t, evader[0], evader[1])
        if u[0] < params[0]:
            return 2.0 * u[1] - 1.0, 2.0 * u[2] - 1.0
        return _base_direction(int(params[3]), params[4:], t, evader, pursuers, velocities, boundary_distance,
                               boundary_point, model)
    return _base_direction(kind, params, t, evader, pursuers, velocities, boundary_distance, boundary_point, model)


@njit(cache=True)
def planner_direction_entry(kind, params, t, evader, pursuers, velocities, boundary_distance, boundary_point, scalars,
                            edge_starts, edge_vectors, inv_edge_sq):
    """:func:`planner_direction` called from Python (a planner's own ``action``): the model as
    :func:`rollout_arrays`."""
    return planner_direction(kind, params, t, evader, pursuers, velocities, boundary_distance, boundary_point,
                             model_of(scalars, edge_starts, edge_vectors, inv_edge_sq))
