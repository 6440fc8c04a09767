"""A composed Hydra config made the typed, checked schema (:func:`to_config`: unknown or deleted keys refused,
OmegaConf's errors as one ConfigError naming the key), and the schemas registered for Hydra's ``defaults`` lists.
With :mod:`cep.runs.command_line` and :mod:`cep.runs.run_files`, the modules that import Hydra or OmegaConf
(lazily)."""

from __future__ import annotations

import re
import typing
from dataclasses import fields, is_dataclass
from typing import Any, Collection, Sequence

from cep.runs.config import Config, ConfigError, EvaluateRun, TrainRun
from cep.runs.config_error import config_keys
from cep.runs.groups import group_option, group_options
from cep.runs.pursuers_config import PursuersRun


def register_configs() -> None:
    """Register the schemas for Hydra's ``defaults`` lists (Hydra is imported here only)."""
    from hydra.core.config_store import ConfigStore

    store = ConfigStore.instance()
    store.store(name="train_schema", node=TrainRun)
    store.store(name="evaluate_schema", node=EvaluateRun)
    store.store(name="train_pursuers_schema", node=PursuersRun)


def schema_keys(schema: type = TrainRun, prefix: str = "") -> set[str]:
    """Every dotted key of a schema (sections and leaves)."""
    keys = set()
    hints = typing.get_type_hints(schema)
    for f in fields(schema):
        keys.add(prefix + f.name)
        if is_dataclass(hints[f.name]):
            keys |= schema_keys(hints[f.name], f"{prefix}{f.name}.")
    return keys


def _check_keys(node, schema: type, prefix: str = "") -> None:
    """Refuse a key the schema lacks (``+foo=1`` would be dropped silently) or a schema key deleted (``~key``)."""
    names = [f.name for f in fields(schema)]
    for key in node.keys():
        if key not in names:
            raise ConfigError(f"{prefix}{key}", _plain(node, key), f"unknown key: {prefix[:-1] or 'the config'} has "
                              f"no {key!r} ({', '.join(names)})")
    hints = typing.get_type_hints(schema)
    for f in fields(schema):
        if f.name not in node:
            raise ConfigError(f"{prefix}{f.name}", None, "a key of the schema cannot be deleted (~key): set it instead")
        if is_dataclass(hints[f.name]) and hasattr(node[f.name], "keys"):
            _check_keys(node[f.name], hints[f.name], f"{prefix}{f.name}.")


def _plain(node, key: str) -> Any:
    """``node[key]`` as plain data, for a message."""
    from omegaconf import OmegaConf

    try:
        value = node[key]
        return OmegaConf.to_container(value) if OmegaConf.is_config(value) else value
    except Exception:  # an unresolvable interpolation, say: show it as written
        return "?"


def to_config(cfg, schema: type = None) -> Config:
    """The typed, checked config of a composed Hydra config (raises ConfigError, and only ConfigError)."""
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    try:
        if schema is not None:
            cfg = OmegaConf.merge(OmegaConf.structured(schema), cfg)
        _check_keys(cfg, OmegaConf.get_type(cfg))
        typed = OmegaConf.to_object(cfg)
    except OmegaConfBaseException as err:
        raise _omegaconf_error(err) from None
    return typed.check()


def with_overrides(cfg: Config, overrides: Sequence[str], allowed: Collection[str]) -> Config:
    """``cfg`` with ``KEY=VALUE`` overrides of the dotted keys ``allowed``: each value converted to its field's type
    by OmegaConf (plain values; no Hydra grammar such as ``null`` or lists) and the whole checked by the schema; a
    config group's key (``pursuit``) takes one of its options' names. Raises ConfigError naming the key."""
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    node = OmegaConf.structured(cfg)
    for item in overrides:
        key, sep, text = item.partition("=")
        if not sep or key not in allowed:
            raise ConfigError("overrides", item, f"must be KEY=VALUE with KEY one of {', '.join(allowed)}")
        with config_keys():
            value = group_option(key, text) if group_options(key) else text
        try:
            OmegaConf.update(node, key, value, merge=False)
        except OmegaConfBaseException as err:
            raise _omegaconf_error(err) from None
    return to_config(node)


def _omegaconf_error(err) -> ConfigError:
    key = re.sub(r"\[\d+\]$", "", getattr(err, "full_key", None) or "config")
    value = getattr(err, "value", None)
    return ConfigError(key, value if value is not None else "?", getattr(err, "msg", str(err)).splitlines()[0])
