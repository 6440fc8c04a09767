"""Typed configuration: dataclass schemas for Hydra, their checks, run-config files, the Hydra entry helper.

Plain dataclasses; this is the one module of the package that imports Hydra or OmegaConf (lazily).
Hydra composes ``conf/train.yaml`` or ``conf/evaluate.yaml`` onto :class:`TrainRun` or
:class:`EvaluateRun`, so an unknown key or a wrong type fails at composition; :func:`to_config`
then builds the dataclasses and checks every value. Each value is checked once, by its owner: the
env and the arena builders their parameters, the planner and the scaffold theirs, this module the
rest; a :class:`cep.sim.checks.ParameterError` from an owner becomes a :class:`ConfigError` named
by the config key. A field's comment is its documentation.
"""

from __future__ import annotations

import sys
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, List, Mapping, Optional

from cep.agents.planner import PotentialField
from cep.agents.policies import SR2L_MODES
from cep.agents.sr2l import Scaffold
from cep.sim import checks
from cep.sim.checks import ParameterError

AGENTS = ("iac", "sr2l", "pfm")
TRAIN_CELLS = ("default", "table1")
CONF_DIR = Path(__file__).resolve().parents[2] / "conf"


class ConfigError(ParameterError):
    """An impossible configuration value; the message names the config key, the value and what is allowed."""


@contextmanager
def config_keys(prefix: str = "", rename: Mapping[str, str] | None = None):
    """Turn a ParameterError raised inside into a ConfigError named by its config key: ``rename[name]`` or
    ``prefix + name``."""
    try:
        yield
    except ConfigError:
        raise
    except ParameterError as err:
        key = (rename or {}).get(err.name) or f"{prefix}{err.name}"
        raise ConfigError(key, err.value, err.allowed) from None


@dataclass
class ArenaConfig:
    """An arena: ``kind`` and that kind's parameters (cep.sim.arena); parameters left null take the kind's defaults."""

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

    def check(self) -> None:
        for kind, key in (("file", "path"), ("vertices", "vertices")):
            checks.require(self.kind != kind or getattr(self, key) is not None, f"arena.{key}", getattr(self, key),
                           f"arena kind {kind!r} needs arena.{key}")

    def spec(self) -> dict:
        """The arena builder's mapping: ``kind`` plus the parameters that were set."""
        return {k: v for k, v in asdict(self).items() if v is not None}


@dataclass
class EnvConfig:
    """Environment constants besides those set by ``pursuers``, ``speed_ratio`` and ``sensing_ratio`` (SPEC 4).

    The env checks them (the start-up check builds one); errors name these keys.
    """

    evader_max_speed: float = 15.0  # Ve_max (m/s); pursuers' Vp_max = Ve_max / speed_ratio
    pursuer_min_speed_fraction: float = 0.5  # Vp_min = this * Vp_max (the paper: 5 of 10 m/s), in (0, 1]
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

    def check(self) -> None:
        # the one value the env does not see as such (it becomes pursuer_min_speed)
        checks.number("env.pursuer_min_speed_fraction", self.pursuer_min_speed_fraction, low=0.0, high=1.0,
                      low_open=True)


@dataclass
class SACConfig:
    """stable-baselines3 SAC hyperparameters (shared by IAC and SR2L), checked here so SB3's assertions never fire."""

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
    n_steps: int = 1  # n-step returns of the critic's target (SB3's NStepReplayBuffer); 1: one-step

    def check(self) -> None:
        checks.positive("learning_rate", self.learning_rate)
        checks.integer("buffer_size", self.buffer_size, low=1)
        checks.integer("batch_size", self.batch_size, low=1)
        checks.number("gamma", self.gamma, low=0.0, high=1.0)
        checks.number("tau", self.tau, low=0.0, high=1.0, low_open=True)
        checks.integer("learning_starts", self.learning_starts, low=0)
        checks.require(all(n >= 1 for n in self.net_arch), "net_arch", self.net_arch, "layer sizes must be >= 1")
        checks.integer("n_steps", self.n_steps, low=1)
        if not self.ent_coef.startswith("auto"):
            try:
                checks.positive("ent_coef", float(self.ent_coef))
            except ValueError:
                raise ParameterError("ent_coef", self.ent_coef, "must be 'auto', 'auto_<x>' or a number") from None

    def sb3_kwargs(self) -> dict:
        """Keyword arguments of SB3's SAC."""
        sac = asdict(self)
        net_arch, ent_coef = sac.pop("net_arch"), sac.pop("ent_coef")
        return {**sac, "policy_kwargs": {"net_arch": list(net_arch)},
                "ent_coef": ent_coef if ent_coef.startswith("auto") else float(ent_coef)}


