"""Scenario files: parsing, defaults, generators, error messages, round trip, saving."""

from __future__ import annotations

import math
import os
import re
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import shapely
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.distance import pdist
from strategies import examples

from swarmsim.errors import ScenarioError, UnreachableError
from swarmsim.geometry.domain import Domain
from swarmsim.instance import Instance
from swarmsim.scenario import (
    Scenario,
    load_scenario,
    loads_scenario,
    save_scenario,
    scenario_to_toml,
)
from swarmsim.scenario.toml_text import dumps

SCENARIOS = sorted((Path(__file__).resolve().parent.parent / "scenarios").glob("*.toml"))

MINIMAL = """\
[domain]
outer = [[0, 0], [40, 0], [40, 30], [0, 30]]
holes = [[[10, 10], [20, 10], [20, 12], [10, 12]]]

[robots]
positions = [[2, 2], [35, 25], [15, 20]]
awake = [0]
radius = 0.0
speed = 1.0
"""

# Two 10 x 10 rooms joined by a neck 1 wide: discs of radius 0.6 cannot pass it.
DUMBBELL_OUTER = (
    "[[0, 0], [10, 0], [10, 4.5], [14, 4.5], [14, 0], [24, 0], [24, 10], [14, 10], "
    "[14, 5.5], [10, 5.5], [10, 10], [0, 10]]"
)


def write(folder: Path, text: str, name: str = "case.toml") -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def load_text(folder: Path, text: str, name: str = "case.toml") -> Scenario:
    return load_scenario(write(folder, text, name))


def generator_toml(
    placement: str,
    *,
    count: int = 60,
    seed: int = 0,
    radius: float = 0.0,
    extra: str = "",
    positions: str | None = None,
) -> str:
    pos = f"positions = {positions}\n" if positions is not None else ""
    return f"""\
[domain]
outer = [[0, 0], [40, 0], [40, 30], [0, 30]]
holes = [[[10, 10], [20, 10], [20, 12], [10, 12]], [[25, 18], [32, 15], [30, 25]]]

[robots]
{pos}count = {count}
placement = "{placement}"
seed = {seed}
radius = {radius!r}
{extra}
"""


# -- the minimal form and defaults -----------------------------------------------------


def test_minimal_form_loads_with_exact_values(tmp_path: Path) -> None:
    path = write(tmp_path, MINIMAL, "office.toml")
    sc = load_scenario(path)
    inst = sc.instance
    assert inst.domain == Domain(
        [(0, 0), (40, 0), (40, 30), (0, 30)], [[(10, 10), (20, 10), (20, 12), (10, 12)]]
    )
    np.testing.assert_array_equal(inst.positions, [[2, 2], [35, 25], [15, 20]])
    assert inst.positions.dtype == np.float64
    assert inst.awake == (0,)
    assert inst.radius == 0.0
    assert inst.speed == 1.0
    assert sc.name == "office"
    assert sc.description == ""
    assert sc.path == str(path)
    assert dict(sc.planner) == {} and dict(sc.simulation) == {} and dict(sc.render) == {}


def test_defaults_are_applied(tmp_path: Path) -> None:
    text = """\
[domain]
outer = [[0, 0], [10, 0], [10, 10], [0, 10]]

[robots]
positions = [[1, 1], [9, 9]]
"""
    inst = load_text(tmp_path, text).instance
    assert inst.domain.holes == ()
    assert inst.awake == (0,)
    assert inst.radius == 0.0
    assert inst.speed == 1.0


def test_loads_scenario_without_path() -> None:
    sc = loads_scenario(MINIMAL)
    assert sc.path is None
    assert sc.name == "untitled"
    assert sc.instance.n_robots == 3


