"""Distances without a dense matrix in memory: rows, columns, files streamed by row blocks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_planners import random_instance

import swarmsim
from swarmsim.errors import InvalidInstanceError, MemoryBudgetError, OutputError
from swarmsim.metrics import distance_column, distance_row, write_distance_matrix

CASES = [("geodesic", 0.0), ("geodesic", 0.2), ("visibility", 0.0)]


@pytest.mark.parametrize(("metric", "radius"), CASES)
@pytest.mark.parametrize("block_rows", [1, 3, 7, None])
def test_streamed_file_is_the_matrix_bit_for_bit(
    tmp_path: Path, metric: str, radius: float, block_rows: int | None
) -> None:
    inst = random_instance(21, n=17, radius=radius)
    out = tmp_path / "d.npy"
    write_distance_matrix(inst, out, metric, block_rows=block_rows)
    got = np.load(out, mmap_mode="r")
    assert np.array_equal(got, swarmsim.distance_matrix(inst, metric))
    assert [p.name for p in tmp_path.iterdir()] == ["d.npy"]  # no temporary left


@pytest.mark.parametrize(("metric", "radius"), CASES)
def test_rows_and_columns_are_the_matrix_bit_for_bit(metric: str, radius: float) -> None:
    inst = random_instance(22, n=20, radius=radius)
    D = swarmsim.distance_matrix(inst, metric)
    for k in (0, 7, 19):
        assert np.array_equal(distance_row(inst, k, metric), D[k])
        assert np.array_equal(distance_column(inst, k, metric), D[:, k])


def test_bad_index_and_stdout_are_refused(tmp_path: Path) -> None:
    inst = random_instance(23, n=5)
    with pytest.raises(InvalidInstanceError, match="not a robot index"):
        distance_row(inst, 5)
    with pytest.raises(OutputError, match="needs a file"):
        write_distance_matrix(inst, "-")


def test_dense_matrix_beyond_the_budget_is_refused_before_any_work(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    inst = random_instance(24, n=30)
    monkeypatch.setenv("SWARMSIM_MEMORY", "64K")  # 12 copies of 30 x 30 doubles: 84 KiB
    with pytest.raises(MemoryBudgetError, match="memory budget"):
        swarmsim.distance_matrix(inst)
    monkeypatch.setenv("SWARMSIM_MEMORY", "128K")
    assert swarmsim.distance_matrix(inst).shape == (30, 30)