@dataclass
class PlannerConfig:
    """The potential field (Eq. F_net) gains; the planner checks them."""

    k_p: float = 1.0  # repulsion from each sensed pursuer, >= 0
    k_b: float = 1.0  # attraction to the nearest boundary point, >= 0

    def build(self) -> PotentialField:
        with config_keys("agent.planner."):
            return PotentialField(self.k_p, self.k_b)


@dataclass
class AgentConfig:
    name: str = "sr2l"  # iac | sr2l | pfm
    sac: SACConfig = field(default_factory=SACConfig)
    scaffold: Scaffold = field(default_factory=Scaffold)  # SR2L's scaffold and its ablations (cep.agents.sr2l)
    planner: PlannerConfig = field(default_factory=PlannerConfig)

    def check(self) -> None:
        with config_keys():
            checks.choice("agent.name", self.name, AGENTS)
        with config_keys("agent.sac."):
            self.sac.check()
        with config_keys("agent.scaffold."):
            self.scaffold.check()
        with config_keys():  # extra transitions from one state would break SB3's n-step sequences
            checks.require(self.sac.n_steps == 1 or self.scaffold.store_action != "both", "agent.sac.n_steps",
                           self.sac.n_steps, "must be 1 with agent.scaffold.store_action=both")
        if self.name != "sr2l":  # a scaffold setting with another agent would be silently ignored
            with config_keys():
                for key, value in asdict(self.scaffold).items():
                    checks.require(value == getattr(Scaffold(), key), f"agent.scaffold.{key}", value,
                                   f"SR2L's scaffold; agent={self.name} has none")
        self.planner.build()


@dataclass
class TrainConfig:
    episodes: int = 100  # training budget in episodes
    checkpoint_every: int = 25  # episodes between checkpoints (model + replay buffer); 0: only at the end
    n_envs: int = 1  # parallel envs (DummyVecEnv)
    progress_bar: bool = True
    eval_every: int = 0  # episodes between evaluations of the actor alone during training (0: none); evals.csv
    eval_episodes: int = 50  # episodes of each such evaluation (the first seeds of the eval seed bank)
    # the training env's reward on capture (cep.runs.shaping): "0" none | a number c (-c) | "horizon" (the
    # discounted regret of standing still until the time-out, so a capture never beats a time-out)
    capture_penalty: str = "0"
    cells: str = "default"  # default: the run's own env | table1: a Table 1 cell (pursuers, V', R') per episode

    def check(self) -> None:
        checks.integer("train.episodes", self.episodes, low=1)
        checks.integer("train.eval_every", self.eval_every, low=0)
        checks.integer("train.eval_episodes", self.eval_episodes, low=1)
        checks.integer("train.checkpoint_every", self.checkpoint_every, low=0)
        checks.integer("train.n_envs", self.n_envs, low=1)
        checks.choice("train.cells", self.cells, TRAIN_CELLS)
        if self.capture_penalty != "horizon":
            try:
                checks.number("train.capture_penalty", float(self.capture_penalty), low=0.0)
            except ValueError:
                raise ParameterError("train.capture_penalty", self.capture_penalty,
                                     "must be 'horizon' or a number >= 0") from None


@dataclass
class EvalConfig:
    episodes: int = 200  # Monte-Carlo episodes (Table 1 uses 1000)
    seed: int = 1_000_000  # seed bank: episode k starts from reset(seed=seed + k), the same for every agent
    batch: int = 64  # episodes run in lockstep (one batched policy call per step)
    policy: str = "deployed"  # an SR2L run as deployed (actor + scaffold, SPEC 3) | actor (the actor alone)

    def check(self) -> None:
        checks.integer("eval.episodes", self.episodes, low=1)
        checks.integer("eval.batch", self.batch, low=1)
        checks.choice("eval.policy", self.policy, SR2L_MODES)


