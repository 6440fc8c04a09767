"""Typed configuration: dataclass schemas for Hydra and their checks (a run folder's config file:
:mod:`cep.runs.run_files`; the config groups: :mod:`cep.runs.groups`).

Plain dataclasses (OmegaConf only to read a mapping they are handed as one). Hydra composes ``cep/conf/train.yaml`` or
``cep/conf/evaluate.yaml`` (the repository's ``conf/``, shipped in the package as ``cep.conf``) onto
:class:`TrainRun` or :class:`EvaluateRun`; :func:`cep.runs.typed_config.to_config` then refuses keys the schema does
not have, builds the dataclasses and checks
every value. Each value is checked once, by its owner: the env and the arena builders their
parameters, the planner and the scaffold theirs, this module the rest (and the limits of a run:
memory, seeds, devices); a :class:`cep.sim.checks.ParameterError` from an owner becomes a
:class:`ConfigError` named by the config key. A field's comment is its documentation.

The rule: every value is either honoured exactly or refused at start-up with one line
``key=value: allowed range or reason`` and exit status 2, never a traceback, a hang or a silent
change. :func:`cep.runs.command_line.hydra_entry` composes and checks every job of a command before Hydra starts
(:func:`cep.runs.command_line.precheck`), so Hydra's own composition errors end the same way.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any, List, Mapping, Optional, Sequence

from cep.agents.policies import SR2L_MODES
from cep.agents.sac_settings import SACConfig
from cep.agents.sr2l import Scaffold
from cep.runs.limits import (SEED_MAX, MEMORY_FRACTION, MAX_ENVS, MAX_EVAL_BATCH, MAX_EPISODES, MAX_T_MAX,
                              MAX_STATE_SCALE, MIN_K_S, MAX_REWARD_TERM, MAX_TORCH_THREADS, MAX_EVADER_STEP,
                              machine_memory, check_device)
from cep.runs.config_error import ConfigError, config_keys
from cep.runs.groups import build_planner, default_planner, group_option
from cep.runs.banks import (BANK_SIZE, EVALUATION_BANKS, JUDGED_EPISODES, Bank, named_bank, require_apart,
                            training_bank)
from cep.sim import checks
from cep.sim.arena import MAX_VERTICES
from cep.sim.checks import ParameterError
from cep.sim.env import MAX_PURSUERS, MAX_RAYS, MIN_PURSUER_RADIUS, OBSERVATIONS
from cep.sim.pursuit import pursuit_strategy
from cep.sim.world import MAX_SUBSTEPS, TRAVEL_PER_SUBSTEP

AGENTS = ("iac", "sr2l", "planner")
#: the pursuers of conf/pursuit/paper.yaml, the default (a config that leaves pursuit null plays the same)
PAPER_PURSUIT = {"_target_": "cep.sim.pursuit.PaperPursuit"}
TRAIN_CELLS = ("default", "table1", "table1_v1")
#: the distillation's limits (train.distil_*): enough for any use measured (4 rounds of 500 episodes, 10 epochs), not
#: a run of days by a typo
MAX_DISTIL_ROUNDS, MAX_DISTIL_EPISODES, MAX_DISTIL_EPOCHS, MAX_DISTIL_ITERATIONS = 100, 100_000, 1000, 20
MAX_CORRECTED_WEIGHT = 1000.0  # train.distil_corrected_weight: corrections of 0.1% of the labels then weigh as the rest
DISTIL_LOSSES = ("mse", "direction")


@dataclass
class ArenaConfig:
    """An arena: ``kind`` and that kind's parameters (cep.sim.arena); parameters left null take the kind's defaults.

    Any arena has at most 10,000 vertices (``cep.sim.arena.MAX_VERTICES``: each edge costs every step).
    """

    kind: str = "rectangle"  # rectangle | regular_polygon | circle | l_shape | star | vertices | file
    width: Optional[float] = None  # rectangle
    height: Optional[float] = None  # rectangle
    center: Optional[List[float]] = None  # the shape's centre [x, y] (m)
    radius: Optional[float] = None  # circle, regular_polygon (circumradius)
    resolution: Optional[int] = None  # circle: number of sides, in [3, 10000]
    n_sides: Optional[int] = None  # regular_polygon, in [3, 10000]
    rotation: Optional[float] = None  # regular_polygon: angle of the first vertex (rad)
    size: Optional[float] = None  # l_shape: side of the square
    notch: Optional[float] = None  # l_shape: side of the removed corner square
    n_points: Optional[int] = None  # star, in [3, 5000]
    outer_radius: Optional[float] = None  # star
    inner_radius: Optional[float] = None  # star
    # vertices: [[x, y], ...], ints or floats (typed Any: OmegaConf's List[List[float]] refuses ints); 3 to 10000
    vertices: Optional[List[Any]] = None
    path: Optional[str] = None  # file: a .wkt or .geojson polygon (no holes)

    def check(self) -> None:
        for kind, key in (("file", "path"), ("vertices", "vertices")):
            checks.require(self.kind != kind or getattr(self, key) is not None, f"arena.{key}", getattr(self, key),
                           f"arena kind {kind!r} needs arena.{key}")
        if self.vertices is not None:
            allowed = "must be a list of 3 to 10000 [x, y] pairs of finite numbers"
            vertices = self.vertices
            checks.require(len(vertices) <= MAX_VERTICES + 1, "arena.vertices", f"<{len(vertices)} vertices>",
                           allowed + " (MAX_VERTICES: each edge costs every step)")
            for vertex in vertices:
                ok = isinstance(vertex, Sequence) and not isinstance(vertex, str) and len(vertex) == 2
                try:
                    ok = ok and all(checks.number("arena.vertices", c) is not None for c in vertex)
                except ParameterError:
                    ok = False
                checks.require(ok, "arena.vertices", vertices, allowed)
            self.vertices = [[float(x), float(y)] for x, y in vertices]

    def spec(self) -> dict:
        """The arena builder's mapping: ``kind`` plus the parameters that were set."""
        return {k: v for k, v in asdict(self).items() if v is not None}


