"""The pursuers' controller (paper Eqs. 1-2 and Section III): patrol, deflect, chase, resume.

Pure numpy: it maps the pursuers' current positions and velocities to the velocities they
command for the next step. Wall deflection itself is the physics' job (elastic segments); the
controller keeps each patrolling pursuer on the heading the physics left it with, at its own
speed. docs/spec.md §1: a pursuer that senses the evader turns towards it at ``Vp_max`` (the
paper's "Ve_max" there is a typo); when the evader leaves its range it resumes patrol at its
own speed on its current heading.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def pursuer_velocities(positions: np.ndarray, velocities: np.ndarray, patrol_speeds: np.ndarray,
                       sensing_radii: np.ndarray, chase_speed: float,
                       evader_position: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Commanded velocities ``(m, 2)`` and the mask of pursuers that chase (sense the evader).

    A pursuer senses the evader when their distance is at most its sensing radius; it then heads
    straight at the evader at ``chase_speed``. Otherwise it keeps its current heading (as the
    walls deflected it) at its own patrol speed. Compiled (numba): it runs every step.
    """
    m = positions.shape[0]
    commanded = np.empty((m, 2))
    chasing = np.zeros(m, dtype=np.bool_)
    ex, ey = evader_position[0], evader_position[1]
    for i in range(m):
        dx, dy = ex - positions[i, 0], ey - positions[i, 1]
        dist = math.sqrt(dx * dx + dy * dy)
        if dist <= sensing_radii[i]:
            chasing[i] = True
            scale = chase_speed / dist if dist > 0 else 0.0
            commanded[i, 0], commanded[i, 1] = dx * scale, dy * scale
        else:
            vx, vy = velocities[i, 0], velocities[i, 1]
            speed = math.sqrt(vx * vx + vy * vy)
            scale = patrol_speeds[i] / speed if speed > 0 else 0.0
            commanded[i, 0], commanded[i, 1] = vx * scale, vy * scale
    return commanded, chasing


@njit(cache=True)
def min_distance_during_step(pursuers_start: np.ndarray, pursuers_end: np.ndarray, evader_start: np.ndarray,
                             evader_end: np.ndarray) -> float:
    """The smallest pursuer-evader distance during a step, each moving linearly (inf with no pursuers).

    Capture is tested on this, not on the end positions only: at a closing speed of 25 m/s a
    pursuer moves 2.5 m per step, more than the capture radius, and could pass through it.
    """
    best = np.inf
    for i in range(pursuers_start.shape[0]):
        rx, ry = pursuers_start[i, 0] - evader_start[0], pursuers_start[i, 1] - evader_start[1]
        dx = (pursuers_end[i, 0] - evader_end[0]) - rx
        dy = (pursuers_end[i, 1] - evader_end[1]) - ry
        dd = dx * dx + dy * dy
        s = min(max(-(rx * dx + ry * dy) / dd, 0.0), 1.0) if dd > 0 else 0.0
        best = min(best, math.hypot(rx + s * dx, ry + s * dy))
    return best
