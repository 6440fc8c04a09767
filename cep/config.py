"""Typed configuration: dataclass schemas registered in Hydra's ConfigStore, with range checks.

Plain dataclasses (Hydra is imported only to register them). Hydra composes ``conf/`` onto these
schemas, so an unknown key or a wrong type fails at composition; :func:`to_config` then builds
the dataclasses, whose ``__post_init__`` checks refuse impossible values with a
:class:`ConfigError` that names the key and the value. A field's comment is its documentation.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any, List, Optional


AGENTS = ("iac", "sr2l", "pfm")


class ConfigError(ValueError):
    """An impossible configuration value; the message names the key and the value."""


def exit_with_config_error(err: ConfigError) -> None:
    """The command-line ending for a bad configuration: the message on stderr, exit status 2."""
    import logging
    import sys

    logging.getLogger("cep").error("config error: %s", err)
    print(f"cep: config error: {err}", file=sys.stderr)
    sys.exit(2)


def _check(ok: bool, key: str, value: Any, why: str) -> None:
    if not ok:
        raise ConfigError(f"{key}={value!r}: {why}")


def _positive(key: str, value: float) -> None:
    _check(isinstance(value, (int, float)) and math.isfinite(value) and value > 0, key, value,
           "must be a finite number > 0")


@dataclass
class ArenaConfig:
    """An arena: ``kind`` and that kind's parameters (see cep.arena); parameters left null take the kind's defaults."""

    kind: str = "rectangle"  # rectangle | regular_polygon | circle | l_shape | star | vertices | file
    width: Optional[float] = None  # rectangle
    height: Optional[float] = None  # rectangle
    center: Optional[List[float]] = None  # the shape's centre (m)
    radius: Optional[float] = None  # circle, regular_polygon (circumradius)
    resolution: Optional[int] = None  # circle: number of sides
    n_sides: Optional[int] = None  # regular_polygon
    rotation: Optional[float] = None  # regular_polygon: angle of the first vertex (rad)
    size: Optional[float] = None  # l_shape: side of the square
    notch: Optional[float] = None  # l_shape: side of the removed corner square
    n_points: Optional[int] = None  # star
    outer_radius: Optional[float] = None  # star
    inner_radius: Optional[float] = None  # star
    vertices: Optional[List[List[float]]] = None  # vertices: [[x, y], ...]
    path: Optional[str] = None  # file: a .wkt or .geojson polygon

    def __post_init__(self):
        for kind, key in (("file", "path"), ("vertices", "vertices")):
            _check(self.kind != kind or getattr(self, key) is not None, f"arena.{key}", getattr(self, key),
                   f"arena kind {kind!r} needs arena.{key}")

    def spec(self) -> dict:
        """The arena builder's mapping: ``kind`` plus the parameters that were set."""
        return {k: v for k, v in asdict(self).items() if v is not None}


@dataclass
class EnvConfig:
    """Environment constants besides those set by ``pursuers``, ``speed_ratio`` and ``sensing_ratio`` (SPEC 4)."""

    evader_max_speed: float = 15.0  # Ve_max (m/s); pursuers' Vp_max = Ve_max / speed_ratio
    pursuer_min_speed_fraction: float = 0.5  # Vp_min = this * Vp_max (the paper: 5 of 10 m/s)
    pursuer_sensing_radius: float = 10.0  # R_p (m); the evader's R_e = R_p * sensing_ratio
    pursuer_sensing_radius_min: Optional[float] = None  # heterogeneous R_p in [this, R_p]; null: all R_p
    dt: float = 0.1  # s per step
    t_max: int = 300  # steps before time-out
    capture_radius: float = 1.0  # m (delta_r; not given in the paper)
    pursuer_radius: float = 1.0  # m, the LIDAR's target
    n_rays: int = 72  # N_s, LIDAR and boundary rays
    lidar_weight: float = 1.0  # W_l
    boundary_weight: float = 1.0  # W_b
    k_s: float = 1.0  # K_s
    max_boundary_distance: Optional[float] = None  # R_b (m); null: from the polygon (the paper's convergence run: 200)
    start_center: List[float] = field(default_factory=lambda: [0.0, 0.0])  # centre of Omega
    start_size: float = 20.0  # side of Omega (m)
    ray_frame: str = "world"  # world | heading
    reward_sign: float = -1.0  # -1: the negative of the paper's regret (SPEC 2)
    escape_bonus: float = 0.0
    capture_penalty: float = 0.0

    def __post_init__(self):
        _check(0 < self.pursuer_min_speed_fraction <= 1, "env.pursuer_min_speed_fraction",
               self.pursuer_min_speed_fraction, "must be in (0, 1] (Vp_min <= Vp_max)")
        for key in ("evader_max_speed", "pursuer_sensing_radius", "dt", "capture_radius", "pursuer_radius",
                    "k_s", "start_size"):
            _positive(f"env.{key}", getattr(self, key))
        _check(self.t_max >= 1, "env.t_max", self.t_max, "must be >= 1")
        _check(self.n_rays >= 1, "env.n_rays", self.n_rays, "must be >= 1")
        _check(self.ray_frame in ("world", "heading"), "env.ray_frame", self.ray_frame, "must be world or heading")