@dataclass
class Config:
    """What both entry points share: the game, the agent, the evaluation."""

    arena: ArenaConfig = field(default_factory=ArenaConfig)
    agent: AgentConfig = field(default_factory=AgentConfig)
    env: EnvConfig = field(default_factory=EnvConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    pursuers: int = 30  # number of pursuers m
    seed: int = 0
    speed_ratio: float = 1.5  # V' = Ve_max / Vp_max
    sensing_ratio: float = 1.5  # R' = R_e / R_p
    torch_threads: int = 1  # torch.set_num_threads; 1 is fastest for small nets on a shared 2-core machine
    device: str = "cpu"

    def check(self) -> "Config":
        """Raise :class:`ConfigError` naming the first impossible value; return self."""
        with config_keys():
            checks.integer("pursuers", self.pursuers, low=0)
            checks.positive("speed_ratio", self.speed_ratio)
            checks.positive("sensing_ratio", self.sensing_ratio)
            checks.integer("torch_threads", self.torch_threads, low=1)
            self.arena.check()
            self.env.check()
            self.eval.check()
            for section in self._sections():
                section.check()
        self.agent.check()
        return self

    def _sections(self) -> list:
        return []

    def env_kwargs(self) -> dict:
        """Keyword arguments of ``gymnasium.make("cep/ConfinementEscape-v0")`` (SPEC 4's ratio mapping)."""
        env = asdict(self.env)
        vp_max = env.pop("evader_max_speed") / self.speed_ratio
        fraction = env.pop("pursuer_min_speed_fraction")
        return {"arena": self.arena.spec(), "n_pursuers": self.pursuers, "evader_max_speed": self.env.evader_max_speed,
                "pursuer_max_speed": vp_max, "pursuer_min_speed": fraction * vp_max,
                "evader_sensing_radius": self.env.pursuer_sensing_radius * self.sensing_ratio, **env}


@dataclass
class TrainRun(Config):
    """``python -m cep.train`` (conf/train.yaml)."""

    train: TrainConfig = field(default_factory=TrainConfig)
    resume: Optional[str] = None  # a run folder to continue (its config and checkpoint)

    def _sections(self) -> list:
        return [self.train]


@dataclass
class EvaluateRun(Config):
    """``python -m cep.evaluate`` (conf/evaluate.yaml)."""

    model: Optional[str] = None  # a trained run folder (or its model.zip) to evaluate; null with agent=pfm


#: env keyword -> the config key it comes from, for the start-up check's messages
ENV_KEYS = {"n_pursuers": "pursuers", "pursuer_max_speed": "speed_ratio",
            "pursuer_min_speed": "env.pursuer_min_speed_fraction", "evader_sensing_radius": "sensing_ratio"}


def check_environment(cfg: Config) -> dict:
    """Build and reset the env once at start-up, so a bad arena or parameter fails before any work.

    Returns the env keywords; raises a ConfigError named by the config key.
    """
    from cep.sim.env import ConfinementEscapeEnv

    kwargs = cfg.env_kwargs()
    rename = {**{k: f"env.{k}" for k in kwargs}, **ENV_KEYS, **{k: f"arena.{k}" for k in cfg.arena.spec()}}
    try:
        with config_keys(rename=rename):
            ConfinementEscapeEnv(**kwargs).reset(seed=0)  # reset too: e.g. a start region leaving no room
    except ConfigError:
        raise
    except ValueError as err:  # a geometric problem of the arena or the start region, said in words
        raise ConfigError("arena", cfg.arena.spec(), str(err)) from None
    return kwargs


def register_configs() -> None:
    """Register the schemas for Hydra's ``defaults`` lists (Hydra is imported here only)."""
    from hydra.core.config_store import ConfigStore

    store = ConfigStore.instance()
    store.store(name="train_schema", node=TrainRun)
    store.store(name="evaluate_schema", node=EvaluateRun)


def to_config(cfg, schema: type = None) -> Config:
    """The typed, checked config of a composed Hydra config (raises ConfigError)."""
    from omegaconf import OmegaConf

    if schema is not None:
        cfg = OmegaConf.merge(OmegaConf.structured(schema), cfg)
    return OmegaConf.to_object(cfg).check()


def save_run_config(cfg: Config, path: str | Path) -> None:
    """The resolved, typed config of a run: what ``resume=`` and ``cep.evaluate model=`` read back."""
    from omegaconf import OmegaConf

    Path(path).write_text(OmegaConf.to_yaml(OmegaConf.structured(cfg)))


def load_run_config(run_dir: str | Path) -> TrainRun:
    """The typed config a run folder was made with (its ``config.yaml``), checked again."""
    from omegaconf import OmegaConf

    path = Path(run_dir) / "config.yaml"
    if not path.is_file():
        raise ConfigError("run folder", str(run_dir), "no config.yaml there; not a cep run folder")
    return to_config(OmegaConf.load(path), TrainRun)


def exit_with_config_error(err: ConfigError) -> None:
    """The command-line ending for a bad configuration: one line on stderr, exit status 2."""
    print(f"cep: config error: {err}", file=sys.stderr)
    sys.exit(2)


def hydra_entry(config_name: str, task: Callable[[Any, Any], Any]) -> None:
    """Run ``task(typed_config, hydra_config)`` under ``@hydra.main`` with ``conf/<config_name>.yaml``.

    A ConfigError, wherever it is raised, ends the command with one line and exit status 2.
    """
    import hydra
    from hydra.core.hydra_config import HydraConfig

    register_configs()

    @hydra.main(config_path=str(CONF_DIR), config_name=config_name, version_base="1.3")
    def main(cfg):
        try:
            return task(to_config(cfg), HydraConfig.get())
        except ConfigError as err:
            exit_with_config_error(err)

    main()
