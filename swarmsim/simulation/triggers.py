"""Wake triggers: when an awake robot wakes a sleeping one.

- ``contact``: an awake robot touching a sleeping one wakes it, whoever it is.  Physical
  touches are reported by the world's collision handler; the plan's wake point (centres
  exactly ``2r`` apart, discs touching) is tested by distance, within a slack of ``1e-3 r``.
- ``sight``: an awake robot wakes its *current* target as soon as the segment between their
  centres is clear of walls (robots never block sight) and, with a sight range, at most
  that long: ``segment_query_first`` against the walls only, or, at the plan's own event
  point, shapely's exact ``covers`` on the closed domain widened by a rounding tolerance (a
  sight line through a reflex vertex, which is where the geodesic visibility distance puts
  wake points, grazes that vertex); the range is tested with the same tolerance.

:func:`event_points` finds, for every wake leg, the arc length along the leg at which the
plan says its trigger fires: the leg's end for contact (when the end touches the target),
and for sight the first point of the leg from which the target is seen (within range) -- the
leg's end for visibility plans (a shortest path to the sight region first meets it at its
end), and an earlier point for geodesic plans (from the target's visibility polygon and the
range circle).
"""

from __future__ import annotations

import logging
import math

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import LineString, Point

from swarmsim.geometry.domain import Domain
from swarmsim.schedule import Schedule
from swarmsim.simulation.controller import Routes
from swarmsim.simulation.settings import TRIGGERS
from swarmsim.simulation.world import World

__all__ = ["CONTACT", "NONE", "SIGHT", "TRIGGER_CODES", "Trigger", "event_points"]

log = logging.getLogger(__name__)

# The codes of Recording.trigger; the names live in settings.TRIGGERS.
NONE, CONTACT, SIGHT = (TRIGGERS.index(name) for name in ("none", "contact", "sight"))
TRIGGER_CODES = {"contact": CONTACT, "sight": SIGHT}
# Touching, within this fraction of r.
_CONTACT_SLACK = 1e-3


class Trigger:
    """Tests of one trigger kind for the robots of a schedule.

    Parameters
    ----------
    kind : {"contact", "sight"}
    domain : Domain
    robots : ndarray of shape (M, 2)
        Robot centres (sleeping robots never move, so these are where targets are).
    radius : float
        Simulated disc radius.
    world : World
    sight_range : float or None
        How far sight reaches (None: unlimited).
    """

    def __init__(
        self,
        kind: str,
        domain: Domain,
        robots: NDArray[np.float64],
        radius: float,
        world: World,
        sight_range: float | None = None,
    ) -> None:
        self.kind = kind
        self.code = TRIGGER_CODES[kind]
        self.robots = robots
        self.radius = float(radius)
        self.world = world
        self.tol = 1e-9 * domain.diagonal
        self.reach = 2.0 * self.radius * (1.0 + _CONTACT_SLACK) + self.tol
        widened = domain.polygon.buffer(self.tol)
        shapely.prepare(widened)
        self._sight_area = widened
        self.sight_reach = math.inf if sight_range is None else sight_range + self.tol

    def holds(self, point: NDArray[np.float64], target: int, planned: bool) -> bool:
        """Whether a robot at ``point`` wakes ``target``.

        ``planned``: ``point`` is the plan's event point, tested with the tolerant exact
        predicate; otherwise it is a measured position, tested as the physics sees it.
        """
        q = self.robots[target]
        gap = math.hypot(point[0] - q[0], point[1] - q[1])
        if self.kind == "contact":
            return bool(gap <= self.reach)
        if gap > self.sight_reach:
            return False
        if planned:
            if point[0] == q[0] and point[1] == q[1]:
                return True
            return bool(self._sight_area.covers(LineString([point, q])))
        return not self.world.walls_block(point, q)