@dataclass
class SACConfig:
    """stable-baselines3 SAC hyperparameters (shared by IAC and SR2L)."""

    learning_rate: float = 3e-4
    buffer_size: int = 100_000  # transitions; ~25 MB at 72 rays (SB3's default 1e6 pickles to ~600 MB)
    batch_size: int = 256
    gamma: float = 0.001  # discount: the paper's convergence section's gamma = 0.001 (the reward is a per-step regret)
    tau: float = 0.005
    learning_starts: int = 1000  # env steps of warm-up (uniform random actions; SR2L's scaffold still acts)
    train_freq: int = 1  # env steps between updates
    gradient_steps: int = 1
    ent_coef: str = "auto"  # "auto", "auto_0.1" or a number as a string
    net_arch: List[int] = field(default_factory=lambda: [64, 64])

    def __post_init__(self):
        _positive("agent.sac.learning_rate", self.learning_rate)
        _check(self.buffer_size >= 1, "agent.sac.buffer_size", self.buffer_size, "must be >= 1")
        _check(self.batch_size >= 1, "agent.sac.batch_size", self.batch_size, "must be >= 1")
        _check(0 <= self.gamma <= 1, "agent.sac.gamma", self.gamma, "must be in [0, 1]")
        _check(0 < self.tau <= 1, "agent.sac.tau", self.tau, "must be in (0, 1]")
        _check(self.learning_starts >= 0, "agent.sac.learning_starts", self.learning_starts, "must be >= 0")
        _check(all(n >= 1 for n in self.net_arch), "agent.sac.net_arch", self.net_arch, "layer sizes must be >= 1")
        if not self.ent_coef.startswith("auto"):
            try:
                _positive("agent.sac.ent_coef", float(self.ent_coef))
            except ValueError:
                raise ConfigError(
                    f"agent.sac.ent_coef={self.ent_coef!r}: must be 'auto', 'auto_<x>' or a number") from None


@dataclass
class ScaffoldConfig:
    """SR2L's scaffold (Algorithm 1) and its ablations (SPEC 3)."""

    beta: float = 10.0  # percent; the planner acts when D_f < -beta (0: whenever it predicts better)
    epsilon: float = 1e-6  # the eps of Eq. (diff)
    # actor: the buffer keeps the actor's own action with the (penalised) reward, which is a statement about
    # that action; executed: Algorithm 1 read literally (SPEC 3). Default deviates: executed + penalised
    # labels the planner's good action with a reward below the actor's bad one, and the actor never learns
    # (0.0% escape after 100 episodes vs 90.5% with actor; see the README).
    store_action: str = "actor"  # actor | executed | both (beyond the paper: also the planner's action with r_p)
    # penalised: r_r - |r_p - r_r| (Eq. scaf_reward) | actual: the env's reward of the planner's action
    planner_reward: str = "penalised"
    comparator: str = "estimator"  # estimator: one-step reward estimates | critic: min twin Q(s, a)
    fade_steps: Optional[int] = None  # null: scaffold for the whole run; N: gone after N env steps
    fade: str = "hard"  # hard: on until fade_steps | linear: consulted with probability 1 - t / fade_steps

    def __post_init__(self):
        _check(0 <= self.beta <= 100, "agent.scaffold.beta", self.beta, "must be in [0, 100]")
        _positive("agent.scaffold.epsilon", self.epsilon)
        _check(self.store_action in ("executed", "actor", "both"), "agent.scaffold.store_action", self.store_action,
               "must be actor, executed or both")
        _check(self.planner_reward in ("penalised", "actual"), "agent.scaffold.planner_reward", self.planner_reward,
               "must be penalised or actual")
        _check(self.comparator in ("estimator", "critic"), "agent.scaffold.comparator", self.comparator,
               "must be estimator or critic")
        _check(self.fade in ("hard", "linear"), "agent.scaffold.fade", self.fade, "must be hard or linear")
        _check(self.fade_steps is None or self.fade_steps >= 1, "agent.scaffold.fade_steps", self.fade_steps,
               "must be null or >= 1")
        _check(self.planner_reward != "actual" or self.store_action == "executed", "agent.scaffold.planner_reward",
               self.planner_reward, "'actual' is the reward of the executed planner action: it needs "
               "agent.scaffold.store_action=executed")


@dataclass
class PlannerConfig:
    """The potential field (Eq. F_net) gains."""

    k_p: float = 1.0  # repulsion from each sensed pursuer
    k_b: float = 1.0  # attraction to the nearest boundary point

    def __post_init__(self):
        for key in ("k_p", "k_b"):
            value = getattr(self, key)
            _check(math.isfinite(value) and value >= 0, f"agent.planner.{key}", value, "must be a finite number >= 0")

    def build(self):
        from cep.planner import PotentialField

        return PotentialField(self.k_p, self.k_b)


