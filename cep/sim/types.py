"""The plain records the simulator hands to its readers: what the evader senses, and the reward's constants."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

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
    """What the evader senses at step ``t``: itself, the pursuers within ``R_e`` and the boundary.

    The input of the potential-field planner and of SR2L's one-step reward estimator.
    """

    t: int
    evader_position: np.ndarray  # (2,)
    pursuer_positions: np.ndarray  # (k, 2), only those within R_e
    pursuer_velocities: np.ndarray  # (k, 2)
    boundary_distance: float  # signed d_b, positive inside
    nearest_boundary_point: np.ndarray  # (2,)
