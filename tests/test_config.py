import subprocess
import sys

from dataclasses import replace

import pytest
import yaml
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf
from omegaconf.errors import ConfigAttributeError, ConfigKeyError, ValidationError

from cep.agents.sr2l import Scaffold
from cep.runs.config import ConfigError, EvaluateRun, TrainRun
from cep.runs.start_up import check_environment
from cep.runs.groups import CONF_DIR
from cep.runs.run_files import CONFIG_VERSION, VERSION_KEY, load_run_config, save_run_config
from cep.sim.env import ConfinementEscapeEnv

def options(group):
    """The options of a config group, nested ones as Hydra names them (``ablation/beta10``)."""
    return sorted(str(p.relative_to(CONF_DIR / group).with_suffix("")) for p in (CONF_DIR / group).rglob("*.yaml"))


def _flat(node, prefix=""):
    out = {}
    for key, value in node.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def _changed(cfg, against):
    """The dotted keys whose values differ between two typed run configs."""
    from dataclasses import asdict

    a, b = _flat(asdict(cfg)), _flat(asdict(against))
    return {k for k in a.keys() | b.keys() if a.get(k) != b.get(k)}


@pytest.mark.parametrize("arena", [a for a in options("arena") if a != "file"])
def test_every_arena_composes_and_builds(arena, compose):
    env = ConfinementEscapeEnv(**compose(f"arena={arena}").env_kwargs())
    assert env.arena.polygon.area > 0


def test_the_file_arena_needs_a_path_and_reads_it(tmp_path, compose):
    with pytest.raises(ConfigError, match="arena kind 'file' needs arena.path"):
        compose("arena=file")
    wkt = tmp_path / "square.wkt"
    wkt.write_text("POLYGON ((-80 -80, 80 -80, 80 80, -80 80, -80 -80))")
    cfg = compose("arena=file", f"arena.path={wkt}")
    assert cfg.env_kwargs()["arena"] == {"kind": "file", "path": str(wkt)}


@pytest.mark.parametrize("group", ["agent", "ratios", "experiment", "debug", "sweep"])
def test_every_option_of_every_group_composes_with_its_entry_point(group, compose, compose_raw):
    assert options(group), f"conf/{group} is empty"
    for name in options(group):
        # a sweep is what cep.evaluate -m plays; an experiment is what cep.train trains: told apart by their group
        entry = "evaluate" if group == "sweep" else "train"
        cfg = compose(f"{group}={name}", entry=entry)
        assert isinstance(cfg, TrainRun if entry == "train" else EvaluateRun), name
        if group == "sweep":
            assert compose_raw(f"sweep={name}", entry="evaluate", hydra=True).hydra.sweeper.params, name


def test_the_experiments_are_grouped_by_purpose_and_none_is_a_no_op(compose):
    names = options("experiment")
    assert {n.split("/")[0] for n in names} == {"paper", "ablation", "study"}, names
    default = compose()
    for name in names:
        assert _changed(compose(f"experiment={name}"), default), f"experiment={name} changes nothing"


def test_an_ablation_turns_one_knob_against_the_default_or_the_ablation_it_names(compose):
    default = compose()
    for name in (n for n in options("experiment") if n.startswith("ablation/")):
        text = (CONF_DIR / "experiment" / f"{name}.yaml").read_text()
        base = next((b for b in options("experiment") if f"  - {b}\n" in text), None)
        against = compose(f"experiment={base}") if base else default
        changed = {k for k in _changed(compose(f"experiment={name}"), against)}
        idea = {k.rpartition(".")[0] for k in changed}  # one knob: one section's values of one idea
        assert len(changed) <= 2 and len(idea) == 1, (name, changed)


def test_experiments_override_the_agent_group_rather_than_its_name():
    for path in (CONF_DIR / "experiment").rglob("*.yaml"):
        data = yaml.safe_load(path.read_text()) or {}
        assert "name" not in data.get("agent", {}), f"{path.name} re-sets agent.name; override /agent instead"
        if "scaffold" in data.get("agent", {}):  # directly or through the experiment it builds on
            defaults = data.get("defaults", [])
            assert {"override /agent": "sr2l"} in defaults or any(
                isinstance(d, str) and d.split("/")[0] in ("paper", "ablation", "study") for d in defaults), path.name


