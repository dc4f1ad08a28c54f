"""The one exception tree of swarmsim.

Every error a user can cause derives from :class:`SwarmsimError`; the ones raised while
validating input at a boundary also derive from :class:`ValueError`, so that generic code
that catches ``ValueError`` keeps working.  The CLI turns any ``SwarmsimError`` into one line
on stderr and exit code 2.
"""

from __future__ import annotations

__all__ = [
    "InvalidDomainError",
    "InvalidInstanceError",
    "PlannerError",
    "ScenarioError",
    "ScheduleError",
    "StudyError",
    "SwarmsimError",
    "UnreachableError",
]


class SwarmsimError(Exception):
    """Base class of every error swarmsim raises on purpose."""


class InvalidDomainError(SwarmsimError, ValueError):
    """The polygonal domain is not valid (self-intersection, bad holes, too few vertices...)."""


class InvalidInstanceError(SwarmsimError, ValueError):
    """Robots, awake set, radius or speed do not describe a valid instance."""


class UnreachableError(InvalidInstanceError):
    """A robot cannot be reached from any initially awake robot through the free space.

    Attributes
    ----------
    robots : tuple of int
        Indices of the unreachable robots.
    """

    def __init__(self, message: str, robots: tuple[int, ...] = ()) -> None:
        super().__init__(message)
        self.robots = tuple(robots)


class ScenarioError(SwarmsimError, ValueError):
    """A scenario file is malformed.

    The message has the form ``"<file>: <field>: <what is wrong>"``.

    Attributes
    ----------
    path : str or None
        The scenario file, when known.
    field : str or None
        The dotted field name (``"robots.radius"``, ``"domain.holes[2]"``), when known.
    """

    def __init__(self, what: str, *, path: str | None = None, field: str | None = None) -> None:
        parts = [p for p in (path, field) if p]
        super().__init__(": ".join([*parts, what]))
        self.path = path
        self.field = field
        self.what = what


class ScheduleError(SwarmsimError, ValueError):
    """A schedule is inconsistent with its instance (found by :func:`swarmsim.verify`)."""


class PlannerError(SwarmsimError, ValueError):
    """A planner was asked for something it cannot do (unknown method or option, limits)."""


class StudyError(SwarmsimError, ValueError):
    """A study file is malformed, or a sweep cannot run as asked (bad output folder...).

    The message has the form ``"<file>: <field>: <what is wrong>"``, like
    :class:`ScenarioError`.

    Attributes
    ----------
    path : str or None
        The study file or output folder, when known.
    field : str or None
        The dotted field name (``"study.planners.cfa.spanner"``), when known.
    """

    def __init__(self, what: str, *, path: str | None = None, field: str | None = None) -> None:
        parts = [p for p in (path, field) if p]
        super().__init__(": ".join([*parts, what]))
        self.path = path
        self.field = field
        self.what = what
