"""Running a study's missing runs on Dask (``distributed``) and collecting rows as they finish.

Where the runs go:

- ``client``: a ``distributed.Client`` the caller made (a notebook's cluster);
- ``scheduler`` (or ``SWARMSIM_SCHEDULER``): the address of a running ``dask scheduler``
  whose workers were started with ``dask worker ADDRESS``;
- otherwise an embedded ``LocalCluster`` of ``workers`` single-threaded worker processes
  (default: one per core), started and stopped here.

How the work is cut: each worker keeps a domain's expensive state (free space, visibility
graph of its reflex vertices) in a :class:`~swarmsim.study.execute.RunCache` that a
worker plugin gives it, so a worker builds a domain once however many of its runs it
gets.  Runs are grouped by domain (grid order keeps a domain's runs together) and each
group is cut into batches of at most 8 runs, one Dask task each: a batch never splits
over workers, which bounds how many workers build one domain on a large cluster, and
there are about eight batches per worker thread, for load balance, a fluid progress bar
and little work lost with a dying worker.  The scheduler queues the tasks in submission
order, so workers move through the domains together.  Only run specs, scenario file
texts and rows cross the network, never matrices.

Failures: a run that raises is an ``error`` row (inside the task).  A worker that dies
is Dask's business: the scheduler re-runs its tasks elsewhere (up to
``distributed.scheduler.allowed-failures`` times, then ``KilledWorker``, which becomes
``error`` rows); ``retries`` re-runs a task that raised.  Rows are written by this
process when a batch's result arrives and de-duplicated by key, so a batch run twice
still gives each key once.

Time limits: with ``time_limit`` each run executes in a thread of the worker that the
task waits for at most that long; a run still going then becomes a ``timeout`` row and
the batch goes on.  A Python thread cannot be stopped, so the runaway computation goes on
in the background until it ends by itself (``best`` at its own ``time_limit``), sharing
the worker's core, but nothing waits for it: a hung run costs its time limit, never the
sweep.  (Restarting the worker would end it, but a restart loses the results the worker
holds and, on a loaded machine, can outlast the cluster's patience for lost workers.)
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import signal
import sys
import threading
from collections import OrderedDict
from collections.abc import Iterator, Sequence
from typing import Any

import pandas as pd
from distributed import Client, LocalCluster, as_completed, get_worker
from distributed.diagnostics.plugin import WorkerPlugin

from swarmsim.errors import StudyError
from swarmsim.study.execute import Progress, RunCache, empty_row, execute
from swarmsim.study.results import ResultStore
from swarmsim.study.spec import RunSpec, Study

__all__ = [
    "PLUGIN_NAME",
    "RunCachePlugin",
    "SweepInterrupted",
    "make_batches",
    "run_batch",
    "run_study",
]

log = logging.getLogger(__name__)

PLUGIN_NAME = "swarmsim-run-cache"
SCHEDULER_ENV = "SWARMSIM_SCHEDULER"
MAX_BATCH = 8
# Batches per worker thread the cut aims at.
_BATCHES_PER_THREAD = 8
# Retries of a task that raised (a run that fails does not raise: it is a row).
RETRIES = 2
# How long to wait for the scheduler of an external cluster, and for its first worker.
CONNECT_TIMEOUT = 10.0
WORKER_WAIT = 60.0


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a sweep; what finished is saved.

    Attributes
    ----------
    saved, total : int
        Runs of the study with a row on disk, and runs in the study.
    out : str
        The output folder.
    """

    def __init__(self, saved: int, total: int, out: str) -> None:
        super().__init__(f"interrupted: {saved} of {total} runs saved in {out}")
        self.saved, self.total, self.out = saved, total, out


class RunCachePlugin(WorkerPlugin):
    """Gives every worker one :class:`~swarmsim.study.execute.RunCache` for its lifetime.

    Registered once per sweep with ``idempotent = True``: a worker that already has one
    (a long-lived cluster running a second sweep) keeps its cache; a worker that joins
    or is restarted later gets a new one.
    """

    idempotent = True
    name = PLUGIN_NAME

    def __init__(self) -> None:
        self.cache: RunCache | None = None

    def setup(self, worker: Any) -> None:
        self.cache = RunCache()

    def teardown(self, worker: Any) -> None:
        self.cache = None


class _IgnoreInterrupts(WorkerPlugin):
    """Workers of the embedded cluster leave Ctrl-C to the sweep, which stops them.

    Ctrl-C in a terminal reaches every process of the group, the worker processes that
    ``LocalCluster`` spawned too; without this each would die printing a traceback while
    the sweep saves its rows and closes the cluster.
    """

    idempotent = True
    name = "swarmsim-ignore-interrupts"

    def setup(self, worker: Any) -> None:
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)


# -- on the worker -------------------------------------------------------------------------


