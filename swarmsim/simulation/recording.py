"""What a simulation run leaves behind: frames, wake events, and the settings that made them.

A :class:`Recording` is a plain value (frozen, read-only arrays) that the renderer and the
report read; it knows nothing of pymunk.  It is saved as one ``.npz`` file (numpy arrays
only, no pickles): the schedule and the settings as JSON text, the domain as its rings.

File layout (``format`` = ``"swarmsim.recording/1"``)::

    format         0-d str      the format tag
    times          (F,)         frame times
    positions      (F, M, 2)    robot centres per frame
    wake_time      (M,)         executed wake times (inf: never woken)
    woken_by       (M,)         int64, -1 (NOBODY): never woken / initially awake
    trigger        (M,)         int8, 0 none, 1 contact, 2 sight (index into TRIGGERS)
    stuck          (M,)         bool
    outer          (V, 2)       the domain's outer ring
    holes          (H, 2)       every hole's vertices, concatenated
    hole_sizes     (K,)         int64, vertices per hole
    schedule       0-d str      the Schedule JSON
    settings       0-d str      JSON object (RunSettings.to_dict)
    stats          0-d str      JSON object (RunStats.to_dict; {} for a hand-made recording)
"""

from __future__ import annotations

import io
import json
import math
import os
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsim.errors import RecordingError, ScheduleError, SwarmsimError
from swarmsim.geometry.domain import Domain
from swarmsim.io import atomic_output
from swarmsim.schedule import Schedule
from swarmsim.simulation.settings import TRIGGERS, RunSettings
from swarmsim.simulation.stats import RunStats

__all__ = ["FORMAT", "TRIGGERS", "Recording", "RecordingError"]

FORMAT = "swarmsim.recording/1"

_ARRAYS = ("times", "positions", "wake_time", "woken_by", "trigger", "stuck")
_TEXTS = ("format", "schedule", "settings", "stats")
_RINGS = ("outer", "holes", "hole_sizes")


def _ro(a: ArrayLike, dtype: Any) -> NDArray[Any]:
    out = np.array(a, dtype=dtype)
    out.setflags(write=False)
    return out


