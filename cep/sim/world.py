"""The pymunk world: boundary segments, pursuer and evader bodies, collision filters, stepping.

Physics only: no rewards, no policies. The boundary is a set of static, perfectly elastic,
frictionless segments that collide with pursuers only, so a pursuer is deflected (velocity
reflected about the wall normal, speed kept) and the evader passes through to escape. Each
segment is thick (radius ``WALL_RADIUS``) and shifted outwards by that radius, so its inner face
is exactly the arena's edge while a fast pursuer cannot tunnel through it in one step.
Pursuers pass through each other (the paper gives no collision between them).
"""

from __future__ import annotations

import math

import numpy as np
import pymunk
import pymunk.batch as pbatch
from numba import njit

BOUNDARY_CATEGORY = 0b001
PURSUER_CATEGORY = 0b010
EVADER_CATEGORY = 0b100

#: the LIDAR's filter: it sees pursuer shapes only (pymunk 7 queries would include sensors otherwise)
PURSUER_QUERY_FILTER = pymunk.ShapeFilter(mask=PURSUER_CATEGORY)

_FIELDS = pbatch.BodyFields.POSITION | pbatch.BodyFields.VELOCITY

#: the walls' half-thickness (m); a circle is caught as long as it moves less than its radius + this per step
WALL_RADIUS = 2.0


class World:
    """One episode's pymunk ``Space``: build a fresh one per reset, so episodes are independent.

    Pursuer positions and velocities move between numpy and pymunk in one batch call each way.
    A circle is deflected correctly while its centre has not crossed a wall's core line, i.e. as
    long as it travels less than ``radius + WALL_RADIUS`` per step; ``substeps`` splits ``dt``
    so that no pursuer travels more than half that (one substep up to 15 m/s at dt = 0.1).
    """

    def __init__(self, edges: np.ndarray, pursuer_positions: np.ndarray, pursuer_velocities: np.ndarray,
                 evader_position: np.ndarray, pursuer_radius: float, max_pursuer_speed: float, dt: float):
        self.dt = float(dt)
        self.substeps = max(1, math.ceil(max_pursuer_speed * dt / (0.5 * (pursuer_radius + WALL_RADIUS))))
        self._sub_dt = self.dt / self.substeps
        space = pymunk.Space()
        space.iterations = 4
        wall_filter = pymunk.ShapeFilter(categories=BOUNDARY_CATEGORY, mask=PURSUER_CATEGORY)
        walls = []
        for a, b in wall_segments(edges, WALL_RADIUS):
            seg = pymunk.Segment(space.static_body, tuple(a), tuple(b), WALL_RADIUS)
            seg.elasticity, seg.friction, seg.filter = 1.0, 0.0, wall_filter
            walls.append(seg)
        space.add(*walls)

        pursuer_filter = pymunk.ShapeFilter(categories=PURSUER_CATEGORY, mask=BOUNDARY_CATEGORY)
        self.pursuer_bodies = []
        for pos, vel in zip(pursuer_positions, pursuer_velocities):
            body = pymunk.Body(1.0, math.inf)  # infinite moment: a pursuer never spins
            body.position, body.velocity = tuple(pos), tuple(vel)
            shape = pymunk.Circle(body, pursuer_radius)
            shape.elasticity, shape.friction, shape.filter = 1.0, 0.0, pursuer_filter
            space.add(body, shape)
            self.pursuer_bodies.append(body)

        # The evader is a kinematic point: pymunk integrates its commanded velocity; it collides with nothing.
        self.evader_body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.evader_body.position = tuple(evader_position)
        space.add(self.evader_body)
        self.space = space

        # Reads go through a buffer pymunk grows itself; writes through one that wraps our own
        # velocity array (set once, edited in place). Sharing one buffer would let pymunk realloc
        # memory that numpy owns.
        self._read_buffer = pbatch.Buffer()
        ids = self._body_ids()
        row = {body_id: k for k, body_id in enumerate(ids)}
        self._evader_row = row[self.evader_body.id]
        rows = np.array([row[b.id] for b in self.pursuer_bodies], dtype=np.intp)
        contiguous = len(rows) and np.array_equal(rows, np.arange(rows[0], rows[0] + len(rows)))
        self._rows = slice(int(rows[0]), int(rows[0]) + len(rows)) if contiguous else rows
        self._velocities = np.zeros((len(ids), 2))
        self._write_buffer = pbatch.Buffer()
        self._write_buffer.set_float_buf(self._velocities)

    def _body_ids(self) -> list[int]:
        buf = pbatch.Buffer()
        pbatch.get_space_bodies(self.space, pbatch.BodyFields.BODY_ID, buf)
        return list(memoryview(buf.int_buf()).cast("P"))

    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(pursuer positions (m, 2), pursuer velocities (m, 2), evader position (2,)), fresh arrays."""
        self._read_buffer.clear()
        pbatch.get_space_bodies(self.space, _FIELDS, self._read_buffer)
        rec = np.frombuffer(self._read_buffer.float_buf(), dtype=np.float64).reshape(-1, 4).copy()
        if not np.isfinite(rec).all():  # pymunk propagates a NaN silently: stop at the first one
            raise RuntimeError("the physics produced a non-finite body state; the episode cannot continue")
        p = rec[self._rows]
        return p[:, 0:2], p[:, 2:4], rec[self._evader_row, 0:2]

    def step(self, pursuer_velocities: np.ndarray, evader_velocity: np.ndarray) -> None:
        """Set every body's velocity, then advance the space by ``dt`` (in ``substeps`` equal steps)."""
        self._velocities[self._rows] = pursuer_velocities
        self._velocities[self._evader_row] = evader_velocity
        pbatch.set_space_bodies(self.space, pbatch.BodyFields.VELOCITY, self._write_buffer)
        for _ in range(self.substeps):
            self.space.step(self._sub_dt)


