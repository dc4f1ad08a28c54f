"""The output folder of a sweep: rows written as runs finish, compacted into one table.

Layout of ``DIR``::

    results.parquet       one row per run of the current study, in grid order
    archive.parquet       rows of runs no longer in the study (restored if they return)
    parts/part-NNNNNN.parquet   rows written as runs finish, not yet compacted
    study.json            what the study was (name, file, number of runs, columns)
    .lock                 held by the sweep writing here

Every file is written under a temporary name and renamed, so a reader (or a sweep that
was killed) never sees half a file.  A row's identity is its ``key``: reading merges
the archive, the results and the parts in that order and keeps the last row of a key,
so a part written twice (a crash between compaction and cleaning up) is harmless.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import logging
import os
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from swarmsim.errors import StudyError
from swarmsim.io import atomic_output, write_json
from swarmsim.study.execute import RESULT_COLUMNS, SIMULATE_COLUMNS
from swarmsim.study.spec import RunSpec, Study, canonical_json

__all__ = ["META_FORMAT", "ResultStore", "expected_columns", "read_results"]

log = logging.getLogger(__name__)

META_FORMAT = "swarmsim.study/1"
_RESULTS = "results.parquet"
_ARCHIVE = "archive.parquet"
_PARTS = "parts"
_META = "study.json"
_LOCK = ".lock"
_PART_NAME = re.compile(r"^part-(\d+)\.parquet$")
# The fixed columns, in the order a reader sees them; parameter columns come between
# the first and the result columns.
_LEADING = ("key", "scenario", "seed", "metric", "planner", "options")


def expected_columns(runs: Iterable[RunSpec], simulate: bool) -> list[str]:
    """The columns of a study's table: leading ones, parameters (sorted), results."""
    params: set[str] = set()
    for r in runs:
        params.update(r.columns())
    middle = sorted(params - set(_LEADING) - set(RESULT_COLUMNS))
    return [*_LEADING, *middle, *RESULT_COLUMNS, *(SIMULATE_COLUMNS if simulate else ())]


def _arrow_safe(df: pd.DataFrame) -> pd.DataFrame:
    """Object columns holding values of several kinds become text, one type per column."""
    out = df.copy()
    for name in out.columns:
        col = out[name]
        if col.dtype != object:
            continue
        kinds = {type(v) for v in col if v is not None and not (isinstance(v, float) and v != v)}
        numeric = {int, float}
        if len(kinds) > 1 and not kinds <= numeric:
            out[name] = [
                None
                if v is None or (isinstance(v, float) and v != v)
                else (v if isinstance(v, str) else canonical_json(v))
                for v in col
            ]
    return out


def _write_parquet(df: pd.DataFrame, path: Path) -> None:
    with atomic_output(path) as tmp:
        _arrow_safe(df).to_parquet(tmp, index=False)


def read_results(out: str | os.PathLike[str]) -> pd.DataFrame:
    """The results table of a sweep's folder, with rows not yet compacted.

    Raises
    ------
    StudyError
        The folder holds no results of a sweep.
    """
    folder = Path(out)
    if not folder.is_dir():
        raise StudyError("no such folder", path=str(folder))
    frames = _frames(folder, with_archive=False)
    if not frames:
        raise StudyError(f"no {_RESULTS} here: not the output of a sweep", path=str(folder))
    table = _merge(frames)
    meta = folder / _META
    if meta.is_file():
        # Parts may hold rows of runs that a changed study dropped: show only its own.
        try:
            info = json.loads(meta.read_text(encoding="utf-8"))
            keys = set(info.get("keys", []))
        except (OSError, ValueError):
            keys = set()
        if keys:
            table = table[table["key"].isin(keys)].reset_index(drop=True)
    return table


def _part_paths(folder: Path) -> list[Path]:
    parts = folder / _PARTS
    if not parts.is_dir():
        return []
    found = [(int(m.group(1)), p) for p in parts.iterdir() if (m := _PART_NAME.match(p.name))]
    return [p for _, p in sorted(found)]


def _frames(folder: Path, with_archive: bool = True) -> list[pd.DataFrame]:
    paths = [folder / _ARCHIVE] if with_archive else []
    paths += [folder / _RESULTS, *_part_paths(folder)]
    frames = []
    for p in paths:
        if not p.is_file():
            continue
        try:
            frames.append(pd.read_parquet(p))
        except Exception as exc:  # a damaged file must not hide every other row
            log.warning("skipping unreadable %s: %s", p, exc)
    return frames


