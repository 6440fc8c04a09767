"""The evader's senses: LIDAR against pursuers (pymunk segment queries) and boundary geometry.

The boundary geometry (:class:`Boundary`) works on the arena's ``(E, 2, 2)`` edge array, exact for
any simple polygon, convex or not. The LIDAR casts only the rays whose angular sector can meet a pursuer
within range: a step with no pursuer within ``R_e`` casts no ray at all.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk
from numba import njit

from cep.sim.world import PURSUER_QUERY_FILTER


def ray_directions(n_rays: int, offset: float = 0.0) -> np.ndarray:
    """Unit vectors ``(n_rays, 2)``: ray k at angle ``offset + 2*pi*k/n_rays``, counter-clockwise from +x."""
    angles = offset + 2 * np.pi * np.arange(n_rays) / n_rays
    return np.column_stack([np.cos(angles), np.sin(angles)])


class Boundary:
    """The arena's boundary as edge arrays: ray ranges, nearest point, inside test (any simple polygon).

    ``edges`` is the arena's ``(E, 2, 2)`` array; ``directions`` the default ``(N, 2)`` unit rays.
    The loops are compiled (numba): a step calls these several times, and numpy's per-call overhead
    on arrays this small cost more than the arithmetic.
    """

    def __init__(self, edges: np.ndarray, directions: np.ndarray):
        self.edges = np.asarray(edges, dtype=np.float64)
        self.a = np.ascontiguousarray(self.edges[:, 0, :])
        self.e = np.ascontiguousarray(self.edges[:, 1, :] - self.edges[:, 0, :])
        self.inv_ee = 1.0 / np.einsum("ij,ij->i", self.e, self.e)
        self.directions = np.ascontiguousarray(directions, dtype=np.float64)

    def ranges(self, origin: np.ndarray, directions: np.ndarray | None = None) -> np.ndarray:
        """b_i: distance from ``origin`` along each ray to the first boundary crossing.

        A ray that meets no edge (possible only from outside the arena) reads 0.
        """
        dirs = self.directions if directions is None else np.ascontiguousarray(directions, dtype=np.float64)
        out = np.empty(len(dirs))
        _ray_ranges(float(origin[0]), float(origin[1]), dirs, self.a, self.e, out)
        return out

    def nearest(self, point: np.ndarray) -> tuple[float, np.ndarray]:
        """(signed distance d_b, nearest boundary point): d_b > 0 inside the arena, < 0 outside.

        The sign makes ``d_b^t - d_b^{t+1}`` the evader's progress towards, and across, the boundary.
        """
        dist, cx, cy, inside = nearest_point(float(point[0]), float(point[1]), self.a, self.e, self.inv_ee)
        return (dist if inside else -dist), np.array((cx, cy))

    def contains(self, point: np.ndarray) -> bool:
        """Even-odd crossing test: is ``point`` inside the polygon?"""
        return bool(nearest_point(float(point[0]), float(point[1]), self.a, self.e, self.inv_ee)[3])

    def path_leaves(self, start: np.ndarray, end: np.ndarray) -> bool:
        """Does any point of the segment ``start -> end`` lie outside the polygon (SPEC 1's escape)?"""
        return bool(path_leaves(float(start[0]), float(start[1]), float(end[0]), float(end[1]), self.a, self.e,
                                self.inv_ee))


@njit(cache=True)
def _ray_ranges(ox, oy, dirs, a, e, out):
    # origin + t*d = a_j + u*e_j  =>  t = cross(w, e) / cross(d, e),  u = cross(w, d) / cross(d, e),  w = a_j - origin
    for k in range(dirs.shape[0]):
        dx, dy = dirs[k, 0], dirs[k, 1]
        best = np.inf
        for j in range(a.shape[0]):
            denom = dx * e[j, 1] - dy * e[j, 0]
            if denom == 0.0:
                continue
            wx, wy = a[j, 0] - ox, a[j, 1] - oy
            t = (wx * e[j, 1] - wy * e[j, 0]) / denom
            if t < 0.0 or t >= best:
                continue
            u = (wx * dy - wy * dx) / denom
            if 0.0 <= u <= 1.0:
                best = t
        out[k] = best if best < np.inf else 0.0


@njit(cache=True)
def nearest_point(px, py, a, e, inv_ee):
    """(distance, nearest x, nearest y, inside) of point (px, py) to the edges (starts a, vectors e, 1/|e|^2)."""
    best, bx, by, crossings = np.inf, 0.0, 0.0, 0
    for j in range(a.shape[0]):
        ax, ay, ex, ey = a[j, 0], a[j, 1], e[j, 0], e[j, 1]
        s = min(max(((px - ax) * ex + (py - ay) * ey) * inv_ee[j], 0.0), 1.0)
        cx, cy = ax + s * ex, ay + s * ey
        d2 = (px - cx) ** 2 + (py - cy) ** 2
        if d2 < best:
            best, bx, by = d2, cx, cy
        if (ay > py) != (ay + ey > py) and px < ax + (py - ay) * ex / ey:  # even-odd: edge crosses the +x ray
            crossings += 1
    return math.sqrt(best), bx, by, crossings % 2 == 1


@njit(cache=True)
def path_leaves(px, py, qx, qy, a, e, inv_ee):
    """Does the segment p -> q leave the polygon (edges: starts ``a``, vectors ``e``)? p is taken inside.

    The segment is cut where it crosses an edge; it leaves if its end, or the middle of any piece
    between two crossings, is outside (even-odd). Exact for any simple polygon, however thin the
    outside strip it crosses; a path that only runs along an edge or touches a vertex stays inside.
    """
    dx, dy = qx - px, qy - py
    cuts = np.empty(a.shape[0] + 2)
    n = 0
    cuts[n] = 0.0
    n += 1
    for j in range(a.shape[0]):
        denom = dx * e[j, 1] - dy * e[j, 0]
        if denom == 0.0:
            continue
        wx, wy = a[j, 0] - px, a[j, 1] - py
        s = (wx * e[j, 1] - wy * e[j, 0]) / denom
        u = (wx * dy - wy * dx) / denom
        if 0.0 < s < 1.0 and 0.0 <= u <= 1.0:
            cuts[n] = s
            n += 1
    cuts[n] = 1.0
    n += 1
    if not nearest_point(qx, qy, a, e, inv_ee)[3]:
        return True
    if n == 2:  # no crossing: the whole path is on the inside
        return False
    cuts = np.sort(cuts[:n])
    for k in range(n - 1):
        mid = 0.5 * (cuts[k] + cuts[k + 1])
        if not nearest_point(px + mid * dx, py + mid * dy, a, e, inv_ee)[3]:
            return True
    return False


@njit(cache=True)
def _candidate_rays(directions, offsets, distances, max_range, radius):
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


def lidar_ranges(space: pymunk.Space, origin: np.ndarray, directions: np.ndarray, max_range: float,
                 offsets: np.ndarray, distances: np.ndarray, pursuer_radius: float) -> tuple[np.ndarray, int]:
    """z_i: range to the first pursuer along each ray, ``max_range`` where nothing is hit.

    ``offsets`` (m, 2) and ``distances`` (m,) are the pursuer centres relative to ``origin``.
    Returns the ranges and the number of rays cast. Only a ray within the angular half-width
    ``asin(r / d)`` of a pursuer centre at distance ``d <= max_range + r`` can hit it, so only those
    are cast (culling); the query itself is pymunk's, against pursuer shapes only.
    """
    z = np.full(len(directions), float(max_range))
    if not len(distances) or distances.min() > max_range + pursuer_radius:
        return z, 0
    cast = _candidate_rays(directions, offsets, distances, float(max_range), float(pursuer_radius))
    ox, oy = float(origin[0]), float(origin[1])
    query = space.segment_query_first
    for k in cast:
        end = (ox + max_range * directions[k, 0], oy + max_range * directions[k, 1])
        info = query((ox, oy), end, 0.0, PURSUER_QUERY_FILTER)
        if info is not None:
            z[k] = info.alpha * max_range
    return z, len(cast)
