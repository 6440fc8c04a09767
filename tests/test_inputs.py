"""Every case of the new-user input report: each value honoured exactly or refused at start-up by its key.

In-process through the same code as the command line: ``cep.runs.train.check_command`` composes and
checks a command as ``python -m cep.train`` does before Hydra starts (``cep.runs.evaluate``'s likewise);
a handful of subprocesses (slow) check the exit status, the one line on stderr and that nothing was
written.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time

import numpy as np
import pytest
from shapely.geometry import Polygon

from cep.runs import evaluate, train
from cep.runs.config import ConfigError
from cep.runs.start_up import check_environment
from cep.sim.checks import ParameterError
from cep.sim.env import ConfinementEscapeEnv

#: the override -> the key its refusal must name (the issue's cases, exactly as reported)
REFUSED = [
    # hangs
    ("speed_ratio=1e-9", "speed_ratio"),
    ("speed_ratio=1e-300", "speed_ratio"),
    ("env.dt=1e6", "env.dt"),
    ("env.evader_max_speed=1e12", "env.evader_max_speed"),
    ("pursuers=100000", "pursuers"),
    ("arena=circle arena.resolution=10000000", "arena.resolution"),
    # tracebacks
    ("seed=-1", "seed"),
    ("seed=4294967296", "seed"),
    ("eval.seed=-1", "eval.seed"),
    ("device=foo", "device"),
    ("agent.sac.train_freq=0", "agent.sac.train_freq"),
    ("agent.sac.train_freq=-1", "agent.sac.train_freq"),
    ("agent.sac.ent_coef=auto_nan", "agent.sac.ent_coef"),
    ("agent.sac.ent_coef=auto_-1", "agent.sac.ent_coef"),
    ("pursuers=1000000000", "pursuers"),
    ("env.n_rays=100000000", "env.n_rays"),
    ("agent.sac.buffer_size=1000000000000", "agent.sac.buffer_size"),
    ("agent.sac.batch_size=1000000000", "agent.sac.batch_size"),
    ("agent.sac.net_arch=[100000,100000]", "agent.sac.net_arch"),
    ("arena=null", "arena"),
    ("arena.center=[nan,0]", "arena.center"),
    # accepted bad values
    ("+foo=1", "foo"),
    ("+env.bar=2", "env.bar"),
    ("agent.sac.gradient_steps=0", "agent.sac.gradient_steps"),
    ("agent.sac.gradient_steps=-5", "agent.sac.gradient_steps"),
    ("agent.sac.ent_coef=autox", "agent.sac.ent_coef"),
    # messages that misled or named the wrong thing
    ("arena.center=[0]", "arena.center"),
    ("arena=circle arena.resolution=2", "arena.resolution"),
    # more of the same families
    ("eval.seed=4294967295", "eval.seed"),  # the bank seed + k runs past 2^32 - 1
    ("pursuers=abc", "pursuers"),
    ("arena=octagon", "arena"),
    ("agent.scaffold.bta=3", "agent.scaffold.bta"),
    ("~pursuers", "pursuers"),
    ("arena.center=5", "arena.center"),
    ("train.progress_bar=2", "train.progress_bar"),
    ("agent.sac.learning_rate=nan", "agent.sac.learning_rate"),
    ("agent=planner agent.sac.gamma=0.5", "agent.sac.gamma"),  # the planner trains nothing: it would be ignored
    ("agent.sac.net_arch=[]" + " agent.sac.batch_size=0", "agent.sac.batch_size"),
    ("seed=0,1", "seed"),  # a sweep without -m
]


def check(entry: str):
    return {"train": train.check_command, "evaluate": evaluate.check_command}[entry]


def _refusal(command: str, entry: str = "train") -> ConfigError:
    with pytest.raises(ConfigError) as err:
        check(entry)(command.split() + (["debug=smoke"] if entry == "train" else []))
    return err.value


def _given(command: str, key: str):
    """The value ``command`` gives ``key``, as Hydra parses it (None for a deletion or a sweep)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    for override in OverridesParser.create().parse_overrides(command.split()):
        if override.key_or_group == key and not override.is_delete() and not override.is_sweep_override():
            value = override.value()
            return "null" if value is None else value
    return None


