"""Deprecated alias of :mod:`cep.agents.planner` (kept for one release)."""

import warnings

from cep.agents.planner import *  # noqa: F401,F403
from cep.agents.planner import PotentialField  # noqa: F401

warnings.warn("cep.planner moved to cep.agents.planner; the alias goes in the next release", DeprecationWarning,
              stacklevel=2)
