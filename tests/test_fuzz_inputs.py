"""Property test of the rule: every override set is honoured exactly or refused with a ConfigError naming a key.

Random override sets (good and bad values: ints, floats with nan / inf / huge / tiny / negative, strings,
lists, null; unknown and deleted keys) go through Hydra's override parser and composition, the schema
(:func:`cep.runs.typed_config.to_config`) and the env's start-up check, in-process; an accepted set must then
step the env (zero action and the planner's), with finite observations inside the observation space
and finite rewards, and run SR2L's scaffold decision. Any other exception, or a case over its time
bound, fails the test.

Group choices (``arena=``, ``agent=``, ``ratios=``) are composed by Hydra once each and cached; key
overrides are applied by Hydra's own override code on a copy (what ``compose`` does last), so a case
costs milliseconds. :func:`test_the_fast_path_composes_as_hydra_does` checks that shortcut against full
compositions. ``python tests/test_fuzz_inputs.py --examples 5000`` runs the property with fresh random
draws and prints the counts.
"""

from __future__ import annotations

import math
import pickle
import signal
import sys
import time
from collections import Counter
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cep.runs.command_line import hydra_errors
from cep.runs.config import ConfigError
from cep.runs.start_up import start_up_env
from cep.runs.groups import CONF_PACKAGE
from cep.runs.typed_config import register_configs, schema_keys, to_config

#: per case: hypothesis's deadline and a hard alarm (a hang never returns, so no deadline could see it)
DEADLINE_S, ALARM_S = 10.0, 30
EXAMPLES = 1000

# -- values ------------------------------------------------------------------------------------------------------

BAD_NUMBERS = ["-1", "0", "-0.0", "nan", "inf", "-inf", "1e308", "-1e308", "1e-300", "5e-324", "1e12", "1e-9",
               "4294967296", "99999999999999999999", "-99999999999999999999", "0.5", "2.5"]
BAD_OTHER = ["abc", "null", "true", "false", "[]", "[1]", "[nan,0]", "[1,2,3]", "'5'", "{}", "{a:1}", "auto",
             "auto_nan", "auto_-1", "autox", "[[1,2]]", "x y", "[1,", "${foo}", "cuda", "cuda:7", "mps"]


WIDE = st.floats(-15, 15).map(lambda e: 10.0**e) | st.integers(1, 10**15)
WIDE = WIDE.map(repr)


def _float(lo: float, hi: float):
    return st.floats(lo, hi, allow_nan=False).map(lambda x: repr(float(x)))


def _int(lo: int, hi: int):
    return st.integers(lo, hi).map(str)


def _pair(lo: float, hi: float):
    return st.tuples(st.integers(int(lo), int(hi)), st.floats(lo, hi)).map(lambda p: f"[{p[0]},{p[1]!r}]")


