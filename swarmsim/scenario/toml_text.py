"""TOML text from plain data: the one writer behind scenario files and study runs.

Scenario files are written in explicit form (:mod:`swarmsim.scenario.writing`), and a study
run hands the scenario table it built back to the loader as text
(:mod:`swarmsim.study.execute`); both use these functions.  Only what ``tomllib`` produces
(tables, arrays, strings, integers, floats, booleans, dates) and numpy scalars and arrays are
supported.  Floats are written with ``repr`` so that they read back bit-identical.
"""

from __future__ import annotations

import datetime as dt
import re
from collections.abc import Mapping
from typing import Any

import numpy as np

from swarmsim.errors import ScenarioError

__all__ = ["dumps", "emit_table", "toml_float", "toml_key", "toml_string", "toml_value"]

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_ESCAPES = {
    '"': '\\"',
    "\\": "\\\\",
    "\b": "\\b",
    "\t": "\\t",
    "\n": "\\n",
    "\f": "\\f",
    "\r": "\\r",
}


def toml_string(text: str) -> str:
    """``text`` as a TOML basic string (quoted, control characters escaped)."""
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def toml_key(key: str) -> str:
    """``key`` bare when TOML allows it, else quoted."""
    return key if _BARE_KEY.fullmatch(key) else toml_string(key)


def toml_float(x: float) -> str:
    """``x`` as TOML text that reads back as the same double."""
    # repr is the shortest text that parses back to the same double; inf and nan are
    # spelt the same in TOML.
    return repr(float(x))


def toml_value(value: Any, name: str) -> str:
    """``value`` as an inline TOML value.

    Parameters
    ----------
    value : Any
        A TOML value, a numpy scalar or array, or a list, tuple or mapping of such.
    name : str
        The dotted field name of ``value``, for the error message.

    Returns
    -------
    str

    Raises
    ------
    ScenarioError
        A value TOML cannot represent (such as ``None``); ``field`` names where it is.
    """
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return toml_float(float(value))
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, (dt.datetime, dt.date, dt.time)):
        return value.isoformat()
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        items = [toml_value(v, f"{name}[{i}]") for i, v in enumerate(value)]
        return "[" + ", ".join(items) + "]"
    if isinstance(value, Mapping):
        items = [f"{toml_key(str(k))} = {toml_value(v, f'{name}.{k}')}" for k, v in value.items()]
        return "{" + ", ".join(items) + "}"
    raise ScenarioError(f"cannot write a value of type {type(value).__name__} to TOML", field=name)


def emit_table(lines: list[str], keys: list[str], table: Mapping[str, Any]) -> None:
    """Append ``[a.b]`` and its key/value lines, then its sub-tables as ``[a.b.c]``.

    Parameters
    ----------
    lines : list of str
        The document so far; a header is preceded by an empty line unless it is the first.
    keys : list of str
        The table's path; empty for the document's root (its keys come without a header).
    table : Mapping
        Nested tables of TOML values.  Arrays of tables are written inline.

    Raises
    ------
    ScenarioError
        A value TOML cannot represent, see :func:`toml_value`.
    """
    plain = [(k, v) for k, v in table.items() if not isinstance(v, Mapping)]
    nested = [(k, v) for k, v in table.items() if isinstance(v, Mapping)]
    if keys and (plain or not nested):
        if lines:
            lines.append("")
        lines.append("[" + ".".join(map(toml_key, keys)) + "]")
    lines += [f"{toml_key(k)} = {toml_value(v, '.'.join([*keys, k]))}" for k, v in plain]
    for k, v in nested:
        emit_table(lines, [*keys, k], v)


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
    ScenarioError
        A value TOML cannot represent (such as ``None``); ``field`` names where it is.
    """
    lines: list[str] = []
    emit_table(lines, [], data)
    return "\n".join(lines) + "\n"
