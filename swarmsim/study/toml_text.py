"""TOML text from plain data, so that a study can hand a scenario it built to the loader.

A study run is a scenario file with some keys replaced; the scenario loader reads TOML
text, so the modified table is written back as text.  Only what ``tomllib`` produces is
supported (tables, arrays, strings, integers, floats, booleans, dates); floats are written
with ``repr`` so that they read back bit-identical.
"""

from __future__ import annotations

import datetime as dt
import math
import re
from collections.abc import Mapping
from typing import Any

__all__ = ["dumps"]

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f"}


def _string(text: str) -> str:
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _string(key)


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return repr(value)  # inf is spelt the same in TOML
    if isinstance(value, str):
        return _string(value)
    if isinstance(value, (dt.datetime, dt.date, dt.time)):
        return value.isoformat()
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{_key(str(k))} = {_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"cannot write a value of type {type(value).__name__} as TOML")


def _table(lines: list[str], keys: list[str], table: Mapping[str, Any]) -> None:
    plain = [(k, v) for k, v in table.items() if not isinstance(v, Mapping)]
    nested = [(k, v) for k, v in table.items() if isinstance(v, Mapping)]
    if keys and (plain or not nested):
        lines.append("[" + ".".join(map(_key, keys)) + "]")
    lines.extend(f"{_key(k)} = {_value(v)}" for k, v in plain)
    for k, v in nested:
        _table(lines, [*keys, k], v)


def dumps(data: Mapping[str, Any]) -> str:
    """``data`` as a TOML document that ``tomllib.loads`` reads back equal.

    Parameters
    ----------
    data : Mapping
        Nested tables of TOML values.  Arrays of tables are written inline.

    Returns
    -------
    str

    Raises
    ------
    TypeError
        A value TOML cannot represent (such as ``None``).
    """
    lines: list[str] = []
    _table(lines, [], data)
    return "\n".join(lines) + "\n"
