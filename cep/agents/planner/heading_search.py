"""Heading search: the potential field's direction or one of N headings, chosen by the estimator's own prediction."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cep.agents.planner.base import PlannerKernel, as_action
from cep.sim import checks
from cep.sim.types import Sensed

#: bounds that keep a typo from costing seconds a step: every heading costs ``steps`` estimator steps
MAX_HEADINGS, MAX_STEPS = 360, 50


@dataclass(frozen=True)
class HeadingSearch:
    """Of ``headings`` directions evenly spaced from +x and the potential field's own (gains ``k_p``, ``k_b``), the
    one whose predicted return over ``steps`` steps, holding it, is the highest, at full speed. The prediction is
    SR2L's estimator rolled forward (every sensed pursuer at its sensed velocity; one predicted capture costs
    ``capture_cost`` more than its step's regret); the potential field's direction wins a tie.

    Where it fails: a pursuer that turns (one that starts chasing) is predicted to go straight on, so a heading that
    passes close to it looks safer than it is; with pursuers beyond R_e it sees nothing more than PFM does.
    """

    headings: int = 16
    steps: int = 5
    k_p: float = 1.0
    k_b: float = 10.0
    capture_cost: float = 10.0
    name: str = "search"

    def __post_init__(self):
        checks.integer("headings", self.headings, low=1, high=MAX_HEADINGS)
        checks.integer("steps", self.steps, low=1, high=MAX_STEPS)
        checks.number("k_p", self.k_p, low=0.0)
        checks.number("k_b", self.k_b, low=0.0)
        checks.number("capture_cost", self.capture_cost, low=0.0)

    @property
    def kernel(self) -> PlannerKernel:
        from cep.agents.planner.kernels import HEADING_SEARCH

        return PlannerKernel(HEADING_SEARCH, np.array((self.headings, self.steps, self.k_p, self.k_b,
                                                       self.capture_cost)))

    def action(self, sensed: Sensed) -> np.ndarray:
        from cep.agents.planner.kernels import planner_direction, rollout_model, situation

        if sensed.boundary is None or sensed.reward_params is None:
            raise ValueError("heading search predicts with the arena and the evader's constants: give a Sensed that "
                             "carries them (the env's sensed does)")
        s = situation(sensed)
        kernel = self.kernel
        return as_action(*planner_direction(kernel.kind, kernel.params, s.t, s.evader, s.pursuers, s.velocities,
                                            s.boundary_distance, s.boundary_point,
                                            rollout_model(sensed.reward_params, sensed.boundary, 0.0)))
