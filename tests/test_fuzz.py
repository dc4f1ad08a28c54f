"""Fuzzing the command line's entry points: random bytes as a scenario, random TOML trees
over the scenario schema, random ``-O`` values and random ``.npz`` members.

For every input: the exit code is 0, 1 or 2; with 2, stderr is one line; never a
traceback; nothing is left behind in the output folder; an existing output file is
unchanged when the command fails.  Examples per test: 75 under the reference profile
(:func:`strategies.examples`), so 15 under ``fast`` (``make test``) and 375 under ``deep``
(``make test-deep``).
"""

from __future__ import annotations

import contextlib
import io
import math
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from strategies import examples

import swarmsim
from swarmsim.cli import main
from swarmsim.planners.registry import PLANNERS, planner_names
from swarmsim.scenario import loads_scenario
from swarmsim.scenario.toml_text import dumps
from swarmsim.simulation import simulate

FUZZ = settings(
    examples(75),
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

TINY = {
    "domain": {
        "outer": [[0, 0], [4, 0], [4, 3], [0, 3]],
        "holes": [[[1.5, 1], [2.5, 1], [2.5, 2]]],
    },
    "robots": {"positions": [[0.5, 0.5], [3.5, 2.5], [3.5, 0.5]], "radius": 0.1},
}
PRECIOUS = b"an output file that was here before\n"


@contextlib.contextmanager
def _folder() -> Iterator[Path]:
    # Hypothesis calls the test many times; a fresh folder each time, removed after.
    path = Path(tempfile.mkdtemp(prefix="swarmsim-fuzz-"))
    try:
        yield path
    finally:
        shutil.rmtree(path)


def _check(argv: list[str], out: Path, existing: Path, made: set[str]) -> int:
    """Run ``main(argv)`` and assert the module docstring's properties."""
    err, std = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(std):
        try:
            code = main(argv)
        except SystemExit as exc:  # main should return, but the property is the code
            code = exc.code if isinstance(exc.code, int) else 2
    text = err.getvalue()
    assert code in (0, 1, 2), (argv, code, text)
    assert "Traceback" not in text, text
    if code == 2:
        assert text.count("\n") == 1 and text.startswith("swarmsim: error: "), text
    left = {p.name for p in out.iterdir()}
    assert not {n for n in left if n.startswith(".")}, left  # no temporary file
    assert left <= {existing.name, *made}, left
    if code != 0:
        assert existing.read_bytes() == PRECIOUS
        assert left == {existing.name}
    return code


# -- random bytes ---------------------------------------------------------------------


@FUZZ
@given(st.one_of(st.binary(max_size=300), st.text(max_size=300).map(str.encode)))
def test_random_bytes_as_a_scenario(data: bytes) -> None:
    with _folder() as d:
        sc = d / "in.toml"
        sc.write_bytes(data)
        out = d / "out"
        out.mkdir()
        existing = out / "plan.json"
        existing.write_bytes(PRECIOUS)
        _check(["plan", str(sc), "--json", str(existing)], out, existing, set())


# -- random TOML trees over the schema ---------------------------------------------------

SCALARS = st.one_of(
    st.integers(-3, 40),
    st.floats(allow_nan=True, allow_infinity=True, width=32),
    st.booleans(),
    st.sampled_from(["", "none", "uniform", "grid", "clusters", "geodesic", "greedy", "x"]),
)
POINT = st.lists(st.floats(-1, 5, allow_nan=False), min_size=0, max_size=3)
VALUES = st.one_of(
    SCALARS,
    st.lists(SCALARS, max_size=4),
    st.lists(POINT, max_size=6),
    st.lists(st.lists(POINT, max_size=5), max_size=3),
)
KEYS = {
    "domain": ["outer", "holes", "wkt", "outre"],
    "robots": [
        *("positions", "awake", "radius", "speed", "count", "placement", "seed"),
        *("clusters", "spacing", "sight_range", "radus"),
    ],
    "planner": ["method", "metric", "spanner", "steiner", "seed", "time_limit", "eps", "grid"],
    "simulation": ["trigger", "ghost", "dt", "radius", "time_limit", "seed", "bogus"],
    "render": ["size", "fps", "speedup"],
    "scenario": ["name", "description"],
}


@st.composite
def scenario_trees(draw: st.DrawFn) -> dict[str, Any]:
    tree = {k: dict(v) for k, v in TINY.items()}
    for _ in range(draw(st.integers(1, 4))):
        table = draw(st.sampled_from(sorted(KEYS)))
        key = draw(st.sampled_from(KEYS[table]))
        action = draw(st.sampled_from(["set", "set", "delete"]))
        target = tree.setdefault(table, {})
        if action == "delete":
            target.pop(key, None)
        else:
            value = draw(VALUES)
            if key == "count" and isinstance(value, int):
                value = min(value, 30)  # a valid count small enough to stay fast
            target[key] = value
    return tree


@FUZZ
@given(scenario_trees())
def test_random_scenario_trees(tree: dict[str, Any]) -> None:
    try:
        text = dumps(tree)
    except swarmsim.ScenarioError:
        assume(False)  # a value TOML cannot hold (the writer refuses it)
    with _folder() as d:
        sc = d / "in.toml"
        sc.write_text(text)
        out = d / "out"
        out.mkdir()
        existing = out / "plan.json"
        existing.write_bytes(PRECIOUS)
        # The planner is greedy whatever the table says (a table's own planner could be
        # slow by design, e.g. best's 30 s); the table is still checked.
        argv = ["plan", str(sc), "--planner", "greedy", "--json", str(existing)]
        code = _check(argv, out, existing, {"plan.json"})
        if code == 0:
            assert existing.read_bytes() != PRECIOUS


# -- random -O values ----------------------------------------------------------------


def _too_slow(method: str, key: str, text: str) -> bool:
    """Valid values that make a planner slow by design (a long search, a fine grid)."""
    try:
        x = float(text)
    except ValueError:
        return False
    if not math.isfinite(x):
        return False
    return (method == "best" and key == "time_limit" and x > 1) or (
        method == "ptas" and ((key == "eps" and 0 < x < 0.05) or (key == "grid" and x > 20))
    )


OPTION_TEXT = st.one_of(
    st.text(max_size=12),
    st.sampled_from(["none", "null", "true", "false", "nan", "inf", "-1", "0", "1", "2.5"]),
    st.integers(-5, 30).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
)


@st.composite
def option_pairs(draw: st.DrawFn) -> tuple[str, str, str]:
    method = draw(st.sampled_from(planner_names()))
    known = sorted(PLANNERS[method].options)
    key = draw(
        st.one_of(st.sampled_from(known), st.text(min_size=1, max_size=8))
        if known
        else st.text(min_size=1, max_size=8)
    )
    return method, key, draw(OPTION_TEXT)


@FUZZ
@given(option_pairs())
def test_random_option_values(pair: tuple[str, str, str]) -> None:
    method, key, text = pair
    assume("=" not in key and key.strip() and "\n" not in key + text)
    assume(not _too_slow(method, key, text))
    with _folder() as d:
        sc = d / "in.toml"
        sc.write_text(dumps(TINY))
        out = d / "out"
        out.mkdir()
        existing = out / "plan.json"
        existing.write_bytes(PRECIOUS)
        argv = ["plan", str(sc), "--planner", method, "-O", f"{key}={text}"]
        if method == "best" and key != "time_limit":
            argv += ["-O", "time_limit=0.2"]
        _check([*argv, "--json", str(existing)], out, existing, {"plan.json"})


# -- random .npz members ---------------------------------------------------------------


@pytest.fixture(scope="module")
def recording_arrays(tmp_path_factory: pytest.TempPathFactory) -> dict[str, np.ndarray]:
    sc = loads_scenario(dumps(TINY))
    inst = sc.instance
    rec = simulate(inst, swarmsim.plan(inst, "greedy"), ghost=True, frame_rate=2.0)
    path = tmp_path_factory.mktemp("rec") / "good.npz"
    rec.save(path)
    with np.load(path) as npz:
        return {k: npz[k] for k in npz.files}


ARRAYS = st.one_of(
    st.tuples(
        st.sampled_from(["<f8", "<i8", "<U5", "|b1", "|i1", "<f4"]),
        st.lists(st.integers(0, 4), max_size=3),
    ),
    st.just(("drop", [])),
)


@settings(
    FUZZ, suppress_health_check=[*FUZZ.suppress_health_check, HealthCheck.function_scoped_fixture]
)
@given(
    st.sampled_from(
        [
            "times",
            "positions",
            "wake_time",
            "woken_by",
            "trigger",
            "stuck",
            "outer",
            "holes",
            "hole_sizes",
            "schedule",
            "settings",
            "stats",
            "format",
        ]
    ),
    ARRAYS,
    st.integers(0, 2**31),
)
def test_random_npz_members(
    recording_arrays: dict[str, np.ndarray], member: str, kind: tuple[str, list[int]], seed: int
) -> None:
    arrays = dict(recording_arrays)
    dtype, shape = kind
    if dtype == "drop":
        arrays.pop(member)
    else:
        rng = np.random.default_rng(seed)
        raw = rng.normal(0, 1e3, size=tuple(shape))
        arrays[member] = raw.astype(dtype) if dtype != "<U5" else raw.astype(str).astype(dtype)
    with _folder() as d:
        rec = d / "rec.npz"
        np.savez(rec, **arrays)
        out = d / "out"
        out.mkdir()
        existing = out / "v.gif"
        existing.write_bytes(PRECIOUS)
        argv = ["render", str(rec), "--out", str(existing), "--plot", str(out / "w.png")]
        argv += ["--fps", "2", "--size", "32x32", "--speedup", "1000"]
        _check(argv, out, existing, {"v.gif", "w.png"})


# -- a few through a subprocess, for the real stderr ----------------------------------


@pytest.mark.parametrize(
    "content",
    [b"\xff\xfe\x00garbage", b"[domain]\nouter = [[0,0],[1,0]]\n", b"[robots]\ncount = 1e400\n"],
)
def test_subprocess_stderr_is_one_line(content: bytes, tmp_path: Path) -> None:
    sc = tmp_path / "in.toml"
    sc.write_bytes(content)
    r = subprocess.run(
        [sys.executable, "-m", "swarmsim", "plan", str(sc), "--json", str(tmp_path / "p.json")],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.toml"]
