"""Heading search: the potential field's direction or one of N headings, chosen against chasing pursuers."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from cep.agents.planner.base import PlannerKernel, PlannerKind, as_action
from cep.agents.planner.kernels import planner_direction_entry, rollout_arrays, situation
from cep.sim import checks
from cep.sim.types import Sensed

#: bounds that keep a typo from costing seconds a step: every heading costs ``steps`` estimator steps
MAX_HEADINGS, MAX_STEPS = 360, 50


@dataclass(frozen=True)
class HeadingSearch:
    """Of the potential field's direction (gains ``k_p``, ``k_b``) and ``headings`` directions evenly spaced from +x,
    the one that brings the evader nearest the boundary after ``steps`` steps held at full speed while every sensed
    pursuer, assumed to chase it head-on at the fastest speed sensed, stays at least ``margin`` metres away; where
    none does, the one that keeps them farthest. With no pursuer sensed, the potential field's direction.

    Where it fails: it assumes the worst of every sensed pursuer and nothing of those beyond R_e, so a pursuer that
    enters the range mid-way can still cut it off; against pursuers faster than it assumes (a patrolling one that
    starts to chase at Vp_max) its margin is too thin.
    """

    headings: int = 16
    steps: int = 5
    k_p: float = 1.0
    k_b: float = 10.0
    margin: float = 3.0
    name: str = "search"

    def __post_init__(self):
        checks.integer("headings", self.headings, low=1, high=MAX_HEADINGS)
        checks.integer("steps", self.steps, low=1, high=MAX_STEPS)
        checks.number("k_p", self.k_p, low=0.0)
        checks.number("k_b", self.k_b, low=0.0)
        checks.number("margin", self.margin, low=0.0)

    @cached_property  # built once: the scaffold asks for it on every step
    def kernel(self) -> PlannerKernel:
        return PlannerKernel(int(PlannerKind.HEADING_SEARCH),
                             np.array((self.headings, self.steps, self.k_p, self.k_b, self.margin)))

    def action(self, sensed: Sensed) -> np.ndarray:
        if sensed.boundary is None or sensed.reward_params is None:
            raise ValueError("heading search predicts with the arena and the evader's constants: give a Sensed that "
                             "carries them (the env's sensed does)")
        return as_action(*planner_direction_entry(self.kernel.kind, self.kernel.params, *situation(sensed),
                                                  *rollout_arrays(sensed.reward_params, sensed.boundary, 0.0)))
