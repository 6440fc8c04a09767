"""The start-up check of a command: its env built and reset once before any work, so a bad arena or parameter ends
in one ConfigError named by its config key."""

from __future__ import annotations

from cep.runs.config import Config, ConfigError, config_keys


#: env keyword -> the config key it comes from, for the start-up check's messages
ENV_KEYS = {"n_pursuers": "pursuers", "pursuer_max_speed": "speed_ratio",
            "pursuer_min_speed": "env.pursuer_min_speed_fraction", "evader_sensing_radius": "sensing_ratio",
            "pursuit": "pursuit"}


def check_environment(cfg: Config) -> dict:
    """Build and reset the env once at start-up, so a bad arena or parameter fails before any work.

    Returns the env keywords; raises a ConfigError named by the config key.
    """
    return start_up_env(cfg)[0]


def start_up_env(cfg: Config):
    """(env keywords, the env after its first reset) of :func:`check_environment`."""
    from cep.sim.env import ConfinementEscapeEnv

    kwargs = cfg.env_kwargs()
    rename = {**{k: f"env.{k}" for k in kwargs}, **ENV_KEYS, **{k: f"arena.{k}" for k in cfg.arena.spec()}}
    try:
        with config_keys(rename=rename):
            env = ConfinementEscapeEnv(**kwargs)
            env.reset(seed=cfg.seed)  # reset too: e.g. a start region leaving no room
    except ConfigError:
        raise
    except ValueError as err:  # a geometric problem of the arena or the start region, said in words
        key = {"vertices": "arena.vertices", "file": "arena.path"}.get(cfg.arena.kind, "arena")
        value = {"arena.vertices": cfg.arena.vertices, "arena.path": cfg.arena.path}.get(key, cfg.arena.spec())
        raise ConfigError(key, value, str(err)) from None
    return kwargs, env