def _same(a, b) -> bool:
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return float(a) == float(b) or (np.isnan(a) and np.isnan(b))
    return str(a) == str(b)


@pytest.mark.parametrize("command, key", REFUSED)
def test_each_reported_value_is_refused_by_its_key_in_one_line(command, key):
    start = time.perf_counter()
    err = _refusal(command)
    assert err.name == key, str(err)
    assert str(err).startswith(f"{key}=") and "\n" not in str(err)
    given = _given(command, key)
    assert given is None or _same(err.value, given), (err.value, given)  # the value as given, not another
    assert time.perf_counter() - start < 30  # refused at start-up: no hang, nothing large allocated


def test_the_refusals_say_the_allowed_range():
    assert "must be an integer in [0, 4294967295]" in str(_refusal("seed=4294967296"))
    assert "must be >= 0.046875" in str(_refusal("speed_ratio=1e-9"))  # 15 m/s * 0.1 s / 32 m (64 half radii)
    assert "must be <= 3.2 s" in str(_refusal("env.dt=1e6"))  # 32 m at Vp_max = 10 m/s
    assert "half this machine's memory" in str(_refusal("agent.sac.buffer_size=1000000000000"))
    assert "[1, 4096], at most 8 layers" in str(_refusal("agent.sac.net_arch=[100000,100000]"))
    assert "must be one of circle, file, hexagon, l_shape, rect200, star, vertices" in str(_refusal("arena=null"))
    assert "must be two finite numbers [x, y]" in str(_refusal("arena.center=[0]"))
    assert "unknown key" in str(_refusal("+foo=1")) and "unknown key" in str(_refusal("+env.bar=2"))
    assert "in [3, 10000]" in str(_refusal("arena=circle arena.resolution=10000000"))
    assert "agent=planner trains nothing" in str(_refusal("agent=planner agent.sac.gamma=0.5"))


def test_the_replay_buffer_bound_follows_the_observation_size():
    # a transition holds obs and next obs: (2 * 72 + 5) * 4 bytes, or (2 * 145 + 5) * 4 with env.observation=channels
    def bound(command):
        return int(re.search(r"in \[1, (\d+)\]", str(_refusal(command))).group(1))

    big = "agent.sac.buffer_size=1000000000000 agent.scaffold.imitate="
    state, channels = bound(big + "0 env.observation=state"), bound(big + "0")
    assert abs(state * 149 - channels * 295) <= 295
    motion = bound(big + "0 env.observation=motion")  # (2 * 217 + 5) * 4 bytes
    assert abs(motion * 439 - channels * 295) <= 439
    # SR2L's memory of take-overs to imitate (the default) counts as half a buffer more
    assert abs(bound(big + "1") * 1.5 - channels) <= 2


def test_the_env_itself_refuses_what_would_hang_or_fill_the_memory_before_building_anything():
    start = time.perf_counter()
    with pytest.raises(ParameterError, match=r"n_pursuers=1000000: must be an integer in \[0, 1000\]"):
        ConfinementEscapeEnv(n_pursuers=1_000_000)
    with pytest.raises(ParameterError, match="n_rays"):
        ConfinementEscapeEnv(n_rays=100_000_000)
    with pytest.raises(ParameterError, match="pursuer_max_speed"):
        ConfinementEscapeEnv(pursuer_max_speed=1e12)
    env = ConfinementEscapeEnv()
    with pytest.raises(ParameterError, match=r"pursuers\[0\].speed"):  # a reset option bounded like the config
        env.reset(seed=0, options={"pursuers": [{"position": [50, 50], "speed": 1e12}]})
    assert time.perf_counter() - start < 10