@dataclass
class EnvConfig:
    """Environment constants besides those set by ``pursuers``, ``speed_ratio`` and ``sensing_ratio`` (docs/spec.md §4).

    The env checks them (the start-up check builds one); errors name these keys.
    """

    evader_max_speed: float = 15.0  # Ve_max (m/s); pursuers' Vp_max = Ve_max / speed_ratio; Ve_max * dt <= 1e6 m
    pursuer_min_speed_fraction: float = 0.5  # Vp_min = this * Vp_max (the paper: 5 of 10 m/s), in (0, 1]
    pursuer_sensing_radius: float = 10.0  # R_p (m); the evader's R_e = R_p * sensing_ratio
    pursuer_sensing_radius_min: Optional[float] = None  # heterogeneous R_p in [this, R_p]; null: all R_p
    # s per step; Vp_max * dt may be at most 32 pursuer radii (64 physics substeps of half a radius each)
    dt: float = 0.1
    t_max: int = 300  # steps before time-out, in [1, 1e7] (SB3's step budget episodes * t_max stays an int64)
    capture_radius: float = 1.0  # m (delta_r; not given in the paper)
    pursuer_radius: float = 1.0  # m, the LIDAR's target, >= 1e-3
    n_rays: int = 72  # N_s, LIDAR and boundary rays, in [1, 3600] (0.1 degree apart)
    lidar_weight: float = 1.0  # W_l, in [0, 1e6] (only W_l / W_b matters; W_l + W_b > 0)
    boundary_weight: float = 1.0  # W_b, in [0, 1e6]
    k_s: float = 1.0  # K_s, in [1e-6, 1e6] (the observation is float32)
    max_boundary_distance: Optional[float] = None  # R_b (m); null: from the polygon (the paper's convergence run: 200)
    start_center: List[float] = field(default_factory=lambda: [0.0, 0.0])  # centre of Omega
    start_size: float = 20.0  # side of Omega (m)
    ray_frame: str = "world"  # world | heading
    # channels (the default, beyond the paper): D_l, D_b and t_f side by side, which the sum hides from the actor
    # (docs/deviations.md) | state: Eq. (state), the paper's per-ray sum t_f (W_l D_l + W_b D_b) / (W_l + W_b) |
    # motion (beyond the paper): the channels and the previous step's D_l
    observation: str = "channels"
    reward_sign: float = -1.0  # -1: the negative of the paper's regret (docs/spec.md §2); or 1
    escape_bonus: float = 0.0  # in [0, 1e6] (SB3 stores rewards as float32)
    capture_penalty: float = 0.0  # in [0, 1e6]

    def check(self) -> None:
        # the one value the env does not see as such (it becomes pursuer_min_speed)
        checks.number("env.pursuer_min_speed_fraction", self.pursuer_min_speed_fraction, low=0.0, high=1.0,
                      low_open=True)
        # the run's limits (float32 observations and rewards, the replay buffer's size), before anything is built
        checks.integer("env.n_rays", self.n_rays, low=1, high=MAX_RAYS)
        checks.integer("env.t_max", self.t_max, low=1, high=MAX_T_MAX)
        checks.number("env.k_s", self.k_s, low=MIN_K_S, high=MAX_STATE_SCALE)
        checks.number("env.lidar_weight", self.lidar_weight, low=0.0, high=MAX_STATE_SCALE)
        checks.number("env.boundary_weight", self.boundary_weight, low=0.0, high=MAX_STATE_SCALE)
        checks.require(self.lidar_weight + self.boundary_weight > 0, "env.boundary_weight", self.boundary_weight,
                       "env.lidar_weight + env.boundary_weight must be > 0 (the state divides by it)")
        for key in ("lidar_weight", "boundary_weight"):  # they weigh the sum of Eq. (state) and nothing else
            checks.require(self.observation == "state" or getattr(self, key) == 1.0, f"env.{key}", getattr(self, key),
                           f"W_l and W_b weigh the two sensors in Eq. (state): with env.observation={self.observation} "
                           "they are not used; set env.observation=state")
        checks.number("env.escape_bonus", self.escape_bonus, low=0.0, high=MAX_REWARD_TERM)
        checks.number("env.capture_penalty", self.capture_penalty, low=0.0, high=MAX_REWARD_TERM)
        for name in ("evader_max_speed", "pursuer_sensing_radius", "dt"):
            checks.positive(f"env.{name}", getattr(self, name))
        checks.number("env.pursuer_radius", self.pursuer_radius, low=MIN_PURSUER_RADIUS)
        checks.choice("env.observation", self.observation, OBSERVATIONS)

    @property
    def observation_size(self) -> int:
        """The observation's length: N_s values of Eq. (state); D_l, D_b (N_s each) and t_f; and (motion) the
        previous D_l."""
        values_per_ray = {"state": 1, "channels": 2, "motion": 3}[self.observation]  # checked in check()
        return values_per_ray * self.n_rays + (0 if self.observation == "state" else 1)  # + t_f


