"""Straight to the boundary: the weakest sensible scaffold."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from cep.agents.planner.base import PlannerKernel, PlannerKind, as_action
from cep.sim.types import Sensed


@dataclass(frozen=True)
class StraightToBoundary:
    """Runs at full speed to the nearest boundary point, ignoring every pursuer (the potential field with k_p = 0).

    Where it fails: wherever a pursuer stands between the evader and the nearest wall; it never turns aside.
    """

    name: str = "straight"

    def action(self, sensed: Sensed) -> np.ndarray:
        offset = np.asarray(sensed.nearest_boundary_point, dtype=np.float64) - sensed.evader_position
        norm = float(np.hypot(*offset))
        return as_action(*(offset / norm if norm > 0 else (0.0, 0.0)))

    @cached_property  # built once: the scaffold asks for it on every step
    def kernel(self) -> PlannerKernel:
        return PlannerKernel(int(PlannerKind.STRAIGHT), np.zeros(0))
