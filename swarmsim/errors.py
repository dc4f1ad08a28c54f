"""The one exception tree of swarmsim.

Every error a user can cause derives from :class:`SwarmsimError`; the ones raised while
validating input at a boundary also derive from :class:`ValueError`, so that generic code
that catches ``ValueError`` keeps working.  The CLI turns any ``SwarmsimError`` into one line
on stderr and exit code 2.

The tree::

    SwarmsimError
    ├── InvalidDomainError        the polygonal domain          (geometry.domain)
    │   └── RingError             one ring, before the domain names it (geometry.rings)
    ├── InvalidInstanceError      robots, awake set, radius, speed (instance)
    │   └── UnreachableError      a robot no awake robot can reach
    ├── ScenarioError             a scenario file: "<file>: <field>: <what>" (scenario)
    ├── ScheduleError             a schedule that does not fit its instance (schedule.verify)
    ├── PlannerError              a planner asked for what it cannot do (planners)
    ├── SimulationError           a simulation setting or radius (simulation)
    ├── RecordingError            a recording file or an inconsistent Recording
    ├── ReportError               a malformed Report JSON (report)
    ├── RenderError               a size, frame rate, extension or undrawable value (render)
    ├── OutputError               an output path that cannot be written (io, render)
    ├── MemoryBudgetError         work that would need more memory than the budget (memory)
    ├── CliError                  a malformed command-line argument (cli)
    └── StudyError                a study file or sweep folder: "<file>: <field>: <what>" (study)

Every class except :class:`SwarmsimError` itself also derives from :class:`ValueError`.
The modules named above re-export the classes they raise, so that
``from swarmsim.io import OutputError`` keeps working.
"""

from __future__ import annotations

__all__ = [
    "CliError",
    "InvalidDomainError",
    "InvalidInstanceError",
    "MemoryBudgetError",
    "OutputError",
    "PlannerError",
    "RecordingError",
    "RenderError",
    "ReportError",
    "RingError",
    "ScenarioError",
    "ScheduleError",
    "SimulationError",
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


class _FileFieldError(SwarmsimError, ValueError):
    """A mistake in an input file, told as ``"<file>: <field>: <what is wrong>"``.

    The shared form of :class:`ScenarioError` and :class:`StudyError`; the parts that are
    not known (``None`` or empty) are left out.

    Parameters
    ----------
    what : str
        What is wrong.
    path : str, optional
        The file (or folder) the mistake is in.
    field : str, optional
        The dotted field name.
    """

    def __init__(self, what: str, *, path: str | None = None, field: str | None = None) -> None:
        parts = [p for p in (path, field) if p]
        super().__init__(": ".join([*parts, what]))
        self.path = path
        self.field = field
        self.what = what


class ScenarioError(_FileFieldError):
    """A scenario file is malformed.

    The message has the form ``"<file>: <field>: <what is wrong>"``.

    Attributes
    ----------
    path : str or None
        The scenario file, when known.
    field : str or None
        The dotted field name (``"robots.radius"``, ``"domain.holes[2]"``), when known.
    """


class ScheduleError(SwarmsimError, ValueError):
    """A schedule is inconsistent with its instance (found by :func:`swarmsim.verify`)."""


class PlannerError(SwarmsimError, ValueError):
    """A planner was asked for something it cannot do (unknown method or option, limits)."""


class RingError(InvalidDomainError):
    """A ring cannot be normalised; the message says why (the caller adds which ring)."""


class SimulationError(SwarmsimError, ValueError):
    """The simulation cannot run as asked (bad setting, radius that does not fit...)."""


class RecordingError(SwarmsimError, ValueError):
    """A recording file is missing, unreadable or corrupt, or a Recording is inconsistent."""


class ReportError(SwarmsimError, ValueError):
    """A Report JSON cannot be read back (wrong format tag, missing key, wrong type)."""


class RenderError(SwarmsimError, ValueError):
    """Something cannot be rendered as asked: a size, frame rate, extension or recording."""


class OutputError(SwarmsimError, ValueError):
    """An output file cannot be written where asked."""


class MemoryBudgetError(SwarmsimError, ValueError):
    """Work that would need more memory than the budget (:mod:`swarmsim.memory`), refused
    before it starts."""


class CliError(SwarmsimError, ValueError):
    """A command-line argument is malformed."""


class StudyError(_FileFieldError):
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
