"""The :class:`Scenario` value: an instance plus the settings tables of its file."""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from swarmsim.instance import Instance

__all__ = ["DEFAULT_NAME", "SETTINGS_TABLES", "Scenario"]

#: The tables a scenario carries as given (read-only), besides its instance.
SETTINGS_TABLES = ("planner", "simulation", "render")
#: The name of a scenario read from text without a file name or ``[scenario].name``.
DEFAULT_NAME = "untitled"


def _freeze(value: Any) -> Any:
    """A deep copy in which every table is a read-only mapping."""
    if isinstance(value, Mapping):
        return MappingProxyType({k: _freeze(v) for k, v in value.items()})
    if isinstance(value, list):
        return [_freeze(v) for v in value]
    if isinstance(value, tuple):
        return tuple(_freeze(v) for v in value)
    return copy.deepcopy(value)


def _empty_table() -> Mapping[str, Any]:
    return MappingProxyType({})


@dataclass(frozen=True)
class Scenario:
    """A scenario: an instance plus the settings a scenario file carries.

    Attributes
    ----------
    instance : Instance
        The validated freeze-tag instance.
    name : str
        ``[scenario].name`` when given, else the file's stem.
    description : str
        ``[scenario].description``, or ``""``.
    planner, simulation, render : Mapping[str, Any]
        The ``[planner]``, ``[simulation]`` and ``[render]`` tables as given, read-only
        (nested tables too); empty when absent.
    path : str or None
        The file the scenario was read from, if any.
    """

    instance: Instance
    name: str = DEFAULT_NAME
    description: str = ""
    planner: Mapping[str, Any] = field(default_factory=_empty_table)
    simulation: Mapping[str, Any] = field(default_factory=_empty_table)
    render: Mapping[str, Any] = field(default_factory=_empty_table)
    path: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.instance, Instance):
            raise TypeError(f"instance must be a swarmsim.Instance, got {type(self.instance)}")
        for name in SETTINGS_TABLES:
            object.__setattr__(self, name, _freeze(getattr(self, name)))
