"""A freeze-tag instance: a domain, robots, the initially awake set, radius, speed and sight."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from swarmsim.errors import InvalidInstanceError, UnreachableError
from swarmsim.geometry.domain import Domain, FreeSpace

__all__ = ["POINT_DISC_FRACTION", "Instance"]

#: Point robots (radius 0) are simulated as discs of this fraction of the domain's diagonal
#: unless a radius is set (:mod:`swarmsim.simulation.radius`); the robot generator keeps
#: that clearance so that a generated scenario that plans also runs.
POINT_DISC_FRACTION = 0.005
# Relative slack for "exactly touching": discs that touch, or a disc touching a wall, are
# valid starting positions.
_TOUCH = 1e-9


@dataclass(frozen=True, eq=False)
class Instance:
    """A freeze-tag instance, validated at construction.

    Parameters
    ----------
    domain : Domain
        The polygonal domain ``P``.
    positions : array_like of shape (N, 2)
        Robot centres, N >= 1.
    awake : sequence of int
        Indices of the initially awake robots (non-empty, no repeats). Default ``(0,)``.
    radius : float
        Disc radius ``r >= 0``; ``0`` means point robots.
    speed : float
        Speed ``v > 0``, the same for every robot.
    sight_range : float or None
        How far a robot sees (centre to centre; walls block sight): a finite number > 0,
        or None for unlimited sight (the paper's VFTP).  Used by the visibility metric and
        the sight trigger.  Default None.

    Raises
    ------
    InvalidInstanceError
        A robot outside ``P``, inside a hole or closer than ``r`` to a wall; two discs
        overlapping; an awake index out of range or repeated; a bad radius, speed or
        sight range.
    UnreachableError
        A robot lies in a component of the free space that holds no awake robot.
    """

    domain: Domain
    positions: NDArray[np.float64]
    awake: tuple[int, ...]
    radius: float
    speed: float
    sight_range: float | None

    def __init__(
        self,
        domain: Domain,
        positions: ArrayLike,
        awake: Any = (0,),
        radius: float = 0.0,
        speed: float = 1.0,
        sight_range: float | None = None,
    ) -> None:
        if not isinstance(domain, Domain):
            raise InvalidInstanceError(f"domain must be a swarmsim.Domain, got {type(domain)}")
        try:
            radius = float(radius)
            speed = float(speed)
        except (TypeError, ValueError):
            raise InvalidInstanceError("radius and speed must be numbers") from None
        if not math.isfinite(radius) or radius < 0:
            raise InvalidInstanceError(f"radius must be a finite number >= 0, got {radius}")
        if not math.isfinite(speed) or speed <= 0:
            raise InvalidInstanceError(f"speed must be a finite number > 0, got {speed}")
        sight_range = _check_sight_range(sight_range)
        try:
            pos = np.array(positions, dtype=np.float64)
        except (TypeError, ValueError):
            raise InvalidInstanceError("positions must be a list of [x, y] pairs") from None
        if pos.ndim != 2 or pos.shape[1] != 2 or len(pos) == 0:
            raise InvalidInstanceError(
                f"positions must be a non-empty list of [x, y] pairs, got shape {pos.shape}"
            )
        bad = np.flatnonzero(~np.all(np.isfinite(pos), axis=1))
        if len(bad):
            raise InvalidInstanceError(
                f"robot {bad[0]} has a non-finite coordinate {pos[bad[0]].tolist()}"
            )
        aw = _check_awake(awake, len(pos))
        _check_positions(domain, pos, radius)
        pos.setflags(write=False)
        object.__setattr__(self, "domain", domain)
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "awake", aw)
        object.__setattr__(self, "radius", radius)
        object.__setattr__(self, "speed", speed)
        object.__setattr__(self, "sight_range", sight_range)
        _check_reachable(self)

    @property
    def n_robots(self) -> int:
        return int(self.positions.shape[0])

    @property
    def free_space(self) -> FreeSpace:
        """The free space ``F`` of the domain for this instance's radius."""
        return self.domain.free_space(self.radius)

    @property
    def sleeping(self) -> NDArray[np.int64]:
        """Indices of the robots asleep at the start, shape (N - k,)."""
        mask = np.ones(self.n_robots, dtype=bool)
        mask[list(self.awake)] = False
        return np.flatnonzero(mask)

    def replace(self, **changes: Any) -> Instance:
        """A copy with some fields changed (validated again)."""
        kw: dict[str, Any] = {
            "domain": self.domain,
            "positions": self.positions,
            "awake": self.awake,
            "radius": self.radius,
            "speed": self.speed,
            "sight_range": self.sight_range,
        }
        kw.update(changes)
        return Instance(**kw)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Instance):
            return NotImplemented
        return (
            self.domain == other.domain
            and np.array_equal(self.positions, other.positions)
            and self.awake == other.awake
            and self.radius == other.radius
            and self.speed == other.speed
            and self.sight_range == other.sight_range
        )

    def __hash__(self) -> int:
        return hash(
            (
                self.domain,
                self.positions.tobytes(),
                self.awake,
                self.radius,
                self.speed,
                self.sight_range,
            )
        )

    def __repr__(self) -> str:
        sight = "" if self.sight_range is None else f", sight_range={self.sight_range:g}"
        return (
            f"Instance({self.domain!r}, robots={self.n_robots}, awake={self.awake}, "
            f"radius={self.radius:g}, speed={self.speed:g}{sight})"
        )


