"""The schema of ``python -m cep.train_pursuers`` (conf/train_pursuers.yaml): the pursuers' PPO learning and the run
around it; the keys every command shares are :class:`cep.runs.config.Config`'s."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import List, Optional

from cep.agents.sac_settings import check_net_arch
from cep.runs.config import Config
from cep.runs.limits import MAX_ENVS, MAX_REWARD_TERM
from cep.sim import checks
from cep.sim.env import MAX_RAYS
from cep.sim.pursuit import STRATEGIES

#: the hand-written strategies a learned residual can sit on (a mixture's member changes per episode: not one)
RESIDUAL_BASES = tuple(name for name in STRATEGIES if name != "mixture")


@dataclass
class PursuerLearning:
    """Pursuers that learn (``python -m cep.train_pursuers``, cep.runs.train_pursuers): SB3 PPO over every pursuer of
    cep.parallel_env, one policy whose parameters all share, against a fixed evader."""

    timesteps: int = 300_000  # pursuer-steps to learn from (an env step counts once per pursuer), in [1, 1e9]
    learning_rate: float = 3e-4  # in (0, 1]
    n_steps: int = 256  # env steps per game between PPO updates, in [1, 1e6]
    batch_size: int = 256  # in [1, n_steps * pursuers * n_envs]
    n_epochs: int = 5  # passes over each batch of experience, in [1, 100]
    gamma: float = 0.99  # in [0, 1]
    net_arch: List[int] = field(default_factory=lambda: [64, 64])  # hidden widths in [1, 4096], at most 8 layers
    n_envs: int = 1  # games played side by side, in [1, 64]
    pursuer_rays: int = 16  # each pursuer's rays (the PettingZoo game's observation), in [1, 3600]
    closing_weight: float = 0.1  # the shaped reward for closing on a sensed evader, in [0, 1e6]
    capture_reward: float = 1.0  # every pursuer's reward for a capture, in [0, 1e6]
    escape_penalty: float = 1.0  # every pursuer's penalty for an escape, in [0, 1e6]
    # the evader they learn against: null, the planner (planner=...); or a trained run folder, its policy
    # (eval.policy: an SR2L run deployed or its actor alone), in that run's own env.*
    evader_model: Optional[str] = None
    # null: the policy's command is the pursuer's velocity; a strategy of RESIDUAL_BASES: the policy learns a
    # residual added to that strategy's command (a zero residual plays the strategy itself)
    base: Optional[str] = None
    log_std_init: float = 0.0  # the exploration noise's log std at the start (SB3's default 0), in [-20, 2]

    def check(self) -> None:
        checks.integer("learn.timesteps", self.timesteps, low=1, high=10**9)
        checks.positive("learn.learning_rate", self.learning_rate, high=1.0)
        checks.integer("learn.n_steps", self.n_steps, low=1, high=10**6)
        checks.integer("learn.batch_size", self.batch_size, low=1)
        checks.integer("learn.n_epochs", self.n_epochs, low=1, high=100)
        checks.number("learn.gamma", self.gamma, low=0.0, high=1.0)
        check_net_arch("learn.net_arch", self.net_arch)
        checks.integer("learn.n_envs", self.n_envs, low=1, high=MAX_ENVS)
        checks.integer("learn.pursuer_rays", self.pursuer_rays, low=1, high=MAX_RAYS)
        for name in ("closing_weight", "capture_reward", "escape_penalty"):
            checks.number(f"learn.{name}", getattr(self, name), low=0.0, high=MAX_REWARD_TERM)
        if self.base is not None:
            checks.choice("learn.base", self.base, RESIDUAL_BASES)
        checks.number("learn.log_std_init", self.log_std_init, low=-20.0, high=2.0)


@dataclass
class PursuersRun(Config):
    """``python -m cep.train_pursuers`` (conf/train_pursuers.yaml)."""

    learn: PursuerLearning = field(default_factory=PursuerLearning)

    def _sections(self) -> list:
        checks.require(self.pursuers >= 1, "pursuers", self.pursuers, "must be >= 1: there is no pursuer to train")
        most = self.learn.n_steps * self.pursuers * self.learn.n_envs
        checks.require(self.learn.batch_size <= most, "learn.batch_size", self.learn.batch_size,
                       f"must be <= learn.n_steps * pursuers * learn.n_envs = {most}")
        return [self.learn]

    def ignored(self, key: str) -> str | None:
        if key.startswith("agent.") or key == "agent":
            return "cep.train_pursuers trains the pursuers: the evader is the planner or learn.evader_model"
        if key.startswith("pursuit"):
            return ("cep.train_pursuers trains every pursuer: it follows no pursuit strategy (learn.base names the "
                    "one a residual is learned on)")
        return super().ignored(key)
