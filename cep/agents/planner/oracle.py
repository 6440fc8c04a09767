"""The oracle: a planner that plans on the true simulator, an upper reference for what an evader could reach.

It is not deployable: it sees everything (every pursuer, its strategy, the physics), where every other planner sees
only what the evader senses. At each step it restores the episode's snapshot (:mod:`cep.sim.snapshot`) in an env of
its own and plays each candidate there, so its rollouts are the game itself, not a model of it.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field

import numpy as np

from cep.agents.planner.base import as_action
from cep.sim import checks

#: bounds that keep a typo from costing minutes a step
MAX_HEADINGS, MAX_HORIZON = 360, 300


@dataclass
class Oracle:
    """Of ``headings`` directions evenly spaced from +x, the one whose rollout on the true simulator does best: the
    evader holds the direction for ``hold`` steps (at full speed), then follows ``then`` (a planner, or the same
    direction when None) to ``horizon`` steps in all. Best is an escape (the soonest), then not captured (the nearest
    the boundary at the rollout's end), then the latest capture. Re-planned every ``replan`` steps (receding horizon;
    the chosen direction is held in between).

    ``budget`` = headings x horizon simulated steps a decision (fewer where rollouts end early); each rollout also
    replays the episode so far (a restore), physics and pursuers only. Plays alone (``agent=planner``): it has no
    ``action(sensed)`` for SR2L's scaffold or distillation, since what the evader senses is not enough for it.
    """

    headings: int = 16
    horizon: int = 20
    hold: int | None = None  # None: the whole horizon
    then: object = None
    replan: int = 1
    name: str = "oracle"
    _held: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    _scratch: weakref.WeakKeyDictionary = field(default_factory=weakref.WeakKeyDictionary, init=False, repr=False,
                                                compare=False)

    def __post_init__(self):
        checks.integer("headings", self.headings, low=1, high=MAX_HEADINGS)
        checks.integer("horizon", self.horizon, low=1, high=MAX_HORIZON)
        if self.hold is not None:
            checks.integer("hold", self.hold, low=1, high=self.horizon)
        checks.integer("replan", self.replan, low=1, high=self.horizon)
        checks.require(self.then is None or callable(getattr(self.then, "action", None)), "then", self.then,
                       "must be None or a planner (an object with action(sensed))")
        angles = 2 * np.pi * np.arange(self.headings) / self.headings
        self._directions = [as_action(math.cos(a), math.sin(a)) for a in angles]

    @property
    def budget(self) -> int:
        """Simulated steps a decision at most (a decision every ``replan`` steps)."""
        return self.headings * self.horizon

    def action(self, sensed):
        raise ValueError("planner=oracle plans on the true simulator, not on what the evader senses: it plays alone "
                         "(agent=planner), never as SR2L's scaffold or teacher")

    def plan(self, env) -> np.ndarray:
        """The action for ``env``'s episode now (``env``: a ConfinementEscapeEnv; its episode is left untouched)."""
        env = env.unwrapped
        snapshot = env.snapshot()
        held = self._held.get(id(env))
        if held is not None and held[0] == snapshot.episode and snapshot.t < held[1]:
            return held[2].copy()
        scratch = self._scratch.get(env)
        if scratch is None:
            scratch = self._scratch[env] = env.spawn()
        best, best_score = 0, None
        for k, direction in enumerate(self._directions):
            scratch.restore(snapshot)
            score = self._rollout(scratch, direction)
            if best_score is None or score > best_score:
                best, best_score = k, score
        self._held[id(env)] = snapshot.episode, snapshot.t + self.replan, self._directions[best]
        return self._directions[best].copy()

    def _rollout(self, env, direction: np.ndarray) -> tuple:
        hold = self.horizon if self.hold is None else self.hold
        for k in range(1, self.horizon + 1):
            action = direction if k <= hold or self.then is None else self.then.action(env.sensed)
            _, _, terminated, truncated, info = env.step(action)
            if info["is_success"]:
                return 2, -k, 0.0
            if info["captured"]:
                return 0, k, 0.0
            if truncated:
                break
        return 1, 0, env.sensed.boundary_distance * -1.0