@dataclass
class AgentConfig:
    name: str = "sr2l"  # iac | sr2l | planner (the planner alone: no training)
    sac: SACConfig = field(default_factory=SACConfig)
    scaffold: Scaffold = field(default_factory=Scaffold)  # SR2L's scaffold and its ablations (cep.agents.sr2l)

    def check(self, obs_size: int = 72) -> None:
        with config_keys():
            checks.choice("agent.name", self.name, AGENTS)
        with config_keys("agent.sac."):
            sr2l = self.name == "sr2l"
            self.sac.check(obs_size, buffers=1 + (sr2l and self.scaffold.counterfactuals > 0)
                           + 0.5 * (sr2l and self.scaffold.imitate > 0),
                           memory_budget=int(MEMORY_FRACTION * machine_memory()), max_n_steps=MAX_T_MAX)
        if self.name != "sr2l":  # a scaffold setting with another agent would be silently ignored
            default = Scaffold()
            with config_keys():
                for key, value in asdict(self.scaffold).items():
                    checks.require(value == getattr(default, key), f"agent.scaffold.{key}", value,
                                   f"SR2L's scaffold; agent={self.name} has none")
        with config_keys("agent.scaffold."):
            self.scaffold.check()
        with config_keys():  # extra transitions from one state would break SB3's n-step sequences
            checks.require(self.sac.n_steps == 1 or self.scaffold.store_action != "both", "agent.sac.n_steps",
                           self.sac.n_steps, "must be 1 with agent.scaffold.store_action=both")


