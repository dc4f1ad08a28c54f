"""Study files: validation with field names, grid expansion, run keys; the domain generator."""

from __future__ import annotations

import itertools
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely

from swarmsim import Domain
from swarmsim.errors import StudyError
from swarmsim.study import loads_study
from swarmsim.study.domains import convex_ring, random_holes
from swarmsim.study.spec import _digest, canonical_json

ROOT = Path(__file__).parent.parent
SCENARIOS = ROOT / "scenarios"

BASE = f"""
[study]
name = "t"
seeds = 2
time_limit = 30.0

[[study.scenarios]]
file = "{SCENARIOS / "office.toml"}"

[[study.scenarios]]
kind = "random_holes"
holes = [3, 6]
count = [5, 8]

[study.planners.greedy]
[study.planners.cfa]
spanner = ["vrw", "theta6"]
return_home = false
"""


def study(text: str = BASE, path: str | None = "study.toml"):
    return loads_study(text, path=path)


def test_grid_is_the_cartesian_product() -> None:
    st = study()
    runs = list(st.runs())
    # (1 file + 2 x 2 generated) scenarios x 2 seeds x (greedy + 2 cfa variants)
    assert len(st) == len(runs) == 5 * 2 * 3
    got = {
        (
            r.scenario,
            dict(r.block).get("holes"),
            dict(r.block).get("count"),
            r.seed,
            r.planner,
            dict(r.options).get("spanner"),
        )
        for r in runs
    }
    want = set()
    blocks = [("office.toml", None, None)] + [
        ("random_holes", h, c) for h, c in itertools.product([3, 6], [5, 8])
    ]
    planners = [("greedy", None), ("cfa", "vrw"), ("cfa", "theta6")]
    for (name, h, c), seed, (p, sp) in itertools.product(blocks, [0, 1], planners):
        want.add((name, h, c, seed, p, sp))
    got = {(Path(s).name if s.endswith(".toml") else s, *rest) for s, *rest in got}
    assert got == want
    assert [r.index for r in runs] == list(range(len(runs)))
    assert all(dict(r.options).get("return_home") is False for r in runs if r.planner == "cfa")
    assert all(r.time_limit == 30.0 for r in runs)


def test_keys_are_hashes_of_the_parameters() -> None:
    runs = list(study().runs())
    assert len({r.key for r in runs}) == len(runs)
    r = runs[7]
    text = canonical_json(
        [
            1,
            r.scenario,
            r.source,
            dict(r.block),
            r.seed,
            r.metric,
            r.planner,
            dict(r.options),
            None if r.simulate is None else dict(r.simulate),
        ]
    )
    assert r.key == _digest(text)[:16]
    # The same study gives the same keys (no dependence on time, order of dict building...).
    assert [x.key for x in study().runs()] == [x.key for x in runs]


def test_a_changed_study_changes_exactly_the_changed_runs() -> None:
    before = {r.key for r in study().runs()}
    after = list(study(BASE.replace('spanner = ["vrw", "theta6"]', 'spanner = ["vrw"]')).runs())
    assert {r.key for r in after} < before  # theta6 runs dropped, every other key kept
    assert len(before) - len(after) == 10
    more = list(study(BASE.replace("count = [5, 8]", "count = [5, 9]")).runs())
    changed = {r.key for r in more} - before
    assert len(changed) == 2 * 2 * 3  # the count = 9 runs, and only those
    assert all(dict(r.block)["count"] == 9 for r in more if r.key in changed)


def test_file_content_is_part_of_the_key(tmp_path: Path) -> None:
    sc = tmp_path / "a.toml"
    sc.write_text((SCENARIOS / "office.toml").read_text())
    text = BASE.replace(str(SCENARIOS / "office.toml"), "a.toml")
    keys = {r.key for r in study(text, str(tmp_path / "s.toml")).runs()}
    sc.write_text(sc.read_text().replace("speed = 1.0", "speed = 2.0"))
    keys2 = {r.key for r in study(text, str(tmp_path / "s.toml")).runs()}
    assert len(keys - keys2) == 2 * 3  # the file's runs, nothing else
    # Files are found relative to the study file's folder.
    assert all(
        r.scenario == "a.toml"
        for r in study(text, str(tmp_path / "s.toml")).runs()
        if r.kind is None
    )


