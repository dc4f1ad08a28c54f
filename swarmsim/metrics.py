"""The two freeze-tag metrics over a set of robots: geodesic contact and sight (GVD).

*Geodesic* (GFTP): the waker walks a shortest path of the free space ``F`` to the first
point where the two discs touch (centres within ``2r``; for point robots, to the sleeper
itself): the exact geodesic distance to that disc, see
:meth:`~swarmsim.geometry.geodesic.GeodesicOracle.contact_distances`.  *Visibility* (VFTP):
the waker walks the shortest path of ``F`` to the first point from which the segment to the
sleeper's centre lies in the domain ``P`` (the geodesic visibility distance, asymmetric),
and, with a sight range ``R`` (:attr:`swarmsim.Instance.sight_range`), is at most ``R``
long: see :mod:`swarmsim.geometry.gvd`.

A :class:`Metric` answers distances for whole matrices or selected pairs, and gives the leg
(a polyline ending at the wake point) that realises a distance.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal, Protocol

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.ops import nearest_points

from swarmsim.errors import InvalidInstanceError
from swarmsim.geometry.domain import Domain, FreeSpace
from swarmsim.geometry.geodesic import GeodesicOracle
from swarmsim.instance import Instance

__all__ = [
    "METRICS",
    "ContactMetric",
    "Metric",
    "MetricName",
    "SightMetric",
    "distance_matrix",
    "make_metric",
]

MetricName = Literal["geodesic", "visibility"]
METRICS: tuple[str, ...] = ("geodesic", "visibility")


class Metric(Protocol):
    """What planners need from a metric over a fixed set of points (robots)."""

    name: str
    points: NDArray[np.float64]

    def matrix(self) -> NDArray[np.float64]:
        """(N, N) distances, row = waker, column = sleeper, ``inf`` if unreachable."""
        ...

    def pairs(self, i: ArrayLike, j: ArrayLike) -> NDArray[np.float64]:
        """(P,) distances for the pairs ``(i[k], j[k])``."""
        ...

    def leg(self, i: int, j: int) -> NDArray[np.float64]:
        """Polyline (K, 2) from point ``i`` to the wake point of point ``j``."""
        ...

    def path(self, p: ArrayLike, q: ArrayLike) -> NDArray[np.float64]:
        """Shortest path (K, 2) in the free space between two arbitrary points."""
        ...

    def leg_from(self, p: ArrayLike, j: int) -> NDArray[np.float64]:
        """Polyline (K, 2) from an arbitrary point ``p`` of ``F`` to the wake point of ``j``."""
        ...


class ContactMetric:
    """Geodesic contact distance among ``points`` for discs of ``radius`` in ``domain``."""

    name = "geodesic"

    def __init__(self, domain: Domain, radius: float, points: ArrayLike) -> None:
        self.domain = domain
        self.radius = float(radius)
        self.free_space = domain.free_space(self.radius)
        self.oracle = GeodesicOracle(self.free_space, points)
        self.points = self.oracle.points
        self._stop = 2.0 * self.radius

    def matrix(self) -> NDArray[np.float64]:
        return self.oracle.contact_distances(self._stop)

    def pairs(self, i: ArrayLike, j: ArrayLike) -> NDArray[np.float64]:
        return self.oracle.pair_distances(i, j, self._stop)

    def leg(self, i: int, j: int) -> NDArray[np.float64]:
        return self.oracle.path(i, j, self._stop)

    def path(self, p: ArrayLike, q: ArrayLike) -> NDArray[np.float64]:
        return GeodesicOracle(self.free_space, np.array([p, q], dtype=np.float64)).path(0, 1)

    def leg_from(self, p: ArrayLike, j: int) -> NDArray[np.float64]:
        def leg(start: NDArray[np.float64]) -> NDArray[np.float64]:
            pts = np.array([start, self.points[j]], dtype=np.float64)
            return GeodesicOracle(self.free_space, pts).path(0, 1, self._stop)

        return _from_rounded_point(self.free_space, self.domain, p, leg)


class SightMetric:
    """Geodesic visibility distance (GVD) among ``points`` in ``domain``, sight reaching
    ``sight_range`` (None: unlimited).

    ``pairs`` builds only the sight regions of the sleepers asked for and only the asked
    pairs' legs (:meth:`~swarmsim.geometry.gvd.VisibilityOracle.pair_distances`), the
    matrix's entries bit for bit; ``matrix`` computes every column.  :attr:`stop` is the
    sight range (``inf`` for unlimited sight): every distance is at least the Euclidean one
    less it, as for :class:`ContactMetric` with its contact distance, so Euclidean
    candidate balls decide nearest-neighbour queries under a range too.
    """

    name = "visibility"

    def __init__(
        self, domain: Domain, radius: float, points: ArrayLike, sight_range: float | None = None
    ) -> None:
        from swarmsim.geometry.gvd import VisibilityOracle

        self.domain = domain
        self.radius = float(radius)
        self.sight_range = sight_range
        self.free_space = domain.free_space(self.radius)
        self.oracle = VisibilityOracle(
            self.free_space,
            points,
            domain_space=domain.free_space(0.0),
            sight_range=sight_range,
        )
        self.points = np.asarray(self.oracle.points)
        #: ``d(i, j) >= |p_i p_j| - stop`` for every pair: the sight range, or ``inf``.
        self.stop = math.inf if sight_range is None else float(sight_range)

    def matrix(self) -> NDArray[np.float64]:
        return np.asarray(self.oracle.distances)

    def pairs(self, i: ArrayLike, j: ArrayLike) -> NDArray[np.float64]:
        return self.oracle.pair_distances(i, j)

    def entries(self, i: ArrayLike, j: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Entries ``[i, j]`` of :meth:`matrix`, bit for bit, without the matrix, and
        whether :meth:`leg` ``(i, j)`` is :meth:`straight_leg` ``(i, j)`` (no bend), (P,)
        each."""
        return self.oracle.pair_entries(i, j)

    def straight_leg(self, i: int, j: int) -> NDArray[np.float64]:
        """:meth:`leg` ``(i, j)`` where :meth:`entries` says ``straight``."""
        return self.leg(i, j)

    def leg(self, i: int, j: int) -> NDArray[np.float64]:
        return np.asarray(self.oracle.path(i, j))

    def path(self, p: ArrayLike, q: ArrayLike) -> NDArray[np.float64]:
        return GeodesicOracle(self.free_space, np.array([p, q], dtype=np.float64)).path(0, 1)

    def leg_from(self, p: ArrayLike, j: int) -> NDArray[np.float64]:
        def leg(start: NDArray[np.float64]) -> NDArray[np.float64]:
            return self.oracle.path_from(start, j)

        return _from_rounded_point(self.free_space, self.domain, p, leg)


