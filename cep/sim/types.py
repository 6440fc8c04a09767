"""The plain records the simulator hands to its readers: what the evader senses, and the reward's constants."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple, Optional

import numpy as np


@dataclass(frozen=True)
class RewardParams:
    """The constants of Eq. (reward): speeds, ranges, the horizon, and the optional terminal terms."""

    evader_max_speed: float
    evader_sensing_radius: float
    dt: float
    t_max: int
    sign: float = -1.0
    escape_bonus: float = 0.0
    capture_penalty: float = 0.0
    capture_radius: float = 1.0


class Sensed(NamedTuple):
    """What the evader senses at step ``t``: itself, the pursuers within ``R_e`` and the boundary; and what it knows
    of itself and of the arena: its reward's constants (its top speed, its range R_e, dt, the horizon) and the
    boundary's geometry.

    The input of every planner (cep.agents.planner) and of SR2L's one-step reward estimator.
    """

    t: int
    evader_position: np.ndarray  # (2,)
    pursuer_positions: np.ndarray  # (k, 2), only those within R_e
    pursuer_velocities: np.ndarray  # (k, 2)
    boundary_distance: float  # signed d_b, positive inside
    nearest_boundary_point: np.ndarray  # (2,)
    reward_params: Optional["RewardParams"] = None  # the evader's own constants (the env fills them in)
    boundary: Optional[Any] = None  # the arena's cep.sim.geometry.Boundary (the env fills it in)