def _check_sight_range(value: Any) -> float | None:
    """None, or a finite number > 0 (as float)."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidInstanceError(f"sight_range must be a number or None, got {value!r}")
    x = float(value)
    if not math.isfinite(x) or x <= 0:
        raise InvalidInstanceError(f"sight_range must be a finite number > 0, got {value!r}")
    return x


def _check_awake(awake: Any, n: int) -> tuple[int, ...]:
    try:
        items = list(awake)
    except TypeError:
        raise InvalidInstanceError("awake must be a list of robot indices") from None
    if not items:
        raise InvalidInstanceError("awake must name at least one robot")
    out: list[int] = []
    for a in items:
        if isinstance(a, bool) or not isinstance(a, (int, np.integer)):
            raise InvalidInstanceError(f"awake index {a!r} is not an integer")
        if not 0 <= int(a) < n:
            raise InvalidInstanceError(f"awake index {a} is out of range for {n} robots")
        if int(a) in out:
            raise InvalidInstanceError(f"awake index {a} is repeated")
        out.append(int(a))
    return tuple(out)


def _check_positions(domain: Domain, pos: NDArray[np.float64], radius: float) -> None:
    poly = domain.polygon
    inside = shapely.intersects_xy(poly, pos[:, 0], pos[:, 1])
    if not inside.all():
        i = int(np.flatnonzero(~inside)[0])
        x, y = pos[i]
        in_shell = shapely.intersects_xy(shapely.Polygon(domain.outer), x, y)
        if in_shell:
            hole = next(
                k
                for k, h in enumerate(domain.holes)
                if shapely.contains_xy(shapely.Polygon(h), x, y)
            )
            raise InvalidInstanceError(f"robot {i} at ({x:g}, {y:g}) is inside hole {hole}")
        raise InvalidInstanceError(f"robot {i} at ({x:g}, {y:g}) is outside the domain")
    if radius > 0:
        pts = shapely.points(pos)
        clearance = shapely.distance(poly.boundary, pts)
        close = clearance < radius * (1 - _TOUCH)
        if close.any():
            i = int(np.flatnonzero(close)[0])
            raise InvalidInstanceError(
                f"robot {i} at ({pos[i, 0]:g}, {pos[i, 1]:g}) is {clearance[i]:.6g} from a wall, "
                f"closer than its radius {radius:g}"
            )
        pairs = cKDTree(pos).query_pairs(2 * radius * (1 - _TOUCH), output_type="ndarray")
        if len(pairs):
            i, j = sorted(pairs.tolist())[0]
            d = float(np.hypot(*(pos[i] - pos[j])))
            raise InvalidInstanceError(
                f"robots {i} and {j} overlap: centres {d:.6g} apart, less than 2r = {2 * radius:g}"
            )


def _check_reachable(inst: Instance) -> None:
    fs = inst.free_space
    comp = fs.components_of(inst.positions)
    outside = np.flatnonzero(comp < 0)
    if len(outside):
        i = int(outside[0])
        raise InvalidInstanceError(
            f"robot {i} at {inst.positions[i].tolist()} is not in the free space for radius "
            f"{inst.radius:g}"
        )
    reach = set(comp[list(inst.awake)].tolist())
    lost = tuple(int(i) for i in np.flatnonzero(~np.isin(comp, list(reach))))
    if lost:
        shown = ", ".join(map(str, lost[:10])) + (" ..." if len(lost) > 10 else "")
        raise UnreachableError(
            f"robot{'s' if len(lost) > 1 else ''} {shown} cannot be reached from any awake "
            f"robot: {'they lie' if len(lost) > 1 else 'it lies'} in a part of the free space "
            "cut off from every awake robot",
            robots=lost,
        )
