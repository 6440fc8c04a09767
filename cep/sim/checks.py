"""One vocabulary for refusing bad parameters, used on every floor of the package.

Each check raises :class:`ParameterError`, a ``ValueError`` that carries the parameter's name, its
value and the allowed range, so a caller that knows the parameter under another name (the run
config's key) can say it in its own words. Checks return the value converted to the plain type
(``float`` or ``int``) they validated.
"""

from __future__ import annotations

import math
from numbers import Integral, Real
from typing import Any, Iterable


class ParameterError(ValueError):
    """A bad parameter: ``name=value``, and what is allowed (the message says all three)."""

    def __init__(self, name: str, value: Any, allowed: str):
        self.name, self.value, self.allowed = name, value, allowed
        super().__init__(f"{name}={value!r}: {allowed}")


def require(ok: bool, name: str, value: Any, allowed: str) -> None:
    """Raise ``ParameterError(name, value, allowed)`` unless ``ok``."""
    if not ok:
        raise ParameterError(name, value, allowed)


def _bound(x) -> str:
    """A bound as written: an integer exactly (2^32 - 1 is 4294967295, not 4.29497e+09), a float shortest."""
    return str(x) if isinstance(x, Integral) else f"{x:g}"


def _range_text(low, high, low_open, high_open) -> str:
    if low is not None and high is not None:
        return f"in {'(' if low_open else '['}{_bound(low)}, {_bound(high)}{')' if high_open else ']'}"
    if low is not None:
        return f"{'>' if low_open else '>='} {_bound(low)}"
    if high is not None:
        return f"{'<' if high_open else '<='} {_bound(high)}"
    return ""


def number(name: str, value: Any, low: float | None = None, high: float | None = None,
           low_open: bool = False, high_open: bool = False) -> float:
    """A finite real number (not a bool) within the given bounds; returns it as a float."""
    bounds = _range_text(low, high, low_open, high_open)
    allowed = "must be a finite number" + (f" {bounds}" if bounds else "")
    ok = isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(value)
    if ok and low is not None:
        ok = value > low if low_open else value >= low
    if ok and high is not None:
        ok = value < high if high_open else value <= high
    require(ok, name, value, allowed)
    return float(value)


def positive(name: str, value: Any, high: float | None = None) -> float:
    """A finite number > 0 (and <= ``high`` when given)."""
    return number(name, value, low=0.0, high=high, low_open=True)


def integer(name: str, value: Any, low: int | None = None, high: int | None = None) -> int:
    """An integer (not a bool, not a float) within the given bounds; returns it as an int."""
    bounds = _range_text(low, high, False, False)
    ok = isinstance(value, Integral) and not isinstance(value, bool)
    if ok and low is not None:
        ok = value >= low
    if ok and high is not None:
        ok = value <= high
    require(ok, name, value, "must be an integer" + (f" {bounds}" if bounds else ""))
    return int(value)


def choice(name: str, value: Any, options: Iterable[Any]) -> Any:
    """One of ``options``."""
    options = tuple(options)
    require(value in options, name, value, f"must be one of {', '.join(map(str, options))}")
    return value
