"""Words for the error messages of swarmsim's TOML files (scenario files and study files).

Both parsers report ``"<file>: <field>: <what is wrong>"``; these functions write the
``<what>`` parts they share, so that the two kinds of file speak alike.
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from typing import Any

__all__ = ["is_number", "show_value", "unknown_key"]


def show_value(value: Any) -> str:
    """A value as the user wrote it in TOML, shortened to 60 characters for a message."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, dict):
        text = "a table"
    elif isinstance(value, list):
        text = "[" + ", ".join(map(show_value, value)) + "]"
    else:
        text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def is_number(value: Any) -> bool:
    """Whether ``value`` is a TOML integer or float (a boolean is not)."""
    # TOML booleans are Python bools, which are ints: they are not numbers here.
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def unknown_key(key: str, valid: Sequence[str]) -> str:
    """The message for an unknown ``key``: the nearest of ``valid``, or all of them."""
    close = difflib.get_close_matches(key, valid, n=1)
    if close:
        return f"unknown key; did you mean {close[0]!r}?"
    return f"unknown key; valid keys are {', '.join(valid)}"
