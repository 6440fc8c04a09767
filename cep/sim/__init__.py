"""The game: arenas, pymunk physics, pursuers, sensors, the paper's state and reward, the gymnasium env.

Depends on gymnasium, pymunk, shapely and numba only (matplotlib when rendering): no torch,
stable-baselines3 or Hydra, so the simulator can be used, and tested, on its own.
"""

from cep.sim.env import ConfinementEscapeEnv, make_env
from cep.sim.types import RewardParams, Sensed

__all__ = ["ConfinementEscapeEnv", "make_env", "RewardParams", "Sensed"]