def wall_segments(edges: np.ndarray, radius: float) -> np.ndarray:
    """Core lines ``(E, 2, 2)`` of thick walls whose inner faces are the arena's edges.

    Each counter-clockwise edge is shifted outwards by ``radius``. At a reflex (inward) vertex a
    wall's rounded end would bulge into the arena, so both walls there are shortened until their
    end caps only touch the neighbouring edge's line. No wall is shortened past its middle: in a
    feature narrower than about ``2 * radius`` the rounded ends still reach into it.
    """
    a, b = edges[:, 0, :], edges[:, 1, :]
    length = np.linalg.norm(b - a, axis=1)
    u = (b - a) / length[:, None]
    n = np.column_stack([u[:, 1], -u[:, 0]])  # outward normals
    trim_start, trim_end = np.zeros(len(edges)), np.zeros(len(edges))
    for j in range(len(edges)):  # vertex b_j joins edge j to edge k
        k = (j + 1) % len(edges)
        if u[j, 0] * u[k, 1] - u[j, 1] * u[k, 0] >= 0:  # convex (left turn): no bulge
            continue
        # trim along each edge, away from the vertex, so the cap is `radius` outside the other edge's line
        trim_end[j] = radius * (1 - n[j] @ n[k]) / (-u[j] @ n[k])
        trim_start[k] = radius * (1 - n[k] @ n[j]) / (u[k] @ n[j])
    trim_start, trim_end = np.minimum(trim_start, length / 2), np.minimum(trim_end, length / 2)
    start = a + radius * n + trim_start[:, None] * u
    end = b + radius * n - trim_end[:, None] * u
    return np.stack([start, end], axis=1)


@njit(cache=True)
def evader_velocity(action: np.ndarray, max_speed: float) -> np.ndarray:
    """Eqs. (3-4): the action is a velocity command in [-1, 1]^2, scaled by ``max_speed``.

    The norm is clipped, not each component, so |v| <= Ve_max in every direction.
    """
    norm = math.hypot(action[0], action[1])
    scale = max_speed / norm if norm > 1.0 else max_speed
    return np.array((action[0] * scale, action[1] * scale))