@dataclass
class AgentConfig:
    name: str = "sr2l"  # iac | sr2l | pfm
    sac: SACConfig = field(default_factory=SACConfig)
    scaffold: ScaffoldConfig = field(default_factory=ScaffoldConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)

    def __post_init__(self):
        _check(self.name in AGENTS, "agent.name", self.name, f"must be one of {AGENTS}")


@dataclass
class TrainConfig:
    episodes: int = 100  # training budget in episodes
    checkpoint_every: int = 25  # episodes between checkpoints (model + replay buffer); 0: only at the end
    n_envs: int = 1  # parallel envs (DummyVecEnv)
    progress_bar: bool = True
    eval_every: int = 0  # episodes between evaluations of the actor alone during training (0: none); evals.csv
    eval_episodes: int = 50  # episodes of each such evaluation (the first seeds of the eval seed bank)

    def __post_init__(self):
        _check(self.episodes >= 1, "train.episodes", self.episodes, "must be >= 1")
        _check(self.eval_every >= 0, "train.eval_every", self.eval_every, "must be >= 0")
        _check(self.eval_episodes >= 1, "train.eval_episodes", self.eval_episodes, "must be >= 1")
        _check(self.checkpoint_every >= 0, "train.checkpoint_every", self.checkpoint_every, "must be >= 0")
        _check(self.n_envs >= 1, "train.n_envs", self.n_envs, "must be >= 1")


@dataclass
class EvalConfig:
    episodes: int = 200  # Monte-Carlo episodes of the final evaluation (Table 1 uses 1000)
    seed: int = 1_000_000  # seed bank: episode k starts from reset(seed=seed + k), the same for every agent
    batch: int = 64  # episodes run in lockstep (one batched policy call per step)

    def __post_init__(self):
        _check(self.episodes >= 1, "eval.episodes", self.episodes, "must be >= 1")
        _check(self.batch >= 1, "eval.batch", self.batch, "must be >= 1")


@dataclass
class Config:
    arena: ArenaConfig = field(default_factory=ArenaConfig)
    agent: AgentConfig = field(default_factory=AgentConfig)
    env: EnvConfig = field(default_factory=EnvConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    pursuers: int = 30  # number of pursuers m
    seed: int = 0
    speed_ratio: float = 1.5  # V' = Ve_max / Vp_max
    sensing_ratio: float = 1.5  # R' = R_e / R_p
    torch_threads: int = 1  # torch.set_num_threads; 1 is fastest for small nets on a shared 2-core machine
    device: str = "cpu"
    resume: Optional[str] = None  # cep.train: a run folder to continue (its config and checkpoint)
    model: Optional[str] = None  # cep.evaluate: a trained run folder (or its model.zip) to evaluate

    def __post_init__(self):
        _check(self.pursuers >= 0, "pursuers", self.pursuers, "must be >= 0")
        _positive("speed_ratio", self.speed_ratio)
        _positive("sensing_ratio", self.sensing_ratio)
        _check(self.torch_threads >= 1, "torch_threads", self.torch_threads, "must be >= 1")

    def env_kwargs(self) -> dict:
        """Keyword arguments of ``gymnasium.make("cep/ConfinementEscape-v0")`` (SPEC 4's ratio mapping)."""
        env = asdict(self.env)
        vp_max = env.pop("evader_max_speed") / self.speed_ratio
        fraction = env.pop("pursuer_min_speed_fraction")
        return {"arena": self.arena.spec(), "n_pursuers": self.pursuers, "evader_max_speed": self.env.evader_max_speed,
                "pursuer_max_speed": vp_max, "pursuer_min_speed": fraction * vp_max,
                "evader_sensing_radius": self.env.pursuer_sensing_radius * self.sensing_ratio, **env}


def register_configs() -> None:
    """Register the schema as ``base_config`` (Hydra is imported here only: the dataclasses are plain)."""
    from hydra.core.config_store import ConfigStore

    ConfigStore.instance().store(name="base_config", node=Config)


def load_run_config(run_dir) -> Config:
    """The typed config a run folder was made with (its ``config.yaml``), range-checked again."""
    from pathlib import Path

    from omegaconf import OmegaConf

    path = Path(run_dir) / "config.yaml"
    if not path.is_file():
        raise ConfigError(f"{run_dir}: no config.yaml there; not a cep run folder")
    return to_config(OmegaConf.merge(OmegaConf.structured(Config), OmegaConf.load(path)))


def to_config(cfg) -> Config:
    """The typed, range-checked :class:`Config` of a composed Hydra config (raises ConfigError)."""
    from omegaconf import OmegaConf

    return OmegaConf.to_object(cfg)
