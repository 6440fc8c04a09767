"""Deprecated alias of :mod:`cep.sim.env` (kept for one release)."""

import warnings

from cep.sim.env import *  # noqa: F401,F403
from cep.sim.env import ConfinementEscapeEnv, make_env  # noqa: F401

warnings.warn("cep.env moved to cep.sim.env; the alias goes in the next release", DeprecationWarning, stacklevel=2)
