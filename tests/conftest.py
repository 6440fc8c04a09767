"""Shared fixtures: the registered env, exact pursuer set-ups, composed run configs, the repository paths."""

from pathlib import Path

import gymnasium as gym
import pytest

import cep

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session", autouse=True)
def temporary_files_inside_pytests_own_folder(tmp_path_factory):
    """SB3 makes an (empty) SB3-<time> folder in the temporary directory for every model that learns without a
    log folder; keep them in pytest's own, pruned, folder instead of the machine's /tmp."""
    import tempfile

    before = tempfile.tempdir
    tempfile.tempdir = str(tmp_path_factory.mktemp("tempfile"))
    yield
    tempfile.tempdir = before


@pytest.fixture(scope="session")
def root() -> Path:
    """The repository root (commands run from there)."""
    return ROOT


@pytest.fixture(scope="session")
def study(root):
    """A script of scripts/studies/ as a module, loaded from its file (the studies import only cep); registered in
    sys.modules, so that its functions pickle into the study's worker processes."""
    import importlib.util
    import sys

    def load(name: str):
        spec = importlib.util.spec_from_file_location(f"study_{name}", root / "scripts" / "studies" / f"{name}.py")
        module = sys.modules[spec.name] = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module

    return load


@pytest.fixture
def make_env():
    """``make_env(**kwargs)``: the registered env (with its wrappers); ``.unwrapped`` reaches the simulator."""
    return lambda **kwargs: gym.make(cep.ENV_ID, **kwargs)


@pytest.fixture
def still_pursuer():
    """``still_pursuer(x, y, heading=0, speed=0, sensing_radius=0)``: a pursuer reset option; radius 0 never chases."""
    def pursuer(x, y, heading=0.0, speed=0.0, sensing_radius=0.0):
        return {"position": [x, y], "heading": heading, "speed": speed, "sensing_radius": sensing_radius}
    return pursuer


@pytest.fixture(scope="session")
def compose_raw():
    """``compose_raw(*overrides, entry="train")``: the Hydra-composed (untyped) config of an entry point, from the
    package ``cep.conf`` as the commands compose it."""
    from hydra import compose, initialize_config_module

    from cep.runs.groups import CONF_PACKAGE
    from cep.runs.typed_config import register_configs

    register_configs()

    def composed(*overrides, entry="train", hydra=False):
        with initialize_config_module(config_module=CONF_PACKAGE, version_base="1.3"):
            return compose(entry, overrides=list(overrides), return_hydra_config=hydra)
    return composed


@pytest.fixture(scope="session")
def compose(compose_raw):
    """``compose(*overrides, entry="train")``: the typed, checked run config (TrainRun or EvaluateRun)."""
    from cep.runs.typed_config import to_config

    return lambda *overrides, entry="train": to_config(compose_raw(*overrides, entry=entry))


@pytest.fixture(scope="session")
def smoke(compose):
    """``smoke(*overrides)``: the typed config of a ``debug=smoke`` training run."""
    return lambda *overrides: compose("debug=smoke", *overrides)


@pytest.fixture(scope="session")
def run_folder():
    """``run_folder(cfg, folder)``: ``folder`` made a run folder of ``cfg`` (its config.yaml and an untrained
    model.zip),
    enough for the commands to load and play it; returns the folder."""
    from cep.runs.run_files import save_run_config
    from cep.runs.train import build_model, make_vec_env

    def make(cfg, folder):
        folder.mkdir(parents=True)
        save_run_config(cfg, folder / "config.yaml")
        build_model(cfg, make_vec_env(cfg, cfg.env_kwargs())).save(folder / "model.zip")
        return folder
    return make


@pytest.fixture
def fixed_actor():
    """``fixed_actor(action)``: an SR2L model class whose deterministic actor always says ``action``."""
    import numpy as np

    from cep.agents.sr2l import SR2L

    def make_class(action):
        class FixedActor(SR2L):
            actor_action = np.asarray(action, dtype=np.float32)

            def predict(self, observation, state=None, episode_start=None, deterministic=False):
                return np.tile(self.actor_action, (len(observation), 1)), None
        return FixedActor
    return make_class