GOOD = {
    "pursuers": _int(0, 60) | st.sampled_from(["1000", "200"]),
    "seed": _int(0, 2**32 - 1),
    "speed_ratio": _float(0.2, 10),
    "sensing_ratio": _float(0.2, 10),
    "torch_threads": _int(1, 4),
    "device": st.just("cpu"),
    "env.evader_max_speed": _float(1, 50),
    "env.pursuer_min_speed_fraction": _float(0.01, 1),
    "env.pursuer_sensing_radius": _float(1, 50),
    "env.pursuer_sensing_radius_min": st.just("null") | _float(0, 1),
    "env.dt": _float(0.01, 0.5),
    "env.t_max": _int(1, 1000),
    "env.capture_radius": _float(0.1, 5),
    "env.pursuer_radius": _float(0.5, 3),
    "env.n_rays": _int(1, 400) | st.just("3600"),
    "env.lidar_weight": _float(0, 5),
    "env.boundary_weight": _float(0.1, 5),
    "env.k_s": _float(0.1, 10),
    "env.max_boundary_distance": st.just("null") | _float(10, 500),
    "env.start_center": _pair(-5, 5),
    "env.start_size": _float(1, 30),
    "env.ray_frame": st.sampled_from(["world", "heading"]),
    "env.observation": st.sampled_from(["state", "channels", "motion"]),
    "env.reward_sign": st.sampled_from(["-1", "1", "-1.0"]),
    "env.escape_bonus": _float(0, 10),
    "env.capture_penalty": _float(0, 10),
    "agent.sac.learning_rate": _float(1e-5, 1e-2),
    "agent.sac.buffer_size": _int(256, 1_000_000),
    "agent.sac.batch_size": _int(1, 256),
    "agent.sac.gamma": _float(0, 1),
    "agent.sac.tau": _float(0.001, 1),
    "agent.sac.learning_starts": _int(0, 5000),
    "agent.sac.train_freq": _int(1, 10),
    "agent.sac.gradient_steps": _int(1, 10),
    "agent.sac.ent_coef": st.sampled_from(["auto", "auto_0.1", "0.2", "1", "auto_1"]),
    "agent.sac.net_arch": st.lists(st.integers(1, 256), max_size=4).map(lambda xs: "[" + ",".join(map(str, xs)) + "]"),
    "agent.scaffold.beta": _float(0, 100),
    "agent.scaffold.epsilon": _float(1e-9, 1),
    "agent.scaffold.store_action": st.sampled_from(["actor", "executed", "both"]),
    "agent.scaffold.comparator": st.sampled_from(["estimator", "critic"]),
    "agent.scaffold.fade_steps": st.just("null") | _int(1, 10000),
    "agent.scaffold.fade": st.sampled_from(["hard", "linear", "jump_start"]),
    "planner.k_p": _float(0, 10) | st.sampled_from(["1e300", "1e-300"]),
    "planner.k_b": _float(0, 10),
    "train.episodes": _int(1, 1000),
    "train.checkpoint_every": _int(0, 100),
    "train.n_envs": _int(1, 8),
    "train.progress_bar": st.sampled_from(["true", "false"]),
    "train.eval_every": _int(0, 100),
    "train.eval_episodes": _int(1, 100),
    "train.select_every": _int(0, 100),
    "train.select_episodes": _int(1, 100),
    "train.select_cells": st.sampled_from(["training", "default", "table1", "table1_v1", "all"]),
    "train.select_seed": _int(0, 2**32 - 1),
    "train.distil_rounds": _int(0, 4),
    "train.distil_episodes": _int(1, 1000),
    "train.distil_epochs": _int(1, 50),
    "train.distil_lr": _float(1e-6, 1),
    "train.distil_seed": _int(0, 2**32 - 1),
    "train.distil_loss": st.sampled_from(["mse", "direction", "l1"]),
    "train.distil_corrected_weight": st.sampled_from(["1", "1.0"]),  # any other needs a correcting teacher
    "eval.episodes": _int(1, 2000),
    "eval.seed": _int(0, 2**32 - 3000),
    "eval.batch": _int(1, 128),
    "eval.policy": st.sampled_from(["deployed", "actor"]),
    "arena.width": _float(40, 1000),
    "arena.height": _float(40, 1000),
    "arena.center": _pair(-5, 5),
    "arena.radius": _float(30, 500),
    "arena.resolution": _int(3, 200) | st.just("10000"),
    "arena.n_sides": _int(3, 200),
    "arena.rotation": _float(-7, 7),
    "arena.size": _float(60, 500),
    "arena.notch": _float(1, 40),
    "arena.n_points": _int(3, 20),
    "arena.outer_radius": _float(60, 300),
    "arena.inner_radius": _float(30, 59),
    "arena.vertices": st.sampled_from(["[[-100,-80],[120,-80],[60,90],[-90,100]]", "[[-50,-50],[50,-50],[0,60]]",
                                       "[[0,0],[10,10],[10,0],[0,10]]", "[[-60,-60],[60.5,-60],[60,60],[-60,60]]"]),
}
#: the groups drawn (each combination is composed by Hydra once: ~0.3 s); ratios are drawn as their two keys
GROUPS = {"arena": ["rect200", "circle", "l_shape", "star", "hexagon", "vertices"], "agent": ["iac", "sr2l", "planner"],
          "planner": ["pfm", "pfm_kb1", "straight", "search", "noisy"],
          "pursuit": ["paper", "intercept", "guard", "converge"]}