def test_globs_expand_to_one_source_per_file() -> None:
    text = BASE.replace(str(SCENARIOS / "office.toml"), str(SCENARIOS / "co*.toml"))
    labels = {r.scenario for r in study(text).runs() if r.kind is None}
    assert {Path(x).name for x in labels} == {
        "comb.toml",
        "contest2017-11.toml",
        "contest2017-3.toml",
        "corridor.toml",
    }


def test_seeds_count_or_list_and_simulate_axes() -> None:
    text = BASE.replace("seeds = 2", "seeds = [4, 9, 11]") + (
        '\n[study.simulate]\ntrigger = ["contact", "sight"]\nmode = "ghost"\nnoise = [0.0, 0.1]\n'
    )
    runs = list(study(text).runs())
    assert {r.seed for r in runs} == {4, 9, 11}
    assert len(runs) == 5 * 3 * 3 * 2 * 2
    sims = {r.simulate for r in runs}
    assert sims == {
        (("mode", "ghost"), ("noise", n), ("trigger", t))
        for n in (0.0, 0.1)
        for t in ("contact", "sight")
    }
    cols = runs[0].columns()
    assert cols["trigger"] in ("contact", "sight") and cols["mode"] == "ghost"
    assert "simulate.noise" in cols


def test_columns_name_every_grid_parameter() -> None:
    r = next(r for r in study().runs() if r.kind and r.planner == "cfa")
    cols = r.columns()
    assert {
        "key",
        "scenario",
        "seed",
        "metric",
        "planner",
        "options",
        "holes",
        "count",
        "cfa.spanner",
        "cfa.return_home",
    } <= set(cols)
    assert cols["options"] == canonical_json(dict(r.options))


@pytest.mark.parametrize(
    ("edit", "field", "words"),
    [
        (("seeds = 2", "sedes = 2"), "study.sedes", "did you mean 'seeds'"),
        (("spanner = [", "spaner = ["), "study.planners.cfa.spaner", "did you mean 'spanner'"),
        (
            ("[study.planners.greedy]", "[study.planners.gredy]"),
            "study.planners.gredy",
            "did you mean 'greedy'",
        ),
        (("count = [5, 8]", "count = [5, 0]"), "study.scenarios[1].count[1]", "must be >= 1"),
        (("count = [5, 8]", "cont = [5, 8]"), "study.scenarios[1].cont", "did you mean 'count'"),
        (("holes = [3, 6]", "holes = []"), "study.scenarios[1].holes", "empty list"),
        (
            ('kind = "random_holes"', 'kind = "random_hole"'),
            "study.scenarios[1].kind",
            "did you mean 'random_holes'",
        ),
        (("time_limit = 30.0", "time_limit = -1"), "study.time_limit", "must be > 0"),
        (("seeds = 2", "seeds = [1, 1]"), "study.seeds", "repeated"),
        (
            ("seeds = 2", 'seeds = 2\nmetric = "visibilty"'),
            "study.metric",
            "did you mean 'visibility'",
        ),
        (
            ("[study.planners.greedy]", "[study.planners.greedy]\n[study.faults]\nmtbf = 1"),
            "study.faults",
            "not available",
        ),
        (
            (
                "[study.planners.greedy]",
                "[study.planners.greedy]\n[study.simulate]\ndt = [0.1, -1]",
            ),
            "study.simulate.dt[1]",
            "must be a finite number > 0",
        ),
        (
            ("[study.planners.greedy]", "[study.planners.greedy]\n[study.simulate]\ntriger = 'x'"),
            "study.simulate.triger",
            "did you mean 'trigger'",
        ),
        (('[study]\nname = "t"', 'seeds = 2\n[study]\nname = "t"'), "seeds", "'study.seeds'"),
        (("[study]", "[stduy]"), "stduy", "did you mean 'study'"),
    ],
)
def test_bad_study_is_one_line_naming_the_field(
    edit: tuple[str, str], field: str, words: str
) -> None:
    with pytest.raises(StudyError) as err:
        study(BASE.replace(*edit))
    msg = str(err.value)
    assert "\n" not in msg
    assert msg.startswith(f"study.toml: {field}: "), msg
    assert words in msg


