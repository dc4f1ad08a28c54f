"""Studies: a grid of runs from a study file, executed on Dask, one results table.

``swarmsim sweep STUDY.toml --out DIR`` and :func:`sweep` run every run of a study
(:mod:`swarmsim.study.spec`) on a Dask cluster (:mod:`swarmsim.study.runner`) and keep
the rows in ``DIR`` (:mod:`swarmsim.study.results`); ``swarmsim sweep report DIR``
summarises them (:mod:`swarmsim.study.report`).  This is the only package of swarmsim
that imports dask, distributed, pandas and pyarrow, and only when a sweep runs or a table
is read: importing it (or parsing a study file) loads none of them.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

from swarmsim.study.spec import RunSpec, Study, load_study, loads_study

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

__all__ = ["RunSpec", "Study", "load_study", "loads_study", "read_results", "sweep"]


def sweep(
    study: Study | str | os.PathLike[str],
    out: str | os.PathLike[str] | None = None,
    *,
    client: Any = None,
    scheduler: str | None = None,
    workers: int | None = None,
    cache: bool = True,
    progress: bool | None = None,
    rerun_failed: bool = False,
) -> pd.DataFrame:
    """Run a study on Dask and return its results table (one row per run).

    Runs that already have a row in ``out`` are not run again, so calling it again after
    an interruption, or after changing the study, runs only what is missing.

    Parameters
    ----------
    study : Study or path
        A study, or a study file to load.
    out : path, optional
        The output folder (default ``results/<study name>``).
    client : distributed.Client, optional
        Run on this client's cluster (a notebook's own); it is left open.
    scheduler : str, optional
        Address of a running ``dask scheduler`` (default ``$SWARMSIM_SCHEDULER``); without
        it and without ``client`` an embedded ``LocalCluster`` runs the study.
    workers : int, optional
        Worker processes of the embedded cluster (default: one per core).
    cache : bool
        Keep each domain's free space and visibility graph on the workers between runs.
    progress : bool, optional
        Progress bar on stderr (default: when stderr is a terminal).
    rerun_failed : bool
        Also run again the runs whose row has status ``error`` or ``timeout``.

    Returns
    -------
    pandas.DataFrame
        The columns of docs/architecture.md section 4 (``key, scenario, seed, planner,
        options``, the grid parameters, ``n_robots, makespan, ..., status, message``), in
        grid order.

    Raises
    ------
    StudyError
        A bad study file, an unusable output folder, an unreachable scheduler.
    SweepInterrupted
        Ctrl-C (a ``KeyboardInterrupt``); every finished row is saved first.

    Examples
    --------
    >>> import swarmsim                                            # doctest: +SKIP
    >>> from distributed import Client                             # doctest: +SKIP
    >>> table = swarmsim.sweep("studies/scaling.toml", out="results/scaling",
    ...                        client=Client(n_workers=2))         # doctest: +SKIP
    """
    from swarmsim.study.runner import run_study

    if not isinstance(study, Study):
        study = load_study(study)
    return run_study(
        study,
        out if out is not None else os.path.join("results", study.name),
        client=client,
        scheduler=scheduler,
        workers=workers,
        cache=cache,
        progress=progress,
        rerun_failed=rerun_failed,
    )


def read_results(out: str | os.PathLike[str]) -> pd.DataFrame:
    """The results table in a sweep's output folder (rows not yet compacted included)."""
    from swarmsim.study.results import read_results as read

    return read(out)