def event_points(
    kind: str,
    routes: Routes,
    schedule: Schedule,
    domain: Domain,
    radius: float,
    sight_range: float | None = None,
) -> NDArray[np.float64]:
    """Arc length (along its owner's route) of each leg's trigger event; NaN for none.

    Parameters
    ----------
    kind : {"contact", "sight"}
    routes : Routes
    schedule : Schedule
    domain : Domain
    radius : float
        Simulated disc radius.
    sight_range : float or None
        How far sight reaches (None: unlimited).

    Returns
    -------
    ndarray of shape (L,)
        NaN for move-only legs, and for wake legs on which the trigger cannot fire by plan
        (contact: the leg ends farther than ``2r`` from its target, as visibility plans do;
        sight: the target is never seen from the leg).
    """
    out = np.full(routes.n_legs, math.nan)
    robots = schedule.robots
    tol = 1e-9 * domain.diagonal
    reach = 2.0 * radius * (1.0 + _CONTACT_SLACK) + tol
    legs = np.flatnonzero(routes.leg_target >= 0)
    if not len(legs):
        return out
    if kind == "contact":
        ends = np.array([routes.leg_path(int(k))[-1] for k in legs])
        gap = np.hypot(*(ends - robots[routes.leg_target[legs]]).T)
        ok = gap <= reach
        out[legs[ok]] = routes.leg_s1[legs[ok]]
        if (~ok).any():
            log.warning(
                "trigger 'contact': %d of %d wake legs end out of contact with their target "
                "(a %s plan); only physical contact can wake those targets",
                int((~ok).sum()),
                len(legs),
                schedule.metric,
            )
        return out
    area = domain.polygon.buffer(tol)
    shapely.prepare(area)
    paths = [routes.leg_path(int(k)) for k in legs]
    targets = robots[routes.leg_target[legs]]
    ends = np.array([p[-1] for p in paths])
    end_sees = shapely.covers(area, shapely.linestrings(np.stack([ends, targets], axis=1)))
    same = np.all(ends == targets, axis=1)
    end_sees |= same
    reach = math.inf if sight_range is None else sight_range + tol
    end_sees &= np.hypot(*(ends - targets).T) <= reach
    vis_cache: dict[int, shapely.Geometry | None] = {}
    for n, k in enumerate(legs.tolist()):
        s0, s1 = float(routes.leg_s0[k]), float(routes.leg_s1[k])
        path = paths[n]
        if schedule.metric == "visibility" or len(path) == 1 or s1 <= s0:
            out[k] = s1 if end_sees[n] else math.nan
            continue
        j = int(routes.leg_target[k])
        first = _first_visible(path, robots[j], domain, area, vis_cache, j, reach)
        if first is None:
            out[k] = s1 if end_sees[n] else math.nan
        else:
            out[k] = s0 + min(first, s1 - s0)
    if np.isnan(out[legs]).any():
        log.warning(
            "trigger 'sight': %d wake legs never see their target",
            int(np.isnan(out[legs]).sum()),
        )
    return out


def _first_visible(
    path: NDArray[np.float64],
    target: NDArray[np.float64],
    domain: Domain,
    area: shapely.Geometry,
    cache: dict[int, shapely.Geometry | None],
    j: int,
    reach: float = math.inf,
) -> float | None:
    """Arc length of the first point of ``path`` that sees ``target`` within ``reach``, or
    None."""
    line = LineString(path)
    if math.isfinite(reach):
        # The part of the path inside the range disc first; sight is tested on it below.
        return _first_visible_within(path, target, domain, area, cache, j, reach)
    if area.covers(LineString([path[0], target])):
        return 0.0
    if j not in cache:
        try:
            from swarmsim.geometry.gvd import visibility_polygon

            cache[j] = visibility_polygon(domain.free_space(0.0), target)
        except Exception as exc:  # an unusual configuration: fall back to sampling
            log.debug("visibility polygon of robot %d failed (%r); sampling instead", j, exc)
            cache[j] = None
    vis = cache[j]
    if vis is not None:
        inter = line.intersection(vis.buffer(1e-9 * domain.diagonal))
        if not inter.is_empty:
            coords = shapely.get_coordinates(inter)
            if len(coords):
                return float(min(line.project(Point(c)) for c in coords))
        return None
    # Sampling fallback: 512 points along the path, exact tests.
    s = np.linspace(0.0, line.length, 512)
    pts = shapely.get_coordinates(shapely.line_interpolate_point(line, s))
    seen = shapely.covers(
        area, shapely.linestrings(np.stack([pts, np.broadcast_to(target, pts.shape)], axis=1))
    )
    if not seen.any():
        return None
    return float(s[int(np.argmax(seen))])


def _first_visible_within(
    path: NDArray[np.float64],
    target: NDArray[np.float64],
    domain: Domain,
    area: shapely.Geometry,
    cache: dict[int, shapely.Geometry | None],
    j: int,
    reach: float,
) -> float | None:
    """:func:`_first_visible` restricted to the points of ``path`` within ``reach`` of
    ``target``: the path is cut where it crosses the range circle (exactly, segment by
    segment), and its parts inside are searched in order."""
    start = 0.0
    for k in range(len(path) - 1):
        p, q = path[k], path[k + 1]
        d = q - p
        length = float(np.hypot(*d))
        f = p - target
        a, b, c = float(d @ d), float(f @ d), float(f @ f) - reach * reach
        disc = b * b - a * c
        if a > 0 and disc >= 0:
            root = math.sqrt(disc)
            t0, t1 = max((-b - root) / a, 0.0), min((-b + root) / a, 1.0)
            if t0 <= t1:
                piece = np.array([p + t0 * d, p + t1 * d])
                first = _first_visible(piece, target, domain, area, cache, j)
                if first is not None:
                    return start + t0 * length + first
        start += length
    return None