#: every group compose_fast recognises
ALL_GROUPS = {**GROUPS, "ratios": ["v1_r1", "v1_r2", "v15_r15", "v2_r1", "v2_r2"], "debug": ["smoke"]}
STRANGE = ["+foo=1", "+env.bar=2", "agent.sac.bta=3", "~pursuers", "~env.dt", "+pursuers=5", "arena.path=x.wkt",
           "resume=/nonexistent/run", "arena=null", "agent=null", "arena=nowhere", "pursuers", "=5", "++seed=3"]


@st.composite
def override_sets(draw) -> list[str]:
    """Group choices (each in 1 of 3 draws), 0-5 key overrides (a good value in 5 of 8 draws, any magnitude in 1
    of 8, a bad one in 2 of 8), sometimes a strange override."""
    overrides = []
    for group in sorted(GROUPS):
        if draw(st.integers(0, 2)) == 0:
            overrides.append(f"{group}={draw(st.sampled_from(GROUPS[group]))}")
    for key in draw(st.lists(st.sampled_from(sorted(GOOD)), max_size=5, unique=True)):
        kind = draw(st.integers(0, 7))
        if kind < 5:
            value = draw(GOOD[key])
        elif kind == 5:  # any magnitude, 1e-15 to 1e15, as a float or an integer
            value = draw(WIDE)
        else:
            value = draw(st.sampled_from(BAD_NUMBERS + BAD_OTHER))
        overrides.append(f"{key}={value}")
    if draw(st.integers(0, 9)) == 0:
        overrides.append(draw(st.sampled_from(STRANGE)))
    return overrides


# -- one case -------------------------------------------------------------------------------------------------

_BASES: dict = {}
KEYS = schema_keys() | {"arena", "agent", "ratios", "run folder", "overrides"}


def _base(groups: tuple[str, ...]):
    """Hydra's composition of the group choices (cached, pickled: a copy costs ~1 ms)."""
    groups = tuple(sorted(groups))
    if groups not in _BASES:
        from hydra import compose, initialize_config_module

        register_configs()
        with initialize_config_module(config_module=CONF_PACKAGE, version_base="1.3"):
            _BASES[groups] = pickle.dumps(compose("train", overrides=list(groups)))
    return pickle.loads(_BASES[groups])


def compose_fast(overrides: list[str]):
    """``compose("train", overrides)`` for this test's overrides: the cached groups, then Hydra's own code for
    the key overrides; every error as ConfigError."""
    from hydra._internal.config_loader_impl import ConfigLoaderImpl
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from omegaconf import OmegaConf

    groups = tuple(o for o in overrides if o.partition("=")[0] in ALL_GROUPS)
    keys = [o for o in overrides if o not in groups]
    with hydra_errors(overrides):
        cfg = _base(groups)
        OmegaConf.set_struct(cfg, True)
        ConfigLoaderImpl._apply_overrides_to_config(OverridesParser.create().parse_overrides(keys), cfg)
    return cfg


@contextmanager
def alarm(seconds: int):
    def fail(signum, frame):
        raise TimeoutError(f"a case ran over {seconds} s")

    previous = signal.signal(signal.SIGALRM, fail)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def play_first_steps(cfg, env) -> None:
    """An accepted config is honoured: the env steps with a zero action and with the planner's, observations
    finite and inside the space, rewards finite; SR2L's scaffold decides on the same state."""
    from cep.agents.sr2l import scaffold_step

    planner = cfg.build_planner()
    obs, _ = env.reset(seed=cfg.seed)
    for action in (np.zeros(2, dtype=np.float32), planner.action(env.sensed)):
        assert np.all(np.isfinite(action)), action
        if cfg.agent.name == "sr2l" and cfg.agent.scaffold.comparator == "estimator":  # the critic needs a model
            choice = scaffold_step([env], action[None, :], planner, cfg.agent.scaffold)
            assert np.all(np.isfinite(choice.executed)) and np.all(np.isfinite(choice.r_r))
        obs, reward, terminated, truncated, _ = env.step(action)
        assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs), obs
        assert math.isfinite(reward) and np.isfinite(np.float32(reward)), reward  # SB3 stores float32
        if terminated or truncated:
            obs, _ = env.reset(seed=cfg.seed + 1)