def test_holes_on_a_file_needs_a_generator() -> None:
    text = BASE.replace(
        f'file = "{SCENARIOS / "office.toml"}"',
        f'file = "{SCENARIOS / "office.toml"}"\nholes = [2]',
    )
    with pytest.raises(StudyError, match=r"study.scenarios\[0\].holes: needs a domain generator"):
        study(text)


def test_missing_file_and_repeated_runs() -> None:
    with pytest.raises(StudyError, match=r"study.scenarios\[0\].file: no file matches"):
        study(BASE.replace(str(SCENARIOS / "office.toml"), "nowhere/*.toml"))
    twice = BASE + f'\n[[study.scenarios]]\nfile = "{SCENARIOS / "office.toml"}"\n'
    with pytest.raises(StudyError, match=r"study.scenarios\[2\]: its runs repeat"):
        list(study(twice).runs())


def test_cli_bad_study_exits_2_with_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(BASE.replace("seeds = 2", "seeds = 'two'"))
    r = subprocess.run(
        [sys.executable, "-m", "swarmsim", "sweep", str(bad), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0
    assert r.stderr.startswith(f"swarmsim: error: {bad}: study.seeds: expected a count")
    assert not (tmp_path / "o").exists()


def test_shipped_studies_are_valid() -> None:
    for path in sorted((ROOT / "studies").glob("*.toml")):
        st = loads_study(path.read_text(), path=str(path))
        assert len(st) == len(list(st.runs())) > 0


def test_parsing_imports_no_dask() -> None:
    code = (
        "import sys, swarmsim\n"
        "from swarmsim.study import load_study\n"
        f"load_study({str(ROOT / 'studies' / 'scaling.toml')!r})\n"
        "bad = [m for m in ('dask', 'distributed', 'pandas', 'pyarrow') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


# -- the domain generator ------------------------------------------------------------------


@pytest.mark.parametrize(("holes", "seed"), [(0, 0), (1, 3), (7, 1), (60, 0), (60, 5)])
def test_random_holes_is_a_valid_seeded_domain(holes: int, seed: int) -> None:
    table = random_holes(holes, side=50.0, seed=seed)
    assert table == random_holes(holes, side=50.0, seed=seed)
    dom = Domain(table["outer"], table["holes"])  # validates: no crossing, no touching
    assert len(dom.holes) == holes
    shell = shapely.Polygon(table["outer"])
    polys = [shapely.Polygon(h) for h in table["holes"]]
    cell = 50.0 / max(1, math.ceil(math.sqrt(holes)))
    for i, p in enumerate(polys):
        assert p.is_valid and math.isclose(p.convex_hull.area, p.area, rel_tol=1e-12)
        assert shell.exterior.distance(p) >= 0.05 * cell - 1e-9
        for q in polys[:i]:
            assert p.distance(q) >= 0.1 * cell - 1e-9
    if holes:
        assert random_holes(holes, side=50.0, seed=seed + 1) != table
    np.testing.assert_array_equal(dom.outer[0], dom.outer[0])


@pytest.mark.parametrize(("n", "seed"), [(3, 0), (6, 1), (40, 2)])
def test_convex_ring_is_strictly_convex_counter_clockwise_inside_its_circle(
    n: int, seed: int
) -> None:
    centre = np.array([3.0, -2.0])
    ring = convex_ring(np.random.default_rng(seed), centre, 1.5, n)
    assert ring.shape == (n, 2) and ring.dtype == np.float64
    np.testing.assert_array_equal(ring, convex_ring(np.random.default_rng(seed), centre, 1.5, n))
    assert np.all(np.hypot(*(ring - centre).T) <= 1.5 + 1e-12)
    # Every turn is strictly to the left: convex, counter-clockwise, no collinear triple.
    a, b, c = ring, np.roll(ring, -1, axis=0), np.roll(ring, -2, axis=0)
    turns = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    assert np.all(turns > 0)
    assert shapely.Polygon(ring).is_valid
