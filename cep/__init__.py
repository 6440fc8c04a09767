"""cep: the confinement escape problem and SR2L (scaffolding reflection in RL), reproducible.

Four floors, imports pointing down only: :mod:`cep.sim` (the game) <- :mod:`cep.agents` (who acts)
<- :mod:`cep.runs` (training and evaluation runs) <- :mod:`cep.analysis` (tables and figures).
Importing ``cep`` registers ``"cep/ConfinementEscape-v1"`` with gymnasium (v0, whose default observation was
Eq. (state), is no longer registered: gymnasium refuses it naming v1); :func:`parallel_env` is the PettingZoo
multi-agent game over the same simulator.
"""

import gymnasium as gym

__version__ = "0.3.0"

ENV_ID = "cep/ConfinementEscape-v1"

if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="cep.sim.env:make_env")


def parallel_env(**kwargs):
    """The multi-agent game, a PettingZoo ParallelEnv over the same simulator (:mod:`cep.sim.parallel`)."""
    from cep.sim.parallel import parallel_env as make

    return make(**kwargs)
