"""The one error of a bad configuration value, and the context that names an owner's ParameterError by its config
key."""

from __future__ import annotations

from contextlib import contextmanager
from typing import Any, Mapping

from cep.sim.checks import ParameterError


class ConfigError(ParameterError):
    """An impossible configuration value; the message names the config key, the value and what is allowed."""

    def __init__(self, name: str, value: Any, allowed: str):
        super().__init__(name, value, " ".join(str(allowed).split()))  # always one line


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
