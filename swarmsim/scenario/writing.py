"""Scenarios as TOML text in explicit form, and scenario files written atomically.

Generated robots are written as positions; floats are written with ``repr`` so that a file
read back gives a bit-identical instance.
"""

from __future__ import annotations

import datetime as dt
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swarmsim.errors import ScenarioError
from swarmsim.io import OutputError, atomic_output
from swarmsim.scenario.model import SETTINGS_TABLES, Scenario

__all__ = ["save_scenario", "scenario_to_toml"]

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


def _toml_string(text: str) -> str:
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _toml_string(key)


def _toml_float(x: float) -> str:
    # repr is the shortest text that parses back to the same double; inf and nan are
    # spelt the same in TOML.
    return repr(float(x))


def _toml_value(value: Any, name: str) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return _toml_float(float(value))
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, (dt.datetime, dt.date, dt.time)):
        return value.isoformat()
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        items = [_toml_value(v, f"{name}[{i}]") for i, v in enumerate(value)]
        return "[" + ", ".join(items) + "]"
    if isinstance(value, Mapping):
        items = [f"{_toml_key(str(k))} = {_toml_value(v, f'{name}.{k}')}" for k, v in value.items()]
        return "{" + ", ".join(items) + "}"
    raise ScenarioError(f"cannot write a value of type {type(value).__name__} to TOML", field=name)


def _emit_table(lines: list[str], keys: list[str], table: Mapping[str, Any]) -> None:
    """Append ``[a.b]`` and its key/value lines, then its sub-tables as ``[a.b.c]``."""
    name = ".".join(keys)
    plain = [(k, v) for k, v in table.items() if not isinstance(v, Mapping)]
    nested = [(k, v) for k, v in table.items() if isinstance(v, Mapping)]
    if plain or not nested:
        lines += ["", "[" + ".".join(map(_toml_key, keys)) + "]"]
        lines += [f"{_toml_key(k)} = {_toml_value(v, f'{name}.{k}')}" for k, v in plain]
    for k, v in nested:
        _emit_table(lines, [*keys, k], v)


def _point_items(points: NDArray[np.float64]) -> list[str]:
    return [f"[{_toml_float(x)}, {_toml_float(y)}]" for x, y in points.tolist()]


def _point_list(points: NDArray[np.float64]) -> str:
    return "[" + ", ".join(_point_items(points)) + "]"


def _multiline(items: list[str]) -> str:
    return "[\n" + "".join(f"    {item},\n" for item in items) + "]"


def scenario_to_toml(scenario: Scenario) -> str:
    """The scenario as TOML text in explicit form.

    Generated robots are written as positions; floats are written with ``repr`` so that
    ``loads_scenario(scenario_to_toml(s)).instance == s.instance`` holds exactly.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    str
        A TOML document with ``[scenario]``, ``[domain]``, ``[robots]`` and, when
        non-empty, ``[planner]``, ``[simulation]`` and ``[render]`` tables.

    Raises
    ------
    ScenarioError
        A settings table holds a value TOML cannot represent (such as ``None``).
    """
    inst = scenario.instance
    lines = ["# swarmsim scenario (explicit form: generated robots are listed as positions)"]
    meta: dict[str, Any] = {"name": scenario.name}
    if scenario.description:
        meta["description"] = scenario.description
    _emit_table(lines, ["scenario"], meta)
    # One vertex (or robot) per line for the long lists, one line per hole.
    lines += [
        "",
        "[domain]",
        "outer = " + _multiline(_point_items(inst.domain.outer)),
        "holes = " + _multiline([_point_list(h) for h in inst.domain.holes]),
        "",
        "[robots]",
        "positions = " + _multiline(_point_items(inst.positions)),
        f"awake = [{', '.join(map(str, inst.awake))}]",
        f"radius = {_toml_float(inst.radius)}",
        f"speed = {_toml_float(inst.speed)}",
        *([] if inst.sight_range is None else [f"sight_range = {_toml_float(inst.sight_range)}"]),
    ]
    for key in SETTINGS_TABLES:
        table = getattr(scenario, key)
        if table:
            _emit_table(lines, [key], table)
    return "\n".join(lines) + "\n"


def save_scenario(scenario: Scenario, path: str | os.PathLike[str]) -> None:
    """Write a scenario file atomically (see :func:`swarmsim.io.atomic_output`).

    The data reach the disk before the rename (fsync); an existing file keeps its mode.

    Parameters
    ----------
    scenario : Scenario
    path : str or path-like
        The destination; its folder must exist.  An existing file is replaced.

    Raises
    ------
    ScenarioError
        The folder does not exist or the file cannot be written (nothing is left behind),
        or a settings value cannot be written as TOML.
    """
    target = Path(os.fsdecode(path))
    text = scenario_to_toml(scenario)
    folder = target.parent
    if not folder.is_dir():
        raise ScenarioError(f"folder {str(folder)!r} does not exist", path=str(target))
    try:
        # fsync: a crash right after the rename must not leave an empty scenario file.
        with atomic_output(target, fsync=True) as tmp:
            with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
                fh.write(text)
    except OutputError as exc:
        cause = exc.__cause__
        reason = getattr(cause, "strerror", None) or cause or exc
        raise ScenarioError(f"cannot write the file: {reason}", path=str(target)) from None
    except OSError as exc:
        raise ScenarioError(
            f"cannot write the file: {exc.strerror or exc}", path=str(target)
        ) from None
