"""What a planner is: it sees what the evader senses and returns an action; optionally a compiled kernel.

A planner is any object with ``action(sensed) -> np.ndarray``: ``sensed`` a :class:`cep.sim.types.Sensed` (the
pursuers within R_e, the nearest boundary point, and what the evader knows of itself and of the arena), the result a
float32 velocity command in the env's action space ``[-1, 1]^2`` (norm <= 1; the env clips the norm). Nothing the
evader cannot sense reaches it. It scaffolds SR2L (``agent=sr2l planner=<name>``), plays alone (``agent=planner``),
teaches the distillation and fills the lookahead's predicted steps.

A planner may also carry a ``kernel`` (:class:`PlannerKernel`): the same action computed inside the compiled
lookahead (:mod:`cep.agents.lookahead`), which then costs no Python call per predicted step. A planner without one
(a user's, written in plain Python) works everywhere all the same, at its own speed: the lookahead calls its
``action`` on each predicted state. ``name`` labels it in results.
"""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from cep.sim.types import Sensed


class PlannerKind(IntEnum):
    """The compiled planners (:mod:`cep.agents.planner.kernels` branches on the kind): the one list of them."""

    POTENTIAL_FIELD = 0
    STRAIGHT = 1
    HEADING_SEARCH = 2
    NOISY = 3


class PlannerKernel(NamedTuple):
    """A planner's compiled form for the lookahead: which of the compiled planners (:mod:`cep.agents.planner.kernels`)
    and its parameters, one float array."""

    kind: int
    params: np.ndarray


@runtime_checkable
class Planner(Protocol):
    """``action(sensed)``: the planner's velocity command (float32, shape (2,), norm <= 1) for what the evader
    senses; ``name``: its label in results. An optional ``kernel`` (:class:`PlannerKernel`, or None) is its compiled
    form."""

    name: str

    def action(self, sensed: Sensed) -> np.ndarray:
        ...


def kernel_of(planner) -> PlannerKernel | None:
    """The planner's compiled form, where it has one."""
    return getattr(planner, "kernel", None)


def as_action(ax: float, ay: float) -> np.ndarray:
    """A velocity command of the env's action space from two floats."""
    return np.array((ax, ay), dtype=np.float32)
