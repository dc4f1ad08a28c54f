"""One run of a study: scenario -> plan -> verify (-> simulate) -> one row of plain values.

:func:`execute` never raises for a run that fails: the row says ``status = "error"`` and
the one-line message.  :class:`RunCache` is the per-worker state that makes a study's
runs cheap: the domain object (which keeps its free spaces and the visibility graph of
their reflex vertices) keyed by the domain's content, and built scenarios keyed by their
parameters.  :func:`plan_and_execute` is the one function that calls swarmsim's run API.
"""

from __future__ import annotations

import dataclasses
import hashlib
import logging
import math
import threading
import time
import tomllib
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

import numpy as np

from swarmsim.errors import ScheduleError, SwarmsimError
from swarmsim.geometry.domain import Domain
from swarmsim.instance import Instance
from swarmsim.scenario import Scenario, loads_scenario
from swarmsim.scenario.toml_text import dumps
from swarmsim.schedule import Schedule
from swarmsim.study.domains import DOMAIN_KINDS
from swarmsim.study.spec import ROBOT_KEYS, RunSpec, canonical_json

__all__ = [
    "RESULT_COLUMNS",
    "SIMULATE_COLUMNS",
    "Progress",
    "RunCache",
    "build_scenario",
    "execute",
    "plan_and_execute",
]

log = logging.getLogger(__name__)

#: Result columns of every row, after the run's parameter columns.
RESULT_COLUMNS = (
    "n_robots",
    "holes",
    "radius",
    "makespan",
    "makespan_all",
    "lower_bound",
    "ratio",
    "verified",
    "plan_seconds",
    "run_seconds",
    "cpu_seconds",
    "status",
    "message",
    "worker",
)
#: Result columns of a study with ``[study.simulate]``.
SIMULATE_COLUMNS = (
    "executed_makespan",
    "never_woken",
    "stuck",
    "wall_penetrations",
    "opportunistic_wakes",
    "late_p50",
    "late_p95",
    "late_max",
)
_MAX_MESSAGE = 500


# -- the per-worker cache ------------------------------------------------------------------


def domain_digest(domain: Domain) -> str:
    """SHA-256 of a domain's rings (its content; two equal domains have one digest)."""
    h = hashlib.sha256()
    for ring in (domain.outer, *domain.holes):
        h.update(np.ascontiguousarray(ring, dtype=np.float64).tobytes())
        h.update(b"|")
    return h.hexdigest()


class RunCache:
    """What a worker keeps between runs: domains by content, scenarios by parameters.

    A :class:`~swarmsim.geometry.domain.Domain` caches its free space per radius, and a
    free space caches the visibility graph of its reflex vertices: handing every run of
    one domain the same object builds those once per worker.  Both maps are bounded
    (least recently used entries are dropped).

    Parameters
    ----------
    domains : int
        Domains kept (each holds its free spaces and visibility graphs).
    scenarios : int
        Built scenarios kept (runs that differ only in planner share one).
    enabled : bool
        False: nothing is kept (every run builds its own state), for comparison.

    Attributes
    ----------
    hits, misses : int
        Domain look-ups that found / did not find the domain.
    """

    def __init__(self, *, domains: int = 8, scenarios: int = 64, enabled: bool = True) -> None:
        self.enabled = enabled
        self._max_domains = domains
        self._max_scenarios = scenarios
        self._domains: OrderedDict[str, Domain] = OrderedDict()
        self._scenarios: OrderedDict[str, Scenario] = OrderedDict()
        self._files: OrderedDict[str, dict[str, Any]] = OrderedDict()
        self._lock = threading.Lock()
        self.hits = 0
        self.misses = 0

    @staticmethod
    def _get(table: OrderedDict[str, Any], key: str) -> Any:
        value = table.get(key)
        if value is not None:
            table.move_to_end(key)
        return value

    @staticmethod
    def _put(table: OrderedDict[str, Any], key: str, value: Any, limit: int) -> None:
        table[key] = value
        table.move_to_end(key)
        while len(table) > limit:
            table.popitem(last=False)

    def domain(self, domain: Domain) -> Domain:
        """The kept domain equal to ``domain`` (keeping ``domain`` if there is none)."""
        if not self.enabled:
            return domain
        key = domain_digest(domain)
        with self._lock:
            kept = self._get(self._domains, key)
            if kept is not None:
                self.hits += 1
                return kept
            self.misses += 1
            self._put(self._domains, key, domain, self._max_domains)
        return domain

    def file_data(self, digest: str, text: str) -> dict[str, Any]:
        """The parsed scenario file (a fresh deep copy the caller may change)."""
        with self._lock:
            data = self._get(self._files, digest) if self.enabled else None
        if data is None:
            data = tomllib.loads(text)
            if self.enabled:
                with self._lock:
                    self._put(self._files, digest, data, self._max_scenarios)
        return _deep_copy(data)

    def scenario(self, spec: RunSpec, text: str | None) -> Scenario:
        """The run's scenario, its instance on the kept domain object.

        Raises
        ------
        ScenarioError
            The scenario the run describes is invalid (robots that do not fit...).
        """
        data = scenario_data(spec, text, self)
        generated = "count" in data.get("robots", {})
        key = canonical_json([spec.source, spec.block, spec.seed if generated else None])
        if self.enabled:
            with self._lock:
                sc = self._get(self._scenarios, key)
            if sc is not None:
                return sc
        sc = loads_scenario(dumps(data), path=spec.scenario)
        dom = self.domain(sc.instance.domain)
        if dom is not sc.instance.domain:
            inst = sc.instance
            sc = dataclasses.replace(
                sc,
                instance=Instance(dom, inst.positions, inst.awake, inst.radius, inst.speed),
            )
        if self.enabled:
            with self._lock:
                self._put(self._scenarios, key, sc, self._max_scenarios)
        return sc


