"""Planners: what scaffolds SR2L, plays alone (``agent=planner``) and fills the lookahead's predicted steps.

The protocol is :mod:`cep.agents.planner.base`; the compiled forms :mod:`cep.agents.planner.kernels`. The Hydra group
``planner`` (``conf/planner/``) builds one from ``_target_``, so a planner of the user's own module needs no edit of
cep (docs/planners.md).
"""

from cep.agents.planner.base import Planner, PlannerKernel, kernel_of
from cep.agents.planner.force import direction
from cep.agents.planner.heading_search import HeadingSearch
from cep.agents.planner.noisy import Noisy
from cep.agents.planner.oracle import AnchoredOracle, Oracle
from cep.agents.planner.potential_field import PotentialField
from cep.agents.planner.straight import StraightToBoundary

__all__ = ["Planner", "PlannerKernel", "kernel_of", "PotentialField", "direction", "StraightToBoundary",
           "HeadingSearch", "Noisy", "Oracle", "AnchoredOracle"]
