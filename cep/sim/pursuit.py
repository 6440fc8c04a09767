"""Pursuit strategies: how the pursuers command their velocities, as a plug-in of the env (``pursuit=``).

A strategy sees the pursuers' :class:`PursuitSituation` each step and returns every pursuer's commanded velocity and
whether it chases. What a pursuer may use: its own state (position, velocity, patrol speed, sensing radius), the
evader's position and last velocity only while the evader is within its own sensing radius R_p, and, for a strategy
that says so, what its team-mates within a communication radius sense. The arena is known to all. The env clips
every command to the pursuer's speed limit Vp_max and leaves the walls to the physics (a command into a wall is
deflected). ``start(arena, n)`` is called at each reset (a place for what a strategy derives from the arena).

Shipped: :class:`PaperPursuit` (the paper's rule, the default), :class:`Intercept`, :class:`Guard` and
:class:`Converge` (cooperative); :class:`Mixture` plays one of several per episode. :class:`Commanded` lets given
pursuers take external commands (the PettingZoo env's learners) while the others follow a strategy.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Mapping, NamedTuple, Protocol, runtime_checkable

import numpy as np
from numba import njit

from cep.sim import checks, plugins
from cep.sim.pursuers import pursuer_velocities


class PursuitSituation(NamedTuple):
    """What the pursuers know at one step: their own states, the evader as sensed (use it only for those that sense
    it, :meth:`sees`), and their limits."""

    t: int
    positions: np.ndarray  # (m, 2)
    velocities: np.ndarray  # (m, 2), after the walls' deflection
    patrol_speeds: np.ndarray  # (m,) each pursuer's own patrol speed V_p^i
    sensing_radii: np.ndarray  # (m,) each pursuer's R_p
    chase_speed: float  # Vp_max, every pursuer's speed limit
    evader_position: np.ndarray  # (2,)
    evader_velocity: np.ndarray  # (2,) the evader's velocity during the last step (zero at the start)
    dt: float
    t_max: int = 300
    pursuer_radius: float = 1.0
    boundary: Any = None  # the arena's cep.sim.geometry.Boundary
    max_boundary_distance: float = 1.0  # R_b, the boundary levels' scale

    def distances(self) -> np.ndarray:
        return np.hypot(*(self.evader_position - self.positions).T)

    def sees(self) -> np.ndarray:
        """(m,) bool: which pursuers sense the evader (within their own R_p)."""
        return self.distances() <= self.sensing_radii


@runtime_checkable
class PursuitStrategy(Protocol):
    """``commands(situation) -> (velocities (m, 2), chasing (m,) bool)``; ``start(arena, n)`` at each reset;
    ``name`` labels it in results. Optional ``memoryless = True``: its commands depend on the situation (and what
    ``start`` set) alone, so a snapshot's restore replays the recorded ones instead of asking again
    (:mod:`cep.sim.snapshot`); leave it out where the strategy remembers anything from step to step."""

    name: str

    def start(self, arena, n_pursuers: int) -> None:
        ...

    def commands(self, situation: PursuitSituation) -> tuple[np.ndarray, np.ndarray]:
        ...


#: below this (m, or m/s) a heading is undefined and the command is zero: dividing by a subnormal length overflows
NO_HEADING = 1e-9


def patrol(situation: PursuitSituation) -> np.ndarray:
    """Every pursuer on the heading the walls left it with, at its own patrol speed (the paper's patrol)."""
    return _patrol(situation.velocities, situation.patrol_speeds)


def towards(positions: np.ndarray, targets: np.ndarray, speed: float) -> np.ndarray:
    """Velocities at ``speed`` from each position straight to its target (zero where they coincide)."""
    return _towards(np.asarray(positions, dtype=np.float64), np.asarray(targets, dtype=np.float64), float(speed))


# Compiled (numba), with numpy's arithmetic operation for operation (np.hypot is C's hypot in both), so every
# episode plays as it did when these were numpy expressions (tests/test_pursuit.py pins them).
@njit(cache=True)
def _patrol(velocities, patrol_speeds):
    out = np.empty_like(velocities)
    for i in range(velocities.shape[0]):
        speed = np.hypot(velocities[i, 0], velocities[i, 1])
        scale = patrol_speeds[i] / speed if speed > NO_HEADING else 0.0
        out[i, 0], out[i, 1] = velocities[i, 0] * scale, velocities[i, 1] * scale
    return out


@njit(cache=True)
def _towards(positions, targets, speed):
    out = np.empty_like(positions)
    for i in range(positions.shape[0]):
        dx, dy = targets[i, 0] - positions[i, 0], targets[i, 1] - positions[i, 1]
        dist = np.hypot(dx, dy)
        scale = speed / dist if dist > NO_HEADING else 0.0
        out[i, 0], out[i, 1] = dx * scale, dy * scale
    return out


@dataclass
class PaperPursuit:
    """The paper's rule (Eqs. 1-2, docs/spec.md §1): patrol at the own speed, deflected by the walls; chase the evader
    at Vp_max straight at its position while it is within R_p; resume patrol at the own speed when it is lost.

    The env plays it in one compiled call with the evader's own kinematics (:func:`cep.sim.pursuers
    .pursuer_velocities`): the paper's episodes, bit for bit."""

    memoryless: ClassVar[bool] = True  # its commands depend on the situation alone (cep.sim.snapshot)
    name: str = "paper"

    def start(self, arena, n_pursuers: int) -> None:
        pass

    def commands(self, situation: PursuitSituation) -> tuple[np.ndarray, np.ndarray]:
        return pursuer_velocities(situation.positions, situation.velocities, situation.patrol_speeds,
                                  situation.sensing_radii, situation.chase_speed, situation.evader_position)


def interception_points(positions: np.ndarray, speed: float, evader: np.ndarray, evader_velocity: np.ndarray):
    """Where a pursuer at ``speed`` meets the evader holding its velocity, soonest: the smallest tau >= 0 with
    |evader + v tau - p| = speed tau; the evader's position itself where no such tau exists (it outruns them)."""
    rel = evader - positions  # (m, 2)
    # the products by the velocity stay numpy's: BLAS rounds rel @ v differently from a plain loop (fused multiply-add)
    return _meeting_points(rel, 2.0 * rel @ evader_velocity, float(evader_velocity @ evader_velocity) - speed * speed,
                           np.asarray(evader, dtype=np.float64), np.asarray(evader_velocity, dtype=np.float64))


@njit(cache=True)
def _meeting_points(rel, b, a, evader, v):
    """The quadratic a tau^2 + b tau + c = 0 (c = |rel|^2) solved per pursuer, as :func:`interception_points` says."""
    points = np.empty_like(rel)
    for i in range(rel.shape[0]):
        c = rel[i, 0] * rel[i, 0] + rel[i, 1] * rel[i, 1]
        if abs(a) < 1e-12:  # as fast as the evader: one root
            tau = -c / b[i] if b[i] < 0 else np.nan
        else:
            disc = b[i] * b[i] - 4 * a * c
            root = math.sqrt(disc) if disc >= 0 else 0.0
            first, second = (-b[i] - root) / (2 * a), (-b[i] + root) / (2 * a)
            first = first if disc >= 0 and first >= 0 else np.inf
            second = second if disc >= 0 and second >= 0 else np.inf
            best = min(first, second)
            tau = best if math.isfinite(best) else np.nan
        if math.isnan(tau):
            points[i, 0], points[i, 1] = evader[0], evader[1]
        else:
            points[i, 0], points[i, 1] = evader[0] + tau * v[0], evader[1] + tau * v[1]
    return points


@dataclass
class Intercept:
    """Chase the evader's predicted interception point instead of its position: where a pursuer at Vp_max meets
    the evader if the evader holds its last velocity (a constant-velocity lead); the evader's position where it
    cannot be caught that way. Patrol as the paper's otherwise."""

    memoryless: ClassVar[bool] = True  # its commands depend on the situation alone (cep.sim.snapshot)
    name: str = "intercept"

    def start(self, arena, n_pursuers: int) -> None:
        pass

    def commands(self, situation: PursuitSituation) -> tuple[np.ndarray, np.ndarray]:
        sees = situation.sees()
        commanded = patrol(situation)
        if sees.any():
            points = interception_points(situation.positions[sees], situation.chase_speed,
                                         situation.evader_position, situation.evader_velocity)
            commanded[sees] = towards(situation.positions[sees], points, situation.chase_speed)
        return commanded, sees


@dataclass
class Guard:
    """Hold stations spaced along the boundary (the exits) instead of patrolling: pursuer i goes at its patrol
    speed to the i-th of m points at equal arc length along the boundary, ``inset`` metres inside it, and waits
    there; it chases at Vp_max while it senses the evader, then returns."""

    inset: float = 5.0
    memoryless: ClassVar[bool] = True  # its commands depend on the situation alone (cep.sim.snapshot)
    name: str = "guard"
    stations: np.ndarray = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        checks.positive("inset", self.inset)

    def start(self, arena, n_pursuers: int) -> None:
        if self.stations is not None and len(self.stations) == n_pursuers:
            return
        ring = arena.polygon.buffer(-self.inset).exterior
        checks.require(not ring.is_empty, "inset", self.inset, "leaves no room inside the arena for the stations")
        self.stations = np.array([ring.interpolate(k / max(n_pursuers, 1), normalized=True).coords[0]
                                  for k in range(n_pursuers)]).reshape(-1, 2)

    def commands(self, situation: PursuitSituation) -> tuple[np.ndarray, np.ndarray]:
        sees = situation.sees()
        offset = self.stations - situation.positions
        dist = np.hypot(offset[:, 0], offset[:, 1])
        speed = np.minimum(situation.patrol_speeds, dist / situation.dt)  # arrive, then hold
        commanded = towards(situation.positions, self.stations, 1.0) * speed[:, None]
        commanded[sees] = towards(situation.positions[sees], np.broadcast_to(situation.evader_position,
                                                                             (int(sees.sum()), 2)),
                                  situation.chase_speed)
        return commanded, sees


@dataclass
class Converge:
    """Cooperative: a pursuer that senses the evader tells its team-mates within ``radius`` metres; every pursuer
    that senses it or hears of it heads at Vp_max for where it was seen (the nearest sighting heard); the others
    patrol as the paper's."""

    radius: float = 30.0
    memoryless: ClassVar[bool] = True  # its commands depend on the situation alone (cep.sim.snapshot)
    name: str = "converge"

    def __post_init__(self):
        checks.positive("radius", self.radius)

    def start(self, arena, n_pursuers: int) -> None:
        pass

    def commands(self, situation: PursuitSituation) -> tuple[np.ndarray, np.ndarray]:
        sees = situation.sees()
        commanded = patrol(situation)
        if not sees.any():
            return commanded, sees
        spotters = situation.positions[sees]
        apart = np.hypot(*(situation.positions[:, None, :] - spotters[None, :, :]).transpose(2, 0, 1))
        hears = (apart <= self.radius).any(axis=1) | sees
        commanded[hears] = towards(situation.positions[hears],
                                   np.broadcast_to(situation.evader_position, (int(hears.sum()), 2)),
                                   situation.chase_speed)
        return commanded, hears


@dataclass
class Commanded:
    """The pursuers of ``controlled`` take the velocities set in ``external`` (each (2,), m/s) before the step; the
    others follow ``base``. What the PettingZoo env's learning pursuers act through. ``residual``: the controlled
    pursuers take ``base``'s command plus ``external`` instead (residual learning on a hand-written strategy: a zero
    residual plays ``base`` exactly; the env clips the sum to Vp_max)."""

    base: Any = field(default_factory=PaperPursuit)
    controlled: tuple = ()
    residual: bool = False
    name: str = "commanded"
    external: np.ndarray = field(default=None, repr=False, compare=False)

    @property
    def memoryless(self) -> bool:  # the external commands are recorded with a snapshot; the base may remember
        return getattr(self.base, "memoryless", False)

    def start(self, arena, n_pursuers: int) -> None:
        self.base.start(arena, n_pursuers)
        self.external = np.zeros((n_pursuers, 2))

    def commands(self, situation: PursuitSituation) -> tuple[np.ndarray, np.ndarray]:
        commanded, chasing = self.base.commands(situation)
        commanded, chasing = np.array(commanded, dtype=np.float64), np.array(chasing, dtype=bool)
        controlled = list(self.controlled)
        commanded[controlled] = commanded[controlled] + self.external[controlled] if self.residual else \
            self.external[controlled]
        chasing[controlled] = situation.sees()[controlled]
        return commanded, chasing


@dataclass
class Mixture:
    """One of ``strategies`` (names of :data:`STRATEGIES`, ``_target_`` mappings or strategy objects) plays each
    episode, drawn uniformly. The draw is a hash of the pursuers' patrol speeds, which the episode's seed fixes and
    no step changes: the same seed meets the same strategy whatever the evader does (paired evaluations), and the
    commands still depend on the situation alone (a snapshot replays them, :mod:`cep.sim.snapshot`)."""

    strategies: tuple = ("paper", "intercept", "guard", "converge")
    name: str = "mixture"
    members: list = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        checks.require(len(self.strategies) >= 1, "pursuit.strategies", list(self.strategies),
                       "must name at least one strategy")
        for spec in self.strategies:
            if isinstance(spec, str):
                checks.choice("pursuit.strategies", spec, tuple(name for name in STRATEGIES if name != self.name))
        self.members = [pursuit_strategy(spec) for spec in self.strategies]

    @property
    def memoryless(self) -> bool:
        return all(getattr(member, "memoryless", False) for member in self.members)

    def start(self, arena, n_pursuers: int) -> None:
        for member in self.members:
            member.start(arena, n_pursuers)

    def playing(self, situation: PursuitSituation) -> int:
        """The index of the member that plays this episode."""
        digest = hashlib.blake2b(np.ascontiguousarray(situation.patrol_speeds, dtype=np.float64).tobytes(),
                                 digest_size=8).digest()
        return int.from_bytes(digest, "little") % len(self.members)

    def commands(self, situation: PursuitSituation) -> tuple[np.ndarray, np.ndarray]:
        return self.members[self.playing(situation)].commands(situation)


#: the strategies by name, for ``gymnasium.make(..., pursuit="intercept")``
STRATEGIES = {"paper": PaperPursuit, "intercept": Intercept, "guard": Guard, "converge": Converge,
              "mixture": Mixture}


def pursuit_strategy(spec: Any) -> Any:
    """A strategy from a name of :data:`STRATEGIES`, a mapping with a ``_target_`` (:func:`cep.sim.plugins.build`,
    the config group conf/pursuit/), or the strategy object itself (ParameterError otherwise)."""
    if spec is None:
        return PaperPursuit()
    if isinstance(spec, str):
        checks.choice("pursuit", spec, tuple(STRATEGIES))
        return STRATEGIES[spec]()
    strategy = plugins.build(spec, "pursuit") if isinstance(spec, Mapping) else spec
    checks.require(callable(getattr(strategy, "commands", None)) and callable(getattr(strategy, "start", None)),
                   "pursuit", spec, f"must be one of {', '.join(STRATEGIES)} or a strategy with start() and "
                   "commands()")
    return strategy


#: a command is clipped only beyond this relative excess over the limit: one computed at the limit (the paper's
#: chase) rounds to a few ulps either side of it and stays exactly as computed
CLIP_TOLERANCE = 1e-9


def clip_speeds(commanded: np.ndarray, limit: float) -> np.ndarray:
    """Each command's norm clipped to ``limit`` (its direction kept): the pursuers' speed limit."""
    norm = np.hypot(commanded[:, 0], commanded[:, 1])
    over = norm > limit * (1.0 + CLIP_TOLERANCE)
    if not over.any():
        return commanded
    scale = np.where(over, limit / np.maximum(norm, 1e-300), 1.0)
    return commanded * scale[:, None]


def finite_commands(commanded: np.ndarray, chasing: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A strategy's output checked: (n, 2) finite velocities and (n,) flags, or a ValueError that says what."""
    commanded, chasing = np.asarray(commanded, dtype=np.float64), np.asarray(chasing, dtype=bool)
    if commanded.shape != (n, 2) or chasing.shape != (n,):
        raise ValueError(f"a pursuit strategy must return ({n}, 2) velocities and ({n},) flags, got "
                         f"{commanded.shape} and {chasing.shape}")
    if not np.all(np.isfinite(commanded)):
        raise ValueError("a pursuit strategy commanded a NaN or infinite velocity")
    return commanded, chasing
