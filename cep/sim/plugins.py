"""Plug-ins built from a plain mapping: ``_target_`` names a class or function (of cep or of the user's own module),
the other keys are its arguments, and a nested mapping with a ``_target_`` of its own is built first. Planners and
pursuit strategies come this way from their config groups (conf/planner/, conf/pursuit/); a bad one is refused by
the key at fault, with a ParameterError."""

from __future__ import annotations

import importlib
import re
from typing import Any, Mapping

from cep.sim.checks import ParameterError


def locate(path: str, key: str) -> Any:
    """The object at a dotted ``path`` (``package.module.Class``): the longest importable module, then attributes."""
    parts = path.split(".")
    for cut in range(len(parts) - 1, 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        try:
            for name in parts[cut:]:
                obj = getattr(obj, name)
        except AttributeError:
            break
        return obj
    raise ParameterError(key, path, "cannot be imported: no module of that path holds it (is its folder on "
                         "PYTHONPATH?)")


def build(spec: Mapping, key: str) -> Any:
    """The object ``spec`` describes; a ParameterError named ``<key>.<argument>`` (or ``<key>._target_``) for the
    target that cannot be imported, an argument it does not take, a value it refuses or any other error its
    constructor raises (:func:`refused`)."""
    if not (isinstance(spec, Mapping) and isinstance(spec.get("_target_"), str)):
        raise ParameterError(f"{key}._target_", spec.get("_target_") if isinstance(spec, Mapping) else spec,
                             "names the class or function to build (a config of its group)")
    target = locate(spec["_target_"], f"{key}._target_")
    kwargs = {name: build(value, f"{key}.{name}") if isinstance(value, Mapping) and "_target_" in value else value
              for name, value in spec.items() if name != "_target_"}
    try:
        return target(**kwargs)
    except ParameterError as err:
        if err.name.startswith(f"{key}."):  # a nested plug-in's, named already
            raise
        raise ParameterError(f"{key}.{err.name}", err.value, err.allowed) from None
    except TypeError as err:
        unexpected = re.search(r"unexpected keyword argument '(\w+)'", str(err))
        if unexpected or not kwargs:
            name = unexpected.group(1) if unexpected else "_target_"
            raise ParameterError(f"{key}.{name}", kwargs.get(name, spec["_target_"]),
                                 f"{spec['_target_']} does not take it: {err}") from None
        raise refused(spec, kwargs, key, err) from None
    except Exception as err:  # a constructor's own refusal (a user's plug-in's too): one line, by its key
        raise refused(spec, kwargs, key, err) from None


def refused(spec: Mapping, kwargs: dict, key: str, err: Exception) -> ParameterError:
    """The ParameterError for a constructor that raised ``err``: named by the first argument its message names
    (``model=...`` or ``'model'``), else by ``<key>._target_``."""
    message = f"{spec['_target_']} refused it: {type(err).__name__}: {err}"
    for name, value in kwargs.items():
        if re.search(rf"\b{re.escape(name)}\b", str(err)):
            return ParameterError(f"{key}.{name}", value, message)
    return ParameterError(f"{key}._target_", spec["_target_"], message)
