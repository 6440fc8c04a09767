"""The registered env as Gymnasium and Stable-Baselines3 expect an env to be: their own checkers, on a few
configurations; the retired id refused by Gymnasium, naming the current one."""

import warnings

import gymnasium as gym
import pytest

import cep

CONFIGURATIONS = [
    {},
    {"arena": "star", "n_pursuers": 10},
    {"arena": "l_shape", "observation": "state"},
    {"observation": "motion", "ray_frame": "heading"},
    {"pursuit": "intercept", "n_pursuers": 50},
    {"pursuit": "guard"},
    {"pursuit": "converge", "arena": "circle"},
]


@pytest.mark.parametrize("kwargs", CONFIGURATIONS,
                         ids=lambda k: ",".join(f"{a}={b}" for a, b in k.items()) or "default")
def test_gymnasium_and_sb3_check_the_registered_env(kwargs):
    from gymnasium.utils.env_checker import check_env as gymnasium_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a warning of either checker is a failure here
        gymnasium_check(gym.make(cep.ENV_ID, **kwargs).unwrapped, skip_render_check=True)
        sb3_check(gym.make(cep.ENV_ID, **kwargs), warn=True)


def test_the_render_mode_passes_gymnasium_s_render_check():
    from gymnasium.utils.env_checker import check_env as gymnasium_check

    gymnasium_check(gym.make(cep.ENV_ID, render_mode="rgb_array").unwrapped)


def test_the_id_is_v1_and_v0_is_refused_naming_v1():
    assert cep.ENV_ID == "cep/ConfinementEscape-v1" and cep.ENV_ID in gym.registry
    with pytest.raises(gym.error.DeprecatedEnv, match="cep/ConfinementEscape-v1"), \
            pytest.warns(DeprecationWarning, match="out of date"):
        gym.make("cep/ConfinementEscape-v0")