def test_scenario_table_and_settings_are_kept_read_only(tmp_path: Path) -> None:
    text = (
        MINIMAL
        + """
[scenario]
name = "my office"
description = "three robots"

[planner]
method = "cfa"
return_home = false
[planner.spanner]
kind = "theta6"

[simulation]
dt = 0.01

[render]
fps = 30
"""
    )
    sc = load_text(tmp_path, text)
    assert sc.name == "my office"
    assert sc.description == "three robots"
    assert sc.planner["method"] == "cfa"
    assert sc.planner["return_home"] is False
    assert sc.planner["spanner"]["kind"] == "theta6"
    assert sc.simulation == {"dt": 0.01}
    assert sc.render == {"fps": 30}
    with pytest.raises(TypeError):
        sc.planner["method"] = "greedy"  # type: ignore[index]
    with pytest.raises(TypeError):
        sc.planner["spanner"]["kind"] = "vrw"


def test_scenario_built_in_code_freezes_its_tables() -> None:
    settings_in: dict[str, Any] = {"method": "cfa", "opts": {"eps": 0.5}}
    sc = Scenario(loads_scenario(MINIMAL).instance, planner=settings_in)
    settings_in["method"] = "changed"
    settings_in["opts"]["eps"] = 9
    assert sc.planner == {"method": "cfa", "opts": {"eps": 0.5}}
    with pytest.raises(TypeError):
        sc.planner["x"] = 1  # type: ignore[index]


def test_wkt_domain_equals_the_outer_holes_form() -> None:
    text = """\
[domain]
wkt = "POLYGON ((0 0, 40 0, 40 30, 0 30, 0 0), (10 10, 20 10, 20 12, 10 12, 10 10))"

[robots]
positions = [[2, 2], [35, 25], [15, 20]]
"""
    assert loads_scenario(text).instance == loads_scenario(MINIMAL).instance


def test_awake_may_be_a_single_index() -> None:
    text = MINIMAL.replace("awake = [0]", "awake = 2")
    assert loads_scenario(text).instance.awake == (2,)


def test_k_awake_robots() -> None:
    text = MINIMAL.replace("awake = [0]", "awake = [2, 0]")
    assert loads_scenario(text).instance.awake == (2, 0)


# -- round trip -------------------------------------------------------------------------


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_shipped_scenario_round_trips(path: Path) -> None:
    sc = load_scenario(path)
    back = loads_scenario(scenario_to_toml(sc))
    assert back.instance == sc.instance
    assert back.name == sc.name
    assert back.description == sc.description
    assert back.planner == sc.planner
    assert back.simulation == sc.simulation
    assert back.render == sc.render


@pytest.mark.parametrize("placement", ["uniform", "grid", "clusters"])
@pytest.mark.parametrize("radius", [0.0, 0.3])
def test_generated_scenario_round_trips_to_explicit_positions(
    placement: str, radius: float
) -> None:
    sc = loads_scenario(generator_toml(placement, radius=radius, seed=7))
    text = scenario_to_toml(sc)
    data = tomllib.loads(text)
    assert "count" not in data["robots"]
    assert len(data["robots"]["positions"]) == sc.instance.n_robots
    assert loads_scenario(text).instance == sc.instance


def test_round_trip_is_bit_exact_for_awkward_floats() -> None:
    text = """\
[domain]
outer = [[0.1, 0.2], [10.000000000000002, 0.2], [10.3, 9.7], [1e-3, 9.9]]

[robots]
positions = [[0.30000000000000004, 1.4142135623730951], [3.3333333333333335, 5e-1]]
awake = [1]
radius = 0.1
speed = 2.718281828459045
"""
    sc = loads_scenario(text)
    assert loads_scenario(scenario_to_toml(sc)).instance == sc.instance


def test_settings_round_trip_with_nested_tables_and_odd_values() -> None:
    sc = Scenario(
        loads_scenario(MINIMAL).instance,
        name='quote " and \\ backslash',
        description="line one\nline two\ttab \x7f del é ü 漢",
        planner={
            "method": "ptas",
            "eps": 0.1,
            "big": 1e300,
            "limit": math.inf,
            "weights": [1, 2.5, -3],
            "steps": [{"a": 1}, {"b": "x"}],
            "odd key": True,
            "deep": {"deeper": {"deepest": [0.1, 0.2]}, "flag": False},
            "empty": {},
        },
        simulation={"ghost": True},
    )
    back = loads_scenario(scenario_to_toml(sc))
    assert back.name == sc.name
    assert back.description == sc.description
    assert back.planner == sc.planner
    assert back.simulation == sc.simulation
    assert back.render == {}


