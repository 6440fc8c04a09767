"""The config groups of ``conf/`` as the plug-ins' registry: a group's options, one option's mapping, the default
scaffold, and a planner built from its spec (the only place of the package that reads conf/ files itself; Hydra
composes them for the command lines)."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import cep.conf
from cep.runs.config_error import ConfigError, config_keys
from cep.sim import checks, plugins

#: the Hydra configs: the package ``cep.conf`` (the repository's ``conf/``; inside a wheel, ``cep/conf/``)
CONF_PACKAGE = "cep.conf"
CONF_DIR = Path(cep.conf.__file__).resolve().parent


def group_options(group: str) -> list[str]:
    """The options of a config group, ``conf/<group>/*.yaml`` by name (nested ones as Hydra names them): the registry
    of the planners, the pursuit strategies, the arenas."""
    return sorted(str(p.relative_to(CONF_DIR / group).with_suffix("")) for p in (CONF_DIR / group).rglob("*.yaml"))


def default_planner() -> dict:
    """The default scaffold, conf/planner/pfm.yaml (its gains are PotentialField's own defaults, tests/test_planner)."""
    return group_option("planner", "pfm")


def group_option(group: str, name: str) -> dict:
    """The plain mapping of ``conf/<group>/<name>.yaml`` (a ConfigError naming the group where there is none), of a
    config file of one's own (a path ending in .yaml), or ``{"_target_": name}`` for a class path (``my.Planner``)."""
    from omegaconf import OmegaConf

    if name.endswith((".yaml", ".yml")):
        checks.require(Path(name).is_file(), group, name, "names no file")
        return OmegaConf.to_container(OmegaConf.load(name), resolve=True)
    options = [o for o in group_options(group) if "/" not in o]
    if "." in name and name not in options:
        return {"_target_": name}
    checks.require(name in options, group, name, f"must be one of {', '.join(options)} (the files of conf/{group}/)")
    return OmegaConf.to_container(OmegaConf.load(CONF_DIR / group / f"{name}.yaml"), resolve=True)


def build_planner(spec: Mapping, key: str = "planner"):
    """The planner a ``planner`` config describes (:func:`cep.sim.plugins.build`: ``_target_``, a class or function
    of cep or of the user's own module, called with the other keys). A ConfigError names the key at fault: the
    target that cannot be imported, an argument it does not take, a value it refuses, or a result without
    ``action``."""
    with config_keys():
        planner = plugins.build(spec, key)
    if not callable(getattr(planner, "action", None)):
        raise ConfigError(f"{key}._target_", spec["_target_"], "must build a planner: an object with action(sensed) "
                          "(cep.agents.planner.base)")
    return planner