def _plain(value: Any) -> Any:
    """A deep copy of ``value`` with mappings as dicts and tuples as lists (JSON's model)."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _dumps(value: Any) -> str:
    """JSON text in which non-finite floats survive (as the strings JSON cannot hold)."""

    def enc(v: Any) -> Any:
        if isinstance(v, float) and not math.isfinite(v):
            return {"__float__": repr(v)}
        if isinstance(v, dict):
            return {k: enc(x) for k, x in v.items()}
        if isinstance(v, list):
            return [enc(x) for x in v]
        return v

    return json.dumps(enc(_plain(value)), allow_nan=False, sort_keys=False)


def _loads(text: str) -> Any:
    def dec(obj: dict[str, Any]) -> Any:
        if set(obj) == {"__float__"}:
            return float(obj["__float__"])
        return obj

    return json.loads(text, object_hook=dec)


@dataclass(frozen=True, eq=False)
class Recording:
    """One simulation run: frames, executed wake events, and what produced them.

    Attributes
    ----------
    times : ndarray of shape (F,), float64
        Frame times, at ``settings["frame_rate"]`` frames per time unit (independent of the
        physics step ``dt``), starting at 0; the last frame is the end of the run.
    positions : ndarray of shape (F, M, 2), float64
        Robot centres per frame, for all M robots of the schedule (scenario robots first,
        then Steiner robots).
    wake_time : ndarray of shape (M,), float64
        Executed wake time; ``inf`` if never woken, 0 for the initially awake.
    woken_by : ndarray of shape (M,), int64
        The robot that woke each robot; :data:`~swarmsim.schedule.NOBODY` (-1) if never
        woken or initially awake.
    trigger : ndarray of shape (M,), int8
        How each robot was woken: 0 none (or initially awake), 1 contact, 2 sight
        (:data:`TRIGGERS`).
    stuck : ndarray of shape (M,), bool
        Robots that made no progress along their route for ``settings["stuck_time"]`` when
        the run ended.
    schedule : Schedule
        The executed schedule (planned paths and times).
    domain : Domain
    settings : RunSettings
        The settings of the run (trigger, ghost, dt, frame_rate, time_limit, radius, seed,
        ...).  A mapping is read with :meth:`RunSettings.from_layers` (a hand-made
        recording may give only some, e.g. ``{"radius": 0.3}``).
    stats : RunStats or None
        Counters of the run (steps, end time and reason, wall penetrations, versions);
        None for a hand-made recording.  A mapping is read with :meth:`RunStats.from_dict`
        (an empty one means None).

    Raises
    ------
    RecordingError
        On construction, when the arrays' shapes disagree with each other or the schedule.
    """

    times: NDArray[np.float64]
    positions: NDArray[np.float64]
    wake_time: NDArray[np.float64]
    woken_by: NDArray[np.int64]
    trigger: NDArray[np.int8]
    stuck: NDArray[np.bool_]
    schedule: Schedule
    domain: Domain
    settings: RunSettings = field(default_factory=RunSettings)
    stats: RunStats | None = None

    def __post_init__(self) -> None:
        conv = {
            "times": np.float64,
            "positions": np.float64,
            "wake_time": np.float64,
            "woken_by": np.int64,
            "trigger": np.int8,
            "stuck": np.bool_,
        }
        for name, dtype in conv.items():
            object.__setattr__(self, name, _ro(getattr(self, name), dtype))
        try:
            if not isinstance(self.settings, RunSettings):
                object.__setattr__(self, "settings", RunSettings.from_layers(self.settings))
            if isinstance(self.stats, Mapping):
                stats = RunStats.from_dict(self.stats) if self.stats else None
                object.__setattr__(self, "stats", stats)
        except SwarmsimError as exc:
            raise RecordingError(f"inconsistent recording: {exc}") from None
        m = self.schedule.n_robots
        f = len(self.times) if self.times.ndim == 1 else -1
        problems = []
        if self.times.ndim != 1:
            problems.append(f"times has shape {self.times.shape}, expected (F,)")
        if self.positions.shape != (f, m, 2):
            problems.append(f"positions has shape {self.positions.shape}, expected ({f}, {m}, 2)")
        for name in ("wake_time", "woken_by", "trigger", "stuck"):
            if getattr(self, name).shape != (m,):
                problems.append(f"{name} has shape {getattr(self, name).shape}, expected ({m},)")
        if problems:
            raise RecordingError("inconsistent recording: " + "; ".join(problems))

    # -- views ---------------------------------------------------------------------------
    @property
    def n_robots(self) -> int:
        """M, the number of robots (Steiner robots included)."""
        return self.schedule.n_robots

    @property
    def n_frames(self) -> int:
        return len(self.times)

    def trigger_name(self, i: int) -> str:
        """``"none"``, ``"contact"`` or ``"sight"`` for robot ``i``."""
        return TRIGGERS[int(self.trigger[i])]

    def report(self) -> dict[str, Any]:
        """The Report JSON of this run, as a dict (a convenience for JSON consumers).

        ``swarmsim.report.build_report(recording)`` gives the typed
        :class:`~swarmsim.report.Report`; this is its :meth:`~swarmsim.report.Report.to_dict`.
        """
        # Imported here: the report module reads recordings through a protocol and does not
        # import this module, so the dependency runs one way only.
        from swarmsim.report import build_report

        return build_report(self).to_dict()

    # -- files ---------------------------------------------------------------------------
    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the recording to ``path`` (``.npz``) atomically.

        The file is written under a temporary name in the same folder, then renamed, so
        that a reader never sees half a file.

        Raises
        ------
        RecordingError
            The folder does not exist or is not writable.
        """
        p = Path(path)
        parent = p.parent if str(p.parent) else Path(".")
        if not parent.is_dir():
            raise RecordingError(f"{p}: folder {parent} does not exist")
        holes = list(self.domain.holes)
        arrays: dict[str, NDArray[Any]] = {
            "format": np.array(FORMAT),
            "times": np.asarray(self.times),
            "positions": np.asarray(self.positions),
            "wake_time": np.asarray(self.wake_time),
            "woken_by": np.asarray(self.woken_by),
            "trigger": np.asarray(self.trigger),
            "stuck": np.asarray(self.stuck),
            "outer": np.asarray(self.domain.outer),
            "holes": np.concatenate(holes) if holes else np.zeros((0, 2)),
            "hole_sizes": np.array([len(h) for h in holes], dtype=np.int64),
            "schedule": np.array(_dumps(self.schedule.to_dict())),
            "settings": np.array(_dumps(self.settings.to_dict())),
            "stats": np.array(_dumps(self.stats.to_dict() if self.stats is not None else {})),
        }
        with atomic_output(p) as tmp, open(tmp, "wb") as fh:
            np.savez(fh, allow_pickle=False, **arrays)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Recording:
        """Read a recording written by :meth:`save`.

        Raises
        ------
        RecordingError
            Naming the file and what is missing or corrupt: no such file, not an ``.npz``
            archive, a wrong format tag, a missing array, bad JSON, or shapes that disagree.
        """
        name = os.fsdecode(path)
        data = _read_archive(name)
        texts: dict[str, Any] = {}
        for key in ("schedule", "settings", "stats"):
            try:
                texts[key] = _loads(str(data[key]))
            except (json.JSONDecodeError, ValueError) as exc:
                raise RecordingError(f"{name}: corrupt {key} JSON: {exc}") from None
        try:
            schedule = Schedule.from_dict(texts["schedule"])
        except ScheduleError as exc:
            raise RecordingError(f"{name}: corrupt schedule: {exc}") from None
        domain = _read_domain(name, data)
        for key in ("settings", "stats"):
            if not isinstance(texts[key], dict):
                raise RecordingError(f"{name}: corrupt {key}: expected a JSON object")
        try:
            settings = RunSettings.from_layers(texts["settings"])
        except SwarmsimError as exc:
            raise RecordingError(f"{name}: corrupt settings: {exc}") from None
        try:
            stats = RunStats.from_dict(texts["stats"]) if texts["stats"] else None
        except RecordingError as exc:
            raise RecordingError(f"{name}: corrupt {exc}") from None
        try:
            return cls(
                times=data["times"],
                positions=data["positions"],
                wake_time=data["wake_time"],
                woken_by=data["woken_by"],
                trigger=data["trigger"],
                stuck=data["stuck"],
                schedule=schedule,
                domain=domain,
                settings=settings,
                stats=stats,
            )
        except RecordingError as exc:
            raise RecordingError(f"{name}: {exc}") from None

    def __repr__(self) -> str:
        awake = int(np.isfinite(self.wake_time).sum())
        return (
            f"Recording(robots={self.n_robots}, frames={self.n_frames}, "
            f"awake={awake}/{self.n_robots}, trigger={self.settings.trigger!r})"
        )


