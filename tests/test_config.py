import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf
from omegaconf.errors import ConfigAttributeError, ConfigKeyError, ValidationError

from cep.config import Config, ConfigError, register_configs, to_config

ROOT = Path(__file__).resolve().parents[1]
CONF = ROOT / "conf"
register_configs()


def composed(*overrides):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose("config", overrides=list(overrides))


def options(group):
    return sorted(p.stem for p in (CONF / group).glob("*.yaml"))


@pytest.mark.parametrize("arena", [a for a in options("arena") if a != "file"])
def test_every_arena_composes_and_builds(arena):
    cfg = to_config(composed(f"arena={arena}"))
    from cep.env import ConfinementEscapeEnv

    env = ConfinementEscapeEnv(**cfg.env_kwargs())
    assert env.arena.polygon.area > 0


def test_the_file_arena_needs_a_path_and_reads_it(tmp_path):
    with pytest.raises(Exception, match="path"):
        to_config(composed("arena=file"))
    wkt = tmp_path / "square.wkt"
    wkt.write_text("POLYGON ((-80 -80, 80 -80, 80 80, -80 80, -80 -80))")
    cfg = to_config(composed("arena=file", f"arena.path={wkt}"))
    assert cfg.env_kwargs()["arena"] == {"kind": "file", "path": str(wkt)}


@pytest.mark.parametrize("group", ["agent", "ratios", "experiment", "debug"])
def test_every_option_of_every_group_composes(group):
    assert options(group), f"conf/{group} is empty"
    for name in options(group):
        cfg = to_config(composed(f"{group}={name}"))
        assert isinstance(cfg, Config)


def test_defaults_are_the_papers_environment():
    cfg = to_config(composed())
    kw = cfg.env_kwargs()
    assert cfg.agent.name == "sr2l" and cfg.pursuers == 30 and cfg.torch_threads == 1
    assert (kw["evader_max_speed"], kw["pursuer_min_speed"], kw["pursuer_max_speed"]) == (15.0, 5.0, 10.0)
    assert (kw["evader_sensing_radius"], kw["pursuer_sensing_radius"]) == (15.0, 10.0)
    assert (kw["dt"], kw["t_max"], kw["n_rays"], kw["capture_radius"]) == (0.1, 300, 72, 1.0)


@pytest.mark.parametrize("v, r, vp_max, re", [(1, 1, 15.0, 10.0), (2, 2, 7.5, 20.0), (1.5, 1.5, 10.0, 15.0)])
def test_ratios_map_to_pursuer_speeds_and_the_evader_sensor(v, r, vp_max, re):
    kw = to_config(composed(f"speed_ratio={v}", f"sensing_ratio={r}")).env_kwargs()
    assert kw["pursuer_max_speed"] == pytest.approx(vp_max) and kw["pursuer_min_speed"] == pytest.approx(vp_max / 2)
    assert kw["evader_sensing_radius"] == pytest.approx(re) and kw["evader_max_speed"] == 15.0


@pytest.mark.parametrize("override, message", [
    ("pursuers=-3", "pursuers=-3"),
    ("agent.scaffold.beta=150", "agent.scaffold.beta=150.0"),
    ("agent.scaffold.beta=-1", "agent.scaffold.beta=-1.0"),
    ("env.pursuer_min_speed_fraction=1.5", "Vp_min <= Vp_max"),
    ("speed_ratio=0", "speed_ratio=0.0"),
    ("agent.scaffold.comparator=oracle", "comparator"),
    ("agent.name=ppo", "agent.name='ppo'"),
    ("train.episodes=0", "train.episodes=0"),
    ("agent.sac.gamma=1.5", "agent.sac.gamma=1.5"),
    ("agent.sac.ent_coef=lots", "ent_coef"),
    ("agent.scaffold.planner_reward=actual", "needs agent.scaffold.store_action=executed"),
    ("env.start_size=0", "env.start_size=0.0"),
])
def test_impossible_values_name_the_key_and_value(override, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        to_config(composed(override))


def test_unknown_keys_and_wrong_types_fail_at_composition():
    with pytest.raises(ConfigCompositionException) as err:
        composed("agent.scaffold.bta=3")
    assert isinstance(err.value.__cause__, ConfigAttributeError) and "bta" in str(err.value.__cause__)
    with pytest.raises(ConfigCompositionException) as err:
        composed("pursuers=abc")
    assert isinstance(err.value.__cause__, ValidationError) and "pursuers" in str(err.value.__cause__)


@pytest.mark.parametrize("override, message", [
    ("pursuers=-3", "pursuers=-3"),
    ("agent.scaffold.bta=3", "bta"),
    ("pursuers=many", "pursuers"),
    ("arena.width=-5", "width must be a positive"),
])
def test_the_command_line_fails_fast_with_the_key_named(tmp_path, override, message):
    proc = subprocess.run([sys.executable, "-m", "cep.train", override, f"hydra.run.dir={tmp_path}"],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    assert message in proc.stderr + proc.stdout
    assert not (tmp_path / "model.zip").exists()


def test_structured_schema_refuses_a_key_that_yaml_could_add():
    base = OmegaConf.structured(Config)
    with pytest.raises(ConfigKeyError):
        OmegaConf.merge(base, {"trian": {"episodes": 3}})


@pytest.mark.parametrize("launcher, target", [("slurm", "SlurmLauncher"), ("local_cluster", "LocalLauncher"),
                                              ("joblib", "JoblibLauncher")])
def test_the_launcher_configs_compose(launcher, target):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose("config", overrides=[f"hydra/launcher={launcher}"], return_hydra_config=True)
    assert cfg.hydra.launcher._target_.endswith(target)
    if launcher == "slurm":
        assert cfg.hydra.launcher.cpus_per_task == 1 and cfg.hydra.launcher.timeout_min == 120