def _merge(frames: Sequence[pd.DataFrame]) -> pd.DataFrame:
    frames = [f for f in frames if len(f)]
    if not frames:
        return pd.DataFrame({"key": pd.Series([], dtype=object)})
    table = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    return table.drop_duplicates(subset="key", keep="last").reset_index(drop=True)


class ResultStore:
    """The output folder of one sweep, locked while the sweep writes to it.

    Parameters
    ----------
    out : str or path-like
        The folder; created (with its parents) when missing.

    Raises
    ------
    StudyError
        ``out`` is a file, cannot be created, or another sweep holds its lock.
    """

    def __init__(self, out: str | os.PathLike[str]) -> None:
        self.folder = Path(out)
        if self.folder.exists() and not self.folder.is_dir():
            raise StudyError("exists and is not a folder", path=str(self.folder))
        try:
            (self.folder / _PARTS).mkdir(parents=True, exist_ok=True)
            self._lock = open(self.folder / _LOCK, "a+")
        except OSError as exc:
            raise StudyError(
                f"cannot create the output folder: {exc.strerror or exc}", path=str(self.folder)
            ) from None
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock.close()
            raise StudyError(
                "another sweep is writing to this folder", path=str(self.folder)
            ) from None
        # Temporary files of a sweep that was killed while writing.
        for d in (self.folder, self.folder / _PARTS):
            for tmp in d.glob(".*.part.parquet"):
                tmp.unlink(missing_ok=True)
        parts = _part_paths(self.folder)
        m = _PART_NAME.match(parts[-1].name) if parts else None
        self._next = int(m.group(1)) + 1 if m else 0

    def close(self) -> None:
        """Release the folder's lock."""
        with contextlib.suppress(OSError):
            fcntl.flock(self._lock, fcntl.LOCK_UN)
        self._lock.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @staticmethod
    def remove_empty(out: str | os.PathLike[str]) -> None:
        """Remove a sweep's folder that holds no rows (only what a sweep creates first)."""
        folder = Path(out)
        if not folder.is_dir() or _part_paths(folder) or (folder / _RESULTS).exists():
            return
        for name in (_META, _LOCK):
            (folder / name).unlink(missing_ok=True)
        with contextlib.suppress(OSError):
            (folder / _PARTS).rmdir()
            folder.rmdir()

    def existing(self) -> pd.DataFrame:
        """Every row on disk (archive, results, parts), the last one of each key."""
        return _merge(_frames(self.folder))

    def write_meta(self, study: Study, runs: Sequence[RunSpec]) -> None:
        from swarmsim.version import __version__

        write_json(
            self.folder / _META,
            {
                "format": META_FORMAT,
                "name": study.name,
                "study_file": study.path,
                "runs": len(runs),
                "simulate": study.simulate is not None,
                "time_limit": study.time_limit,
                "swarmsim": __version__,
                "keys": [r.key for r in runs],
            },
        )

    def write_part(self, rows: Sequence[dict[str, Any]]) -> Path:
        """Write finished rows as the next part file (atomically); returns its path."""
        path = self.folder / _PARTS / f"part-{self._next:06d}.parquet"
        self._next += 1
        try:
            _write_parquet(pd.DataFrame(list(rows)), path)
        except OSError as exc:
            raise StudyError(
                f"cannot write finished rows: {exc.strerror or exc}", path=str(path)
            ) from None
        return path

    def compact(self, runs: Sequence[RunSpec], simulate: bool) -> pd.DataFrame:
        """Merge everything into ``results.parquet`` (this study's runs, grid order).

        Rows of keys not in ``runs`` go to ``archive.parquet``; the parts are removed
        once both files are written.

        Returns
        -------
        pandas.DataFrame
            The study's rows (only runs that have one), with :func:`expected_columns`.
        """
        parts = _part_paths(self.folder)
        table = self.existing()
        order = {r.key: r.index for r in runs}
        mine = table["key"].isin(order.keys())
        current = table[mine].copy()
        current["_order"] = current["key"].map(order)
        current = current.sort_values("_order").drop(columns="_order")
        current = current.reindex(columns=expected_columns(runs, simulate))
        current = current.reset_index(drop=True)
        _write_parquet(current, self.folder / _RESULTS)
        other = table[~mine]
        archive = self.folder / _ARCHIVE
        if len(other):
            _write_parquet(other.reset_index(drop=True), archive)
        else:
            archive.unlink(missing_ok=True)
        for p in parts:
            p.unlink(missing_ok=True)
        return current
