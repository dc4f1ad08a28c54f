"""The 2017 freeze-tag-with-obstacles contest problem set, as swarmsim scenarios.

One problem per line: ``K: ROBOTS`` or ``K: ROBOTS#OBSTACLES``; ``ROBOTS`` a comma-separated
list of points ``(x,y)``, the first one awake; ``OBSTACLES`` a ``;``-separated list of
polygons, each a comma-separated list of at least three vertices. The obstacles are holes
in the unbounded plane, so the importer adds an outer box (the bounding box of everything,
enlarged by a margin) and merges obstacles that overlap or share an edge into one hole (the
domain model refuses overlapping holes). Robots are points (radius 0) moving at speed 1.

The set itself is in the repository, ``benchmarks/data/hackathon2017/robots.mat`` (see the
README beside it for its source).

Every line of the file is checked when it is read, whichever problem is asked for: a file
that is not UTF-8, cut short, or has a malformed point or polygon anywhere is refused with
a :class:`~swarmsim.errors.ScenarioError` of the form ``FILE: line K: what is wrong``.
"""

from __future__ import annotations

import logging
import os
import re
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.errors import GEOSException
from shapely.geometry import Polygon
from shapely.ops import unary_union

from swarmsim.errors import ScenarioError, SwarmsimError
from swarmsim.geometry.domain import Domain
from swarmsim.instance import Instance
from swarmsim.scenario import Scenario

__all__ = ["MAX_BYTES", "contest_problem", "contest_problems"]

log = logging.getLogger(__name__)

#: The largest problem set read (the 2017 set is 656 KB); a larger file is refused unread.
MAX_BYTES = 64 * 2**20
#: Largest coordinate magnitude accepted: far beyond the set's (under 1000), small enough
#: that areas and squared distances stay finite and well resolved in float64.
_MAX_COORD = 1e9
# Margin of the outer box around everything, as a fraction of the larger extent.
_MARGIN = 0.1

# The grammar, with possessive quantifiers: a line is checked in one pass without
# backtracking (0.04 s for the whole 2017 set), and a bad line fails as fast.
_NUMBER = r"[-+]?+(?:\d++(?:\.\d*+)?+|\.\d++)(?:[eE][-+]?+\d++)?+"
_POINT_TEXT = rf"\(\s*+{_NUMBER}\s*+,\s*+{_NUMBER}\s*+\)"
_LIST_TEXT = rf"\s*+{_POINT_TEXT}(?:\s*+,\s*+{_POINT_TEXT})*+\s*+"
_RING_TEXT = rf"\s*+{_POINT_TEXT}(?:\s*+,\s*+{_POINT_TEXT}){{2,}}+\s*+"
_LINE = re.compile(
    rf"\s*+\d++\s*+:{_LIST_TEXT}(?:#(?:{_RING_TEXT}(?:;{_RING_TEXT})*+|\s*+))?+", re.ASCII
)
_LIST = re.compile(_LIST_TEXT, re.ASCII)
_POINT = re.compile(rf"\(\s*+({_NUMBER})\s*+,\s*+({_NUMBER})\s*+\)", re.ASCII)
_SPACE = re.compile(r"\s*+", re.ASCII)
_COMMA = re.compile(r"\s*+,\s*+", re.ASCII)
_KEY = re.compile(r"\s*+(\d++)\s*+:", re.ASCII)


@dataclass(frozen=True)
class _Line:
    """A line of the problem set whose syntax is right: its number (1-based) and text."""

    number: int
    text: str


class _LineError(Exception):
    """What is wrong at a column of a line (turned into a ScenarioError naming the line)."""

    def __init__(self, what: str, column: int | None = None) -> None:
        super().__init__(what)
        self.what = what
        self.column = column


def _excerpt(text: str, pos: int, end: int) -> str:
    """What stands at ``pos`` (up to 16 characters of ``text[:end]``), quoted."""
    rest = text[pos : min(end, pos + 16)]
    if not rest:
        return "nothing"
    return repr(rest + ("..." if end > pos + 16 else ""))


def _point_list(text: str, start: int, end: int, what: str) -> NDArray[np.float64]:
    """The points ``(x,y), (x,y), ...`` that make up all of ``text[start:end]``, (n, 2).

    Raises
    ------
    _LineError
        Anything in the span that is not such a list, or a coordinate out of range
        (column 1-based in the line).
    """
    if _LIST.fullmatch(text, start, end):
        coords = np.array(_POINT.findall(text, start, end), dtype=np.float64)
        if np.all(np.abs(coords) <= _MAX_COORD):
            return coords
    # Slow path, only for a list with an error: find where it is.
    pts: list[tuple[float, float]] = []
    pos = start
    while True:
        pos = _SPACE.match(text, pos, end).end()  # type: ignore[union-attr]
        m = _POINT.match(text, pos, end)
        if m is None:
            found = _excerpt(text, pos, end)
            raise _LineError(f"{what}: expected a point (x,y), found {found}", pos + 1)
        for g in (1, 2):
            if not abs(float(m.group(g))) <= _MAX_COORD:
                raise _LineError(
                    f"{what}: coordinate {m.group(g)} is out of range (at most "
                    f"{_MAX_COORD:g} in size)",
                    m.start(g) + 1,
                )
        pts.append((float(m.group(1)), float(m.group(2))))
        pos = _SPACE.match(text, m.end(), end).end()  # type: ignore[union-attr]
        if pos >= end:
            return np.array(pts, dtype=np.float64)
        c = _COMMA.match(text, pos, end)
        if c is None:
            found = _excerpt(text, pos, end)
            raise _LineError(f"{what}: expected ',' between points, found {found}", pos + 1)
        pos = c.end()


