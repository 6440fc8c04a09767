"""The potential field's force (paper Eq. F_net) and its direction, compiled: what :class:`cep.agents.planner
.PotentialField` acts on, and what the compiled planners fall back to inside a rollout (:mod:`cep.agents.planner
.kernels`), which so depend on the equation, not on a planner class."""

from __future__ import annotations

import math

from numba import njit

EPS = 1e-9  # m: below it a distance counts as this, so a pursuer (or the boundary) on the evader pushes finitely


@njit(cache=True)
def direction(evader, pursuers, boundary_point, k_p, k_b):
    """F's unit direction (0, 0 where F vanishes): the action of :meth:`PotentialField.action`, compiled for
    callers that plan ahead (:mod:`cep.agents.lookahead`)."""
    scale = max(k_p, k_b)
    if scale == 0.0:
        scale = 1.0
    fx, fy = net_force(evader, pursuers, boundary_point, k_p / scale, k_b / scale)
    norm = math.hypot(fx, fy)
    if norm < EPS:
        return 0.0, 0.0
    return fx / norm, fy / norm


@njit(cache=True)
def net_force(evader, pursuers, boundary_point, k_p, k_b):
    """Eq. (F_net): F = sum_i (k_p / d_i^2) d_hat_i + (k_b / d_b^2) d_hat_b."""
    bx, by = boundary_point[0] - evader[0], boundary_point[1] - evader[1]
    d_b = max(math.hypot(bx, by), EPS)
    fx, fy = k_b / d_b**3 * bx, k_b / d_b**3 * by  # (k_b / d_b^2) * (to_boundary / d_b)
    for i in range(pursuers.shape[0]):
        ax, ay = evader[0] - pursuers[i, 0], evader[1] - pursuers[i, 1]
        d = max(math.hypot(ax, ay), EPS)
        fx += k_p / d**3 * ax  # (k_p / d^2) * (away / d)
        fy += k_p / d**3 * ay
    return fx, fy