@dataclass
class TrainConfig:
    episodes: int = 100  # training budget in episodes, in [1, 1e7]
    checkpoint_every: int = 25  # episodes between checkpoints (model + replay buffer); 0: only at the end
    n_envs: int = 1  # parallel envs (DummyVecEnv), in [1, 64]
    progress_bar: Any = True  # true | false (typed Any so that a value such as 2 is refused, not read as true)
    eval_every: int = 0  # episodes between evaluations of the actor alone during training (0: none); evals.csv
    eval_episodes: int = 50  # episodes of each such evaluation (the first seeds of the eval seed bank), in [1, 1e7]
    # the training env's reward on capture (cep.runs.shaping): "0" none | a number c in [0, 1e6] (-c) | "horizon"
    # (the discounted regret of standing still until the time-out, so a capture never beats a time-out)
    capture_penalty: str = "0"
    # default: the run's own env | table1: a Table 1 cell (pursuers, V', R') per episode | table1_v1: one of its 10
    # cells with V' = 1 (R' 1 or 2, 10-50 pursuers), where pursuers are as fast as the evader
    cells: str = "default"
    # the run's model chosen by validation (cep.runs.selection): every N episodes the actor alone plays
    # select_episodes seeds of the bank select_seed + k in each of select_cells' cells; the best snapshot becomes
    # model.zip (the last stays as model_last.zip). 0: the last snapshot is the model
    select_every: int = 0
    select_episodes: int = 20  # episodes a cell of each validation, in [1, 1e7]
    select_cells: str = "training"  # training (train.cells' cells) | default (the run's env) | table1 | table1_v1
    select_seed: int = named_bank("selection")  # the validation's seed bank (cep.runs.banks)
    # after training, DAgger rounds that copy the run's deployed policy (actor + scaffold) into its actor
    # (cep.runs.distil, beyond the paper); 0: none. Each round plays distil_episodes episodes of train.cells' cells
    # (round 0 the deployed policy, later rounds the actor alone) on the seed bank distil_seed + k
    distil_rounds: int = 0  # in [0, 100]
    distil_episodes: int = 500  # episodes a round, in [1, 1e5]
    distil_epochs: int = 10  # passes over all labels so far after each round, in [1, 1000]
    distil_lr: float = 1e-4  # Adam's step size for the actor's fit, in (0, 1]
    # the fit's loss (cep.runs.distil.action_loss): mse | direction (the unit directions' and the speeds' errors)
    distil_loss: str = "mse"
    distil_seed: int = named_bank("distillation")  # the distillation's seed bank (cep.runs.banks)
    # the distillation's teacher: deployed (the run's deployed policy) | a planner: a conf/planner/ option or a mapping
    # with its _target_ (e.g. the oracle, which plans on the true simulator: privileged, while the actor it teaches
    # plays from what it senses)
    distil_teacher: Any = "deployed"
    # the weight in the actor's fit of a state a correcting teacher (oracle_anchored*) corrected, the other states'
    # being 1 (as if it were labelled that many times in its batch; the rounds' reported mse stay unweighted): the
    # corrections are about 1% of its labels. In [1, 1000]; 1: every label alike
    distil_corrected_weight: float = 1.0
    # expert iteration (beyond the paper): the distillation run this many times, each one's teacher the deployed
    # policy of the model the one before distilled (the scaffold improving the improved actor); with more than one,
    # every iteration's actor alone plays the validation's bank (train.select_episodes a cell of select_cells, on
    # select_seed) and the best becomes model.zip. In [1, 20]; 1: the distillation once
    distil_iterations: int = 1
    # fine-tuning (beyond the paper): a trained run folder (or its model.zip) whose networks, their optimisers and
    # entropy coefficient start a fresh run (its replay buffer does not; read when the run starts, not on resume or
    # evaluation); its observation and nets must be this run's. null: fresh networks
    init_from: Optional[str] = None

    def teacher_planner(self):
        """The planner ``distil_teacher`` names (a ConfigError naming the key where it builds none)."""
        spec = self.distil_teacher
        if isinstance(spec, str):
            with config_keys(rename={"planner": "train.distil_teacher"}):
                spec = group_option("planner", spec)
        checks.require(isinstance(spec, Mapping), "train.distil_teacher", spec,
                       "must be deployed, a conf/planner/ option or a mapping with a _target_")
        return build_planner(spec, "train.distil_teacher")

    def check(self) -> None:
        checks.integer("train.episodes", self.episodes, low=1, high=MAX_EPISODES)
        checks.integer("train.eval_every", self.eval_every, low=0)
        checks.integer("train.eval_episodes", self.eval_episodes, low=1, high=MAX_EPISODES)
        checks.integer("train.checkpoint_every", self.checkpoint_every, low=0)
        checks.integer("train.n_envs", self.n_envs, low=1, high=MAX_ENVS)
        checks.require(isinstance(self.progress_bar, bool), "train.progress_bar", self.progress_bar,
                       "must be true or false")
        checks.choice("train.cells", self.cells, TRAIN_CELLS)
        checks.integer("train.select_every", self.select_every, low=0)
        checks.integer("train.select_episodes", self.select_episodes, low=1, high=MAX_EPISODES)
        checks.choice("train.select_cells", self.select_cells, ("training",) + TRAIN_CELLS)
        checks.integer("train.select_seed", self.select_seed, low=0, high=SEED_MAX - self.select_episodes + 1)
        checks.integer("train.distil_rounds", self.distil_rounds, low=0, high=MAX_DISTIL_ROUNDS)
        checks.integer("train.distil_episodes", self.distil_episodes, low=1, high=MAX_DISTIL_EPISODES)
        checks.integer("train.distil_epochs", self.distil_epochs, low=1, high=MAX_DISTIL_EPOCHS)
        checks.number("train.distil_lr", self.distil_lr, low=0.0, high=1.0, low_open=True)
        checks.choice("train.distil_loss", self.distil_loss, DISTIL_LOSSES)
        teacher = None if self.distil_teacher == "deployed" else self.teacher_planner()
        checks.number("train.distil_corrected_weight", self.distil_corrected_weight, low=1.0,
                      high=MAX_CORRECTED_WEIGHT)
        if self.distil_corrected_weight != 1.0:
            checks.require(getattr(teacher, "corrects_actor", False), "train.distil_corrected_weight",
                           self.distil_corrected_weight, "weighs the states a correcting teacher corrected: it needs "
                           "train.distil_teacher=oracle_anchored or oracle_anchored_40 (else 1)")
        checks.integer("train.distil_iterations", self.distil_iterations, low=1, high=MAX_DISTIL_ITERATIONS)
        if self.distil_iterations > 1:
            checks.require(self.distil_rounds > 0 and self.distil_teacher == "deployed", "train.distil_iterations",
                           self.distil_iterations, "iterates a distillation of the deployed policy: it needs "
                           "train.distil_rounds > 0 and train.distil_teacher=deployed")
        checks.require(self.init_from is None or isinstance(self.init_from, str), "train.init_from", self.init_from,
                       "must be a run folder or a model .zip file")
        checks.integer("train.distil_seed", self.distil_seed, low=0,
                       high=SEED_MAX - self.distil_rounds * self.distil_episodes + 1)
        if self.capture_penalty != "horizon":
            try:
                checks.number("train.capture_penalty", float(self.capture_penalty), low=0.0, high=MAX_REWARD_TERM)
            except (TypeError, ValueError):
                raise ParameterError("train.capture_penalty", self.capture_penalty,
                                     f"must be 'horizon' or a number in [0, {MAX_REWARD_TERM:g}]") from None


