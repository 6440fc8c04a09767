"""The oracle: a planner that plans on the true simulator, an upper reference for what an evader could reach.

It is not deployable: it sees everything (every pursuer, its strategy, the physics), where every other planner sees
only what the evader senses. At each step it restores the episode's snapshot (:mod:`cep.sim.snapshot`) in an env of
its own and plays each candidate there, so its rollouts are the game itself, not a model of it.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from cep.agents.planner.base import as_action
from cep.sim import checks

#: bounds that keep a typo from costing minutes a step
MAX_HEADINGS, MAX_HORIZON = 360, 300


def evenly_spaced(headings: int) -> list[np.ndarray]:
    """``headings`` unit actions evenly spaced from +x, counter-clockwise: what both oracles try."""
    angles = 2 * np.pi * np.arange(headings) / headings
    return [as_action(math.cos(a), math.sin(a)) for a in angles]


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
        self._directions = evenly_spaced(self.headings)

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
            score = step_score(env, info, truncated, k, self.horizon)
            if score is not None:
                return score
        raise AssertionError("step_score scores the horizon's last step")  # pragma: no cover


def step_score(env, info: dict, truncated: bool, k: int, horizon: int) -> tuple | None:
    """A rollout's score once its k-th step ends it (None: it goes on); higher is better: an escape (the soonest),
    then not captured by the horizon or the episode's time limit (the nearest the boundary), then the latest
    capture."""
    if info["is_success"]:
        return 2, -k, 0.0
    if info["captured"]:
        return 0, k, 0.0
    if truncated or k == horizon:
        return 1, 0, env.sensed.boundary_distance * -1.0
    return None


@dataclass
class AnchoredOracle:
    """The oracle as a correction of a trained actor (a distillation's teacher, ``train.distil_teacher=
    oracle_anchored``): the actor's own action, unless the actor's own rollout on the true simulator (``horizon``
    steps of its deterministic actions) ends in a capture and one of ``headings`` directions, held ``hold`` steps
    and then the actor, does not; then the best such direction. The labels it gives differ from the actor's own
    actions only where the actor is about to be caught, so a DAgger round teaches those states and leaves the rest.

    It needs the actor: :meth:`policy` binds it (``actions``: a batch of observations to the actor's deterministic
    actions). Not deployable, and not a planner of what the evader senses: it neither plays alone nor scaffolds."""

    headings: int = 8
    horizon: int = 20
    hold: int = 5
    name: str = "oracle_anchored"
    #: what the distillation and the config recognise a correcting teacher by (it binds to an actor: :meth:`policy`)
    corrects_actor: ClassVar[bool] = True

    def __post_init__(self):
        checks.integer("headings", self.headings, low=1, high=MAX_HEADINGS)
        checks.integer("horizon", self.horizon, low=1, high=MAX_HORIZON)
        checks.integer("hold", self.hold, low=1, high=self.horizon)

    def action(self, sensed):
        raise ValueError("planner=oracle_anchored corrects a trained actor on the true simulator: it is a "
                         "distillation's teacher only (train.distil_teacher=oracle_anchored)")

    def policy(self, actions) -> AnchoredPolicy:
        """The teacher for the actor whose deterministic actions ``actions(obs_batch)`` gives."""
        return AnchoredPolicy(self, actions)


class AnchoredPolicy:
    """:class:`AnchoredOracle` bound to an actor: ``act(obs, envs)`` as every policy of cep.agents.policies does;
    ``steps`` and ``corrected`` count the states asked about and those it corrected."""

    label = "oracle_anchored"
    #: what the distillation recognises a correcting teacher's policy by: act's second value flags the corrected states
    corrects_actor: ClassVar[bool] = True

    def __init__(self, oracle: AnchoredOracle, actions):
        self.oracle, self.actions = oracle, actions
        self._directions = evenly_spaced(oracle.headings)
        self._scratch: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
        self.steps = self.corrected = 0

    def act(self, obs, envs):
        own = np.asarray(self.actions(obs), dtype=np.float32).copy()
        envs = [env.unwrapped for env in envs]
        snapshots = [env.snapshot() for env in envs]
        scratch = [self._scratch.get(env) or self._scratch.setdefault(env, env.spawn()) for env in envs]
        scores = self._rollouts(scratch, snapshots, [None] * len(envs))  # every actor's own rollout, in lockstep
        corrected = np.zeros(len(envs), dtype=bool)
        for i, score in enumerate(scores):
            if score[0] > 0:
                continue
            tried = [self._rollouts([scratch[i]], [snapshots[i]], [d])[0] for d in self._directions]
            best = max(range(len(tried)), key=lambda k: tried[k])
            if tried[best][0] > 0:
                own[i], corrected[i] = self._directions[best], True
        self.steps, self.corrected = self.steps + len(envs), self.corrected + int(corrected.sum())
        return own, corrected

    def _rollouts(self, envs, snapshots, first) -> list[tuple]:
        """Each env (distinct) restored to its snapshot and played ``horizon`` steps: ``first[i]`` held ``hold``
        steps (None: the actor from the start), then the actor; the actor's actions of the live envs in one batch
        a step."""
        oracle = self.oracle
        obs = [env.restore(snapshot)[0] for env, snapshot in zip(envs, snapshots)]
        scores: list = [None] * len(envs)
        for k in range(1, oracle.horizon + 1):
            live = [i for i, score in enumerate(scores) if score is None]
            if not live:
                break
            need = [i for i in live if first[i] is None or k > oracle.hold]
            chosen = dict(zip(need, self.actions(np.stack([obs[i] for i in need])))) if need else {}
            for i in live:
                obs[i], _, _, truncated, info = envs[i].step(chosen[i] if i in chosen else first[i])
                scores[i] = step_score(envs[i], info, truncated, k, oracle.horizon)
        return scores
