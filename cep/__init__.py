"""cep: the confinement escape problem and SR2L (scaffolding reflection in RL), reproducible.

Importing ``cep`` registers ``"cep/ConfinementEscape-v0"`` with gymnasium.
"""

import gymnasium as gym

__version__ = "0.1.0"

ENV_ID = "cep/ConfinementEscape-v0"

if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="cep.env:make_env")
