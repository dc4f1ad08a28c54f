"""The settings of a simulation run: what a user asks for, and what one run used.

:class:`SimulationSettings` holds what can be asked for (a ``[simulation]`` table,
``-S KEY=VALUE`` on the command line, keyword arguments of
:func:`swarmsim.simulation.simulate`); ``None`` means "derive it from the instance and
the schedule".  :meth:`SimulationSettings.from_layers` merges such tables, later ones
winning, and validates the result once, with a message that names the setting.

:class:`RunSettings` is what one run used: the same settings with every derived value
filled in (trigger, dt, time limit, radius, stuck time), plus how the radius was chosen
and the path tolerance.  It is stored in the :class:`~swarmsim.simulation.Recording` and
copied into the Report JSON's ``settings``; :meth:`RunSettings.to_dict` is that JSON
object, keys in field order.

:data:`TRIGGERS` names the wake triggers by their code (the values of
``Recording.trigger``); the simulation, the recording and the report all read it here.

This module imports no physics engine.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Self

from swarmsim.errors import SimulationError

__all__ = ["TRIGGERS", "RunSettings", "SimulationSettings"]

#: Trigger names by code: ``TRIGGERS[Recording.trigger[i]]``; code 0 is "not woken by a
#: trigger" (never woken, or initially awake).
TRIGGERS = ("none", "contact", "sight")
# The ones a setting may name.
_WAKE_TRIGGERS = TRIGGERS[1:]
# Numeric settings that must be finite and > 0 (when given: None means derived).
_POSITIVE = ("dt", "frame_rate", "time_limit", "radius", "stuck_time", "sight_range")


def _check_number(name: str, value: Any, *, positive: bool = True, integer: bool = False) -> Any:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SimulationError(f"simulation setting {name!r} must be a number, got {value!r}")
    if integer and int(value) != value:
        raise SimulationError(f"simulation setting {name!r} must be an integer, got {value!r}")
    x = float(value)
    if not math.isfinite(x) or (x <= 0 if positive else x < 0):
        sign = "> 0" if positive else ">= 0"
        raise SimulationError(f"simulation setting {name!r} must be a finite number {sign}")
    return int(x) if integer else x


def _check_bool(name: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise SimulationError(f"simulation setting {name!r} must be true or false, got {value!r}")
    return value


@dataclass(frozen=True)
class SimulationSettings:
    """Simulation settings as asked for; ``None`` fields are derived for each run.

    Construction validates and normalises every value (numbers become ``float`` or
    ``int``).

    Attributes
    ----------
    trigger : {"contact", "sight"} or None
        How a robot wakes another (:mod:`swarmsim.simulation.triggers`).  None:
        ``"contact"`` for geodesic plans, ``"sight"`` for visibility plans.
    ghost : bool
        Awake robots pass through each other (and through sleeping ones; touching still
        triggers); walls still collide.  Default False.
    dt : float or None
        Physics step.  None: a robot moves a quarter of its radius per step.
    frame_rate : float
        Recorded frames per time unit (independent of ``dt``).  Default 20.
    time_limit : float or None
        None: 3 x the planned makespan (Steiner robots included) plus a margin.
    radius : float or None
        Simulated disc radius.  None: the instance's radius; for point robots the plan's
        radius, else 0.5% of the domain's diagonal (:mod:`swarmsim.simulation.radius`).
        For point robots the schedule must be planned for that radius: one planned for
        points is re-planned (same planner, metric and options).  For disc robots another
        value simulates discs of that radius along the plan made for theirs (a mismatch,
        for robustness experiments).
    seed : int
        Seeds the velocity noise (the only randomness).  Default 0.
    stuck_time : float or None
        A robot with less than 0.1 r of progress along its route for this long is stuck.
        None: ``max(50 dt, 0.02 diagonal / speed)``.
    noise : float
        Standard deviation of a random velocity added to every command, as a fraction of
        the speed.  Default 0.
    catch_up : float
        Extra speed (fraction of the speed) with which a robot woken inside a step makes
        up for the rest of that step.  Default 0.25; 0 turns it off.
    iterations : int
        pymunk solver iterations, > 0.  Default 10.
    finish_routes : bool
        Run on after everyone is awake until every route is finished (robots walk back
        home).  Default False: the run ends at the last wake.
    sight_range : float or None
        How far robots see (the sight trigger, and the visibility metric of the plan): a
        visibility plan made for another range is re-planned for this one (same planner,
        metric and options).  None: the instance's ``sight_range``.

    Raises
    ------
    SimulationError
        A value of the wrong type or out of range, naming the setting.
    """

    trigger: str | None = None
    ghost: bool = False
    dt: float | None = None
    frame_rate: float = 20.0
    time_limit: float | None = None
    radius: float | None = None
    seed: int = 0
    stuck_time: float | None = None
    noise: float = 0.0
    catch_up: float = 0.25
    iterations: int = 10
    finish_routes: bool = False
    sight_range: float | None = None

    # Whether a radius of 0 is valid (a recording of point robots drawn as points).
    _ZERO_RADIUS: ClassVar[bool] = False

    def __post_init__(self) -> None:
        # The order of the checks fixes which message a table with several mistakes gets.
        if self.trigger is not None and (
            not isinstance(self.trigger, str) or self.trigger not in _WAKE_TRIGGERS
        ):
            raise SimulationError(
                f"simulation setting 'trigger' must be 'contact' or 'sight', got {self.trigger!r}"
            )
        _check_bool("finish_routes", self.finish_routes)
        _check_bool("ghost", self.ghost)
        for name in _POSITIVE:
            value = getattr(self, name)
            if value is not None or name == "frame_rate":
                positive = not (name == "radius" and self._ZERO_RADIUS)
                object.__setattr__(self, name, _check_number(name, value, positive=positive))
        for name in ("noise", "catch_up"):
            object.__setattr__(self, name, _check_number(name, getattr(self, name), positive=False))
        object.__setattr__(
            self, "iterations", _check_number("iterations", self.iterations, integer=True)
        )
        object.__setattr__(
            self, "seed", _check_number("seed", self.seed, positive=False, integer=True)
        )

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The setting names, in order."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def from_layers(cls, *layers: Mapping[str, Any] | SimulationSettings | None) -> Self:
        """Merge setting tables, later ones winning, and validate the result.

        Parameters
        ----------
        *layers : Mapping, SimulationSettings or None
            Tables of settings (a ``[simulation]`` table, ``-S`` options, keyword
            arguments).  ``None`` values (and ``None`` layers) are skipped, so that an
            option left unset does not hide a table's value.  A settings object is a
            complete layer: all its values count, defaults included (its ``None`` ones are
            skipped); give a mapping to change only some settings.

        Returns
        -------
        SimulationSettings (or the subclass it is called on)

        Raises
        ------
        SimulationError
            An unknown setting (with the nearest valid name suggested) or a bad value.
        """
        valid = cls.names()
        merged: dict[str, Any] = {}
        for layer in layers:
            table = layer.to_dict() if isinstance(layer, SimulationSettings) else (layer or {})
            for key, value in table.items():
                if key not in valid:
                    close = difflib.get_close_matches(key, list(valid), n=1)
                    hint = f"; did you mean {close[0]!r}?" if close else ""
                    raise SimulationError(
                        f"unknown simulation setting {key!r}{hint} (valid: {', '.join(valid)})"
                    )
                if value is not None:
                    merged[key] = value
        return cls(**merged)

    def replace(self, **changes: Any) -> Self:
        """A copy with some settings changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The settings as a JSON-able dict, keys in field order; ``sight_range`` only when
        set (unlimited sight leaves the dict as it was before ranges existed)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        if out["sight_range"] is None:
            del out["sight_range"]
        return out


@dataclass(frozen=True)
class RunSettings(SimulationSettings):
    """The settings one run used: every derived value filled in, and how the radius came.

    Built by :func:`swarmsim.simulation.run.prepare`; a hand-made
    :class:`~swarmsim.simulation.Recording` may leave values unknown (``None``) and give
    radius 0 (robots drawn as points).

    Attributes
    ----------
    scenario_radius : float or None
        The instance's radius (0 for point robots).
    planned_radius : float or None
        The radius the executed schedule was planned for.
    replanned : bool or None
        Whether :func:`~swarmsim.simulation.simulate` re-planned a point-robot schedule for
        the simulation radius.
    path_tolerance : float or None
        A robot within this distance of its carrot is on its path.
    """

    scenario_radius: float | None = None
    planned_radius: float | None = None
    replanned: bool | None = None
    path_tolerance: float | None = None

    _ZERO_RADIUS: ClassVar[bool] = True

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("scenario_radius", "planned_radius", "path_tolerance"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _check_number(name, value, positive=False))
        if self.replanned is not None:
            _check_bool("replanned", self.replanned)
