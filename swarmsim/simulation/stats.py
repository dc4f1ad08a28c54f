"""Counters of one simulation run: :class:`RunStats`.

Built by :meth:`swarmsim.simulation.run.Simulation.recording`, stored in the
:class:`~swarmsim.simulation.Recording` (as the JSON object :meth:`RunStats.to_dict`) and
read by the report.  Nothing in it depends on the wall clock, so the same run gives the
same stats.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from swarmsim.errors import RecordingError

__all__ = ["END_REASONS", "RunStats"]

#: Why a run ended (``"stopped"``: a recording taken before the end).
END_REASONS = (
    "everyone awake",
    "every route finished",
    "time limit",
    "no robot moving",
    "every moving robot stuck",
    "stopped",
)


@dataclass(frozen=True)
class RunStats:
    """Counters of one run.

    Attributes
    ----------
    steps : int
        Physics steps taken.
    end_time : float
        Simulated time at the end (``steps * dt``).
    end_reason : str
        One of :data:`END_REASONS`.
    wall_penetrations : int
        Steps in which some disc overlapped a wall by more than 10% of its radius.
    max_wall_penetration : float
        The deepest overlap, as a fraction of the radius.
    skipped_legs : tuple of int, length M
        Per robot, the wake legs it skipped or turned back on because their target was
        already awake.
    versions : Mapping[str, str]
        ``swarmsim`` and ``pymunk`` versions, read-only.
    """

    steps: int
    end_time: float
    end_reason: str
    wall_penetrations: int
    max_wall_penetration: float
    skipped_legs: tuple[int, ...]
    versions: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "skipped_legs", tuple(int(k) for k in self.skipped_legs))
        object.__setattr__(
            self, "versions", MappingProxyType({str(k): str(v) for k, v in self.versions.items()})
        )

    def __reduce__(self) -> tuple[Any, ...]:
        # Read-only mappings do not pickle (a sweep ships values between processes).
        values = (getattr(self, f.name) for f in dataclasses.fields(self))
        return (
            type(self),
            tuple(dict(v) if isinstance(v, MappingProxyType) else v for v in values),
        )

    def to_dict(self) -> dict[str, Any]:
        """The stats as a JSON-able dict (the ``stats`` entry of a recording file)."""
        return {
            "steps": self.steps,
            "end_time": self.end_time,
            "end_reason": self.end_reason,
            "wall_penetrations": self.wall_penetrations,
            "max_wall_penetration": self.max_wall_penetration,
            "skipped_legs": list(self.skipped_legs),
            "versions": dict(self.versions),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunStats:
        """Read :meth:`to_dict` back.

        Raises
        ------
        RecordingError
            A missing or unknown key, or a value of the wrong type.
        """
        names = ("steps", "end_time", "end_reason", "wall_penetrations",
                 "max_wall_penetration", "skipped_legs", "versions")  # fmt: skip
        missing = [k for k in names if k not in data]
        extra = sorted(set(data) - set(names))
        if missing or extra:
            what = f"missing {', '.join(missing)}" if missing else f"unknown {', '.join(extra)}"
            raise RecordingError(f"stats: {what}")
        try:
            stats = cls(
                steps=_whole(data["steps"]),
                end_time=float(data["end_time"]),
                end_reason=str(data["end_reason"]),
                wall_penetrations=_whole(data["wall_penetrations"]),
                max_wall_penetration=float(data["max_wall_penetration"]),
                skipped_legs=tuple(_whole(k) for k in data["skipped_legs"]),
                versions=dict(data["versions"]),
            )
        except (TypeError, ValueError) as exc:
            raise RecordingError(f"stats: {exc}") from None
        if not math.isfinite(stats.end_time):
            raise RecordingError("stats: end_time must be finite")
        return stats


def _whole(value: Any) -> int:
    if isinstance(value, bool) or int(value) != value:
        raise ValueError(f"expected a whole number, got {value!r}")
    return int(value)