def test_device_cuda_is_refused_where_torch_has_no_cuda(monkeypatch):
    import torch

    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    err = _refusal("device=cuda")
    assert err.name == "device" and "CUDA is not available" in str(err)
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    monkeypatch.setattr(torch.cuda, "device_count", lambda: 1)
    assert "cuda:0 to cuda:0" in str(_refusal("device=cuda:1"))


@pytest.mark.parametrize("value", ["[[-100,-80],[120,-80],[60,90],[-90,100]]",
                                   "[[-100,-80],[120.5,-80],[60,90],[-90,100]]"])
def test_an_integer_vertex_list_is_honoured(value, compose):
    """The README's example: integers wherever floats are, the polygon checks still run."""
    train.check_command(["arena=vertices", f"arena.vertices={value}", "debug=smoke"])
    cfg = compose("arena=vertices", f"arena.vertices={value}")
    assert cfg.arena.vertices[0] == [-100.0, -80.0] and all(isinstance(c, float) for v in cfg.arena.vertices for c in v)
    env = ConfinementEscapeEnv(**check_environment(cfg))
    assert env.arena.polygon.area > 0


def test_an_integer_vertex_list_still_meets_the_polygon_checks(compose):
    err = _refusal("arena=vertices arena.vertices=[[0,0],[100,100],[100,0],[0,100]]")
    assert err.name == "arena.vertices" and "Self-intersection" in str(err)
    assert _refusal("arena=vertices arena.vertices=[[0,0],[1,'a'],[2,2]]").name == "arena.vertices"


def test_integers_are_accepted_wherever_floats_are(compose):
    cfg = compose("speed_ratio=2", "env.dt=1", "env.start_center=[1,2]", "arena.width=150", "arena.center=[0,1]",
                  "agent.scaffold.beta=5", "planner.k_p=3")
    assert (cfg.speed_ratio, cfg.env.dt, cfg.env.start_center, cfg.arena.width) == (2.0, 1.0, [1.0, 2.0], 150.0)
    check_environment(cfg)


def test_arena_files_are_refused_by_path_with_the_file_named(tmp_path):
    binary = tmp_path / "arena.wkt"
    binary.write_bytes(bytes(range(256)))
    err = _refusal(f"arena=file arena.path={binary}")
    assert err.name == "arena.path" and str(binary) in str(err) and "not a text file" in str(err)
    err = _refusal(f"arena=file arena.path={tmp_path}")
    assert err.name == "arena.path" and "is a folder" in str(err)
    listed = tmp_path / "arena.geojson"
    listed.write_text(json.dumps([[0, 0], [1, 0], [0, 1]]))
    err = _refusal(f"arena=file arena.path={listed}")
    assert err.name == "arena.path" and "JSON list" in str(err)
    holed = tmp_path / "holed.wkt"
    holed.write_text(Polygon([(-90, -90), (90, -90), (90, 90), (-90, 90)], [[(30, 30), (60, 30), (60, 60)]]).wkt)
    err = _refusal(f"arena=file arena.path={holed}")
    assert err.name == "arena.path" and "hole" in str(err)
    missing = tmp_path / "missing.wkt"
    assert "not found" in str(_refusal(f"arena=file arena.path={missing}"))


def test_a_shapely_polygon_with_a_hole_is_refused_not_filled():
    holed = Polygon([(-90, -90), (90, -90), (90, 90), (-90, 90)], [[(30, 30), (60, 30), (60, 60)]])
    with pytest.raises(ValueError, match="1 hole"):
        ConfinementEscapeEnv(arena=holed)