@dataclass
class EvalConfig:
    episodes: int = 200  # Monte-Carlo episodes (Table 1 uses 1000), in [1, 1e7]
    # the named seed bank the episodes start from, episode k from reset(seed=first + k), the same for every policy
    # (cep.runs.banks): tuning (first seed 1,000,000: every development choice) | test (7,000,000: the final
    # reports only, nothing is chosen on it)
    bank: str = "tuning"
    # a bank of one's own instead of eval.bank: its first seed, in [0, 2^32 - 1], the bank staying <= 2^32 - 1;
    # null: eval.bank's
    seed: Optional[int] = None
    # episodes run in lockstep (one batched policy call per step), in [1, 1024]; null: the policy's own
    # (cep.runs.episodes.lockstep_batch). A speed setting only: every episode is the same at any batch
    batch: Optional[int] = None
    policy: str = "deployed"  # an SR2L run as deployed (actor + scaffold, docs/spec.md §3) | actor (the actor alone)

    @property
    def first_seed(self) -> int:
        """The first seed of the bank played: ``eval.seed``, else the named bank's."""
        return named_bank(self.bank) if self.seed is None else self.seed

    def check(self) -> None:
        checks.integer("eval.episodes", self.episodes, low=1, high=MAX_EPISODES)
        checks.choice("eval.bank", self.bank, EVALUATION_BANKS)
        if self.seed is not None:
            checks.integer("eval.seed", self.seed, low=0, high=SEED_MAX)
            checks.require(self.bank == "tuning", "eval.seed", self.seed,
                           f"a bank of one's own replaces eval.bank={self.bank}: give one of the two")
            # the test bank is played by name only, so that no result of it is ever labelled a bank of one's own
            require_apart(Bank("seed bank of one's own", "eval.seed", self.seed, self.episodes),
                          Bank("test bank", "eval.bank", named_bank("test"), BANK_SIZE),
                          "the test bank is played as eval.bank=test only")
        else:
            checks.require(self.episodes <= BANK_SIZE, "eval.episodes", self.episodes,
                           f"the {self.bank} bank holds {BANK_SIZE} episodes before the next bank's first seed: "
                           f"must be in [1, {BANK_SIZE}]")
        checks.require(self.first_seed + self.episodes - 1 <= SEED_MAX, "eval.seed", self.first_seed,
                       f"the seed bank eval.seed + k, k < eval.episodes={self.episodes}, must stay <= {SEED_MAX}: "
                       f"eval.seed <= {SEED_MAX - self.episodes + 1}")
        if self.batch is not None:
            checks.integer("eval.batch", self.batch, low=1, high=MAX_EVAL_BATCH)
        checks.choice("eval.policy", self.policy, SR2L_MODES)