def _deep_copy(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _deep_copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_deep_copy(v) for v in value]
    return value


def scenario_data(spec: RunSpec, text: str | None, cache: RunCache | None = None) -> dict[str, Any]:
    """The scenario file table of a run: the file's (or a generated domain), keys replaced.

    The block's ``[robots]`` keys replace the file's; where robots are generated
    (``count``), the study seed replaces ``[robots] seed``.
    """
    block = dict(spec.block)
    if spec.kind is not None:
        generator, defaults = DOMAIN_KINDS[spec.kind]
        params = {k: block.get(k, d) for k, d in defaults.items()}
        params["seed"] = params.pop("domain_seed")
        data: dict[str, Any] = {
            "scenario": {"name": spec.scenario},
            "domain": generator(**params),
            "robots": {},
        }
    else:
        if text is None:
            raise SwarmsimError(f"{spec.scenario}: the scenario file's text was not sent")
        data = cache.file_data(spec.source, text) if cache else tomllib.loads(text)
    robots = data.setdefault("robots", {})
    for key in ROBOT_KEYS:
        if key in block:
            robots[key] = block[key]
    if "count" in robots:
        robots["seed"] = spec.seed
    return data


def build_scenario(spec: RunSpec, text: str | None) -> Scenario:
    """The scenario of a run, built from scratch (no cache)."""
    return loads_scenario(dumps(scenario_data(spec, text)), path=spec.scenario)


# -- the adapter ---------------------------------------------------------------------------


def plan_and_execute(
    scenario: Scenario,
    *,
    planner: str,
    metric: str,
    options: dict[str, Any],
    simulation: dict[str, Any] | None,
    on_stage: Callable[[str], None] = lambda stage: None,
) -> tuple[Schedule, dict[str, Any] | None]:
    """Plan a scenario and, when asked, execute the plan: the one call into the run API.

    :func:`swarmsim.pipeline.plan_scenario` or :func:`~swarmsim.pipeline.run_scenario`
    decide what runs, as for ``swarmsim plan`` and ``swarmsim run``: the study's planner,
    metric and options over the scenario's ``[planner]`` table, point robots planned as
    discs of the simulation radius when the run is simulated, and every schedule verified
    exactly once (by the pipeline).

    Parameters
    ----------
    scenario : Scenario
    planner, metric : str
    options : dict
        Planner options.
    simulation : dict or None
        Simulation settings over the scenario's ``[simulation]`` table; None: plan only.
    on_stage : callable
        Told ``"plan"``, or ``"plan and simulate"``, as the run enters the pipeline.

    Returns
    -------
    schedule : Schedule
        Verified against the instance it was planned for.
    report : dict or None
        The Report JSON of the execution (None when not simulated).

    Raises
    ------
    SwarmsimError
        Whatever the pipeline raises (bad settings, planner refusals, a schedule that
        fails verification).
    """
    from swarmsim.pipeline import plan_scenario, run_scenario

    if simulation is None:
        on_stage("plan")
        planned = plan_scenario(scenario, planner=planner, metric=metric, options=options)
        return planned.schedule, None
    on_stage("plan and simulate")
    run = run_scenario(
        scenario, planner=planner, metric=metric, options=options, settings=simulation
    )
    return run.schedule, run.report.to_dict()


# -- one run -------------------------------------------------------------------------------


class Progress:
    """Where a run is (``stage``), shared with the thread that watches its time limit."""

    def __init__(self) -> None:
        self.stage = "scenario"
        self.row: dict[str, Any] = {}


def _one_line(text: str) -> str:
    line = " ".join(str(text).split())
    return line if len(line) <= _MAX_MESSAGE else line[: _MAX_MESSAGE - 3] + "..."


