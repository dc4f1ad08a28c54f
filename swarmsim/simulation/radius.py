"""The simulated disc radius: which radius, where it comes from, and whether the robots fit.

Point robots (radius 0) are simulated as discs: of the ``radius`` setting when given, else
of the radius the plan was made for, else of :data:`RADIUS_FRACTION` of the domain's
diagonal.  Plan and execution must describe the same robots, so a point-robot scenario is
*planned* at that radius as well (:func:`swarmsim.pipeline.plan_scenario` with
``radius=``, or the re-planning in :func:`swarmsim.simulation.simulate`); both go through
:func:`as_discs`, which gives the one error message when the discs do not fit.  Disc
robots are simulated at their own radius unless the setting says otherwise.

This module imports no physics engine.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from swarmsim.errors import InvalidInstanceError, SimulationError
from swarmsim.geometry.domain import Domain
from swarmsim.instance import POINT_DISC_FRACTION, Instance

__all__ = [
    "RADIUS_FRACTION",
    "SimulationRadius",
    "as_discs",
    "check_fit",
    "default_radius",
    "largest_radius",
    "simulation_radius",
]

log = logging.getLogger(__name__)

#: The default simulation radius of point-robot scenarios, as a fraction of the diagonal.
RADIUS_FRACTION = POINT_DISC_FRACTION
# Discs may touch walls and each other within this relative slack.
_SLACK = 1e-9


@dataclass(frozen=True)
class SimulationRadius:
    """A simulated disc radius and where it comes from (for messages).

    Attributes
    ----------
    value : float
        The radius, > 0 for point-robot instances.
    source : str
        ``"[simulation] radius"``, ``"the plan's radius"``, ``"the scenario's radius"`` or
        ``"0.5% of the domain's diagonal"``.
    """

    value: float
    source: str


def default_radius(instance: Instance) -> float:
    """The simulation radius of a point-robot instance: 0.5% of the domain's diagonal."""
    return RADIUS_FRACTION * instance.domain.diagonal


def simulation_radius(
    instance: Instance, asked: float | None, plan_radius: float = 0.0
) -> SimulationRadius:
    """The radius at which ``instance`` is simulated.

    Parameters
    ----------
    instance : Instance
    asked : float or None
        The ``radius`` setting (validated: finite, > 0), if any.
    plan_radius : float
        The radius the schedule to execute was planned for (0: for points, or no
        schedule yet).

    Returns
    -------
    SimulationRadius
        ``asked`` if given; for disc instances their radius; for point instances the plan's
        radius if > 0, else :func:`default_radius`.
    """
    if asked is not None:
        return SimulationRadius(float(asked), "[simulation] radius")
    if instance.radius > 0:
        return SimulationRadius(instance.radius, "the scenario's radius")
    if plan_radius > 0:
        return SimulationRadius(float(plan_radius), "the plan's radius")
    return SimulationRadius(
        default_radius(instance), f"{RADIUS_FRACTION:.1%} of the domain's diagonal"
    )


def as_discs(instance: Instance, radius: SimulationRadius, where: str | None = None) -> Instance:
    """The point-robot ``instance`` as discs of the simulation radius (validated again).

    Parameters
    ----------
    instance : Instance
        Radius 0.
    radius : SimulationRadius
    where : str, optional
        Prefix of the error message (the scenario file).

    Returns
    -------
    Instance
        ``instance`` with ``radius = radius.value``.

    Raises
    ------
    SimulationError
        The discs do not fit (a robot too close to a wall or to another robot, or one cut
        off in the eroded free space), naming the radius, where it came from and the
        largest radius that fits.
    """
    r = radius.value
    try:
        discs = instance.replace(radius=r)
    except InvalidInstanceError as exc:
        fit = largest_radius(instance.domain, instance.positions)
        prefix = f"{where}: " if where else ""
        raise SimulationError(
            f"{prefix}the robots are points, simulated as discs of radius {r:g} "
            f"({radius.source}): {exc}; the largest radius they allow is {fit:.6g} "
            f"(set [simulation] radius below it, e.g. radius = {fit * 0.9:.3g})"
        ) from None
    log.info("point robots simulated and planned as discs of radius %g (%s)", r, radius.source)
    return discs


def largest_radius(domain: Domain, pos: NDArray[np.float64]) -> float:
    """The largest disc radius at which robots at ``pos`` neither overlap nor touch a wall.

    ``pos`` has shape (N, 2); O(N log N + N V) for V domain vertices.
    """
    clearance = float(shapely.distance(domain.polygon.boundary, shapely.points(pos)).min())
    if len(pos) > 1:
        d, _ = cKDTree(pos).query(pos, k=2)
        clearance = min(clearance, float(d[:, 1].min()) / 2)
    return clearance


def check_fit(domain: Domain, pos: NDArray[np.float64], radius: float, what: str) -> None:
    """Discs of ``radius`` at ``pos`` (shape (N, 2)) must not overlap each other or the walls.

    Raises
    ------
    SimulationError
        Naming the first robot (or pair) that does not fit, and the largest radius that does.
    """
    clearance = shapely.distance(domain.polygon.boundary, shapely.points(pos))
    close = np.flatnonzero(clearance < radius * (1 - _SLACK))
    if len(close):
        i = int(close[0])
        raise SimulationError(
            f"{what}: robot {i} at {pos[i].tolist()} is {clearance[i]:.6g} from a wall, closer "
            f"than the simulation radius {radius:g} (largest radius that fits: "
            f"{largest_radius(domain, pos):.6g})"
        )
    pairs = cKDTree(pos).query_pairs(2 * radius * (1 - _SLACK), output_type="ndarray")
    if len(pairs):
        i, j = sorted(pairs.tolist())[0]
        raise SimulationError(
            f"{what}: robots {i} and {j} overlap as discs of radius {radius:g} (largest radius "
            f"that fits: {largest_radius(domain, pos):.6g})"
        )
