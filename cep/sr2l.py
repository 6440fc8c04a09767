"""Deprecated alias of :mod:`cep.agents.sr2l` (kept for one release)."""

import warnings

from cep.agents.sr2l import *  # noqa: F401,F403
from cep.agents.sr2l import SR2L, Scaffold  # noqa: F401

warnings.warn("cep.sr2l moved to cep.agents.sr2l; the alias goes in the next release", DeprecationWarning,
              stacklevel=2)
