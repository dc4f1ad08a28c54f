"""Planners chosen by name: ``plan(instance, method="cfa", metric="geodesic", **options)``.

Each planner module registers a function ``fn(instance, metric, **options) -> Schedule``
with its option defaults; :func:`plan` checks the method, metric and option names, runs
the planner, and records the planning time and the lower bounds in ``schedule.info``.

Every planner also takes ``metric_cache``, a :class:`~swarmsim.metrics.MetricCache` from
which it takes its metric; the lower bounds are computed on the metric the planner built
over its robots (scenario robots first), so its geodesic work serves them too.
"""

from __future__ import annotations

import difflib
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from swarmsim.errors import PlannerError
from swarmsim.instance import Instance
from swarmsim.metrics import METRICS, MetricCache
from swarmsim.schedule import Schedule

__all__ = ["PLANNERS", "PlannerSpec", "plan", "planner_names", "register"]

log = logging.getLogger(__name__)

PlannerFn = Callable[..., Schedule]


@dataclass(frozen=True)
class PlannerSpec:
    """A registered planner: its function, option defaults and supported metrics."""

    name: str
    fn: PlannerFn
    options: MappingProxyType[str, Any]
    metrics: tuple[str, ...]
    summary: str


PLANNERS: dict[str, PlannerSpec] = {}


def register(
    name: str, *, options: dict[str, Any] | None = None, metrics: tuple[str, ...] = METRICS
) -> Callable[[PlannerFn], PlannerFn]:
    """Decorator: register ``fn`` as planner ``name`` with the given option defaults."""

    def deco(fn: PlannerFn) -> PlannerFn:
        doc = (fn.__doc__ or "").strip().splitlines()
        PLANNERS[name] = PlannerSpec(
            name, fn, MappingProxyType(dict(options or {})), metrics, doc[0] if doc else ""
        )
        return fn

    return deco


# The planner modules; importing one registers it.
_MODULES = ("greedy", "cfa", "exact", "ptas", "best")


def _load_all() -> None:
    # Imported on first use, so that importing swarmsim stays cheap.
    import importlib

    for mod in _MODULES:
        importlib.import_module(f"swarmsim.planners.{mod}")


def planner_names() -> list[str]:
    """Names of the registered planners."""
    _load_all()
    return sorted(PLANNERS)


def plan(
    instance: Instance, method: str = "greedy", metric: str = "geodesic", **options: Any
) -> Schedule:
    """Plan an awakening schedule for ``instance`` with the planner called ``method``.

    Parameters
    ----------
    instance : Instance
    method : str
        A registered planner name (see :func:`planner_names`).
    metric : {"geodesic", "visibility"}
    **options
        Planner options; unknown names are an error listing the valid ones.

    Returns
    -------
    Schedule
        With ``info["planning_time"]`` (seconds), ``info["options"]`` and
        ``info["lower_bounds"]`` filled in.

    Raises
    ------
    PlannerError
        Unknown method, metric or option, or a metric the planner does not support.
    """
    _load_all()
    if method not in PLANNERS:
        near = difflib.get_close_matches(method, PLANNERS, n=1)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise PlannerError(
            f"unknown planner {method!r}{hint} (valid: {', '.join(sorted(PLANNERS))})"
        )
    spec = PLANNERS[method]
    if metric not in METRICS:
        raise PlannerError(f"unknown metric {metric!r} (valid: {', '.join(METRICS)})")
    if metric not in spec.metrics:
        raise PlannerError(
            f"planner {method!r} does not support metric {metric!r} "
            f"(it supports: {', '.join(spec.metrics)})"
        )
    unknown = sorted(set(options) - set(spec.options))
    if unknown:
        valid = ", ".join(sorted(spec.options)) or "none"
        raise PlannerError(f"planner {method!r} has no option {unknown[0]!r} (valid: {valid})")
    opts = {**spec.options, **options}
    cache = MetricCache(instance.domain, instance.radius, metric, instance.sight_range)
    t0 = time.perf_counter()
    sched = spec.fn(instance, metric=metric, metric_cache=cache, **opts)
    elapsed = time.perf_counter() - t0
    from swarmsim.planners.bounds import lower_bounds

    sched.info.setdefault("options", {k: v for k, v in opts.items() if _plain(v)})
    sched.info["planning_time"] = elapsed
    # The planner's own metric when it built one (over its robots, scenario robots first).
    oracle = cache.find(sched.robots) or cache.get(instance.positions)
    sched.info["lower_bounds"] = lower_bounds(instance, metric, sched.robots, oracle=oracle)
    log.info("%s/%s: makespan %.4f in %.3f s", method, metric, sched.makespan, elapsed)
    return sched


def _plain(v: Any) -> bool:
    return v is None or isinstance(v, (bool, int, float, str))
