"""Boundary geometry of a polygon given as its ``(E, 2, 2)`` edge array: ray ranges, nearest point, inside,
whether a path leaves it, and clearance tests for sampling. numpy and numba only (no pymunk), exact for any
simple polygon, convex or not. The loops are compiled: a step calls these several times, and numpy's
per-call overhead on arrays this small cost more than the arithmetic.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


def ray_directions(n_rays: int, offset: float = 0.0) -> np.ndarray:
    """Unit vectors ``(n_rays, 2)``: ray k at angle ``offset + 2*pi*k/n_rays``, counter-clockwise from +x."""
    angles = offset + 2 * np.pi * np.arange(n_rays) / n_rays
    return np.column_stack([np.cos(angles), np.sin(angles)])


class Boundary:
    """The arena's boundary as edge arrays: ray ranges, nearest point, inside test (any simple polygon).

    ``edges`` is the arena's ``(E, 2, 2)`` array; ``directions`` the default ``(N, 2)`` unit rays.
    """

    def __init__(self, edges: np.ndarray, directions: np.ndarray | None = None):
        self.edges = np.asarray(edges, dtype=np.float64)
        self.a = np.ascontiguousarray(self.edges[:, 0, :])
        self.e = np.ascontiguousarray(self.edges[:, 1, :] - self.edges[:, 0, :])
        self.inv_ee = 1.0 / np.einsum("ij,ij->i", self.e, self.e)
        self.directions = None if directions is None else np.ascontiguousarray(directions, dtype=np.float64)

    def ranges(self, origin: np.ndarray, directions: np.ndarray | None = None) -> np.ndarray:
        """b_i: distance from ``origin`` along each ray to the first boundary crossing.

        A ray that meets no edge (possible only from outside the arena) reads 0.
        """
        dirs = self.directions if directions is None else np.ascontiguousarray(directions, dtype=np.float64)
        out = np.empty(len(dirs))
        ray_ranges(float(origin[0]), float(origin[1]), dirs, self.a, self.e, out)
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
        """Does any point of the segment ``start -> end`` lie outside the polygon (docs/spec.md §1's escape)?"""
        return bool(path_leaves(float(start[0]), float(start[1]), float(end[0]), float(end[1]), self.a, self.e,
                                self.inv_ee))


@njit(cache=True)
def _crossing(ox, oy, dx, dy, ax, ay, ex, ey):
    """(t, u) where origin + t*d meets edge a + u*e; (nan, nan) when parallel.

    t = cross(w, e) / cross(d, e), u = cross(w, d) / cross(d, e), w = a - origin.
    """
    denom = dx * ey - dy * ex
    if denom == 0.0:
        return np.nan, np.nan
    wx, wy = ax - ox, ay - oy
    return (wx * ey - wy * ex) / denom, (wx * dy - wy * dx) / denom


@njit(cache=True)
def ray_ranges(ox, oy, dirs, a, e, out):
    """out[k]: distance from (ox, oy) along unit ray dirs[k] to the first edge crossing; 0 when none."""
    for k in range(dirs.shape[0]):
        best = np.inf
        for j in range(a.shape[0]):
            t, u = _crossing(ox, oy, dirs[k, 0], dirs[k, 1], a[j, 0], a[j, 1], e[j, 0], e[j, 1])
            if 0.0 <= t < best and 0.0 <= u <= 1.0:  # nan (parallel) fails every comparison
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
        s, u = _crossing(px, py, dx, dy, a[j, 0], a[j, 1], e[j, 0], e[j, 1])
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
def keep_clear_points(u, low, span, a, e, inv_ee, clearance, excluded_box, out, count):
    """Rejection sampling's keep step: of the points ``low + span * u`` (``u``: (k, 2) uniform draws in [0, 1)),
    those inside the polygon, at least ``clearance`` from its boundary and outside the closed box ``excluded_box`` =
    (x0, y0, x1, y1), in order, written into ``out`` from row ``count`` on until it is full. Returns the rows of
    ``out`` filled."""
    x0, y0, x1, y1 = excluded_box[0], excluded_box[1], excluded_box[2], excluded_box[3]
    for i in range(u.shape[0]):
        if count == out.shape[0]:
            break
        px, py = low[0] + span[0] * u[i, 0], low[1] + span[1] * u[i, 1]
        if x0 <= px <= x1 and y0 <= py <= y1:
            continue
        dist, _, _, inside = nearest_point(px, py, a, e, inv_ee)
        if inside and dist >= clearance:
            out[count, 0], out[count, 1] = px, py
            count += 1
    return count