def test_scaffold_settings_for_an_agent_without_a_scaffold_are_refused(compose):
    assert compose("experiment=ablation/beta10").agent.scaffold.beta == 10.0
    with pytest.raises(ConfigError, match="agent.scaffold.beta=10.0: SR2L's scaffold; agent=iac has none"):
        compose("agent=iac", "experiment=ablation/beta10")  # the command line's agent wins over the experiment's
    with pytest.raises(ConfigError, match="agent.scaffold.comparator='critic'"):
        compose("agent=planner", "agent.scaffold.comparator=critic")


def test_the_default_sr2l_is_distilled_and_the_paper_experiment_restores_algorithm_1(compose):
    default, paper = compose("agent=sr2l"), compose("experiment=paper/algorithm1")
    assert (default.env.observation, default.agent.scaffold.imitate, default.agent.sac.net_arch,
            default.agent.scaffold.lookahead, default.train.episodes) == ("channels", 1.0, [256, 256], 2, 100)
    assert default.env.observation_size == 2 * 72 + 1 and paper.env.observation_size == 72
    assert compose("env.observation=motion").env.observation_size == 3 * 72 + 1
    assert (paper.env.observation, paper.agent.scaffold.imitate, paper.agent.sac.net_arch,
            paper.agent.scaffold.lookahead) == ("state", 0.0, [64, 64], 1)
    paper.env.observation, paper.agent.scaffold.imitate, paper.agent.sac.net_arch, paper.agent.scaffold.lookahead = (
        "channels", 1.0, [256, 256], 2)
    assert paper == default  # the four values and nothing else
    actor = compose("experiment=study/actor_alone")
    assert _changed(actor, default) == {"agent.scaffold.imitate_on", "train.episodes", "train.cells",
                                        "train.distil_rounds", "train.distil_loss"}
    assert (actor.train.distil_rounds, actor.train.distil_episodes, actor.train.distil_loss) == (4, 500, "direction")


def test_iac_shares_the_observation_and_nets_and_has_no_imitation(compose):
    iac = compose("agent=iac")
    assert (iac.env.observation, iac.agent.sac.net_arch) == ("channels", [256, 256])
    with pytest.raises(ConfigError, match="agent.scaffold.imitate=0.0: SR2L's scaffold; agent=iac has none"):
        compose("agent=iac", "agent.scaffold.imitate=0")


def test_the_table1_sweep_is_the_papers_grid(compose_raw):
    from cep.analysis.report import paper_table1

    cfg = compose_raw("sweep=table1", entry="evaluate", hydra=True)
    params = cfg.hydra.sweeper.params
    pursuers = [int(m) for m in params.pursuers.split(",")]
    ratios = [compose_raw(f"ratios={r}", entry="evaluate") for r in params.ratios.split(",")]
    grid = {(float(r.speed_ratio), float(r.sensing_ratio), m) for r in ratios for m in pursuers}
    assert grid == set(paper_table1())


def test_defaults_are_the_papers_environment(compose):
    cfg = compose()
    kw = cfg.env_kwargs()
    assert cfg.agent.name == "sr2l" and cfg.pursuers == 30 and cfg.torch_threads == 1
    assert (kw["evader_max_speed"], kw["pursuer_min_speed"], kw["pursuer_max_speed"]) == (15.0, 5.0, 10.0)
    assert (kw["evader_sensing_radius"], kw["pursuer_sensing_radius"]) == (15.0, 10.0)
    assert (kw["dt"], kw["t_max"], kw["n_rays"], kw["capture_radius"]) == (0.1, 300, 72, 1.0)
    # the scaffold is Algorithm 1's but distilled (imitate = 1); the observation channels: both deviations
    assert cfg.eval.policy == "deployed" and cfg.agent.scaffold == replace(Scaffold(), imitate=1.0)
    assert kw["observation"] == "channels"