def empty_row(spec: RunSpec) -> dict[str, Any]:
    """The row of a run with its parameters and no results yet."""
    row = spec.columns()
    nan = math.nan
    row.update(
        n_robots=None,
        holes=None,
        radius=dict(spec.block).get("radius", nan),
        makespan=nan,
        makespan_all=nan,
        lower_bound=nan,
        ratio=nan,
        verified=False,
        plan_seconds=nan,
        run_seconds=nan,
        cpu_seconds=nan,
        status="error",
        message="",
        worker=None,
    )
    if spec.simulate is not None:
        row.update(dict.fromkeys(SIMULATE_COLUMNS, nan))
    return row


def _lateness(report: dict[str, Any]) -> tuple[float, float, float]:
    """Median, 95th percentile and max of executed - planned wake time (scenario robots)."""
    late = [
        r["executed"] - r["planned"]
        for r in report["robots"]
        if not r["steiner"] and r["trigger"] is not None and r["executed"] is not None
    ]
    if not late:
        return math.nan, math.nan, math.nan
    a = np.asarray(late, dtype=np.float64)
    return float(np.median(a)), float(np.percentile(a, 95)), float(a.max())


def execute(
    spec: RunSpec,
    text: str | None,
    cache: RunCache | None = None,
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Run one run of a study and return its row.

    Parameters
    ----------
    spec : RunSpec
    text : str or None
        The scenario file's text (None for a generated domain).
    cache : RunCache, optional
        Per-worker state; default: a disabled one (nothing reused).
    progress : Progress, optional
        Updated with the stage and the row so far, for a watcher of the time limit.

    Returns
    -------
    dict
        :meth:`RunSpec.columns`, then :data:`RESULT_COLUMNS` (and
        :data:`SIMULATE_COLUMNS` when the run simulates).  ``status`` is ``"ok"``,
        ``"error"`` (``message`` says why, on one line) or ``"timeout"`` (the run
        finished past its time limit).  Every schedule is checked by
        :func:`swarmsim.verify` (inside the pipeline); a schedule it rejects is an
        error.
    """
    cache = cache or RunCache(enabled=False)
    progress = progress or Progress()
    t0 = time.perf_counter()
    c0 = time.thread_time()
    row = empty_row(spec)
    progress.row = row

    def stage(name: str) -> None:
        progress.stage = name

    try:
        sc = cache.scenario(spec, text)
        inst = sc.instance
        row.update(n_robots=inst.n_robots, holes=len(inst.domain.holes), radius=inst.radius)
        sim = dict(spec.simulate) if spec.simulate is not None else None
        if sim is not None:
            sim["ghost"] = sim.pop("mode") == "ghost"
            sim["seed"] = spec.seed
        sched, report = plan_and_execute(
            sc,
            planner=spec.planner,
            metric=spec.metric,
            options=dict(spec.options),
            simulation=sim,
            on_stage=stage,
        )
        lb = float(sched.info["lower_bounds"]["best"])
        row.update(
            makespan=float(sched.makespan),
            makespan_all=float(sched.makespan_all),
            lower_bound=lb,
            ratio=float(sched.makespan) / lb if lb > 0 else math.nan,
            plan_seconds=float(sched.info["planning_time"]),
        )
        row["verified"] = True  # the pipeline verified it (a rejection raised)
        if report is not None:
            p50, p95, pmax = _lateness(report)
            executed = report["executed_makespan"]
            row.update(
                executed_makespan=math.nan if executed is None else float(executed),
                never_woken=len(report["never_woken"]),
                stuck=len(report["stuck"]),
                wall_penetrations=int(report["wall_penetrations"]),
                opportunistic_wakes=len(report["opportunistic_wakes"]),
                late_p50=p50,
                late_p95=p95,
                late_max=pmax,
            )
        row["status"] = "ok"
    except ScheduleError as exc:
        row["message"] = _one_line(f"verify: {exc}")
    except SwarmsimError as exc:
        row["message"] = _one_line(f"{progress.stage}: {exc}")
    except Exception as exc:  # a bug in one run must not end the study: record it
        log.debug("run %s failed", spec.key, exc_info=True)
        row["message"] = _one_line(f"{progress.stage}: {type(exc).__name__}: {exc}")
    elapsed = time.perf_counter() - t0
    row["run_seconds"] = elapsed
    # CPU time of this thread: what the run cost, whatever else shares the machine.
    row["cpu_seconds"] = time.thread_time() - c0
    if row["status"] == "ok" and spec.time_limit is not None and elapsed > spec.time_limit:
        row["status"] = "timeout"
        row["message"] = (
            f"finished after {elapsed:.3g} s, past the time limit of {spec.time_limit:g} s"
        )
    progress.stage = "done"
    return row