#: the keys whose product gives the pursuers' top speed Vp_max * dt / pursuer_radius, in the order they are blamed
_SPEED_KEYS = ("speed_ratio", "env.evader_max_speed", "env.dt", "env.pursuer_radius")


@dataclass
class Config:
    """What both entry points share: the game, the agent, the evaluation."""

    arena: ArenaConfig = field(default_factory=ArenaConfig)
    agent: AgentConfig = field(default_factory=AgentConfig)
    # the planner that scaffolds SR2L or plays alone (agent=planner): conf/planner/<name>.yaml, a _target_ and its
    # arguments (cep.agents.planner; a class of your own module too, docs/planners.md); null: the potential field
    planner: Any = None
    # the pursuers' strategy: conf/pursuit/<name>.yaml (cep.sim.pursuit; a strategy of your own module too,
    # docs/pursuers.md); null: the paper's
    pursuit: Any = None
    env: EnvConfig = field(default_factory=EnvConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    pursuers: int = 30  # number of pursuers m, in [0, 1000] (cep.sim.env.MAX_PURSUERS: ~1 us each per substep)
    seed: int = 0  # in [0, 2^32 - 1]
    speed_ratio: float = 1.5  # V' = Ve_max / Vp_max
    sensing_ratio: float = 1.5  # R' = R_e / R_p
    torch_threads: int = 1  # torch.set_num_threads, in [1, 256]; 1 is fastest for small nets on a shared 2-core machine
    device: str = "cpu"  # cpu | cuda | cuda:<N> | mps, only where torch sees that device

    def check(self) -> "Config":
        """Raise :class:`ConfigError` naming the first impossible value; return self."""
        with config_keys():
            checks.integer("pursuers", self.pursuers, low=0, high=MAX_PURSUERS)
            checks.integer("seed", self.seed, low=0, high=SEED_MAX)
            checks.positive("speed_ratio", self.speed_ratio)
            checks.positive("sensing_ratio", self.sensing_ratio)
            checks.integer("torch_threads", self.torch_threads, low=1, high=MAX_TORCH_THREADS)
            check_device("device", self.device)
            self.arena.check()
            self.env.check()
            self.eval.check()
            for section in self._sections():
                section.check()
            self._check_derived()
        self.agent.check(self.env.observation_size)
        with config_keys():
            self._check_planner()
        return self

    def _check_planner(self) -> None:
        from omegaconf import OmegaConf

        if OmegaConf.is_config(self.pursuit):
            self.pursuit = OmegaConf.to_container(self.pursuit, resolve=True)
        if self.pursuit == PAPER_PURSUIT:
            self.pursuit = None  # the paper's, as every run before the group recorded it
        pursuit_strategy(self.pursuit)
        if OmegaConf.is_config(self.planner):
            self.planner = OmegaConf.to_container(self.planner, resolve=True)
        if self.planner is None:
            self.planner = default_planner()
        checks.require(self.agent.name != "iac" or self.planner == default_planner(), "planner", self.planner,
                       "IAC has no planner: the planner scaffolds SR2L (agent=sr2l) or plays alone (agent=planner)")
        planner = build_planner(self.planner)
        checks.require(self.agent.name == "planner" or getattr(planner, "plan", None) is None, "planner",
                       self.planner.get("_target_"), "plans on the true simulator (it sees everything, so it cannot "
                       "teach what the evader senses): it plays alone, agent=planner")
        checks.require(not getattr(planner, "corrects_actor", False), "planner", self.planner.get("_target_"),
                       "corrects a trained actor on the true simulator: it is a distillation's teacher only "
                       "(train.distil_teacher)")

    def build_planner(self):
        """The run's planner (:func:`build_planner`)."""
        return build_planner(default_planner() if self.planner is None else self.planner)

    def _sections(self) -> list:
        return []

    def _blame(self, keys: Sequence[str]) -> str:
        """The first of ``keys`` set away from its default (the one the user most likely changed), else the first."""
        default = type(self)()
        for key in keys:
            if dotted_get(self, key) != dotted_get(default, key):
                return key
        return keys[0]

    def _check_derived(self) -> None:
        """The env keywords computed from several keys (docs/spec.md §4's ratio mapping), each refusal named by one of
        them."""
        env = self.env
        vp_max, dt, radius = env.evader_max_speed / self.speed_ratio, env.dt, env.pursuer_radius
        key = self._blame(_SPEED_KEYS)
        value = dotted_get(self, key)
        checks.require(math.isfinite(vp_max) and vp_max > 0, key, value,
                       f"the pursuers' top speed Vp_max = env.evader_max_speed / speed_ratio = {vp_max:g} m/s must be "
                       "a finite number > 0")
        reach = MAX_SUBSTEPS * TRAVEL_PER_SUBSTEP * radius  # the farthest a pursuer may travel in one env step
        if vp_max * dt > reach:  # substeps_needed(vp_max, dt, radius) > MAX_SUBSTEPS, without its division
            bound = {"speed_ratio": f">= {env.evader_max_speed * dt / reach:.6g}",
                     "env.evader_max_speed": f"<= {reach * self.speed_ratio / dt:.6g} m/s",
                     "env.dt": f"<= {reach / vp_max:.6g} s",
                     "env.pursuer_radius": f">= {vp_max * dt / (MAX_SUBSTEPS * TRAVEL_PER_SUBSTEP):.6g} m"}[key]
            raise ParameterError(key, value, f"must be {bound}: a pursuer at Vp_max = env.evader_max_speed / "
                                 f"speed_ratio = {vp_max:g} m/s covers {vp_max * dt:g} m in env.dt = {dt:g} s, and a "
                                 f"step is at most {MAX_SUBSTEPS} physics substeps of {TRAVEL_PER_SUBSTEP:g} pursuer "
                                 f"radius (env.pursuer_radius = {radius:g} m): {reach:g} m")
        step = env.evader_max_speed * dt
        if step > MAX_EVADER_STEP:
            key = self._blame(("env.evader_max_speed", "env.dt"))
            bound = (f"<= {MAX_EVADER_STEP / dt:.6g} m/s" if key == "env.evader_max_speed" else
                     f"<= {MAX_EVADER_STEP / env.evader_max_speed:.6g} s")
            raise ParameterError(key, dotted_get(self, key), f"must be {bound}: the evader's step "
                                 f"env.evader_max_speed * env.dt = {step:g} m may be at most {MAX_EVADER_STEP:g} m "
                                 "(rewards are float32)")
        r_e = env.pursuer_sensing_radius * self.sensing_ratio
        key = self._blame(("sensing_ratio", "env.pursuer_sensing_radius"))
        checks.require(math.isfinite(r_e) and r_e > 0, key, dotted_get(self, key),
                       f"the evader's sensing radius R_e = env.pursuer_sensing_radius * sensing_ratio = {r_e:g} m "
                       "must be a finite number > 0")

    def env_kwargs(self) -> dict:
        """Keyword arguments of ``gymnasium.make("cep/ConfinementEscape-v1")`` (docs/spec.md §4's ratio mapping)."""
        env = asdict(self.env)
        vp_max = env.pop("evader_max_speed") / self.speed_ratio
        fraction = env.pop("pursuer_min_speed_fraction")
        kwargs = {"arena": self.arena.spec(), "n_pursuers": self.pursuers,
                  "evader_max_speed": self.env.evader_max_speed, "pursuer_max_speed": vp_max,
                  "pursuer_min_speed": fraction * vp_max,
                  "evader_sensing_radius": self.env.pursuer_sensing_radius * self.sensing_ratio, **env}
        if self.pursuit is not None and self.pursuit != PAPER_PURSUIT:
            kwargs["pursuit"] = self.pursuit
        return kwargs

    def ignored(self, key: str) -> str | None:
        """Why a command-line override of ``key`` would have no effect in this config (it is then refused)."""
        if key == "eval.bank" and self.eval.seed is not None:
            return "eval.seed gives the bank's first seed: eval.bank is not used"
        return None


def dotted_get(obj: Any, key: str) -> Any:
    """The attribute at the dotted ``key`` of a config (``train.episodes``); AttributeError where there is none."""
    for part in key.split("."):
        obj = getattr(obj, part)
    return obj


@dataclass
class TrainRun(Config):
    """``python -m cep.train`` (conf/train.yaml)."""

    train: TrainConfig = field(default_factory=TrainConfig)
    resume: Optional[str] = None  # a run folder to continue (its config and checkpoint); only train.episodes may change

    def _sections(self) -> list:
        return [self.train, _RunBanks(self), _DistilNeedsScaffold(self.train.distil_rounds, self.agent.name)]

    def ignored(self, key: str) -> str | None:
        if self.agent.name == "planner" and (key == "seed" or key.startswith(("train.", "agent.sac."))):
            return "agent=planner trains nothing: its run is the evaluation of the planner (eval.*, planner.*)"
        return super().ignored(key)


@dataclass
class _RunBanks:
    """A training run's seed banks, kept apart (cep.runs.banks): its training episodes, the validations and the
    distillation never meet the bank it is evaluated on or the test bank. A refusal names the key that moved a bank
    (the one set away from its default)."""

    run: "TrainRun"

    def check(self) -> None:
        run, train, evaluation = self.run, self.run.train, self.run.eval
        judged = max(evaluation.episodes, JUDGED_EPISODES, train.eval_episodes if train.eval_every else 0)
        checks.require(evaluation.first_seed + judged - 1 <= SEED_MAX, "eval.seed", evaluation.first_seed,
                       f"the seed bank eval.seed + k, k < {judged} (the evaluations during training or a Table 1 "
                       f"cell's {JUDGED_EPISODES}), must stay <= {SEED_MAX}")
        judged_banks = [Bank("evaluation bank", "eval.seed", evaluation.first_seed, judged),
                        Bank("test bank", "eval.bank", named_bank("test"), BANK_SIZE)]
        movable = {"eval.seed": evaluation.seed is not None}
        learned = [(training_bank(run.seed, train.episodes + train.n_envs),
                    "the run would be judged on episodes it trained on"),
                   (Bank("validations", "train.select_seed", train.select_seed,
                         train.select_episodes if train.select_every or train.distil_iterations > 1 else 0),
                    "a model chosen on its test episodes would be judged on them"),
                   (Bank("distillation's episodes", "train.distil_seed", train.distil_seed,
                         train.distil_rounds * train.distil_episodes),
                    "an actor fitted on its test episodes would be judged on them")]
        for bank, why in learned:
            for judged_bank in judged_banks:
                if movable.get(judged_bank.key) and run._blame((bank.key, judged_bank.key)) == judged_bank.key:
                    require_apart(judged_bank, bank, why)
                require_apart(bank, judged_bank, why)
        # the banks that shape the model are kept apart from each other too: a validation on the episodes the actor
        # was fitted or trained on would choose the snapshot that remembers them best
        for i, (bank, _) in enumerate(learned):
            for other, _ in learned[i + 1:]:
                first, second = (other, bank) if run._blame((bank.key, other.key)) == other.key else (bank, other)
                require_apart(first, second, "the validations, the distillation and the training episodes must "
                              "each play start states of their own")


@dataclass
class _DistilNeedsScaffold:
    """The distillation copies the deployed SR2L policy (actor + scaffold): IAC has no scaffold to copy."""

    rounds: int
    agent: str

    def check(self) -> None:
        checks.require(self.rounds == 0 or self.agent == "sr2l", "train.distil_rounds", self.rounds,
                       f"must be 0 for agent={self.agent}: the distillation copies SR2L's deployed policy (actor + "
                       "scaffold) into its actor")


@dataclass
class DeployConfig:
    """An SR2L run deployed with another scaffold setting than it was trained with (cep.evaluate only); null: the
    run's own. The trained actor is unchanged; only Algorithm 1's test-time choice differs."""

    beta: Optional[float] = None  # agent.scaffold.beta at deployment, in [0, 100]
    lookahead: Optional[int] = None  # agent.scaffold.lookahead at deployment, in [1, 100] (needs the estimator)

    def check(self) -> None:
        self.apply(Scaffold())  # the scaffold's own ranges; the run's own scaffold is checked when it is loaded

    def overrides(self) -> dict:
        """The scaffold fields to replace: those set."""
        return {k: v for k, v in asdict(self).items() if v is not None}

    def apply(self, scaffold: Scaffold) -> Scaffold:
        """``scaffold`` with the values set here, checked; ConfigError naming ``deploy.<field>`` if it refuses one."""
        try:
            return replace(scaffold, **self.overrides()).check()
        except ParameterError as err:
            raise ConfigError(f"deploy.{err.name}", err.value, err.allowed) from None


@dataclass
class EvaluateRun(Config):
    """``python -m cep.evaluate`` (conf/evaluate.yaml)."""

    model: Optional[str] = None  # a trained run folder (or its model.zip) to evaluate; null with agent=planner
    deploy: DeployConfig = field(default_factory=DeployConfig)  # deploy.beta, deploy.lookahead: see DeployConfig

    def _sections(self) -> list:
        return [self.deploy]

    def ignored(self, key: str) -> str | None:
        if key == "seed":
            return "cep.evaluate plays the seed bank eval.bank (or eval.seed + k): set one of those"
        if key.startswith(("agent.sac.", "train.")):
            return "cep.evaluate trains nothing"
        # with model=, env.* and the agent's settings are refused by cep.runs.evaluate.resolve_model
        return super().ignored(key)