def test_each_entry_point_has_only_its_own_keys(compose_raw):
    assert "resume" in compose_raw() and "model" not in compose_raw()
    assert "model" in compose_raw(entry="evaluate") and "resume" not in compose_raw(entry="evaluate")
    assert "train" not in compose_raw(entry="evaluate")
    with pytest.raises(ConfigCompositionException):
        compose_raw("model=x")
    with pytest.raises(ConfigCompositionException):
        compose_raw("train.episodes=3", entry="evaluate")


@pytest.mark.parametrize("v, r, vp_max, re", [(1, 1, 15.0, 10.0), (2, 2, 7.5, 20.0), (1.5, 1.5, 10.0, 15.0)])
def test_ratios_map_to_pursuer_speeds_and_the_evader_sensor(v, r, vp_max, re, compose):
    kw = compose(f"speed_ratio={v}", f"sensing_ratio={r}").env_kwargs()
    assert kw["pursuer_max_speed"] == pytest.approx(vp_max) and kw["pursuer_min_speed"] == pytest.approx(vp_max / 2)
    assert kw["evader_sensing_radius"] == pytest.approx(re) and kw["evader_max_speed"] == 15.0


@pytest.mark.parametrize("override, message", [
    ("pursuers=-3", "pursuers=-3: must be an integer in [0, 1000]"),
    ("agent.scaffold.beta=150", r"agent.scaffold.beta=150.0: must be a finite number in [0, 100]"),
    ("agent.scaffold.beta=-1", "agent.scaffold.beta=-1.0"),
    ("env.pursuer_min_speed_fraction=1.5", "env.pursuer_min_speed_fraction=1.5: must be a finite number in (0, 1]"),
    ("speed_ratio=0", "speed_ratio=0.0: must be a finite number > 0"),
    ("agent.scaffold.comparator=oracle", "agent.scaffold.comparator='oracle': must be one of estimator, critic"),
    ("agent.name=ppo", "agent.name='ppo': must be one of iac, sr2l, planner"),
    ("train.episodes=0", "train.episodes=0: must be an integer in [1, 10000000]"),
    ("agent.sac.gamma=1.5", "agent.sac.gamma=1.5"),
    ("agent.sac.ent_coef=lots", "agent.sac.ent_coef='lots'"),
    ("agent.scaffold.planner_reward=actual", "needs store_action=executed"),
    ("planner.k_p=-1", "planner.k_p=-1: must be a finite number >= 0"),
    ("eval.policy=both", "eval.policy='both': must be one of deployed, actor"),
])
def test_impossible_values_name_the_key_and_value(override, message, compose):
    with pytest.raises(ConfigError) as err:
        compose(override)
    assert message in str(err.value)


@pytest.mark.parametrize("override, key", [
    ("env.start_size=0", "env.start_size=0.0"),
    ("env.dt=-1", "env.dt=-1.0"),
    ("pursuers=5", None),
    ("arena.width=-5", "arena.width=-5.0: must be a finite number > 0"),
    ("env.start_center=[95,0]", "arena="),
])
def test_the_start_up_check_names_the_config_key(override, key, compose):
    if key is None:
        assert check_environment(compose(override))["n_pursuers"] == 5
        return
    with pytest.raises(ConfigError) as err:  # by the schema's checks, or else by the env built at start-up
        check_environment(compose(override))
    assert str(err.value).startswith(key), str(err.value)


def test_unknown_keys_and_wrong_types_fail_at_composition(compose_raw):
    with pytest.raises(ConfigCompositionException) as err:
        compose_raw("agent.scaffold.bta=3")
    assert isinstance(err.value.__cause__, ConfigAttributeError) and "bta" in str(err.value.__cause__)
    with pytest.raises(ConfigCompositionException) as err:
        compose_raw("pursuers=abc")
    assert isinstance(err.value.__cause__, ValidationError) and "pursuers" in str(err.value.__cause__)