def outcome(overrides: list[str]) -> str:
    """``honoured`` or ``refused``; anything else raises."""
    with alarm(ALARM_S):
        try:
            cfg = to_config(compose_fast(overrides))
            _, env = start_up_env(cfg)
        except ConfigError as err:  # named by a key of the schema, or by the (unknown) key the override gave
            given_keys = {o.partition("=")[0].lstrip("+~") for o in overrides}
            assert err.name in KEYS | given_keys, f"{err} names no config key"
            assert "\n" not in str(err), f"{err!r} is not one line"
            return "refused"
        play_first_steps(cfg, env)
        return "honoured"


COUNTS: Counter = Counter()


@settings(max_examples=EXAMPLES, deadline=DEADLINE_S * 1000, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(override_sets())
def _property(overrides):
    COUNTS[outcome(overrides)] += 1


@pytest.mark.slow  # ~30 s: the full suite's; the quick tier keeps the fast-path property below
def test_every_override_set_is_honoured_or_refused_by_key(capsys):
    """At least 1000 random override sets; each honoured or refused with a ConfigError, none other."""
    COUNTS.clear()
    start = time.perf_counter()
    _property()
    runs = sum(COUNTS.values())
    with capsys.disabled():
        print(f"\nfuzz: {runs} override sets, {COUNTS['refused']} refused, {COUNTS['honoured']} honoured, "
              f"0 other ({time.perf_counter() - start:.0f} s)")
    assert runs >= EXAMPLES
    assert COUNTS["refused"] >= runs // 10 and COUNTS["honoured"] >= runs // 10, COUNTS


@settings(max_examples=40, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(override_sets())
def test_the_fast_path_composes_as_hydra_does(compose_raw, overrides):
    """The cached shortcut gives what Hydra's full composition gives: the same config, or a refusal of the
    same key."""
    def typed(compose):
        try:
            return to_config(compose())
        except ConfigError as err:
            return ("refused", err.name)

    def full():
        with hydra_errors(overrides):
            return compose_raw(*overrides)

    assert typed(lambda: compose_fast(overrides)) == typed(full)


@settings(max_examples=30, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(st.sampled_from([k for k in GOOD if k.startswith("agent.sac.")] + ["env.n_rays"]),
                       st.none(), max_size=4).flatmap(
    lambda keys: st.tuples(*[st.one_of(GOOD[k], st.sampled_from(BAD_NUMBERS)).map(lambda v, k=k: f"{k}={v}")
                             for k in keys])))
def test_an_accepted_sac_config_builds_in_stable_baselines3(overrides):
    """SB3's own assertions (train_freq, ent_coef, buffer and batch sizes, nets) never fire on an accepted config."""
    from cep.runs.train import build_model, make_vec_env

    try:
        cfg = to_config(compose_fast(["debug=smoke", *overrides]))
        kwargs, _ = start_up_env(cfg)
    except ConfigError:
        return
    with alarm(ALARM_S):
        model = build_model(cfg, make_vec_env(cfg, kwargs))
    sac = cfg.agent.sac
    assert model.replay_buffer.buffer_size == max(sac.buffer_size // cfg.train.n_envs, 1)
    assert (model.batch_size, model.gradient_steps, model.train_freq.frequency) == (
        sac.batch_size, sac.gradient_steps, sac.train_freq)



def main(argv: list[str]) -> None:
    """``python tests/test_fuzz_inputs.py [--examples N]``: fresh random draws, and the counts."""
    import argparse

    from hypothesis import seed

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", type=int, default=EXAMPLES)
    parser.add_argument("--seed", type=int, default=int(time.time()))
    args = parser.parse_args(argv)
    prop = settings(max_examples=args.examples, deadline=DEADLINE_S * 1000, derandomize=False, database=None,
                    suppress_health_check=list(HealthCheck))(seed(args.seed)(given(override_sets())(
                        lambda overrides: COUNTS.update([outcome(overrides)]))))
    start = time.perf_counter()
    prop()
    runs = sum(COUNTS.values())
    print(f"fuzz (seed {args.seed}): {runs} override sets, {COUNTS['refused']} refused, {COUNTS['honoured']} "
          f"honoured, 0 other ({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).parent))
    main(sys.argv[1:])