def _read_archive(name: str) -> dict[str, NDArray[Any]]:
    """Every entry of the ``.npz`` file ``name``, checked for the format tag and entries."""
    try:
        raw = Path(name).read_bytes()
    except FileNotFoundError:
        raise RecordingError(f"{name}: no such file") from None
    except IsADirectoryError:
        raise RecordingError(f"{name}: is a folder, not a recording") from None
    except OSError as exc:
        raise RecordingError(f"{name}: cannot read the file: {exc.strerror or exc}") from None
    try:
        npz = np.load(io.BytesIO(raw), allow_pickle=False)
    except (ValueError, OSError, zipfile.BadZipFile, EOFError) as exc:
        raise RecordingError(f"{name}: not a swarmsim recording (.npz): {exc}") from None
    if not isinstance(npz, np.lib.npyio.NpzFile):
        raise RecordingError(f"{name}: not a swarmsim recording (.npz archive expected)")
    with npz:
        missing = [k for k in (*_TEXTS, *_ARRAYS, *_RINGS) if k not in npz.files]
        if "format" in missing:
            raise RecordingError(f"{name}: not a swarmsim recording (no 'format' entry)")
        try:
            data = {k: npz[k] for k in npz.files}
        except (ValueError, OSError, zipfile.BadZipFile, EOFError) as exc:
            raise RecordingError(f"{name}: corrupt archive: {exc}") from None
    tag = str(data["format"])
    if tag != FORMAT:
        raise RecordingError(f"{name}: format {tag!r} is not {FORMAT!r}")
    if missing:
        raise RecordingError(f"{name}: corrupt recording: missing {', '.join(missing)}")
    return data


def _read_domain(name: str, data: Mapping[str, NDArray[Any]]) -> Domain:
    """The domain of a recording file's rings."""
    try:
        sizes = np.asarray(data["hole_sizes"], dtype=np.int64)
        flat = np.asarray(data["holes"], dtype=np.float64).reshape(-1, 2)
        if sizes.sum() != len(flat) or (sizes < 0).any():
            raise ValueError("hole sizes do not match the hole vertices")
        holes = np.split(flat, np.cumsum(sizes)[:-1]) if len(sizes) else []
        return Domain(np.asarray(data["outer"], dtype=np.float64), holes)
    except (ValueError, SwarmsimError) as exc:
        raise RecordingError(f"{name}: corrupt domain: {exc}") from None
