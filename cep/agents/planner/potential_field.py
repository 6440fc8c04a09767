"""The potential field method (PFM, paper Eq. F_net): SR2L's default scaffold and a baseline of its own.

It sees only what the evader senses (a :class:`cep.sim.types.Sensed`): the pursuers within ``R_e`` and the nearest
boundary point. No torch, no SB3.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from cep.agents.planner.base import PlannerKernel, PlannerKind
from cep.agents.planner.force import direction, net_force
from cep.sim import checks
from cep.sim.types import Sensed


@dataclass(frozen=True)
class PotentialField:
    """F = sum_i (k_p / d_i^2) d_hat_i + (k_b / d_b^2) d_hat_b; the action is F's direction at full speed.

    ``d_hat_i`` points away from pursuer i, ``d_hat_b`` towards the nearest boundary point. Where it fails: between
    pursuers whose pushes cancel it stops in the field's local minimum, and a pursuer as fast as the evader that it
    runs from may still catch it (it looks no step ahead).
    """

    k_p: float = 1.0
    # the paper gives no gains; only k_b / k_p matters. 10: PFM's best mean escape over Table 1 on the tuning bank,
    # with no time-outs (k_b = 1 leaves it in the field's local minima between slow pursuers; docs/deviations.md)
    k_b: float = 10.0
    name: str = "pfm"

    def __post_init__(self):
        checks.number("k_p", self.k_p, low=0.0)
        checks.number("k_b", self.k_b, low=0.0)

    @cached_property  # built once: the scaffold asks for it on every step
    def kernel(self) -> PlannerKernel:
        return PlannerKernel(int(PlannerKind.POTENTIAL_FIELD), np.array((self.k_p, self.k_b)))

    def force(self, sensed: Sensed) -> np.ndarray:
        """Eq. (F_net) at the evader's position."""
        fx, fy = net_force(sensed.evader_position, sensed.pursuer_positions, sensed.nearest_boundary_point,
                            self.k_p, self.k_b)
        return np.array((fx, fy))

    def action(self, sensed: Sensed) -> np.ndarray:
        """Unit-norm velocity command along F (float32, in the env's action space).

        Only F's direction matters, so the gains enter scaled by the larger of them: the same action for
        any common scale of k_p and k_b (no overflow for huge gains, no zero force for tiny ones).
        """
        ax, ay = direction(sensed.evader_position, sensed.pursuer_positions, sensed.nearest_boundary_point,
                           self.k_p, self.k_b)
        return np.array((ax, ay), dtype=np.float32)
