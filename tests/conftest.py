import math

import gymnasium as gym
import numpy as np
import pytest

import cep


def make(**kwargs):
    """The registered env (with its wrappers); ``.unwrapped`` reaches the simulator."""
    return gym.make(cep.ENV_ID, **kwargs)


def still_pursuer(x, y, heading=0.0, speed=0.0, sensing_radius=0.0):
    """A pursuer option dict; with sensing_radius 0 it never chases."""
    return {"position": [x, y], "heading": heading, "speed": speed, "sensing_radius": sensing_radius}


@pytest.fixture
def empty_rect():
    return make(n_pursuers=0)


__all__ = ["make", "still_pursuer", "math", "np"]