def _worker_cache(use_cache: bool) -> tuple[RunCache, str | None]:
    try:
        worker = get_worker()
    except ValueError:  # not inside a worker (called directly)
        return RunCache(enabled=use_cache), None
    plugin = worker.plugins.get(PLUGIN_NAME)
    cache = getattr(plugin, "cache", None)
    if not use_cache or cache is None:
        cache = RunCache(enabled=False)
    return cache, worker.address


def _run_with_limit(spec: RunSpec, text: str | None, cache: RunCache) -> dict[str, Any]:
    """The run's row; a ``timeout`` row if it is still going at its time limit."""
    if spec.time_limit is None:
        return execute(spec, text, cache)
    progress = Progress()
    box: list[dict[str, Any]] = []
    thread = threading.Thread(
        target=lambda: box.append(execute(spec, text, cache, progress)),
        name=f"swarmsim-run-{spec.key}",
        daemon=True,
    )
    thread.start()
    thread.join(spec.time_limit)
    if box:
        return box[0]
    log.warning(
        "run %s passed its time limit of %g s; it goes on in the background until it ends",
        spec.key,
        spec.time_limit,
    )
    row = dict(progress.row) or empty_row(spec)
    row.update(
        status="timeout",
        verified=False,
        run_seconds=spec.time_limit,
        message=f"stopped at the time limit of {spec.time_limit:g} s while in stage "
        f"{progress.stage!r}",
    )
    return row


def run_batch(
    specs: Sequence[RunSpec], texts: dict[str, str], use_cache: bool = True
) -> list[dict[str, Any]]:
    """Run a batch of runs on a worker (the task function); one row per run.

    Parameters
    ----------
    specs : sequence of RunSpec
    texts : dict
        Scenario file text by source digest, for the batch's runs.
    use_cache : bool
        Reuse the worker's :class:`RunCache` (False: every run builds its own state).

    Returns
    -------
    list of dict
        The rows, in the order of ``specs``, each with ``worker`` (the address).
    """
    cache, address = _worker_cache(use_cache)
    rows = []
    for spec in specs:
        row = _run_with_limit(spec, texts.get(spec.source), cache)
        row["worker"] = address or "local"
        rows.append(row)
    return rows


# -- on the client -------------------------------------------------------------------------


