"""The optional dependencies (pyproject's extras) and the one line that names the extra a feature needs.

``pip install -e .`` installs what the paper's pipeline needs (the env, SAC and SR2L, training, evaluation, Table 1
sweeps with joblib, the figures); the rest comes with an extra: ``pursuers`` (the PettingZoo game and pursuers that
learn), ``cluster`` (the submitit launchers, SLURM), ``analysis`` (rliable's intervals of the headline), ``all``.
"""

from __future__ import annotations

import importlib
from types import ModuleType

#: an optional module -> the extra that installs it
EXTRA_OF = {"pettingzoo": "pursuers", "supersuit": "pursuers", "rliable": "analysis", "pandas": "analysis",
            "hydra_plugins.hydra_submitit_launcher": "cluster"}


class MissingExtra(ImportError):
    """A feature used without the extra that installs its dependency; the message is the one line to act on."""


def install_line(extra: str) -> str:
    return f'pip install -e ".[{extra}]" (or "cep[{extra}]"; ".[all]" for every extra)'


def require(module: str, feature: str) -> ModuleType:
    """``module`` imported, or MissingExtra naming ``feature``, the module and the extra to install."""
    try:
        return importlib.import_module(module)
    except ImportError:
        extra = EXTRA_OF[module]
        raise MissingExtra(f"{feature} needs {module.removeprefix('hydra_plugins.')}, of the '{extra}' extra: "
                           f"{install_line(extra)}") from None
