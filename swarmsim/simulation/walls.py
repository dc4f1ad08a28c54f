"""Keeping discs that left their path off the walls: a detour round walls, and no step into one.

A robot on its path cannot hit a wall: the path keeps the clearance ``r`` and the controller
commands motion along it.  A robot pushed off its path (physical mode) is steered straight
back at its carrot, and that line can cross a wall: the robot then presses into the wall,
overlaps it for the step in which the contact starts (pymunk finds a contact only once the
shapes overlap, after the position update, so a disc driving at a wall enters it by up to
its step length, an eighth of ``r`` at the default ``dt``), and when the carrot is behind
the wall it stays there for good.  :class:`WallGuard` changes the commands of such robots
only:

- **detour**: a robot whose carrot it cannot see (the segment from it to the carrot leaves
  the free space) is sent along the first leg of the shortest path in the free space to the
  carrot instead, at the speed it was commanded;
- **no step into a wall**: from every command the part that would bring the disc closer
  than ``r`` to a wall within the step is removed (the component along the wall's normal,
  beyond what the gap allows), so the disc slides along the wall instead of entering it.

Robots on their path are left alone, so runs in which nobody leaves the path (ghost mode,
or physical mode without crowding) are unchanged bit for bit.
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray

from swarmsim.geometry.domain import FreeSpace
from swarmsim.geometry.geodesic import GeodesicOracle
from swarmsim.geometry.visibility import segments_visible

__all__ = ["WallGuard"]

# Passes of the wall limits before a robot still pressing into a wall is stopped.
_PASSES = 4


class WallGuard:
    """Detours and wall clipping for the velocity commands of robots off their path.

    Parameters
    ----------
    free_space : FreeSpace
        The free space of the simulated radius (the legal disc centres).
    seg_a, seg_b : ndarray of shape (W, 2), float64
        Wall segment endpoints (the world's walls).
    radius : float
        Disc radius, > 0.
    dt : float
        The physics step, > 0.

    Notes
    -----
    Per call, O(K log W) to find the walls within reach of the K robots given (a shapely
    STRtree), O(pairs) numpy for the clipping, and one segment-visibility test per robot;
    a detour costs one shortest-path query (O(R V) visibility to the reflex vertices).
    """

    def __init__(
        self,
        free_space: FreeSpace,
        seg_a: NDArray[np.float64],
        seg_b: NDArray[np.float64],
        radius: float,
        dt: float,
    ) -> None:
        self.fs = free_space
        self.r = float(radius)
        self.dt = float(dt)
        self._a = np.ascontiguousarray(seg_a, dtype=np.float64)
        d = np.ascontiguousarray(seg_b, dtype=np.float64) - self._a
        self._d = d
        len2 = np.einsum("ij,ij->i", d, d)
        self._inv_len2 = np.where(len2 > 0, 1.0 / np.where(len2 > 0, len2, 1.0), 0.0)
        self._tree = shapely.STRtree(shapely.linestrings(np.stack([self._a, seg_b], axis=1)))
        #: Robots sent on a detour so far (one count per step and robot).
        self.detours = 0

    def command(
        self,
        ids: NDArray[np.int64],
        astray: NDArray[np.int64],
        here: NDArray[np.float64],
        cmd: NDArray[np.float64],
        carrots: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """The velocity commands of one step, made safe for the robots off their path.

        Parameters
        ----------
        ids : int64 (A,)
            The active robots; ``cmd`` and ``carrots`` (float64 (A, 2)) are theirs.
        astray : int64 (K,)
            Slots (indices into ``ids``) of the robots whose command is not along their
            path.
        here : float64 (M, 2)
            Every robot's position at the start of the commanded step.

        Returns
        -------
        float64 (A, 2)
            ``cmd`` itself when no robot is astray, else a new array.
        """
        if not len(astray):
            return cmd
        cmd = cmd.copy()
        p = here[ids[astray]]
        cmd[astray] = self.clip(p, self.detour(p, cmd[astray], carrots[astray]))
        return cmd

    def detour(
        self,
        here: NDArray[np.float64],
        vel: NDArray[np.float64],
        carrot: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """Robots that cannot see their carrot head along a shortest path to it instead.

        Shapes (K, 2); returns ``vel`` itself when every robot sees its carrot.
        """
        if not len(here):
            return vel
        start = self._into_free_space(here)
        seen = segments_visible(self.fs, start, carrot)
        blind = np.flatnonzero(~seen)
        if not len(blind):
            return vel
        vel = vel.copy()
        oracle = GeodesicOracle(self.fs, np.concatenate([start[blind], carrot[blind]]))
        n = len(blind)
        for q, k in enumerate(blind.tolist()):
            speed = float(np.hypot(*vel[k]))
            if speed == 0.0 or not np.isfinite(oracle.pair_distances([q], [n + q])[0]):
                continue
            path = oracle.path(q, n + q)
            # The first point of the path that is not where the robot is.
            gap = np.hypot(*(path - here[k]).T)
            ahead = np.flatnonzero(gap > 1e-9 * self.r)
            if not len(ahead):
                continue
            w = path[ahead[0]] - here[k]
            vel[k] = w * (speed / float(np.hypot(*w)))
            self.detours += 1
        return vel

    def _into_free_space(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        """``p`` with every point outside the free space moved to its nearest point of it."""
        poly = self.fs.polygon
        pts = shapely.points(p)
        out = ~shapely.covers(poly, pts)
        if not out.any():
            return p
        q = p.copy()
        # The nearest point lies on the boundary, which the closed free space contains.
        q[out] = shapely.get_coordinates(shapely.shortest_line(poly, pts[out]))[0::2]
        return q

    def _near_walls(
        self, p: NDArray[np.float64], reach: float
    ) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
        """Walls within ``r + reach`` of the points ``p`` (K, 2): for each (point, wall) pair
        the point's index, the unit normal from the wall to the point, and the distance."""
        qi, wi = self._tree.query(shapely.points(p), predicate="dwithin", distance=self.r + reach)
        c = p[qi] - self._a[wi]
        t = np.clip(np.einsum("ij,ij->i", c, self._d[wi]) * self._inv_len2[wi], 0.0, 1.0)
        n = c - t[:, None] * self._d[wi]
        dist = np.hypot(n[:, 0], n[:, 1])
        n /= np.where(dist > 0, dist, 1.0)[:, None]
        return qi.astype(np.int64), n, dist

    def clip(self, here: NDArray[np.float64], vel: NDArray[np.float64]) -> NDArray[np.float64]:
        """Remove from each velocity what would bring its disc within ``r`` of a wall.

        For every wall within a step of a disc, its approach speed along the wall's normal
        (from the nearest wall point to the centre) is capped at ``(distance - r) / dt``,
        zero for a disc touching or overlapping the wall.  The distance to a segment is a
        convex function of the centre, so the linear step then ends at least ``min(r,
        distance)`` from each wall.  Shapes (K, 2) in, (K, 2) out (``vel`` itself when no
        wall is within reach).
        """
        if not len(here):
            return vel
        reach = float(np.hypot(vel[:, 0], vel[:, 1]).max()) * self.dt
        q, n, dist = self._near_walls(here, reach)
        if not len(q):
            return vel
        vel = vel.copy()
        _limit(vel, q, n, np.maximum(dist - self.r, 0.0) / self.dt)
        return vel


def _limit(
    vel: NDArray[np.float64],
    k: NDArray[np.int64],
    n: NDArray[np.float64],
    allowed: NDArray[np.float64],
) -> None:
    """Cap the approach speed ``-vel[k] . n`` at ``allowed`` for every limit, in place.

    Each pass moves every robot out of its worst violated limit (the two walls of a corner
    take two passes); a robot still violating one after a few passes is stopped, which
    satisfies every limit (each ``allowed`` is >= 0).
    """
    for _ in range(_PASSES):
        excess = np.maximum(-np.einsum("ij,ij->i", n, vel[k]) - allowed, 0.0)
        if not excess.any():
            return
        order = np.lexsort((excess, k))
        last = np.r_[k[order][1:] != k[order][:-1], True]
        pick = order[last]
        vel[k[pick]] += n[pick] * excess[pick][:, None]
    excess = -np.einsum("ij,ij->i", n, vel[k]) - allowed
    vel[k[excess > 1e-12 * (1.0 + allowed)]] = 0.0
