"""The evader's LIDAR: pymunk segment queries against pursuers, cast only where a pursuer can be hit.

Only the rays whose angular sector can meet a pursuer within range are cast: a step with no
pursuer within ``R_e`` casts no ray at all. The boundary's geometry is :mod:`cep.sim.geometry`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cep.sim.world import World


@njit(cache=True)
def candidate_rays(directions, offsets, distances, max_range, radius):
    """Indices of the rays whose direction lies within asin(r / d) of a pursuer centre in range.

    Within the half-width means cos(angle to the centre) >= cos(asin(r / d)) = sqrt(1 - r^2 / d^2).
    """
    n = directions.shape[0]
    mask = np.zeros(n, dtype=np.bool_)
    for i in range(distances.shape[0]):
        d = distances[i]
        if d > max_range + radius:
            continue
        if d <= radius:  # the evader is inside this pursuer's body: every ray starts in it
            mask[:] = True
            break
        cx, cy = offsets[i, 0] / d, offsets[i, 1] / d
        threshold = math.sqrt(1.0 - (radius / d) ** 2) - 1e-12
        for k in range(n):
            if directions[k, 0] * cx + directions[k, 1] * cy >= threshold:
                mask[k] = True
    return np.flatnonzero(mask)


@njit(cache=True)
def ray_ends(origin, directions, max_range, cast, out):
    """Writes into ``out[j]`` the far end ``origin + max_range * directions[cast[j]]`` of each ray to cast."""
    for j in range(cast.shape[0]):
        k = cast[j]
        out[j, 0], out[j, 1] = origin[0] + max_range * directions[k, 0], origin[1] + max_range * directions[k, 1]


def cast_rays(world: World, origin: np.ndarray, ends: np.ndarray, max_range: float, cast: np.ndarray,
              n_rays: int) -> np.ndarray:
    """z_k for each of ``n_rays`` rays: pymunk's segment query from ``origin`` to ``ends[j]`` along ray ``cast[j]``,
    ``max_range`` along the rays not cast."""
    z = np.full(n_rays, float(max_range))
    if len(cast):
        start = (float(origin[0]), float(origin[1]))
        for k, alpha in zip(cast.tolist(), world.first_pursuer_hits(start, ends.tolist())):
            z[k] = alpha * max_range
    return z