def test_round_trip_keeps_pinch_points_between_touching_holes() -> None:
    # Hole 1's vertex (5, 4) lies on hole 0's edge; Domain inserts it into hole 0.
    dom = Domain(
        [(0, 0), (10, 0), (10, 10), (0, 10)],
        [[(2, 4), (2, 2), (8, 2), (8, 4)], [(5, 4), (6, 6), (4, 6)]],
    )
    assert [5.0, 4.0] in dom.holes[0].tolist()
    inst = Instance(dom, [(1, 1), (9, 9)])
    assert loads_scenario(scenario_to_toml(Scenario(inst))).instance == inst


def test_to_toml_omits_empty_settings_tables() -> None:
    data = tomllib.loads(scenario_to_toml(loads_scenario(MINIMAL)))
    assert set(data) == {"scenario", "domain", "robots"}
    assert data["robots"]["awake"] == [0]


def test_to_toml_rejects_values_toml_cannot_hold() -> None:
    sc = Scenario(loads_scenario(MINIMAL).instance, planner={"x": None})
    with pytest.raises(ScenarioError, match=r"planner\.x"):
        scenario_to_toml(sc)


def test_dumps_reads_back_equal_with_root_keys_and_deep_tables() -> None:
    data = {
        "top": 1,
        "text": 'cr\r lf\n quote " nul \x00',
        "a": {"x": -0.0, "y": [1e-310, math.inf, -math.inf], "b": {"c": {"d": "deep"}}},
        "only": {"sub": {"k": True}},
        "empty": {},
        "odd key": {"inline": [{"p": 1}, {"q": [2, 3]}]},
    }
    text = dumps(data)
    assert tomllib.loads(text) == data
    assert math.copysign(1.0, tomllib.loads(text)["a"]["x"]) == -1.0


def test_dumps_refuses_none_naming_the_field() -> None:
    with pytest.raises(ScenarioError, match=r"^a\.b\[1\]: cannot write a value of type NoneType"):
        dumps({"a": {"b": [1, None]}})


finite = st.floats(min_value=0.0, max_value=10.0, allow_nan=False, allow_infinity=False)


@examples(40)
@given(
    pts=st.lists(st.tuples(finite, finite), min_size=1, max_size=8),
    speed=st.floats(min_value=1e-6, max_value=1e6),
    note=st.text(max_size=20),
)
def test_round_trip_property(pts: list[tuple[float, float]], speed: float, note: str) -> None:
    dom = Domain([(0, 0), (10, 0), (10, 10), (0, 10)])
    inst = Instance(dom, pts, speed=speed)
    sc = Scenario(inst, description=note, render={"note": note})
    back = loads_scenario(scenario_to_toml(sc))
    assert back.instance == inst
    assert back.description == note
    assert back.render == {"note": note}


# -- generators -------------------------------------------------------------------------

PLACEMENTS = ["uniform", "grid", "clusters"]


@pytest.mark.parametrize("placement", PLACEMENTS)
def test_generator_is_deterministic_per_seed(placement: str) -> None:
    a = loads_scenario(generator_toml(placement, seed=3)).instance.positions
    b = loads_scenario(generator_toml(placement, seed=3)).instance.positions
    c = loads_scenario(generator_toml(placement, seed=4)).instance.positions
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize("placement", PLACEMENTS)
@pytest.mark.parametrize("radius", [0.0, 0.5])
@pytest.mark.parametrize("count", [1, 60, 300])
def test_generated_robots_are_valid_and_spaced(placement: str, radius: float, count: int) -> None:
    inst = loads_scenario(generator_toml(placement, count=count, radius=radius)).instance
    pos = inst.positions
    assert pos.shape == (count, 2)
    fs = inst.free_space
    comp = fs.components_of(pos)
    assert (comp >= 0).all()
    assert len(set(comp.tolist())) == 1
    if radius:
        wall = shapely.distance(inst.domain.polygon.boundary, shapely.points(pos))
        assert wall.min() >= radius
    spacing = max(2 * radius, inst.domain.diagonal / 1000)
    if count > 1:
        assert pdist(pos).min() >= spacing


