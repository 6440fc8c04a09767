"""cep: the confinement escape problem and SR2L (scaffolding reflection in RL), reproducible.

Four floors, imports pointing down only: :mod:`cep.sim` (the game) <- :mod:`cep.agents` (who acts)
<- :mod:`cep.runs` (training and evaluation runs) <- :mod:`cep.analysis` (tables and figures).
Importing ``cep`` registers ``"cep/ConfinementEscape-v1"`` with gymnasium (v0, whose default observation was
Eq. (state), is no longer registered: gymnasium refuses it naming v1); :func:`parallel_env` is the PettingZoo
multi-agent game over the same simulator.

The stable public surface is :data:`__all__`, each name loaded on first use so that ``import cep`` stays light
(gymnasium only); everything else is internal and may change between versions (docs/architecture.md).
"""

import importlib as _importlib

import gymnasium as _gym

__version__ = "0.3.0"

ENV_ID = "cep/ConfinementEscape-v1"

if ENV_ID not in _gym.registry:
    _gym.register(id=ENV_ID, entry_point="cep.sim.env:make_env")

#: the public names loaded on first use: name -> the module that defines it
_LAZY = {
    "ConfinementEscapeEnv": "cep.sim.env",
    "Planner": "cep.agents.planner.base",
    "PotentialField": "cep.agents.planner.potential_field",
    "PursuitStrategy": "cep.sim.pursuit",
    "SR2L": "cep.agents.sr2l",
    "Scaffold": "cep.agents.sr2l",
    "Policy": "cep.agents.policies",
    "load_policy": "cep.agents.policies",
    "trained_policy": "cep.agents.policies",
}

__all__ = ["ENV_ID", "parallel_env", *_LAZY, "__version__"]


def parallel_env(**kwargs):
    """The multi-agent game, a PettingZoo ParallelEnv over the same simulator (:mod:`cep.sim.parallel`); it needs
    the ``pursuers`` extra (pettingzoo), and says so in one line without it."""
    from cep.sim.parallel import parallel_env as make

    return make(**kwargs)


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(_importlib.import_module(_LAZY[name]), name)
        globals()[name] = value  # looked up once
        return value
    raise AttributeError(f"module 'cep' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