def _parse_line(text: str) -> tuple[int, NDArray[np.float64], list[NDArray[np.float64]]]:
    """Problem number, robots (n, 2) and obstacle rings (m_j, 2) of one line.

    Raises
    ------
    _LineError
        The line is not ``K: ROBOTS`` or ``K: ROBOTS#OBSTACLES``, with the column.
    """
    key = _KEY.match(text)
    if key is None:
        raise _LineError("expected 'K: ROBOTS#OBSTACLES' (K the problem number)", 1)
    body = key.end()
    split = text.find("#", body)
    if split >= 0 and (again := text.find("#", split + 1)) >= 0:
        raise _LineError("more than one '#' (expected ROBOTS#OBSTACLES)", again + 1)
    robots = _point_list(text, body, len(text) if split < 0 else split, "robots")
    rings: list[NDArray[np.float64]] = []
    if split >= 0 and text[split + 1 :].strip():
        start = split + 1
        j = 0
        while True:
            semi = text.find(";", start)
            stop = len(text) if semi < 0 else semi
            ring = _point_list(text, start, stop, f"obstacle {j}")
            if len(ring) < 3:
                raise _LineError(
                    f"obstacle {j}: a polygon needs at least 3 vertices, got {len(ring)}",
                    start + 1,
                )
            rings.append(ring)
            if semi < 0:
                break
            start, j = semi + 1, j + 1
    return int(key.group(1)), robots, rings


def _read(path: str | os.PathLike[str]) -> tuple[str, dict[int, _Line], bool]:
    """Read a problem set and check the syntax of every line.

    Returns the path as given, the lines by problem number, and whether the file ends
    inside its last line (no line end).

    Raises
    ------
    ScenarioError
        Unreadable, too large, not UTF-8, empty, a line that is not a problem, or a
        problem number twice.
    """
    src = str(path)
    try:
        with open(path, "rb") as fp:
            size = os.fstat(fp.fileno()).st_size  # 0 for a pipe: read up to the limit
            data = b"" if size > MAX_BYTES else fp.read(MAX_BYTES + 1)
    except FileNotFoundError:
        raise ScenarioError("no such file", path=src) from None
    except IsADirectoryError:
        raise ScenarioError("is a folder, not a problem set", path=src) from None
    except OSError as exc:
        raise ScenarioError(f"cannot read the problem set ({exc.strerror})", path=src) from None
    if max(size, len(data)) > MAX_BYTES:
        raise ScenarioError(
            f"larger than {MAX_BYTES // 2**20} MiB: not a problem set of the 2017 contest",
            path=src,
        )
    data = data.removeprefix(b"\xef\xbb\xbf")
    raw_lines = data.split(b"\n")
    cut = not data.endswith(b"\n")
    out: dict[int, _Line] = {}
    for n, raw in enumerate(raw_lines, 1):
        try:
            text = raw.decode("utf-8").removesuffix("\r")
        except UnicodeDecodeError as exc:
            raise ScenarioError(
                f"not UTF-8 text (byte 0x{raw[exc.start]:02x} at column {exc.start + 1})",
                path=src,
                field=f"line {n}",
            ) from None
        if not text.strip():
            continue
        if not _LINE.fullmatch(text):
            try:
                _parse_line(text)
                what = "expected 'K: ROBOTS#OBSTACLES'"  # pragma: no cover - grammar drift
            except _LineError as exc:
                what = f"column {exc.column}: {exc.what}" if exc.column else exc.what
            if cut and n == len(raw_lines):
                what += " (the file ends inside this line: is it cut short?)"
            raise ScenarioError(what, path=src, field=f"line {n}")
        k = int(_KEY.match(text).group(1))  # type: ignore[union-attr]
        if k in out:
            raise ScenarioError(
                f"problem {k} again (first on line {out[k].number})", path=src, field=f"line {n}"
            )
        out[k] = _Line(n, text)
    if not out:
        raise ScenarioError(
            "no problems in the file (expected lines 'K: ROBOTS#OBSTACLES')", path=src
        )
    return src, out, cut


def contest_problems(path: str | os.PathLike[str]) -> dict[int, str]:
    """The raw lines of the problem set (the text after ``K:``), by problem number.

    The syntax of every line is checked (see the module's notes); reading the 2017 set
    takes about 0.05 s.

    Raises
    ------
    ScenarioError
        The file is missing, a folder, larger than :data:`MAX_BYTES`, not UTF-8, empty, or
        has a line that is not ``K: ROBOTS#OBSTACLES`` with well-formed points and polygons
        (the message names the line and column), or a problem number twice.
    """
    _, problems, _ = _read(path)
    return {k: p.text.partition(":")[2] for k, p in problems.items()}