@pytest.mark.parametrize("placement", PLACEMENTS)
def test_explicit_spacing_is_honoured(placement: str) -> None:
    text = generator_toml(placement, count=80, radius=0.2, extra="spacing = 1.5")
    pos = loads_scenario(text).instance.positions
    assert len(pos) == 80
    assert pdist(pos).min() >= 1.5


@pytest.mark.parametrize("placement", PLACEMENTS)
def test_generated_robots_follow_explicit_ones(placement: str) -> None:
    text = generator_toml(
        placement,
        count=50,
        radius=0.4,
        positions="[[2, 2], [38, 28]]",
        extra="spacing = 1.0",
    )
    inst = loads_scenario(text).instance
    assert inst.n_robots == 52
    np.testing.assert_array_equal(inst.positions[:2], [[2, 2], [38, 28]])
    assert pdist(inst.positions).min() >= 1.0


def test_grid_placement_is_a_lattice() -> None:
    pos = loads_scenario(generator_toml("grid", count=40)).instance.positions
    # All x (and y) offsets between robots are multiples of one common step.
    xs = np.unique(np.round(pos[:, 0], 9))
    steps = np.diff(xs)
    step = steps.min()
    assert np.allclose(steps / step, np.round(steps / step), atol=1e-6)


def test_clusters_are_tighter_than_uniform() -> None:
    extra = "clusters = 2"
    clustered = loads_scenario(generator_toml("clusters", count=200, extra=extra)).instance
    uniform = loads_scenario(generator_toml("uniform", count=200)).instance
    assert np.median(pdist(clustered.positions)) < np.median(pdist(uniform.positions))


def dumbbell(robots: str, extra: str = "") -> str:
    return f"""\
[domain]
outer = {DUMBBELL_OUTER}

[robots]
{robots}
radius = 0.6
{extra}
"""


def test_generated_robots_stay_in_the_awake_robots_component() -> None:
    # F splits into two rooms; the awake robot is in the left one.
    text = dumbbell('positions = [[5, 5]]\ncount = 30\nplacement = "uniform"')
    inst = loads_scenario(text).instance
    assert isinstance(inst.free_space.polygon, shapely.MultiPolygon)
    assert (inst.positions[:, 0] < 10).all()


def test_generated_robots_use_the_largest_component_without_explicit_ones() -> None:
    # Make the right room larger than the left one.
    outer = DUMBBELL_OUTER.replace("[24, 0], [24, 10]", "[30, 0], [30, 10]")
    text = dumbbell('count = 30\nplacement = "uniform"').replace(DUMBBELL_OUTER, outer)
    inst = loads_scenario(text).instance
    assert (inst.positions[:, 0] > 14).all()


def test_open_field_has_its_generated_swarm() -> None:
    sc = load_scenario(Path(__file__).resolve().parent.parent / "scenarios" / "open_field.toml")
    assert sc.instance.n_robots == 200
    assert pdist(sc.instance.positions).min() >= sc.instance.domain.diagonal / 1000


# -- errors -----------------------------------------------------------------------------


def fails(tmp_path: Path, text: str, name: str = "bad.toml") -> ScenarioError:
    path = write(tmp_path, text, name)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    err = info.value
    assert err.path == str(path)
    assert str(err).startswith(f"{path}: ")
    return err


def check(err: ScenarioError, field: str, pattern: str) -> None:
    assert err.field == field, str(err)
    assert str(err).startswith(f"{err.path}: {field}: "), str(err)
    assert re.search(pattern, err.what), str(err)


def test_misspelt_key_suggests_the_right_one(tmp_path: Path) -> None:
    err = fails(tmp_path, MINIMAL.replace("radius =", "radus ="), "office.toml")
    assert (
        str(err) == f"{tmp_path / 'office.toml'}: robots.radus: unknown key; did you mean 'radius'?"
    )


SQUARE = "[domain]\nouter = [[0, 0], [10, 0], [10, 10], [0, 10]]\n"


