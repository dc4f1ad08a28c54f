"""Planners chosen by name: ``plan(instance, method="cfa", metric="geodesic", **options)``.

Each planner module registers a function ``fn(instance, metric, **options) -> Schedule``
with its options, each an :class:`~swarmsim.planners.options.Option` (a default and a
type); :func:`plan` checks the method, the metric, and every option's name and value
(:func:`check_options`), runs the planner, and records the planning time and the lower
bounds in ``schedule.info``.  :func:`parse_options` reads ``KEY=VALUE`` text by each
option's type (the command line's ``-O``).

Every planner also takes ``metric_cache``, a :class:`~swarmsim.metrics.MetricCache` from
which it takes its metric; the lower bounds are computed on the metric the planner built
over its robots (scenario robots first), so its geodesic work serves them too.
"""

from __future__ import annotations

import difflib
import logging
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from swarmsim.errors import PlannerError
from swarmsim.instance import Instance
from swarmsim.metrics import METRICS, MetricCache
from swarmsim.planners.options import Option, OptionType
from swarmsim.schedule import Schedule

__all__ = [
    "PLANNERS",
    "PlannerSpec",
    "check_options",
    "parse_options",
    "plan",
    "planner_names",
    "planner_spec",
    "register",
]

log = logging.getLogger(__name__)

PlannerFn = Callable[..., Schedule]


@dataclass(frozen=True)
class PlannerSpec:
    """A registered planner: its function, options and supported metrics.

    Attributes
    ----------
    options : Mapping[str, Any]
        Option defaults by name.
    types : Mapping[str, OptionType]
        Option types by name (the same keys).
    """

    name: str
    fn: PlannerFn
    options: MappingProxyType[str, Any]
    metrics: tuple[str, ...]
    summary: str
    types: MappingProxyType[str, OptionType]


# The registry itself: filled once by the planner modules' @register at import.
PLANNERS: dict[str, PlannerSpec] = {}


def register(
    name: str, *, options: dict[str, Option] | None = None, metrics: tuple[str, ...] = METRICS
) -> Callable[[PlannerFn], PlannerFn]:
    """Decorator: register ``fn`` as planner ``name`` with the given options."""

    def deco(fn: PlannerFn) -> PlannerFn:
        doc = (fn.__doc__ or "").strip().splitlines()
        opts = dict(options or {})
        PLANNERS[name] = PlannerSpec(
            name,
            fn,
            MappingProxyType({k: o.default for k, o in opts.items()}),
            metrics,
            doc[0] if doc else "",
            MappingProxyType({k: o.type for k, o in opts.items()}),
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


def planner_spec(method: Any) -> PlannerSpec:
    """The registered planner called ``method``.

    Raises
    ------
    PlannerError
        An empty or unknown name (the nearest valid one suggested).
    """
    _load_all()
    valid = ", ".join(sorted(PLANNERS))
    if not isinstance(method, str):
        raise PlannerError(f"a planner name must be text, got {method!r} (valid: {valid})")
    if not method.strip():
        raise PlannerError(f"the planner name is empty (valid: {valid})")
    if method not in PLANNERS:
        near = difflib.get_close_matches(method, PLANNERS, n=1)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise PlannerError(f"unknown planner {method!r}{hint} (valid: {valid})")
    return PLANNERS[method]


def _option_type(spec: PlannerSpec, key: str) -> OptionType:
    if key not in spec.types:
        near = difflib.get_close_matches(key, list(spec.types), n=1)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        valid = ", ".join(sorted(spec.types)) or "none"
        raise PlannerError(f"planner {spec.name!r} has no option {key!r}{hint} (valid: {valid})")
    return spec.types[key]


def check_options(method: str, options: Mapping[str, Any]) -> dict[str, Any]:
    """``options`` checked against planner ``method``'s names and types.

    Returns
    -------
    dict
        The options as given (valid values are not rewritten).

    Raises
    ------
    PlannerError
        An unknown planner or option (the nearest valid name suggested), or a value that
        is not of the option's type and range, in one line naming the option.
    """
    spec = planner_spec(method)
    out: dict[str, Any] = {}
    for key, value in options.items():
        kind = _option_type(spec, key)
        try:
            out[key] = kind.check(value)
        except ValueError:
            raise PlannerError(
                f"planner {method!r} option {key}: expected {kind.expected}, got {_show(value)}"
            ) from None
    return out


def parse_options(method: str, texts: Mapping[str, str]) -> dict[str, Any]:
    """Read ``KEY=VALUE`` text options by planner ``method``'s option types, and check them.

    ``steiner=none`` stays the text ``"none"`` (a Steiner set); ``max_iterations=none``
    is ``None`` (an option that may be None); ``seed=1.5`` is refused.

    Raises
    ------
    PlannerError
        As :func:`check_options`, or text the option's type cannot read.
    """
    spec = planner_spec(method)
    values: dict[str, Any] = {}
    for key, text in texts.items():
        kind = _option_type(spec, key)
        try:
            values[key] = kind.parse(text)
        except ValueError:
            raise PlannerError(
                f"planner {method!r} option {key}: expected {kind.expected}, got {text!r}"
            ) from None
    return check_options(method, values)


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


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
        Unknown method, metric or option, a bad option value (:func:`check_options`), or
        a metric the planner does not support.
    """
    spec = planner_spec(method)
    if metric not in METRICS:
        raise PlannerError(f"unknown metric {metric!r} (valid: {', '.join(METRICS)})")
    if metric not in spec.metrics:
        raise PlannerError(
            f"planner {method!r} does not support metric {metric!r} "
            f"(it supports: {', '.join(spec.metrics)})"
        )
    opts = {**spec.options, **check_options(method, options)}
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