@pytest.mark.parametrize("command, key", [
    ("env.pursuer_sensing_radius_min=20", "env.pursuer_sensing_radius_min"),
    ("env.lidar_weight=0 env.boundary_weight=0", "env.boundary_weight"),
    ("env.start_center=[nan,0]", "env.start_center"),
    ("env.start_center=[1]", "env.start_center"),
    ("env.max_boundary_distance=-1", "env.max_boundary_distance"),
    ("env.capture_radius=0", "env.capture_radius"),
    ("env.ray_frame=sideways", "env.ray_frame"),
    ("env.observation=summed", "env.observation"),
    ("env.reward_sign=0", "env.reward_sign"),
    ("env.start_size=0", "env.start_size"),
    ("sensing_ratio=1e308", "sensing_ratio"),
    ("env.pursuer_sensing_radius=1e308 sensing_ratio=2", "sensing_ratio"),  # R_e = R_p * R' overflows
    ("env.pursuer_radius=1e-9", "env.pursuer_radius"),
    ("env.pursuer_radius=5e-324 planner.k_b=0.0", "env.pursuer_radius"),  # found by the fuzz: 0.5 * r == 0
    ("env.k_s=1e300", "env.k_s"),
    ("env.escape_bonus=1e300", "env.escape_bonus"),
    ("arena.width=-5", "arena.width"),
    ("arena=star arena.inner_radius=200", "arena.inner_radius"),
    ("arena=l_shape arena.notch=300", "arena.notch"),
    ("arena=hexagon arena.rotation=nan", "arena.rotation"),
    ("env.start_size=199", "arena"),  # no room for pursuers: said in words, named by the arena
    ("arena.width=1e308", "arena"),  # beyond cep.sim.arena.MAX_EXTENT
    ("arena=vertices arena.vertices=[[0,0],[1e6,0],[0,1e6]]", "arena.vertices"),
    ("env.evader_max_speed=1e300 speed_ratio=1e300", "env.evader_max_speed"),  # a 1e299 m step: float32 rewards
])
def test_the_start_up_env_check_names_the_config_key_not_the_env_keyword(command, key):
    assert _refusal(command).name == key


def test_evaluating_a_model_refuses_env_and_agent_values_that_would_be_ignored(tmp_path, smoke, run_folder):
    run = run_folder(smoke("env.n_rays=36"), tmp_path / "run")
    evaluate.check_command([f"model={run}", "pursuers=10", "arena=star"])  # the game's setting is the command's
    for override, key in [("env.n_rays=36", "env.n_rays"), ("env.n_rays=72", "env.n_rays"),
                          ("agent.scaffold.beta=50", "agent.scaffold.beta"),
                          ("planner.k_b=2", "planner.k_b"), ("agent.sac.gamma=0.5", "agent.sac.gamma"),
                          ("seed=3", "seed"), ("debug=smoke", "debug")]:
        err = _refusal(f"model={run} {override}", entry="evaluate")
        assert err.name == key, str(err)
    assert "comes from the run's own config (env.n_rays=36 there)" in str(_refusal(f"model={run} env.n_rays=72",
                                                                                    entry="evaluate"))
    assert _refusal(f"model={run / 'model.zip'} agent=iac", entry="evaluate").name == "agent"
    damaged = tmp_path / "damaged" / "model.zip"
    damaged.parent.mkdir()
    damaged.write_bytes(b"PK not a zip")
    assert "not a readable SB3 model" in str(_refusal(f"model={damaged}", entry="evaluate"))


def test_a_multirun_is_checked_job_by_job_before_any_starts():
    train.check_command(["seed=0,1", "debug=smoke"], multirun=True)
    err = _refusal_multi(["pursuers=10,100000", "debug=smoke"])
    assert err.name == "pursuers" and err.value == 100000
    err = _refusal_multi(["sweep=table1", "agent=planner", "eval.seed=4294967000"], entry="evaluate")
    assert err.name == "eval.seed"


def _refusal_multi(overrides, entry="train") -> ConfigError:
    with pytest.raises(ConfigError) as err:
        check(entry)(overrides, multirun=True)
    return err.value