BAD_CASES: list[tuple[str, str, str, str]] = [
    # (id, TOML text, field, regex on the message)
    ("domain key", MINIMAL.replace("holes =", "hole ="), "domain.hole", "did you mean 'holes'"),
    (
        "scenario key",
        MINIMAL + '[scenario]\nnmae = "x"\n',
        "scenario.nmae",
        "did you mean 'name'",
    ),
    ("no suggestion", MINIMAL.replace("speed =", "zzz ="), "robots.zzz", "valid keys are"),
    ("unknown table", MINIMAL + "[planer]\nmethod = 'cfa'\n", "planer", "did you mean 'planner'"),
    (
        "robot key at top level",
        "radius = 1.0\n" + MINIMAL,
        "radius",
        "did you mean 'robots.radius'",
    ),
    ("settings not a table", "planner = 3\n" + MINIMAL, "planner", "expected a table"),
    (
        "radius string",
        MINIMAL.replace("radius = 0.0", 'radius = "abc"'),
        "robots.radius",
        "expected a number, got 'abc'",
    ),
    (
        "radius bool",
        MINIMAL.replace("radius = 0.0", "radius = true"),
        "robots.radius",
        "expected a number, got true",
    ),
    (
        "speed bool",
        MINIMAL.replace("speed = 1.0", "speed = false"),
        "robots.speed",
        "expected a number, got false",
    ),
    ("radius nan", MINIMAL.replace("radius = 0.0", "radius = nan"), "robots.radius", "finite"),
    ("speed inf", MINIMAL.replace("speed = 1.0", "speed = inf"), "robots.speed", "finite"),
    (
        "position nan",
        MINIMAL.replace("[15, 20]]", "[nan, 20]]"),
        "robots.positions[2]",
        "finite",
    ),
    (
        "position short",
        MINIMAL.replace("[35, 25]", "[35]"),
        "robots.positions[1]",
        r"expected \[x, y\]",
    ),
    (
        "position string",
        MINIMAL.replace("[35, 25]", '["35", 25]'),
        "robots.positions[1]",
        r"expected \[x, y\]",
    ),
    (
        "position bool",
        MINIMAL.replace("[35, 25]", "[true, 25]"),
        "robots.positions[1]",
        r"expected \[x, y\]",
    ),
    (
        "positions not a list",
        MINIMAL.replace("positions = [[2, 2], [35, 25], [15, 20]]", "positions = 5"),
        "robots.positions",
        "expected a list",
    ),
    ("outer inf", MINIMAL.replace("[40, 0]", "[inf, 0]"), "domain.outer[1]", "finite"),
    (
        "hole vertex wrong",
        MINIMAL.replace("[20, 12], [10, 12]]]", "[20, 12], [10]]]"),
        "domain.holes[0][3]",
        r"expected \[x, y\]",
    ),
    ("holes not a list", MINIMAL.replace("holes = [[", "holes = 3 #"), "domain.holes", "rings"),
    (
        "outer too few",
        MINIMAL.replace("[[0, 0], [40, 0], [40, 30], [0, 30]]", "[[0, 0], [40, 0]]"),
        "domain.outer",
        "at least 3",
    ),
    (
        "hole crosses outer",
        MINIMAL.replace(
            "holes = [[[10, 10], [20, 10], [20, 12], [10, 12]]]",
            "holes = [[[10, 10], [20, 10], [20, 12], [10, 12]], [[30, 5], [50, 5], [50, 8]]]",
        ),
        "domain.holes[1]",
        "hole 1 crosses the outer ring",
    ),
    (
        "hole touches outer",
        MINIMAL.replace(
            "[[10, 10], [20, 10], [20, 12], [10, 12]]", "[[0, 10], [20, 10], [20, 12]]"
        ),
        "domain.holes[0]",
        "touches the outer ring",
    ),
    (
        "holes overlap",
        MINIMAL.replace(
            "holes = [[[10, 10], [20, 10], [20, 12], [10, 12]]]",
            "holes = [[[10, 10], [20, 10], [20, 12], [10, 12]], [[15, 11], [25, 11], [25, 14]]]",
        ),
        "domain.holes[0]",
        "holes 0 and 1 overlap",
    ),
    (
        "self-intersecting outer",
        MINIMAL.replace(
            "[[0, 0], [40, 0], [40, 30], [0, 30]]", "[[0, 0], [40, 30], [40, 0], [0, 30]]"
        ),
        "domain.outer",
        "self-intersecting",
    ),
    (
        "wkt and outer",
        MINIMAL.replace("[domain]", '[domain]\nwkt = "POLYGON ((0 0, 1 0, 1 1))"'),
        "domain.outer",
        "either wkt or outer",
    ),
    (
        "wkt garbage",
        '[domain]\nwkt = "POLYGON ((0 0, 1"\n[robots]\npositions = [[0, 0]]\n',
        "domain.wkt",
        "WKT",
    ),
    (
        "wkt multipolygon",
        '[domain]\nwkt = "MULTIPOLYGON (((0 0, 1 0, 1 1, 0 0)))"\n[robots]\npositions = [[0, 0]]\n',
        "domain.wkt",
        "Polygon",
    ),
    (
        "wkt not a string",
        "[domain]\nwkt = 3\n[robots]\npositions = [[0, 0]]\n",
        "domain.wkt",
        "expected a string",
    ),
    ("no outer", "[domain]\n[robots]\npositions = [[0, 0]]\n", "domain.outer", "missing"),
    ("no domain", "[robots]\npositions = [[0, 0]]\n", "domain", r"missing table \[domain\]"),
    ("no robots table", SQUARE, "robots", r"missing table \[robots\]"),
    ("no robots", SQUARE + "[robots]\nradius = 0.1\n", "robots", "no robots"),
    (
        "robot in hole",
        MINIMAL.replace("[15, 20]]", "[15, 11]]"),
        "robots.positions[2]",
        "robot 2 .* inside hole 0",
    ),
    (
        "robot outside",
        MINIMAL.replace("[35, 25]", "[45, 25]"),
        "robots.positions[1]",
        "outside the domain",
    ),
    (
        "robot too close to a wall",
        MINIMAL.replace("radius = 0.0", "radius = 0.5").replace("[35, 25]", "[35, 29.8]"),
        "robots.positions[1]",
        "from a wall, closer than its radius",
    ),
    (
        "discs overlap",
        MINIMAL.replace("radius = 0.0", "radius = 0.5").replace("[15, 20]", "[2.5, 2.5]"),
        "robots.positions[2]",
        "robots 0 and 2 overlap",
    ),
    ("awake range", MINIMAL.replace("awake = [0]", "awake = [3]"), "robots.awake", "out of range"),
    ("awake negative", MINIMAL.replace("awake = [0]", "awake = [-1]"), "robots.awake", "range"),
    ("awake repeat", MINIMAL.replace("awake = [0]", "awake = [1, 1]"), "robots.awake", "repeated"),
    ("awake empty", MINIMAL.replace("awake = [0]", "awake = []"), "robots.awake", "at least one"),
    (
        "awake float",
        MINIMAL.replace("awake = [0]", "awake = [0, 1.5]"),
        "robots.awake[1]",
        "expected an integer, got 1.5",
    ),
    ("awake string", MINIMAL.replace("awake = [0]", 'awake = "0"'), "robots.awake", "indices"),
    ("negative radius", MINIMAL.replace("radius = 0.0", "radius = -1"), "robots.radius", ">= 0"),
    ("zero speed", MINIMAL.replace("speed = 1.0", "speed = 0"), "robots.speed", "> 0"),
    ("negative speed", MINIMAL.replace("speed = 1.0", "speed = -2.5"), "robots.speed", "> 0"),
    ("count zero", SQUARE + "[robots]\ncount = 0\n", "robots.count", ">= 1"),
    ("count float", SQUARE + "[robots]\ncount = 2.5\n", "robots.count", "integer"),
    ("count bool", SQUARE + "[robots]\ncount = true\n", "robots.count", "integer"),
    (
        "placement misspelt",
        SQUARE + '[robots]\ncount = 3\nplacement = "unifrom"\n',
        "robots.placement",
        "did you mean 'uniform'",
    ),
    ("seed negative", SQUARE + "[robots]\ncount = 3\nseed = -1\n", "robots.seed", ">= 0"),
    ("seed float", SQUARE + "[robots]\ncount = 3\nseed = 1.0\n", "robots.seed", "integer"),
    (
        "clusters without clusters placement",
        SQUARE + "[robots]\ncount = 3\nclusters = 2\n",
        "robots.clusters",
        "only used with placement = 'clusters'",
    ),
    (
        "clusters zero",
        SQUARE + '[robots]\ncount = 3\nplacement = "clusters"\nclusters = 0\n',
        "robots.clusters",
        ">= 1",
    ),
    (
        "generator key without count",
        MINIMAL.replace("awake = [0]", "awake = [0]\nseed = 3"),
        "robots.seed",
        "only used with robots.count",
    ),
    (
        "spacing below 2r",
        SQUARE + "[robots]\ncount = 3\nradius = 0.5\nspacing = 0.5\n",
        "robots.spacing",
        "2 \\* radius",
    ),
    (
        "radius too big for generator",
        SQUARE + "[robots]\ncount = 3\nradius = 6\n",
        "robots.radius",
        "no free space",
    ),
    ("name not a string", MINIMAL + "[scenario]\nname = 3\n", "scenario.name", "expected a string"),
    ("name empty", MINIMAL + '[scenario]\nname = ""\n', "scenario.name", "empty"),
]


