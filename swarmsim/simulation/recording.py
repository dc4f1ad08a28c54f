"""What a simulation run leaves behind: frames, wake events, and the settings that made them.

A :class:`Recording` is a plain value (frozen, read-only arrays) that the renderer and the
report read; it knows nothing of pymunk.  It is saved as one ``.npz`` file (numpy arrays
only, no pickles): the schedule and the settings as JSON text, the domain as its rings.

File layout (``format`` = ``"swarmsim.recording/1"``)::

    format         0-d str      the format tag
    times          (F,)         frame times
    positions      (F, M, 2)    robot centres per frame (float32; float64 in older files)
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

Frames are what a run's memory would grow with (M x 2 numbers, 20 times per time unit), so
a run hands them to a *frame store* as it makes them: :class:`FrameBuffer` keeps them in a
preallocated float32 array that grows by doubling; :class:`FrameFile` writes them to disk
as they come, and at the end into the recording file (the archive is uncompressed, so the
positions member is one contiguous array).  :meth:`Recording.load` memory-maps that member
instead of reading it, and :meth:`Recording.save` writes it in chunks: a recording far
larger than memory can be saved, loaded and drawn frame by frame.  Float32 positions are
exact to about 1e-7 of the domain's size, far below a pixel; report values come from the
wake events (float64), never from frames.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import struct
import tempfile
import weakref
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsim.errors import RecordingError, ScheduleError, SwarmsimError
from swarmsim.geometry.domain import Domain
from swarmsim.io import OutputError, open_output
from swarmsim.schedule import Schedule
from swarmsim.simulation.settings import TRIGGERS, RunSettings
from swarmsim.simulation.stats import RunStats

__all__ = ["FORMAT", "TRIGGERS", "FrameBuffer", "FrameFile", "Recording", "RecordingError"]

FORMAT = "swarmsim.recording/1"

_ARRAYS = ("times", "positions", "wake_time", "woken_by", "trigger", "stuck")
_TEXTS = ("format", "schedule", "settings", "stats")
_RINGS = ("outer", "holes", "hole_sizes")


def _ro(a: ArrayLike, dtype: Any) -> NDArray[Any]:
    out = np.array(a, dtype=dtype)
    out.setflags(write=False)
    return out


def _ro_frames(a: ArrayLike) -> NDArray[np.floating[Any]]:
    """Positions as float32 or float64, not copied when already read-only (a frame store's
    buffer or a memory-mapped file: the big array of a recording)."""
    arr = np.asanyarray(a)
    if arr.dtype not in (np.float32, np.float64):
        return _ro(arr, np.float64)
    if arr.flags.writeable:
        return _ro(arr, arr.dtype)
    return arr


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
    positions : ndarray of shape (F, M, 2), float32 or float64
        Robot centres per frame, for all M robots of the schedule (scenario robots first,
        then Steiner robots).  A simulation's recording has float32 frames (in memory, or
        memory-mapped from the file it was streamed to); F may be 0 (a run asked for no
        frames).  Other float arrays are kept as float64, other types converted to it.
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
    positions: NDArray[np.floating[Any]]
    wake_time: NDArray[np.float64]
    woken_by: NDArray[np.int64]
    trigger: NDArray[np.int8]
    stuck: NDArray[np.bool_]
    schedule: Schedule
    domain: Domain
    settings: RunSettings = field(default_factory=RunSettings)
    stats: RunStats | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "positions", _ro_frames(self.positions))
        conv = {
            "times": np.float64,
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
        """Write the recording to ``path`` (``.npz``) by :mod:`swarmsim.io`'s rules.

        A regular file is written under a temporary name in the same folder, then renamed,
        so that a reader never sees half a file; a FIFO or device is written through.
        Memory-mapped positions are written by numpy in chunks, never read whole.

        Raises
        ------
        RecordingError
            The path cannot take an output (a folder, a missing folder...).
        """
        p = Path(path)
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
        try:
            with open_output(p, "wb") as fh:
                np.savez(fh, allow_pickle=False, **arrays)
        except OutputError as exc:
            raise RecordingError(str(exc)) from None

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


class FrameBuffer:
    """Frames kept in memory: a preallocated float32 array that grows by doubling.

    Parameters
    ----------
    n_robots : int
        M, the robots per frame.
    capacity : int
        Frames to allocate for at first (an estimate of the run's length).

    Memory: 8 M bytes per frame held, at most twice what the run needs (and three times
    for the moment of a growth copy); never a list of per-frame arrays.
    """

    def __init__(self, n_robots: int, capacity: int) -> None:
        self._buf = np.empty((max(int(capacity), 2), int(n_robots), 2), dtype=np.float32)
        self.count = 0

    def _room(self, frames: int) -> None:
        if frames > len(self._buf):
            grown = np.empty((max(frames, 2 * len(self._buf)), *self._buf.shape[1:]), np.float32)
            grown[: self.count] = self._buf[: self.count]
            self._buf = grown

    def add(self, frame: NDArray[np.float64]) -> None:
        """Append one frame, shape (M, 2) (converted to float32)."""
        self._room(self.count + 1)
        self._buf[self.count] = frame
        self.count += 1

    def frames(self, last: NDArray[np.float64] | None = None, *, final: bool) -> NDArray[Any]:
        """The frames so far, and ``last`` after them (not kept: frames added later follow
        the ones added before), shape (F, M, 2), float32, read-only.

        ``final``: nothing will be added any more, so the buffer itself is handed out;
        otherwise a copy.
        """
        n = self.count
        if last is not None:
            self._room(n + 1)
            self._buf[n] = last
            n += 1
        out = self._buf[:n] if final else self._buf[:n].copy()
        out.flags.writeable = False
        return out


class FrameFile:
    """Frames written to disk as they are made, then into the recording file at ``path``.

    The frames go, in float32 and in chunks of at most 8 MiB, to a temporary file beside
    ``path`` (same folder, so nothing crosses file systems); :meth:`save` writes the
    recording there atomically and returns it with its positions memory-mapped from it.
    The temporary file is removed by :meth:`close` (or when the store is garbage
    collected); a run that fails leaves nothing behind.

    Parameters
    ----------
    path : path-like
        The recording file to write (``.npz``).
    n_robots : int

    Raises
    ------
    RecordingError
        The folder does not exist or is not writable (before anything is simulated).
    """

    _CHUNK_BYTES = 8 << 20

    def __init__(self, path: str | os.PathLike[str], n_robots: int) -> None:
        p = Path(path)
        parent = p.parent if str(p.parent) else Path(".")
        if not parent.is_dir():
            raise RecordingError(f"{p}: folder {parent} does not exist")
        try:
            fd, raw = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".frames.part", dir=parent)
        except OSError as exc:
            raise RecordingError(f"{p}: cannot write there ({exc.strerror})") from None
        self.path = p
        self._fd = fd
        self._raw = raw
        self._m = int(n_robots)
        self._frame_bytes = 8 * self._m
        per_chunk = max(1, self._CHUNK_BYTES // max(self._frame_bytes, 1))
        self._chunk = np.empty((per_chunk, self._m, 2), dtype=np.float32)
        self._in_chunk = 0
        self.count = 0
        self._finalizer = weakref.finalize(self, _discard, fd, raw)

    def add(self, frame: NDArray[np.float64]) -> None:
        """Append one frame, shape (M, 2) (converted to float32)."""
        self._chunk[self._in_chunk] = frame
        self._in_chunk += 1
        self.count += 1
        if self._in_chunk == len(self._chunk):
            self._flush()

    def _flush(self) -> None:
        k = self._in_chunk
        if k:
            at = (self.count - k) * self._frame_bytes
            _write_at(self._fd, self._chunk[:k].data.cast("B"), at)
            self._in_chunk = 0

    def frames(self, last: NDArray[np.float64] | None = None) -> NDArray[Any]:
        """The frames so far and ``last`` after them (overwritten by the next frame added),
        as a read-only memory map of the temporary file, shape (F, M, 2), float32."""
        self._flush()
        n = self.count
        if last is not None:
            tail = np.ascontiguousarray(last, dtype=np.float32)
            _write_at(self._fd, tail.data.cast("B"), n * self._frame_bytes)
            n += 1
        if not n or not self._m:
            return np.zeros((n, self._m, 2), dtype=np.float32)
        return np.memmap(self._raw, dtype=np.float32, mode="r", shape=(n, self._m, 2))

    def save(self, recording: Recording) -> Recording:
        """Write ``recording`` (its positions those of :meth:`frames`) to :attr:`path`;
        the same recording, its positions memory-mapped from the file written."""
        recording.save(self.path)
        if not self.path.is_file():
            # A FIFO or a device was written through: there is nothing to map back.
            return recording
        with zipfile.ZipFile(self.path) as zf:
            mapped = _mapped_member(os.fspath(self.path), zf, "positions.npy")
        if mapped is None:
            return recording
        return dataclasses.replace(recording, positions=mapped)

    def close(self) -> None:
        """Remove the temporary frames file (the recording file, once saved, stays)."""
        self._finalizer()


def _write_at(fd: int, data: memoryview, offset: int) -> None:
    while len(data):
        done = os.pwrite(fd, data, offset)
        data, offset = data[done:], offset + done


def _discard(fd: int, raw: str) -> None:
    try:
        os.close(fd)
    finally:
        Path(raw).unlink(missing_ok=True)


@dataclass(frozen=True)
class _Member:
    """One array of a recording archive, as its headers describe it (nothing decompressed)."""

    shape: tuple[int, ...]
    dtype: np.dtype[Any]
    packed: int  # bytes in the archive
    size: int  # bytes once decompressed


# Kinds of dtype each member may have (numpy's dtype.kind letters).
_KINDS = {
    "times": "fiu",
    "positions": "fiu",
    "wake_time": "fiu",
    "woken_by": "iu",
    "trigger": "iu",
    "stuck": "biu",
    "outer": "fiu",
    "holes": "fiu",
    "hole_sizes": "iu",
    **{k: "U" for k in _TEXTS},
}
# A member that decompresses to more than this many times its packed size, and to more
# than _BOMB_FLOOR bytes, is refused: np.savez stores arrays as they are (1:1), and
# compressed floats of a real run shrink a few times at most.
_BOMB_RATIO = 100
_BOMB_FLOOR = 64 << 20


def _members(name: str, zf: zipfile.ZipFile) -> dict[str, _Member]:
    """The header of every member the format knows, read without decompressing its data."""
    out: dict[str, _Member] = {}
    for info in zf.infolist():
        key = info.filename.removesuffix(".npy")
        if key not in _KINDS:
            continue  # unknown members are never read
        try:
            with zf.open(info) as fh:
                version = np.lib.format.read_magic(fh)
                if version == (1, 0):
                    shape, _fortran, dtype = np.lib.format.read_array_header_1_0(fh)
                elif version == (2, 0):
                    shape, _fortran, dtype = np.lib.format.read_array_header_2_0(fh)
                else:
                    raise ValueError(f"unsupported .npy version {version}")
                header = fh.tell()
        except (ValueError, OSError, zipfile.BadZipFile, EOFError) as exc:
            raise RecordingError(f"{name}: corrupt entry {key!r}: {exc}") from None
        if dtype.hasobject:
            raise RecordingError(f"{name}: entry {key!r} holds Python objects, not numbers")
        size = header + math.prod(shape) * dtype.itemsize
        if size != info.file_size:
            raise RecordingError(
                f"{name}: corrupt entry {key!r}: its header describes {size} bytes, the "
                f"archive holds {info.file_size}"
            )
        out[key] = _Member(tuple(shape), dtype, info.compress_size, info.file_size)
    return out


def _check_members(name: str, members: Mapping[str, _Member]) -> None:
    """Refuse, before decompressing anything, members of the wrong kind or shape, shapes
    that disagree, a zip bomb, or more than the memory budget."""
    from swarmsim.memory import require

    for key, m in members.items():
        if m.dtype.kind not in _KINDS[key]:
            what = "text" if _KINDS[key] == "U" else "numbers"
            raise RecordingError(f"{name}: entry {key!r} must hold {what}, not {m.dtype.str}")
        if m.size > _BOMB_FLOOR and m.size > _BOMB_RATIO * max(m.packed, 1):
            raise RecordingError(
                f"{name}: entry {key!r} would expand from {m.packed} to {m.size} bytes: "
                "not a recording swarmsim wrote"
            )
    want = {
        "times": 1,
        "positions": 3,
        "wake_time": 1,
        "woken_by": 1,
        "trigger": 1,
        "stuck": 1,
        "outer": 2,
        "holes": 2,
        "hole_sizes": 1,
        **{k: 0 for k in _TEXTS},
    }
    for key, ndim in want.items():
        if key in members and len(members[key].shape) != ndim:
            raise RecordingError(
                f"{name}: entry {key!r} has shape {members[key].shape}, expected {ndim} axes"
            )
    if {"times", "positions", "wake_time"} <= set(members):
        f, n = members["times"].shape[0], members["wake_time"].shape[0]
        problems = [
            f"{key} has shape {members[key].shape}, expected {shape}"
            for key, shape in (
                ("positions", (f, n, 2)),
                ("woken_by", (n,)),
                ("trigger", (n,)),
                ("stuck", (n,)),
            )
            if key in members and members[key].shape != shape
        ]
        if problems:
            raise RecordingError(f"{name}: inconsistent recording: " + "; ".join(problems))
    for key in ("outer", "holes"):
        if key in members and members[key].shape[1:] != (2,):
            raise RecordingError(f"{name}: entry {key!r} has shape {members[key].shape}")
    # Each array is read, then converted (a copy) once.
    total = 2 * sum(m.size for m in members.values())
    require(total, f"{name}: loading the recording", "the recording is too large for this budget")


def _read_archive(name: str) -> dict[str, NDArray[Any]]:
    """The entries of the ``.npz`` file ``name``, checked from their headers (kinds, shapes,
    sizes) before any data are decompressed, then for the format tag."""
    try:
        zf = zipfile.ZipFile(name)
    except FileNotFoundError:
        raise RecordingError(f"{name}: no such file") from None
    except IsADirectoryError:
        raise RecordingError(f"{name}: is a folder, not a recording") from None
    except (zipfile.BadZipFile, EOFError, ValueError) as exc:
        raise RecordingError(f"{name}: not a swarmsim recording (.npz): {exc}") from None
    except OSError as exc:
        raise RecordingError(f"{name}: cannot read the file: {exc.strerror or exc}") from None
    with zf:
        members = _members(name, zf)
        missing = [k for k in (*_TEXTS, *_ARRAYS, *_RINGS) if k not in members]
        if "format" in missing:
            raise RecordingError(f"{name}: not a swarmsim recording (no 'format' entry)")
        _check_members(name, members)
        try:
            data = {}
            for key in members:
                if key == "positions":
                    # Stored uncompressed (as save and numpy.savez write it): mapped, not read.
                    mapped = _mapped_member(name, zf, "positions.npy")
                    if mapped is not None:
                        data[key] = mapped
                        continue
                with zf.open(f"{key}.npy") as fh:
                    data[key] = np.lib.format.read_array(fh, allow_pickle=False)
        except (ValueError, OSError, zipfile.BadZipFile, EOFError, KeyError, struct.error) as exc:
            raise RecordingError(f"{name}: corrupt archive: {exc}") from None
    tag = str(data["format"])
    if tag != FORMAT:
        raise RecordingError(f"{name}: format {tag!r} is not {FORMAT!r}")
    if missing:
        raise RecordingError(f"{name}: corrupt recording: missing {', '.join(missing)}")
    return data


# The fixed part of a zip local file header, and where its name and extra lengths are.
_LOCAL_HEADER = 30
_LOCAL_SIGNATURE = b"PK\x03\x04"


def _mapped_member(name: str, zf: zipfile.ZipFile, member: str) -> NDArray[Any] | None:
    """The ``.npy`` member ``member`` of the zip file ``name`` as a read-only memory map.

    None where it cannot be mapped (compressed, empty, or a header version or dtype that
    only ``numpy.load`` reads); ValueError on a corrupt header or a truncated file.
    """
    info = zf.getinfo(member)
    if info.compress_type != zipfile.ZIP_STORED:
        return None
    with open(name, "rb") as fh:
        fh.seek(info.header_offset)
        local = fh.read(_LOCAL_HEADER)
        if len(local) < _LOCAL_HEADER or local[:4] != _LOCAL_SIGNATURE:
            raise ValueError(f"bad local header of {member}")
        n_name, n_extra = struct.unpack("<HH", local[26:30])
        fh.seek(info.header_offset + _LOCAL_HEADER + n_name + n_extra)
        version = np.lib.format.read_magic(fh)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(fh)
        elif version == (2, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(fh)
        else:
            return None
        offset = fh.tell()
    if dtype.hasobject or fortran or not math.prod(shape):
        return None
    return np.memmap(name, dtype=dtype, mode="r", offset=offset, shape=shape)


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
