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


# -- on a generated scenario: convex holes, robots from the scenario generator ----------------


def _hexagon(cx: float, cy: float, r: float, turn: float) -> list[list[float]]:
    a = turn + np.arange(6) * np.pi / 3
    return np.column_stack([cx + r * np.cos(a), cy + 0.7 * r * np.sin(a)]).tolist()


def _generated(tmp_path: Path, radius: float, n: int = 40) -> swarmsim.Instance:
    """A 30 x 30 square with five tilted convex hexagons and ``n`` robots placed uniformly
    by the scenario generator (seeded), loaded from a TOML file as the CLI does."""
    holes = [
        _hexagon(7, 7, 3, 0.3),
        _hexagon(21, 8, 2.5, 1.1),
        _hexagon(15, 16, 3.5, 0.7),
        _hexagon(7, 23, 2.5, 0.1),
        _hexagon(23, 23, 3, 1.4),
    ]
    ring = [[0, 0], [30, 0], [30, 30], [0, 30]]
    text = (
        f'[scenario]\nname = "gen"\n\n[domain]\nouter = {ring}\nholes = {holes}\n\n'
        f'[robots]\ncount = {n}\nplacement = "uniform"\nseed = 3\nawake = [0]\n'
        f"radius = {radius}\n"
    )
    path = tmp_path / "gen.toml"
    path.write_text(text)
    return swarmsim.load_scenario(path).instance


@pytest.mark.parametrize("radius", [0.0, 0.4])
def test_queries_on_a_generated_scenario_are_the_dense_matrix(
    tmp_path: Path, radius: float
) -> None:
    from swarmsim.metrics import ContactMetric

    inst = _generated(tmp_path, radius)
    n = inst.n_robots
    D = swarmsim.distance_matrix(inst)
    assert np.isfinite(D).all() and (D[~np.eye(n, dtype=bool)] > 0).all()
    # A fresh metric asked pair by pair in a random order (each answer may leave rows and
    # visibility facts behind for the next): every entry is the dense one, bit for bit.
    m = ContactMetric(inst.domain, inst.radius, inst.positions)
    order = np.random.default_rng(1).permutation(n * n)
    got = np.empty(n * n)
    for s in range(0, n * n, 37):
        k = order[s : s + 37]
        got[k] = m.entries(k // n, k % n)[0]
    assert np.array_equal(got.reshape(n, n), D)
    for k in (0, n // 2, n - 1):
        assert np.array_equal(distance_row(inst, k), D[k])
        assert np.array_equal(distance_column(inst, k), D[:, k])
    out = tmp_path / "d.npy"
    write_distance_matrix(inst, out, block_rows=6)
    assert np.array_equal(np.load(out), D)