def make_batches(runs: Sequence[RunSpec], threads: int) -> list[list[RunSpec]]:
    """Cut runs into batches of one domain each, in grid order.

    The batch size is ``len(runs) / (8 threads)`` clamped to ``[1, 8]``; each domain's
    runs are cut into that many nearly equal batches.
    """
    size = max(1, min(MAX_BATCH, len(runs) // max(1, _BATCHES_PER_THREAD * threads)))
    groups: OrderedDict[str, list[RunSpec]] = OrderedDict()
    for r in runs:
        groups.setdefault(r.domain, []).append(r)
    batches = []
    for group in groups.values():
        n = math.ceil(len(group) / size)
        for k in range(n):
            batches.append(group[k * len(group) // n : (k + 1) * len(group) // n])
    return batches


@contextlib.contextmanager
def _connect(client: Client | None, scheduler: str | None, workers: int | None) -> Iterator[Client]:
    if client is not None:
        yield client
        return
    address = scheduler or os.environ.get(SCHEDULER_ENV) or None
    if address:
        try:
            c = Client(address, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError) as exc:
            raise StudyError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
        try:
            try:
                c.wait_for_workers(1, timeout=WORKER_WAIT)
            except TimeoutError:
                raise StudyError(
                    f"no worker joined the Dask scheduler at {address} within "
                    f"{WORKER_WAIT:g} s (start one: dask worker {address})"
                ) from None
            yield c
        finally:
            c.close()
        return
    n = workers or os.cpu_count() or 1
    if n < 1:
        raise StudyError(f"--workers must be >= 1, got {n}")
    cluster = LocalCluster(
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        # No dashboard; the scheduler's HTTP endpoints on a free port, not 8787.
        scheduler_kwargs={"dashboard_address": ":0"},
    )
    try:
        c = Client(cluster)
        try:
            c.register_plugin(_IgnoreInterrupts(), name=_IgnoreInterrupts.name)
            yield c
        finally:
            c.close()
    finally:
        cluster.close()


def _progress_bar(total: int, initial: int, name: str, enabled: bool | None) -> Any:
    from tqdm.auto import tqdm

    show = sys.stderr.isatty() if enabled is None else enabled
    return tqdm(
        total=total, initial=initial, desc=name, unit="run", file=sys.stderr, disable=not show
    )


def _collect(
    c: Client,
    todo: Sequence[RunSpec],
    texts: dict[str, str],
    store: ResultStore,
    use_cache: bool,
    bar: Any,
) -> int:
    """Run ``todo`` and write its rows; returns how many runs the cluster dropped unrun."""
    if use_cache:
        c.register_plugin(RunCachePlugin(), name=PLUGIN_NAME)
    threads = sum(c.nthreads().values()) or 1
    batches = make_batches(todo, threads)
    log.info("%d runs in %d batches on %d worker threads", len(todo), len(batches), threads)
    owed = {r.key for r in todo}
    errors = 0

    def submit(batch: Sequence[RunSpec]) -> Any:
        need = {r.source: texts[r.source] for r in batch if r.source in texts}
        return c.submit(run_batch, list(batch), need, use_cache, pure=False, retries=RETRIES)

    pending = {submit(b): b for b in batches}
    queue = as_completed(list(pending))
    dropped = 0
    try:
        for fut in queue:
            batch = pending.pop(fut)
            if fut.status == "cancelled":
                # The cluster let go of the task (a scheduler that went away): not a row.
                dropped += len(batch)
                continue
            if fut.status == "finished":
                rows = fut.result()
            else:
                exc = fut.exception()
                what = f"{type(exc).__name__}: {exc}" if exc is not None else fut.status
                rows = []
                for spec in batch:
                    row = empty_row(spec)
                    row["message"] = " ".join(f"task failed: {what}".split())[:500]
                    rows.append(row)
            rows = [r for r in rows if r["key"] in owed]
            if rows:
                store.write_part(rows)
                owed.difference_update(r["key"] for r in rows)
                errors += sum(r["status"] != "ok" for r in rows)
                bar.update(len(rows))
                bar.set_postfix_str(f"errors={errors}", refresh=False)
            fut.release()
    finally:
        for fut in pending:
            fut.cancel()
    return dropped


def run_study(
    study: Study,
    out: str | os.PathLike[str],
    *,
    client: Client | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    cache: bool = True,
    progress: bool | None = None,
    rerun_failed: bool = False,
) -> pd.DataFrame:
    """Run every run of ``study`` that has no row in ``out`` yet; return the study's table.

    Parameters
    ----------
    study : Study
    out : path
        The output folder (see :mod:`swarmsim.study.results`).
    client : distributed.Client, optional
        Run on this client's cluster (not closed here).
    scheduler : str, optional
        Address of a running Dask scheduler; default ``$SWARMSIM_SCHEDULER``.
    workers : int, optional
        Worker processes of the embedded local cluster (default: one per core).
    cache : bool
        Keep per-domain state on the workers between runs.
    progress : bool, optional
        Show a progress bar on stderr (default: when stderr is a terminal).
    rerun_failed : bool
        Run again the runs whose row says ``error`` or ``timeout``.

    Returns
    -------
    pandas.DataFrame
        One row per run of the study, in grid order (see docs/architecture.md, section 4);
        ``attrs["sweep"]`` says how many runs the study has (``runs``), how many had a
        row before (``done_before``) and how many this call set out to run (``to_run``).

    Raises
    ------
    StudyError
        The output folder is unusable or the scheduler cannot be reached.
    SweepInterrupted
        Ctrl-C: the finished rows are saved in ``out`` first.
    """
    runs = list(study.runs())
    simulate = study.simulate is not None
    fresh = not os.path.exists(out)
    try:
        return _run(study, runs, simulate, out, client, scheduler, workers, cache, progress,
                    rerun_failed)  # fmt: skip
    except StudyError:
        # Nothing ran (no cluster, say): leave no folder behind that was not there before.
        if fresh:
            ResultStore.remove_empty(out)
        raise


def _run(
    study: Study,
    runs: list[RunSpec],
    simulate: bool,
    out: str | os.PathLike[str],
    client: Client | None,
    scheduler: str | None,
    workers: int | None,
    cache: bool,
    progress: bool | None,
    rerun_failed: bool,
) -> pd.DataFrame:
    with ResultStore(out) as store:
        have = store.existing()
        keys = {r.key for r in runs}
        if rerun_failed and len(have):
            have = have[have["status"] == "ok"]
        done = set(have["key"]) & keys if len(have) else set()
        todo = [r for r in runs if r.key not in done]
        store.write_meta(study, runs)
        log.info("%s: %d runs, %d to run", study.name, len(runs), len(todo))
        interrupted = False
        dropped = 0
        bar = _progress_bar(len(runs), len(done), study.name, progress)
        try:
            if todo:
                with _connect(client, scheduler, workers) as c:
                    dropped = _collect(c, todo, study.texts(), store, cache, bar)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            bar.close()
        table = store.compact(runs, simulate)
    table.attrs["sweep"] = {"runs": len(runs), "done_before": len(done), "to_run": len(todo)}
    if interrupted:
        raise SweepInterrupted(len(table), len(runs), str(out))
    if dropped:
        raise StudyError(
            f"the Dask cluster dropped {dropped} runs unrun (did the scheduler go away?); "
            f"{len(table)} of {len(runs)} runs are saved, run the sweep again to resume",
            path=str(out),
        )
    return table