@pytest.mark.parametrize(
    ("text", "field", "pattern"),
    [case[1:] for case in BAD_CASES],
    ids=[case[0] for case in BAD_CASES],
)
def test_bad_input_names_file_and_field(
    tmp_path: Path, text: str, field: str, pattern: str
) -> None:
    check(fails(tmp_path, text), field, pattern)


def test_unreachable_robot_is_a_scenario_error(tmp_path: Path) -> None:
    # The neck is 1 wide and the discs need 1.2: the right room is cut off.
    err = fails(tmp_path, dumbbell("positions = [[5, 5], [3, 3], [19, 5]]"))
    check(err, "robots.positions[2]", "robot 2 cannot be reached")
    assert isinstance(err.__cause__, UnreachableError)
    assert err.__cause__.robots == (2,)


def test_several_unreachable_robots_are_named(tmp_path: Path) -> None:
    err = fails(tmp_path, dumbbell("positions = [[5, 5], [19, 5], [19, 8]]"))
    check(err, "robots.positions", "robots 1, 2 cannot be reached")


def test_explicit_robot_error_wins_over_generator(tmp_path: Path) -> None:
    text = generator_toml("uniform", positions="[[15, 11]]")  # inside the first hole
    check(fails(tmp_path, text), "robots.positions[0]", "inside hole 0")


