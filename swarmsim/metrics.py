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

import logging
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Literal, Protocol

import numpy as np
import shapely
from numpy.lib.format import open_memmap
from numpy.typing import ArrayLike, NDArray
from shapely.ops import nearest_points

from swarmsim.errors import InvalidInstanceError, OutputError
from swarmsim.geometry.domain import Domain, FreeSpace
from swarmsim.geometry.geodesic import GeodesicOracle
from swarmsim.instance import Instance
from swarmsim.io import atomic_output
from swarmsim.memory import dense_matrix_bytes, require

__all__ = [
    "DENSE_PEAK_COPIES",
    "METRICS",
    "ContactMetric",
    "Metric",
    "MetricCache",
    "MetricName",
    "SightMetric",
    "distance_column",
    "distance_matrix",
    "distance_row",
    "make_metric",
    "require_dense_matrix",
    "write_distance_matrix",
]

log = logging.getLogger(__name__)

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
    """Geodesic contact distance among ``points`` for discs of ``radius`` in ``domain``.

    Built lazily: what a query needs is computed then and kept in :attr:`oracle` (see
    :class:`~swarmsim.geometry.geodesic.GeodesicOracle`), so a planner that asks for a few
    rows or the pairs of its candidates never pays for the N x N matrix.
    """

    name = "geodesic"

    def __init__(self, domain: Domain, radius: float, points: ArrayLike) -> None:
        self.domain = domain
        self.radius = float(radius)
        self.free_space = domain.free_space(self.radius)
        self.oracle = GeodesicOracle(self.free_space, points)
        self.points = self.oracle.points
        #: The contact distance ``2 r``: every distance is at least the Euclidean one less it.
        self.stop = 2.0 * self.radius

    def matrix(self) -> NDArray[np.float64]:
        return self.oracle.contact_distances(self.stop)

    def pairs(self, i: ArrayLike, j: ArrayLike) -> NDArray[np.float64]:
        return self.oracle.pair_distances(i, j, self.stop)

    def entries(self, i: ArrayLike, j: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Entries ``[i, j]`` of :meth:`matrix`, bit for bit, without the matrix, and
        whether :meth:`leg` ``(i, j)`` is :meth:`straight_leg` ``(i, j)`` (P,) each; see
        :meth:`~swarmsim.geometry.geodesic.GeodesicOracle.entries`."""
        return self.oracle.entries(i, j, self.stop)

    def leg(self, i: int, j: int) -> NDArray[np.float64]:
        return self.oracle.path(i, j, self.stop)

    def straight_leg(self, i: int, j: int) -> NDArray[np.float64]:
        """The straight leg from ``i`` to ``j``'s wake point: :meth:`leg` where
        :meth:`entries` says ``straight``."""
        return self.oracle.straight_leg(i, j, self.stop)

    def path(self, p: ArrayLike, q: ArrayLike) -> NDArray[np.float64]:
        return GeodesicOracle(self.free_space, np.array([p, q], dtype=np.float64)).path(0, 1)

    def leg_from(self, p: ArrayLike, j: int) -> NDArray[np.float64]:
        def leg(start: NDArray[np.float64]) -> NDArray[np.float64]:
            return self.oracle.path_from(start, j, self.stop)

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


class MetricCache:
    """The metrics of one planning run, built once per point set and kept.

    :func:`swarmsim.planners.plan` hands one to the planner, which takes its metric from it
    (:meth:`get`); the lower bounds then use that same metric (:meth:`find`), so whatever
    the planner computed (rows, visibility) serves the bounds too and no second oracle is
    built.

    Parameters
    ----------
    domain : Domain
    radius : float
    metric : {"geodesic", "visibility"}
    sight_range : float or None
        The visibility metric's range (None: unlimited).
    """

    def __init__(
        self, domain: Domain, radius: float, metric: str, sight_range: float | None = None
    ) -> None:
        self.domain = domain
        self.radius = float(radius)
        self.metric = metric
        self.sight_range = sight_range
        self._built: dict[bytes, ContactMetric | SightMetric] = {}

    @staticmethod
    def _key(points: ArrayLike) -> bytes:
        return np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2).tobytes()

    def get(self, points: ArrayLike) -> ContactMetric | SightMetric:
        """The metric over ``points`` (array_like of shape (N, 2)), built on first use."""
        key = self._key(points)
        m = self._built.get(key)
        if m is None:
            m = make_metric(self.domain, self.radius, points, self.metric, self.sight_range)
            self._built[key] = m
        return m

    def find(self, points: ArrayLike) -> ContactMetric | SightMetric | None:
        """The metric over ``points`` if one was built, else None."""
        return self._built.get(self._key(points))


#: Peak memory of building a dense N x N matrix, in N x N float64 matrices: the result,
#: the min-plus product's buffer, the Euclidean distances and their (N, N, 2) differences,
#: the upper-triangle indices.  Measured 11.96 (geodesic) and 5.2 (visibility) at N=3000.
DENSE_PEAK_COPIES = 12.0


def require_dense_matrix(n: int, what: str, instead: str) -> None:
    """Refuse, before any work, a dense ``n x n`` metric matrix beyond the memory budget.

    Raises
    ------
    MemoryBudgetError
        ``"<what> needs ... for the dense N x N distance matrix ...: <instead>"``
        (:func:`swarmsim.memory.require`).
    """
    need = dense_matrix_bytes(n, DENSE_PEAK_COPIES)
    require(need, f"{what} (N={n}: a dense N x N distance matrix)", instead)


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

    Raises
    ------
    MemoryBudgetError
        The matrix and its work arrays would not fit the memory budget
        (:mod:`swarmsim.memory`); checked before any work.  :func:`write_distance_matrix`
        writes it to a file in bounded memory instead.

    Examples
    --------
    >>> import swarmsim
    >>> dom = swarmsim.Domain([(0, 0), (4, 0), (4, 4), (0, 4)], [[(1, 1), (3, 1), (3, 3), (1, 3)]])
    >>> inst = swarmsim.Instance(dom, [(0.5, 2), (3.5, 2)])
    >>> float(swarmsim.distance_matrix(inst)[0, 1])  # around the square hole
    4.23606797749979

    Raises
    ------
    MemoryBudgetError
        The matrix and its work arrays would not fit the memory budget
        (:mod:`swarmsim.memory`); checked before any work.
    """
    require_dense_matrix(
        instance.n_robots,
        "the distance matrix",
        "write it to a .npy file by row blocks (swarmsim distances --format npy), or ask "
        "for one row or column (--from / --to)",
    )
    m = _instance_metric(instance, metric)
    return m.matrix()


def _instance_metric(instance: Instance, metric: str) -> ContactMetric | SightMetric:
    """The metric over the instance's robots, with its sight range."""
    return make_metric(
        instance.domain, instance.radius, instance.positions, metric, instance.sight_range
    )


def _entries(m: ContactMetric | SightMetric, i: ArrayLike, j: ArrayLike) -> NDArray[np.float64]:
    """Entries ``[i, j]`` of ``m.matrix()`` without the matrix."""
    if isinstance(m, ContactMetric):
        return m.entries(i, j)[0]
    return m.pairs(i, j)


def _check_index(k: int, n: int, what: str) -> None:
    if not (isinstance(k, (int, np.integer)) and 0 <= k < n):
        raise InvalidInstanceError(f"{what} {k!r} is not a robot index (0 .. {n - 1})")


def distance_row(instance: Instance, i: int, metric: str = "geodesic") -> NDArray[np.float64]:
    """Row ``i`` of :func:`distance_matrix` (from robot ``i`` to every robot), bit for bit,
    without the matrix: (N,) float64.

    Time O(N R) plus a few visibility tests per robot; memory O(N R) (R reflex vertices).

    Raises
    ------
    InvalidInstanceError
        ``i`` is not a robot index.
    """
    n = instance.n_robots
    _check_index(i, n, "robot")
    m = _instance_metric(instance, metric)
    return _entries(m, np.full(n, i), np.arange(n))


def distance_column(instance: Instance, j: int, metric: str = "geodesic") -> NDArray[np.float64]:
    """Column ``j`` of :func:`distance_matrix` (from every robot to robot ``j``), bit for
    bit, without the matrix: (N,) float64.  Costs as :func:`distance_row`.

    Raises
    ------
    InvalidInstanceError
        ``j`` is not a robot index.
    """
    n = instance.n_robots
    _check_index(j, n, "robot")
    m = _instance_metric(instance, metric)
    return _entries(m, np.arange(n), np.full(n, j))


# Pairs per row block of write_distance_matrix (a block's work arrays stay ~100 MB).
_BLOCK_PAIRS = 1 << 20


def write_distance_matrix(
    instance: Instance,
    path: str | os.PathLike[str],
    metric: str = "geodesic",
    *,
    block_rows: int | None = None,
) -> None:
    """Write :func:`distance_matrix` to a ``.npy`` file by row blocks, in bounded memory.

    The file is a memory map of the output (:func:`numpy.lib.format.open_memmap`) filled
    block by block, so memory stays O(B N) for blocks of B rows, plus the oracle's O(N R)
    rows; the values are the matrix's bit for bit (read back with ``numpy.load``, which can
    map it too: ``mmap_mode="r"``).  The file appears complete or not at all.

    Parameters
    ----------
    instance : Instance
    path : str or path-like
        The ``.npy`` file.
    metric : {"geodesic", "visibility"}
    block_rows : int, optional
        Rows per block (default: about a million pairs per block).

    Raises
    ------
    OutputError
        The path cannot be written (``-`` is refused: a memory map needs a file).
    """
    if os.fspath(path) == "-":
        raise OutputError("a .npy distance matrix needs a file, not standard output")
    n = instance.n_robots
    m = _instance_metric(instance, metric)
    block = block_rows or max(1, _BLOCK_PAIRS // max(n, 1))
    # The geodesic matrix of point robots is symmetric: the columns before a block are the
    # rows already written.
    symmetric = isinstance(m, ContactMetric) and m.stop == 0
    with atomic_output(Path(path)) as tmp:
        out = open_memmap(tmp, mode="w+", dtype=np.float64, shape=(n, n))
        for s in range(0, n, block):
            e = min(n, s + block)
            first = s if symmetric else 0
            if symmetric:
                assert isinstance(m, ContactMetric)
                out[s:e, s:] = m.oracle.distance_block(s, e)
            else:
                ii = np.repeat(np.arange(s, e), n - first)
                jj = np.tile(np.arange(first, n), e - s)
                out[s:e, first:] = _entries(m, ii, jj).reshape(e - s, n - first)
            if symmetric and s:
                out[s:e, :s] = out[:s, s:e].T
            log.debug("distances: rows %d..%d of %d", s, e, n)
        out.flush()
        del out
