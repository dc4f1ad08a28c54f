"""Scenarios as TOML text in explicit form, and scenario files written atomically.

Generated robots are written as positions; floats are written with ``repr`` so that a file
read back gives a bit-identical instance.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swarmsim.errors import ScenarioError
from swarmsim.io import OutputError, open_output
from swarmsim.scenario.model import SETTINGS_TABLES, Scenario
from swarmsim.scenario.toml_text import emit_table, toml_float

__all__ = ["save_scenario", "scenario_to_toml"]


def _point_items(points: NDArray[np.float64]) -> list[str]:
    return [f"[{toml_float(x)}, {toml_float(y)}]" for x, y in points.tolist()]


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
    emit_table(lines, ["scenario"], meta)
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
        f"radius = {toml_float(inst.radius)}",
        f"speed = {toml_float(inst.speed)}",
        *([] if inst.sight_range is None else [f"sight_range = {toml_float(inst.sight_range)}"]),
    ]
    for key in SETTINGS_TABLES:
        table = getattr(scenario, key)
        if table:
            emit_table(lines, [key], table)
    return "\n".join(lines) + "\n"


def save_scenario(scenario: Scenario, path: str | os.PathLike[str]) -> None:
    """Write a scenario file by :mod:`swarmsim.io`'s rules (atomically for a regular file).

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
    if str(target) != "-" and not folder.is_dir():
        raise ScenarioError(f"folder {str(folder)!r} does not exist", path=str(target))
    try:
        # open_output fsyncs before the rename: a crash right after it must not leave an
        # empty scenario file.
        with open_output(target, "w", newline="\n") as fh:
            fh.write(text)
    except OutputError as exc:
        cause = exc.__cause__
        reason = getattr(cause, "strerror", None) or str(exc).removeprefix(f"{target}: ")
        raise ScenarioError(f"cannot write the file: {reason}", path=str(target)) from None
    except OSError as exc:
        raise ScenarioError(
            f"cannot write the file: {exc.strerror or exc}", path=str(target)
        ) from None
