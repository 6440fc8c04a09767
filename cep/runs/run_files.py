"""A run folder's ``config.yaml``: written with the version of its layout, read back through one migration per
older version, so that a run of any cep version loads as the run it was (its observation, its scaffold), never with
the current defaults in place of its own.

Version 0 is every file written before the stamp (cep <= 0.3): they are told apart by the keys they lack. A change of
the layout from now on raises :data:`CONFIG_VERSION` and adds the migration from the version before.
"""

from __future__ import annotations

import copy
import functools
from pathlib import Path

from cep.sim.files import file_version
from cep.runs.config import Config, ConfigError, TrainRun
from cep.runs.groups import default_planner
from cep.runs.typed_config import to_config

#: the layout of the config.yaml this cep writes
CONFIG_VERSION = 1
#: the file's top-level key that holds it (outside the schema: a command line cannot set it)
VERSION_KEY = "cep_config_version"

#: keys a version-0 config.yaml may lack because it was written before they existed, with the value such a run used
#: (the defaults now differ: without this an older run would load with another observation or scaffold)
KEYS_BEFORE_THEY_EXISTED = {"env.observation": "state", "agent.scaffold.imitate": 0.0, "agent.scaffold.lookahead": 1,
                            "eval.bank": "tuning"}


def save_run_config(cfg: Config, path: str | Path) -> None:
    """The resolved, typed config of a run, stamped with :data:`CONFIG_VERSION`: what ``resume=`` and
    ``cep.evaluate model=`` read back."""
    from omegaconf import OmegaConf

    stamped = OmegaConf.merge({VERSION_KEY: CONFIG_VERSION}, OmegaConf.structured(cfg))
    Path(path).write_text(OmegaConf.to_yaml(stamped))


def load_run_config(run_dir: str | Path) -> TrainRun:
    """The typed config a run folder was made with (its ``config.yaml``, migrated to the current layout), checked again.

    Read once per process and file version (a sweep's every cell asks for its model's run): a copy each call."""
    path = Path(run_dir) / "config.yaml"
    if not path.is_file():
        raise ConfigError("run folder", str(run_dir), "no config.yaml there; not a cep run folder")
    return copy.deepcopy(_read_run_config(str(run_dir), *file_version(path)))


def _from_version_0(raw) -> None:
    """Files before the stamp: the planner before it was a config group (agent.planner.k_p / k_b, agent=pfm) in the
    current keys, and each key the file lacks at the value such a run used."""
    from omegaconf import OmegaConf

    agent = raw.get("agent")
    if not OmegaConf.is_dict(agent):
        return
    if "planner" in agent and "planner" not in raw:
        raw["planner"] = {"_target_": default_planner()["_target_"], **agent["planner"]}
    if "planner" in agent:
        del agent["planner"]
    if agent.get("name") == "pfm":
        agent["name"] = "planner"
    for key, then in KEYS_BEFORE_THEY_EXISTED.items():
        parent, _, leaf = key.rpartition(".")
        section = OmegaConf.select(raw, parent)
        if OmegaConf.is_dict(section) and leaf not in section:
            section[leaf] = then


#: version k -> the function that brings a file of version k to version k + 1, in place
MIGRATIONS = {0: _from_version_0}


@functools.lru_cache(maxsize=32)
def _read_run_config(run_dir: str, path: str, *version: int) -> TrainRun:
    from omegaconf import OmegaConf

    try:
        raw = OmegaConf.load(path)
    except Exception as err:  # yaml's errors are of several types
        raise ConfigError("run folder", run_dir, f"its config.yaml cannot be read: {err}") from None
    if not OmegaConf.is_dict(raw):
        raise ConfigError("run folder", run_dir, "its config.yaml is not a mapping of config keys")
    stamp = raw.pop(VERSION_KEY, 0)
    if not isinstance(stamp, int) or not 0 <= stamp <= CONFIG_VERSION:
        raise ConfigError("run folder", run_dir, f"its config.yaml is of layout {VERSION_KEY}={stamp!r}; this cep "
                          f"reads 0 to {CONFIG_VERSION} (a newer cep wrote it?)")
    for k in range(stamp, CONFIG_VERSION):
        MIGRATIONS[k](raw)
    agent = raw.get("agent")
    if OmegaConf.is_dict(agent) and agent.get("name") != "sr2l" and "scaffold" in agent:
        # the scaffold took no part in this run: its values are the defaults of the cep that wrote the file
        del agent["scaffold"]
    return to_config(raw, TrainRun)