@pytest.mark.parametrize("placement", PLACEMENTS)
def test_count_too_large_says_how_many_fit(tmp_path: Path, placement: str) -> None:
    # Centres live in an 8 x 8 square and must be 2 apart: at most 25 fit.
    text = SQUARE + f'[robots]\ncount = 100\nplacement = "{placement}"\nradius = 1.0\n'
    # Refused either at once by the area bound (uniform, clusters: random packing jams) or
    # after placing as many as fit (grid); either way the count it names is at most 25.
    err = fails(tmp_path, text)
    check(err, "robots.count", r"100 robots .* (only \d+ fit|at most about \d+)")
    m = re.search(r"only (\d+) fit|at most about (\d+)", err.what)
    assert m is not None
    if m.group(1) is not None:
        assert 1 <= int(m.group(1)) <= 25
    else:
        # Discs of radius 1 about the centres lie in the 8 x 8 square grown by 1, of area
        # 64 + 32 + pi; random sequential packing fills at most 0.5472 of it.
        density = 1.0 if placement == "grid" else 0.5472
        assert int(m.group(2)) == math.floor((96 + math.pi) * density / math.pi)


def test_missing_file_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "nowhere.toml"
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value) == f"{path}: no such file"
    assert info.value.path == str(path)


def test_folder_is_not_a_scenario(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="is a folder"):
        load_scenario(tmp_path)


def test_non_utf8_file(tmp_path: Path) -> None:
    path = tmp_path / "latin.toml"
    path.write_bytes(MINIMAL.encode() + b"# caf\xe9\n")
    with pytest.raises(ScenarioError, match="UTF-8"):
        load_scenario(path)