@pytest.mark.slow
@pytest.mark.parametrize("override, message", [
    ("pursuers=-3", "pursuers=-3"),
    ("agent.scaffold.bta=3", "bta"),
    ("pursuers=many", "pursuers"),
    ("arena.width=-5", "arena.width=-5.0: must be a finite number > 0"),
])
def test_the_command_line_fails_fast_with_the_key_named(tmp_path, override, message, root):
    proc = subprocess.run([sys.executable, "-m", "cep.train", override, f"hydra.run.dir={tmp_path}"],
                          cwd=root, capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    assert message in proc.stderr + proc.stdout
    assert not (tmp_path / "model.zip").exists()


def test_structured_schema_refuses_a_key_that_yaml_could_add():
    base = OmegaConf.structured(TrainRun)
    with pytest.raises(ConfigKeyError):
        OmegaConf.merge(base, {"trian": {"episodes": 3}})


def test_a_saved_run_config_loads_back_equal(tmp_path, compose):
    cfg = compose("agent.scaffold.beta=25", "pursuers=12", "arena=star")
    save_run_config(cfg, tmp_path / "config.yaml")
    assert load_run_config(tmp_path) == cfg
    with pytest.raises(ConfigError, match="not a cep run folder"):
        load_run_config(tmp_path / "nowhere")


def test_a_run_config_is_read_once_per_file_version_and_each_caller_gets_its_own_copy(tmp_path, compose):
    save_run_config(compose("pursuers=12"), tmp_path / "config.yaml")
    first = load_run_config(tmp_path)
    first.pursuers = 40  # a caller's change stays its own
    assert load_run_config(tmp_path).pursuers == 12
    save_run_config(compose("pursuers=7", "arena=star"), tmp_path / "config.yaml")  # the run folder re-made
    again = load_run_config(tmp_path)
    assert (again.pursuers, again.arena.kind) == (7, "star")


def test_an_older_run_without_a_scaffold_loads_whatever_scaffold_defaults_it_recorded(tmp_path, compose):
    """An IAC run saved when the scaffold's defaults were others (beta 10 then) still loads: its scaffold did
    nothing."""
    cfg = compose("agent=iac", "pursuers=12")
    save_run_config(cfg, tmp_path / "config.yaml")
    saved = OmegaConf.load(tmp_path / "config.yaml")
    saved.agent.scaffold.beta = 10.0
    OmegaConf.save(saved, tmp_path / "config.yaml")
    assert load_run_config(tmp_path) == cfg
    del saved[VERSION_KEY]  # as the files before the stamp
    OmegaConf.save(saved, tmp_path / "config.yaml")
    assert load_run_config(tmp_path) == cfg


def test_a_run_saved_before_a_key_existed_loads_with_the_value_it_used(tmp_path, compose):
    """A config.yaml without env.observation, agent.scaffold.imitate or .lookahead was written when the run saw the
    paper's state, did not imitate and compared one step; today's defaults (channels, 1, 2) must not replace them."""
    cfg = compose("pursuers=12")
    save_run_config(cfg, tmp_path / "config.yaml")
    saved = OmegaConf.load(tmp_path / "config.yaml")
    del saved.env["observation"], saved.agent.scaffold["imitate"], saved.agent.scaffold["lookahead"]
    del saved[VERSION_KEY]  # the files of version 0, before the stamp
    OmegaConf.save(saved, tmp_path / "config.yaml")
    loaded = load_run_config(tmp_path)
    assert (loaded.env.observation, loaded.agent.scaffold.imitate, loaded.agent.scaffold.lookahead) == (
        "state", 0.0, 1)
    loaded.env.observation, loaded.agent.scaffold.imitate, loaded.agent.scaffold.lookahead = "channels", 1.0, 2
    assert loaded == cfg


def test_a_run_config_carries_its_layout_version_and_one_of_a_newer_cep_is_refused(tmp_path, compose):
    save_run_config(compose("pursuers=12"), tmp_path / "config.yaml")
    saved = OmegaConf.load(tmp_path / "config.yaml")
    assert saved[VERSION_KEY] == CONFIG_VERSION == 1
    saved[VERSION_KEY] = CONFIG_VERSION + 1
    OmegaConf.save(saved, tmp_path / "config.yaml")
    with pytest.raises(ConfigError, match=rf"^run folder='{tmp_path}': its config.yaml is of layout "
                                          rf"cep_config_version=2; this cep reads 0 to 1 \(a newer cep wrote it\?\)$"):
        load_run_config(tmp_path)


def test_the_committed_models_of_the_results_load_as_version_0(root):
    for run in sorted((root / "results" / "paper" / "models").iterdir()):
        if (run / "config.yaml").is_file():
            assert VERSION_KEY not in (run / "config.yaml").read_text()  # written before the stamp
            assert load_run_config(run).env.observation == "channels"


@pytest.mark.parametrize("launcher, target", [("slurm", "SlurmLauncher"), ("local_cluster", "LocalLauncher"),
                                              ("joblib", "JoblibLauncher")])
def test_the_launcher_configs_compose(launcher, target, compose_raw):
    cfg = compose_raw(f"hydra/launcher={launcher}", hydra=True)
    assert cfg.hydra.launcher._target_.endswith(target)
    if launcher == "slurm":
        assert cfg.hydra.launcher.cpus_per_task == 1 and cfg.hydra.launcher.timeout_min == 120


def test_one_set_of_defaults_for_the_env_the_learner_and_the_run():
    """gymnasium.make, SR2L built in Python and python -m cep.train agree on every value they share."""
    import gymnasium as gym

    import cep
    from cep.agents.planner import PotentialField
    from cep.agents.sr2l import SR2L
    from stable_baselines3.common.vec_env import DummyVecEnv

    run = TrainRun()
    made, from_run = gym.make(cep.ENV_ID).unwrapped, ConfinementEscapeEnv(**run.env_kwargs())
    shared = ("n_pursuers", "evader_max_speed", "pursuer_speed_range", "pursuer_sensing_range", "evader_sensing_radius",
              "dt", "t_max", "capture_radius", "pursuer_radius", "n_rays", "ray_frame", "observation", "lidar_weight",
              "boundary_weight", "k_s", "max_boundary_distance", "reward_params", "observation_space")
    assert {k: getattr(made, k) for k in shared} == {k: getattr(from_run, k) for k in shared}
    assert made.arena.polygon.equals(from_run.arena.polygon) and made.observation == "channels"
    model = SR2L("MlpPolicy", DummyVecEnv([lambda: gym.make(cep.ENV_ID)]))
    sac = run.agent.sac
    assert {k: getattr(model, k) for k in ("learning_rate", "buffer_size", "batch_size", "gamma", "tau",
                                           "learning_starts", "gradient_steps", "n_steps")} == \
        {k: getattr(sac, k) for k in ("learning_rate", "buffer_size", "batch_size", "gamma", "tau", "learning_starts",
                                      "gradient_steps", "n_steps")}
    assert model.train_freq.frequency == sac.train_freq and model.ent_coef == sac.ent_coef
    assert model.policy.net_arch == sac.net_arch == [256, 256]
    assert model.scaffold == run.agent.scaffold and model.planner == PotentialField() == run.build_planner()


def test_overrides_of_a_finished_runs_config_are_typed_and_checked_as_on_the_command_line():
    from cep.runs.typed_config import with_overrides

    keys = ("train.distil_rounds", "train.distil_lr", "pursuit")
    cfg = with_overrides(TrainRun(), ["train.distil_rounds=2", "train.distil_lr=1e-4", "pursuit=intercept"], keys)
    assert (cfg.train.distil_rounds, cfg.train.distil_lr) == (2, 1e-4) and isinstance(cfg.train.distil_lr, float)
    assert cfg.pursuit == {"_target_": "cep.sim.pursuit.Intercept"}  # a group's key takes its conf/ option's name
    assert cfg.train.episodes == TrainRun().train.episodes  # nothing else changes
    with pytest.raises(ConfigError, match=r"train.distil_rounds=101: must be an integer in \[0, 100\]"):
        with_overrides(TrainRun(), ["train.distil_rounds=101"], keys)
    with pytest.raises(ConfigError, match="overrides='train.episodes=3': must be KEY=VALUE with KEY one of"):
        with_overrides(TrainRun(), ["train.episodes=3"], keys)