def _from_rounded_point(
    fs: FreeSpace,
    domain: Domain,
    p: ArrayLike,
    leg: Callable[[NDArray[np.float64]], NDArray[np.float64]],
) -> NDArray[np.float64]:
    """``leg(p)``, or, when ``p`` is a rounding error outside ``F``, a step inside first.

    A wake point computed on a window or a chord can land 1e-16 outside the free space; the
    exact kernel then sees nothing from it. Such a point steps to the nearest point of ``F``
    shrunk by 1e-9 of the domain's diagonal, and the leg starts with that step.
    """
    start = np.asarray(p, dtype=np.float64)
    try:
        return leg(start)
    except ValueError:
        pass
    inner = fs.polygon.buffer(-1e-9 * domain.diagonal)
    if inner.is_empty or shapely.distance(inner, shapely.Point(start)) > 1e-6 * domain.diagonal:
        raise ValueError(f"no leg from {start.tolist()}: it is not in the free space")
    near = np.array(nearest_points(inner, shapely.Point(start))[0].coords[0])
    rest = leg(near)
    return np.vstack([start[None, :], rest])


def make_metric(
    domain: Domain,
    radius: float,
    points: ArrayLike,
    metric: str = "geodesic",
    sight_range: float | None = None,
) -> ContactMetric | SightMetric:
    """The metric called ``metric`` over ``points`` (``sight_range``: visibility only).

    Raises
    ------
    InvalidInstanceError
        If ``metric`` is not one of :data:`METRICS`.
    """
    if metric == "geodesic":
        return ContactMetric(domain, radius, points)
    if metric == "visibility":
        return SightMetric(domain, radius, points, sight_range)
    raise InvalidInstanceError(f"unknown metric {metric!r}; choose one of {', '.join(METRICS)}")


def distance_matrix(instance: Instance, metric: str = "geodesic") -> NDArray[np.float64]:
    """The exact N x N distance matrix of an instance's robots under ``metric``.

    Parameters
    ----------
    instance : Instance
    metric : {"geodesic", "visibility"}
        See the module docstring. ``"visibility"`` is asymmetric and uses the instance's
        ``sight_range``.

    Returns
    -------
    ndarray of shape (N, N), float64
        Row = waker, column = sleeper; ``inf`` where unreachable; zero diagonal.

    Examples
    --------
    >>> import swarmsim
    >>> dom = swarmsim.Domain([(0, 0), (4, 0), (4, 4), (0, 4)], [[(1, 1), (3, 1), (3, 3), (1, 3)]])
    >>> inst = swarmsim.Instance(dom, [(0.5, 2), (3.5, 2)])
    >>> float(swarmsim.distance_matrix(inst)[0, 1])  # around the square hole
    4.23606797749979
    """
    m = make_metric(
        instance.domain, instance.radius, instance.positions, metric, instance.sight_range
    )
    return m.matrix()
