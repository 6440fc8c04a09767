"""The pymunk world: boundary segments, pursuer and evader bodies, collision filters, stepping.

Physics only: no rewards, no policies. The boundary is a chain of static, perfectly elastic,
frictionless segments of zero thickness lying exactly on the arena's edges; they collide with
pursuers only, so a pursuer is deflected (velocity reflected about the wall normal, speed kept)
and the evader passes through to escape. A pursuer (a circle of radius r) is deflected correctly
as long as its centre never reaches a wall line within one physics step, so each env step is
split into substeps in which no pursuer travels more than r / 2: exact for any simple polygon,
with slits, spikes and reflex corners, at any speed. Pursuers pass through each other (the paper
gives no collision between them).

One ``World`` serves every episode of an env with the same pursuer count: :meth:`World.place`
moves the bodies to a new start in one batch call and drops the contact state pymunk caches
between steps, so an episode never depends on the one before it.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk
import pymunk.batch as pbatch
from numba import njit
# pymunk's C API under its Python wrappers, for the calls an env step makes most (the space step, the LIDAR's
# segment query, the batch transfers of the bodies' state): the wrappers cost more than the C work here
from pymunk._chipmunk import ffi as _ffi
from pymunk._chipmunk import lib as _cp

BOUNDARY_CATEGORY = 0b001
PURSUER_CATEGORY = 0b010

#: the LIDAR's filter: it sees pursuer shapes only (pymunk 7 queries would include sensors otherwise)
PURSUER_QUERY_FILTER = pymunk.ShapeFilter(mask=PURSUER_CATEGORY)

#: a pursuer travels at most this fraction of its radius per physics substep
TRAVEL_PER_SUBSTEP = 0.5
#: the most substeps an env step may take: a pursuer may cover at most 32 of its radii per env step
#: (e.g. 32 m at dt = 0.1 s: 320 m/s); each substep costs about one space step (~4 us at 30 pursuers)
MAX_SUBSTEPS = 64

_PLACE = pbatch.BodyFields.POSITION | pbatch.BodyFields.VELOCITY
_PARKED = 1e6  # where bodies wait while the contact cache is dropped: far from every wall and each other


def substeps_needed(max_speed: float, dt: float, pursuer_radius: float) -> int:
    """Physics substeps per env step so that no pursuer travels more than ``TRAVEL_PER_SUBSTEP`` radii in one."""
    return max(1, math.ceil(max_speed * dt / (TRAVEL_PER_SUBSTEP * pursuer_radius)))


class _BodyBatch:
    """``pymunk.batch.get_space_bodies`` / ``set_space_bodies`` for one field set and one buffer, with the C
    arguments built once: pymunk builds them on every call (~5 of the ~9 us a call here; two calls an env step, three a
    reset)."""

    def __init__(self, space: pymunk.Space, fields: pbatch.BodyFields, buffer: pbatch.Buffer, width: int):
        self._space, self._buffer, self._width = space._space, buffer, width
        self._array = buffer._float_arr
        self._data = _ffi.new("pmBatchedData *")
        self._data.fields, self._data.floatArray, self._data.intArray = fields.value, buffer._float_arr, \
            buffer._int_arr
        self._getter = _ffi.addressof(_cp, "pmSpaceBodyGetIteratorFuncBatched")
        self._setter = _ffi.addressof(_cp, "pmSpaceBodySetIteratorFuncBatched")
        self._view, self._view_of = None, None

    def write(self) -> None:
        """Every body's fields from the buffer, in pymunk's body order (``set_space_bodies``)."""
        n = self._array.num
        self._array.num = 0  # the setter reads from the array's start, as pymunk's own call arranges
        _cp.cpSpaceEachBody(self._space, self._setter, self._data)
        self._array.num = n

    def read(self) -> np.ndarray:
        """Every body's fields, a fresh (bodies, width) array in pymunk's body order (``get_space_bodies``)."""
        self._array.num = 0  # the getter appends: start from empty
        _cp.cpSpaceEachBody(self._space, self._getter, self._data)
        if self._view_of != self._array.arr or self._view.size != self._array.num:  # pymunk (re)allocated it
            self._view_of = self._array.arr
            self._view = np.frombuffer(_ffi.buffer(self._view_of, _ffi.sizeof("cpFloat") * self._array.num),
                                       dtype=np.float64)
        return self._view.reshape(-1, self._width).copy()


class World:
    """The pymunk ``Space`` of an env: walls, ``n_pursuers`` pursuer bodies and the evader body.

    Positions and velocities move between numpy and pymunk in one batch call each way. Build it
    once; :meth:`place` starts an episode.
    """

    def __init__(self, edges: np.ndarray, n_pursuers: int, pursuer_radius: float, dt: float):
        self.dt, self.pursuer_radius, self.n_pursuers = float(dt), float(pursuer_radius), int(n_pursuers)
        self.substeps, self._sub_dt = 1, self.dt
        space = pymunk.Space()
        space.iterations = 4
        wall_filter = pymunk.ShapeFilter(categories=BOUNDARY_CATEGORY, mask=PURSUER_CATEGORY)
        walls = []
        for a, b in edges:
            seg = pymunk.Segment(space.static_body, tuple(a), tuple(b), 0.0)
            seg.elasticity, seg.friction, seg.filter = 1.0, 0.0, wall_filter
            walls.append(seg)
        for k, seg in enumerate(walls):  # a closed chain: a circle sliding over a joint meets no edge's end
            seg.set_neighbors(tuple(edges[k - 1][0]), tuple(edges[(k + 1) % len(edges)][1]))
        space.add(*walls)

        pursuer_filter = pymunk.ShapeFilter(categories=PURSUER_CATEGORY, mask=BOUNDARY_CATEGORY)
        self.pursuer_bodies = []
        for k in range(self.n_pursuers):
            body = pymunk.Body(1.0, math.inf)  # infinite moment: a pursuer never spins
            body.position = (_PARKED + 10.0 * k, _PARKED)
            shape = pymunk.Circle(body, pursuer_radius)
            shape.elasticity, shape.friction, shape.filter = 1.0, 0.0, pursuer_filter
            space.add(body, shape)
            self.pursuer_bodies.append(body)
        # The evader is a kinematic point: pymunk integrates its commanded velocity; it collides with nothing.
        self.evader_body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        space.add(self.evader_body)
        self.space = space
        self._cp_space = space._space
        self._query_info = _ffi.new("cpSegmentQueryInfo *")
        # the filter as the C struct, built once (cffi would convert pymunk's tuple on every query, ~0.6 us)
        self._query_filter_memory = _ffi.new("cpShapeFilter *", tuple(PURSUER_QUERY_FILTER))
        self._query_filter = self._query_filter_memory[0]

        # Reads go through a buffer pymunk grows itself; writes through buffers that wrap our own arrays
        # (set once, edited in place). Sharing one buffer would let pymunk realloc memory that numpy owns.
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
        self._write_velocities = _BodyBatch(space, pbatch.BodyFields.VELOCITY, self._write_buffer, 2)
        self._read_state = _BodyBatch(space, _PLACE, self._read_buffer, 4)
        self._parked = np.column_stack([_PARKED + 10.0 * np.arange(len(ids)), np.full(len(ids), _PARKED),
                                        np.zeros(len(ids)), np.zeros(len(ids))])
        # x, y, vx, vy in pymunk's body order. The walls' static body is parked from the first placement on and
        # never moves again (its shapes keep the geometry they were added with): its position enters pymunk's
        # contact arithmetic (~1e-12 m), and the episodes pinned in tests/test_episode_digests.py were made so.
        self._placement = self._parked.copy()
        self._place_buffer = pbatch.Buffer()
        self._place_buffer.set_float_buf(self._placement)
        self._place = _BodyBatch(space, _PLACE, self._place_buffer, 4)

    def _body_ids(self) -> list[int]:
        buf = pbatch.Buffer()
        pbatch.get_space_bodies(self.space, pbatch.BodyFields.BODY_ID, buf)
        return list(memoryview(buf.int_buf()).cast("P"))

    def place(self, pursuer_positions: np.ndarray, pursuer_velocities: np.ndarray, evader_position: np.ndarray,
              max_pursuer_speed: float, clear_of_walls: bool = True) -> None:
        """Start an episode: every body at its start, the cached contacts of the last episode dropped, and
        the substeps sized for this episode's fastest pursuer.

        pymunk warm-starts a contact from the impulses it cached, which would carry one episode into the next.
        ``clear_of_walls``: no pursuer starts touching a wall (the env's own draws keep them a radius clear). Then
        one tiny space step at the starts, with pymunk's collision persistence 0, both drops every cached contact
        and indexes the starts. Otherwise (a reset option's start may touch a wall) every body is first parked far
        from the walls for a tiny step of its own that drops the cache, and the starts' step keeps the contacts it
        finds: with persistence 0 pymunk would drop a contact in the very step that found it.
        """
        self.substeps = substeps_needed(max_pursuer_speed, self.dt, self.pursuer_radius)
        self._sub_dt = self.dt / self.substeps
        if not clear_of_walls:
            self._placement[:] = self._parked
            self._place.write()
            self._tiny_step(persistence=0)
        # The starts, at rest: the tiny step moves nothing (v = 0) but brings the spatial index up to date, so the
        # first observation's LIDAR queries see every pursuer.
        self._placement[self._rows, 0:2] = pursuer_positions
        self._placement[self._evader_row, 0:2] = evader_position
        self._placement[:, 2:4] = 0.0
        self._place.write()
        self._tiny_step(persistence=0 if clear_of_walls else None)
        self._placement[self._rows, 2:4] = pursuer_velocities
        self._place.write()

    def _tiny_step(self, persistence: int | None) -> None:
        """A space step of 1 ns, with pymunk's collision persistence set to ``persistence`` for it (0: the step ends
        with no contact cached, not even one it found; None: as it is)."""
        kept = _cp.cpSpaceGetCollisionPersistence(self._cp_space)
        if persistence is not None:
            _cp.cpSpaceSetCollisionPersistence(self._cp_space, persistence)
        _cp.cpSpaceStep(self._cp_space, 1e-9)  # Space.step's bookkeeping (adds, removes, callbacks) has nothing to do
        _cp.cpSpaceSetCollisionPersistence(self._cp_space, kept)

    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(pursuer positions (m, 2), pursuer velocities (m, 2), evader position (2,)), fresh arrays.

        pymunk carries a NaN on silently: the env checks them (:func:`cep.sim.env._sense`).
        """
        rec = self._read_state.read()
        p = rec[self._rows]
        return p[:, 0:2], p[:, 2:4], rec[self._evader_row, 0:2]

    def step(self, pursuer_velocities: np.ndarray, evader_velocity: np.ndarray) -> None:
        """Set every body's velocity, then advance the space by ``dt`` (in ``substeps`` equal steps)."""
        self._velocities[self._rows] = pursuer_velocities
        self._velocities[self._evader_row] = evader_velocity  # an array or an (x, y) pair
        self._write_velocities.write()
        for _ in range(self.substeps):  # Space.step's bookkeeping (adds, removes, callbacks) has nothing to do here
            _cp.cpSpaceStep(self._cp_space, self._sub_dt)

    def first_pursuer_hits(self, start: tuple[float, float], ends) -> list[float]:
        """pymunk's segment query from ``start`` to each of ``ends`` ((x, y) pairs) against pursuer shapes only: the
        fraction of each segment before its first hit, 1.0 where nothing is hit (pymunk 7 queries would include
        sensors too). One C call a segment, its arguments bound once."""
        query, space, query_filter, info, null = (_cp.cpSpaceSegmentQueryFirst, self._cp_space, self._query_filter,
                                                  self._query_info, _ffi.NULL)
        return [info.alpha if query(space, start, end, 0.0, query_filter, info) != null else 1.0 for end in ends]


@njit(cache=True)
def evader_velocity(action: np.ndarray, max_speed: float) -> np.ndarray:
    """Eqs. (3-4): the action is a velocity command in [-1, 1]^2, scaled by ``max_speed``.

    The norm is clipped, not each component, so |v| <= Ve_max in every direction.
    """
    norm = math.hypot(action[0], action[1])
    scale = max_speed / norm if norm > 1.0 else max_speed
    return np.array((action[0] * scale, action[1] * scale))
