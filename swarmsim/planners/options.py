"""Types of planner options: how a value is checked, and how text (``-O key=value``) is read.

Each planner registers its options as :class:`Option` values (a default and a type), so
that a value is checked the same way wherever it comes from: a Python call, a scenario's
``[planner]`` table, or the command line.  Text is read by the option's type, never
guessed from its look: ``-O steiner=none`` is the Steiner set ``"none"``, ``-O
max_iterations=none`` is ``None``, ``-O seed=1.5`` is refused.

Types: :func:`choice` (one of some names), :func:`boolean`, :func:`integer` and
:func:`number` (finite, with bounds; optionally ``None``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Option", "OptionType", "boolean", "choice", "integer", "number"]

# Words that mean None for an option that may be None (TOML has no null).
_NONE_WORDS = ("none", "null")
_TRUE = ("true", "yes", "on", "1")
_FALSE = ("false", "no", "off", "0")


@dataclass(frozen=True)
class OptionType:
    """How an option's value is checked and read from text.

    Attributes
    ----------
    expected : str
        What a valid value is, for messages (``"an integer >= 0"``).
    check : callable
        ``value -> value``, returned as given (so a plan records what was asked); raises
        ``ValueError`` for an invalid value.
    parse : callable
        ``text -> value`` (then checked); raises ``ValueError`` for unreadable text.
    """

    expected: str
    check: Callable[[Any], Any]
    parse: Callable[[str], Any]


@dataclass(frozen=True)
class Option:
    """A registered planner option: its default and its type."""

    default: Any
    type: OptionType


def _nullable(expected: str, nullable: bool) -> str:
    return f"{expected} or none" if nullable else expected


def choice(*names: str) -> OptionType:
    """One of ``names`` (strings, compared exactly)."""
    valid = tuple(names)
    expected = "one of " + ", ".join(valid)

    def check(value: Any) -> Any:
        if not isinstance(value, str) or value not in valid:
            raise ValueError(expected)
        return value

    return OptionType(expected, check, lambda text: text)


def boolean() -> OptionType:
    """``True`` or ``False``; text: true/false, yes/no, on/off, 1/0 (any case)."""
    expected = "true or false"

    def check(value: Any) -> Any:
        if not isinstance(value, (bool, np.bool_)):
            raise ValueError(expected)
        return value

    def parse(text: str) -> Any:
        low = text.strip().lower()
        if low in _TRUE:
            return True
        if low in _FALSE:
            return False
        raise ValueError(expected)

    return OptionType(expected, check, parse)


def _num(x: float) -> str:
    # Integers in full (1000000, not 1e+06); other numbers in short.
    return str(x) if isinstance(x, int) else f"{x:g}"


def _bounds(low: float | None, high: float | None, low_open: bool = False) -> str:
    if low is not None and high is not None:
        return f" in {_num(low)}..{_num(high)}"
    if low is not None:
        return f" {'>' if low_open else '>='} {_num(low)}"
    if high is not None:
        return f" <= {_num(high)}"
    return ""


def integer(
    minimum: int | None = None, maximum: int | None = None, *, nullable: bool = False
) -> OptionType:
    """An integer (not a bool, not a float) within ``minimum..maximum``; ``None`` if
    ``nullable``."""
    expected = _nullable("an integer" + _bounds(minimum, maximum), nullable)

    def check(value: Any) -> Any:
        if value is None and nullable:
            return None
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
            raise ValueError(expected)
        v = int(value)
        if (minimum is not None and v < minimum) or (maximum is not None and v > maximum):
            raise ValueError(expected)
        return value

    def parse(text: str) -> Any:
        t = text.strip()
        if nullable and t.lower() in _NONE_WORDS:
            return None
        try:
            return int(t)
        except ValueError:
            raise ValueError(expected) from None

    return OptionType(expected, check, parse)


def number(
    minimum: float | None = None,
    maximum: float | None = None,
    *,
    exclusive_minimum: bool = False,
    nullable: bool = False,
) -> OptionType:
    """A finite number (int or float, not a bool) within the bounds; ``None`` if
    ``nullable``.  ``exclusive_minimum``: the value must be > ``minimum``."""
    expected = _nullable("a finite number" + _bounds(minimum, maximum, exclusive_minimum), nullable)

    def check(value: Any) -> Any:
        if value is None and nullable:
            return None
        if isinstance(value, (bool, np.bool_)) or not isinstance(
            value, (int, float, np.integer, np.floating)
        ):
            raise ValueError(expected)
        v = float(value)
        if not math.isfinite(v):
            raise ValueError(expected)
        if minimum is not None and (v <= minimum if exclusive_minimum else v < minimum):
            raise ValueError(expected)
        if maximum is not None and v > maximum:
            raise ValueError(expected)
        return value

    def parse(text: str) -> Any:
        t = text.strip()
        if nullable and t.lower() in _NONE_WORDS:
            return None
        for cast in (int, float):
            try:
                return cast(t)
            except ValueError:
                pass
        raise ValueError(expected)

    return OptionType(expected, check, parse)