def _ranges(keys: list[int]) -> str:
    """``1..30`` or ``1..3, 5, 7..9`` for sorted problem numbers."""
    parts: list[str] = []
    start = prev = keys[0]
    for k in [*keys[1:], None]:
        if k is not None and k == prev + 1:
            prev = k
            continue
        parts.append(f"{start}..{prev}" if prev > start else str(start))
        if k is not None:
            start = prev = k
    return ", ".join(parts)


def contest_problem(path: str | os.PathLike[str], k: int, *, what: str = "problem") -> Scenario:
    """Problem ``k`` of the 2017 set as a :class:`~swarmsim.scenario.Scenario`.

    Parameters
    ----------
    path : path
        The problem set (``robots.mat``).
    k : int
        The problem number.
    what : str
        How an unknown ``k`` is named in the error (the CLI says ``--problem``).

    Raises
    ------
    ScenarioError
        No such problem (``WHAT: no problem K in FILE ...``), any error of
        :func:`contest_problems`, a coordinate of problem ``k`` beyond 1e9 in size, or
        its geometry is not a valid domain: an obstacle without area, or a robot inside an
        obstacle (``FILE: line N: ...``).

    Notes
    -----
    Reading and checking the 2017 set takes about 0.05 s; building the domain of a
    problem up to 0.5 s (problem 5, 139 obstacles).
    """
    src, problems, cut = _read(path)
    if k not in problems:
        raise ScenarioError(
            f"no problem {k} in {src} (it has problems {_ranges(sorted(problems))})",
            field=what,
        )
    line = problems[k]
    field = f"line {line.number}"
    if line.number == max(p.number for p in problems.values()) and cut:
        log.warning(
            "%s: %s has no line end: if the file was cut short, problem %d is incomplete",
            src,
            field,
            k,
        )
    try:
        _, robots, rings = _parse_line(line.text)
        return _scenario(k, robots, rings)
    except _LineError as exc:
        what = f"column {exc.column}: {exc.what}" if exc.column else exc.what
        raise ScenarioError(what, path=src, field=field) from None
    except (SwarmsimError, GEOSException) as exc:
        raise ScenarioError(f"problem {k}: {exc}", path=src, field=field) from None


def _scenario(k: int, robots: NDArray[np.float64], rings: list[NDArray[np.float64]]) -> Scenario:
    """The scenario of problem ``k``: obstacles merged, an outer box around everything.

    Raises
    ------
    _LineError
        An obstacle without area, or a robot inside an obstacle or a courtyard.
    InvalidDomainError, InvalidInstanceError
        What the domain or instance model refuses.
    """
    polys: list[Polygon] = []
    for j, ring in enumerate(rings):
        poly = shapely.make_valid(Polygon(ring))
        areas = [g for g in getattr(poly, "geoms", [poly]) if isinstance(g, Polygon) and g.area > 0]
        if not areas:
            raise _LineError(f"obstacle {j} has no area (its vertices are on one line)")
        polys.extend(areas)
    merged = unary_union(polys) if polys else Polygon()
    parts = [g for g in getattr(merged, "geoms", [merged]) if not g.is_empty and g.area > 0]
    everything = np.vstack([robots, *(np.asarray(g.exterior.coords) for g in parts)])
    lo, hi = everything.min(axis=0), everything.max(axis=0)
    margin = _MARGIN * max(float((hi - lo).max()), 1.0)
    box = [
        (lo[0] - margin, lo[1] - margin),
        (hi[0] + margin, lo[1] - margin),
        (hi[0] + margin, hi[1] + margin),
        (lo[0] - margin, hi[1] + margin),
    ]
    # An obstacle with a courtyard: its inner rings are free space the contest robots may
    # stand in, but a hole with a hole is no polygon with holes; keep only the outline and
    # say so if a robot would then be inside.
    holes = [list(g.exterior.coords) for g in parts]
    dom = Domain(box, holes)
    for i, p in enumerate(robots):
        pt = shapely.Point(p)
        if dom.polygon.covers(pt):
            continue
        where = f"robot {i} at ({p[0]:g}, {p[1]:g})"
        if any(Polygon(g.exterior).covers(pt) and not g.covers(pt) for g in parts):
            raise _LineError(
                f"{where} lies in a courtyard of merged obstacles, which swarmsim cannot represent"
            )
        raise _LineError(f"{where} lies inside an obstacle")
    inst = Instance(dom, robots, awake=(0,), radius=0.0, speed=1.0)
    n_vertices = sum(len(h) - 1 for h in holes)
    return Scenario(
        inst,
        name=f"contest2017-{k}",
        description=(
            f"2017 freeze-tag contest, problem {k}: {len(robots)} robots, "
            f"{len(parts)} obstacles ({n_vertices} vertices) after merging"
        ),
        path=None,
    )