def test_the_progress_bar_writes_the_step_count_in_full(tmp_path, smoke):
    from cep.runs.callbacks import EpisodeLogger
    from cep.runs.train import build_model, make_vec_env

    cfg = smoke("train.progress_bar=true")
    model = build_model(cfg, make_vec_env(cfg, cfg.env_kwargs()), tmp_path)
    logger = EpisodeLogger(cfg, tmp_path, [], [], cfg.env_kwargs(), 0.0, checkpoint=lambda m: None)
    logger.init_callback(model)
    logger._on_training_start()
    logger.num_timesteps = 12_345
    logger.end_episode({"episode": {"r": -3.0, "l": 30}, "is_success": True, "captured": False, "timed_out": False})
    assert "steps=12,345" in logger.bar.postfix and "e+" not in logger.bar.postfix
    logger._on_training_end()


def test_the_training_curve_labels_the_take_over_line_per_episode(tmp_path, monkeypatch):
    from cep.runs import curve

    seen = []
    monkeypatch.setattr(curve, "save_figure", lambda fig, path: seen.append(fig) or path)
    rows = [{"episode": k, "reward_per_step": -0.1, "escaped": True, "captured": False, "timed_out": False,
             "takeover_rate": 0.5} for k in range(1, 30)]
    curve.training_curve(rows, tmp_path / "c.png", "SR2L")
    labels = [t.get_text() for t in seen[0].axes[1].get_legend().get_texts()]
    assert "planner take-over (per episode)" in labels and "escape (last 20)" in labels


# -- the command line: exit status 2, one line on stderr, nothing written ----------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("args, key", [
    (["seed=-1"], "seed"),
    (["arena=null"], "arena"),
    (["+foo=1"], "foo"),
    (["speed_ratio=1e-9"], "speed_ratio"),
    (["agent.sac.buffer_size=1000000000000"], "agent.sac.buffer_size"),
])
def test_the_command_line_refuses_with_one_line_and_exit_status_2(tmp_path, args, key):
    proc = subprocess.run([sys.executable, "-m", "cep.train", *args, "debug=smoke"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert proc.stderr.startswith(f"cep: config error: {key}=") and proc.stderr.count("\n") == 1, proc.stderr
    assert proc.stdout == "" and list(tmp_path.iterdir()) == []  # refused before Hydra made a run folder


@pytest.mark.slow
def test_evaluating_a_model_with_an_env_value_exits_2_with_one_line(tmp_path, smoke, run_folder):
    run = run_folder(smoke("env.n_rays=36"), tmp_path / "run")
    elsewhere = tmp_path / "cwd"
    elsewhere.mkdir()
    proc = subprocess.run([sys.executable, "-m", "cep.evaluate", f"model={run}", "env.n_rays=36"], cwd=elsewhere,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr[-2000:]
    assert proc.stderr.startswith("cep: config error: env.n_rays=36: with model=, env.* comes from the run's own")
    assert list(elsewhere.iterdir()) == []


@pytest.mark.slow
@pytest.mark.parametrize("entry, words", [
    ("cep.train", ["agent: iac, planner, sr2l", "pursuers=30", "resume=<run folder>",
                   "python -m cep.train debug=smoke"]),
    ("cep.evaluate", ["ratios: v15_r15", "model=<run folder or model.zip>", "eval.seed=1000000",
                      "python -m cep.evaluate agent=planner"]),
])
def test_help_lists_the_groups_the_main_keys_and_examples(tmp_path, entry, words):
    proc = subprocess.run([sys.executable, "-m", entry, "--help"], cwd=tmp_path, capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    for word in words:
        assert word in proc.stdout, word
    assert proc.stdout.count("python -m ") >= 4 and "powered by Hydra" not in proc.stdout


def test_an_impossible_bound_never_passes_the_schema():
    """The limits hold at their edges: the largest allowed value passes, one more is refused."""
    from cep.runs.config import EvalConfig
    from cep.runs.limits import SEED_MAX

    EvalConfig(seed=SEED_MAX - 199, episodes=200).check()
    with pytest.raises(ParameterError, match="eval.seed"):
        EvalConfig(seed=SEED_MAX - 198, episodes=200).check()
    assert np.iinfo(np.uint32).max == SEED_MAX
