"""Any planner, made worse by a knob: with probability p a uniformly random action instead of its own."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from cep.agents.planner.base import PlannerKernel, PlannerKind, as_action, kernel_of
from cep.agents.planner.kernels import seed_words, state_uniforms
from cep.sim import checks
from cep.sim.types import Sensed


@dataclass(frozen=True)
class Noisy:
    """``base``'s action, or with probability ``p`` a uniformly random one in [-1, 1]^2. The coin and the random
    action are a fixed function of (``seed``, the step, the evader's position): the same state always gets the same
    action, in any episode, batch or lookahead, so a run repeats and nothing needs a generator's state. p = 0 is
    ``base`` bit for bit, p = 1 ignores it.

    Where it fails: as ``base`` does, and on a share p of the steps anywhere.
    """

    base: Any
    p: float = 0.3
    seed: int = 0
    name: str = ""

    def __post_init__(self):
        checks.number("p", self.p, low=0.0, high=1.0)
        checks.integer("seed", self.seed, low=0, high=2**63 - 1)
        checks.require(callable(getattr(self.base, "action", None)), "base", self.base,
                       "must be a planner: an object with action(sensed)")
        if not self.name:
            object.__setattr__(self, "name", f"noisy_{getattr(self.base, 'name', 'planner')}")

    @cached_property  # built once: the scaffold asks for it on every step
    def kernel(self) -> PlannerKernel | None:
        base = kernel_of(self.base)
        if base is None or base.kind == PlannerKind.NOISY:
            return None
        return PlannerKernel(int(PlannerKind.NOISY),
                             np.concatenate([[self.p, *seed_words(self.seed), base.kind], base.params]))

    def action(self, sensed: Sensed) -> np.ndarray:
        u = state_uniforms(self.seed, float(sensed.t), float(sensed.evader_position[0]),
                           float(sensed.evader_position[1]))
        if u[0] < self.p:
            return as_action(2.0 * u[1] - 1.0, 2.0 * u[2] - 1.0)
        return self.base.action(sensed)