def test_toml_syntax_error_has_line_and_column(tmp_path: Path) -> None:
    err = fails(tmp_path, MINIMAL.replace("speed = 1.0", "speed 1.0"))
    assert "invalid TOML" in err.what
    assert re.search(r"line 9, column \d+", err.what), str(err)


def test_loads_scenario_errors_use_the_given_path() -> None:
    with pytest.raises(ScenarioError) as info:
        loads_scenario(MINIMAL.replace("radius =", "radus ="), path="inline.toml")
    assert str(info.value).startswith("inline.toml: robots.radus: ")
    with pytest.raises(ScenarioError) as info:
        loads_scenario(MINIMAL.replace("radius =", "radus ="))
    assert str(info.value).startswith("robots.radus: ")


# -- saving -----------------------------------------------------------------------------


def test_save_scenario_writes_atomically(tmp_path: Path) -> None:
    sc = loads_scenario(generator_toml("clusters", radius=0.2))
    target = tmp_path / "saved.toml"
    target.write_text("old contents")
    save_scenario(sc, target)
    assert os.listdir(tmp_path) == ["saved.toml"]
    back = load_scenario(target)
    assert back.instance == sc.instance
    assert back.name == sc.name


def test_save_scenario_into_missing_folder_creates_nothing(tmp_path: Path) -> None:
    sc = loads_scenario(MINIMAL)
    target = tmp_path / "missing" / "x.toml"
    with pytest.raises(ScenarioError) as info:
        save_scenario(sc, target)
    assert str(info.value).startswith(f"{target}: ")
    assert "does not exist" in str(info.value)
    assert os.listdir(tmp_path) == []


def test_save_scenario_with_unwritable_value_leaves_nothing(tmp_path: Path) -> None:
    sc = Scenario(loads_scenario(MINIMAL).instance, render={"bad": None})
    with pytest.raises(ScenarioError):
        save_scenario(sc, tmp_path / "x.toml")
    assert os.listdir(tmp_path) == []


def test_save_scenario_keeps_the_mode_of_the_file_it_replaces(tmp_path: Path) -> None:
    sc = loads_scenario(MINIMAL)
    target = tmp_path / "kept.toml"
    target.write_text("old contents")
    target.chmod(0o600)
    save_scenario(sc, target)
    assert os.stat(target).st_mode & 0o777 == 0o600
    assert load_scenario(target).instance == sc.instance
    fresh = tmp_path / "fresh.toml"
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    save_scenario(sc, fresh)
    assert os.stat(fresh).st_mode & 0o777 == os.stat(plain).st_mode & 0o777
    assert fresh.read_bytes() == scenario_to_toml(sc).encode("utf-8")


def test_save_scenario_onto_a_folder_fails_cleanly(tmp_path: Path) -> None:
    sc = loads_scenario(MINIMAL)
    target = tmp_path / "folder.toml"
    target.mkdir()
    with pytest.raises(ScenarioError) as info:
        save_scenario(sc, target)
    assert str(info.value).startswith(f"{target}: cannot write the file: ")
    assert os.listdir(tmp_path) == ["folder.toml"]
    assert os.listdir(target) == []


def test_save_scenario_with_no_room_for_a_temporary_name(tmp_path: Path) -> None:
    # The name fits the file system, the temporary name beside it does not.
    target = tmp_path / ("s" * 240 + ".toml")
    with pytest.raises(ScenarioError) as info:
        save_scenario(loads_scenario(MINIMAL), target)
    assert str(info.value) == f"{target}: cannot write the file: File name too long"
    assert os.listdir(tmp_path) == []


# -- shipped scenarios ------------------------------------------------------------------


def test_scenarios_are_shipped() -> None:
    names = {p.name for p in SCENARIOS}
    assert {"office.toml", "corridor.toml", "open_field.toml"} <= names


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_shipped_scenario_loads(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    assert text.startswith("#"), "every shipped scenario opens with a comment saying what it shows"
    sc = load_scenario(path)
    assert sc.name
    assert sc.description
    assert sc.instance.n_robots >= 2
