"""The shared words of scenario-file and study-file error messages."""

from __future__ import annotations

import pytest

from swarmsim.errors import ScenarioError, StudyError
from swarmsim.field_messages import is_number, show_value, unknown_key
from swarmsim.scenario import loads_scenario
from swarmsim.study.spec import loads_study


def test_show_value_spells_toml_and_shortens() -> None:
    assert show_value(True) == "true"
    assert show_value([1, False, {"a": 1}, "x"]) == "[1, false, a table, 'x']"
    long = show_value("y" * 100)
    assert len(long) == 60 and long.endswith("...") and long.startswith("'yyy")


@pytest.mark.parametrize(
    ("value", "expected"),
    [(0, True), (-2.5, True), (float("nan"), True), (True, False), ("1", False), (None, False)],
)
def test_is_number_excludes_booleans(value: object, expected: bool) -> None:
    assert is_number(value) is expected


def test_unknown_key_names_the_nearest_or_all() -> None:
    assert unknown_key("radios", ("radius", "speed")) == "unknown key; did you mean 'radius'?"
    assert unknown_key("zzz", ["radius", "speed"]) == "unknown key; valid keys are radius, speed"


def test_both_parsers_word_an_unknown_key_alike() -> None:
    scenario = (
        "[domain]\nouter = [[0, 0], [1, 0], [1, 1]]\n"
        "[robots]\npositions = [[0.5, 0.3]]\nradios = 1\n"
    )
    with pytest.raises(ScenarioError) as sc:
        loads_scenario(scenario, path="s.toml")
    with pytest.raises(StudyError) as st:
        loads_study('[study]\nnmae = "x"\n', path="t.toml")
    assert str(sc.value) == "s.toml: robots.radios: unknown key; did you mean 'radius'?"
    assert str(st.value) == "t.toml: study.nmae: unknown key; did you mean 'name'?"


@pytest.mark.parametrize("cls", [ScenarioError, StudyError])
def test_file_errors_read_file_field_what_and_stay_apart(cls: type[ScenarioError]) -> None:
    err = cls("must be > 0", path="f.toml", field="robots.speed")
    assert str(err) == "f.toml: robots.speed: must be > 0"
    assert (err.path, err.field, err.what) == ("f.toml", "robots.speed", "must be > 0")
    assert str(cls("bad", field="a.b")) == "a.b: bad"
    assert str(cls("bad", path="f.toml")) == "f.toml: bad"
    assert isinstance(err, ValueError)
    other = StudyError if cls is ScenarioError else ScenarioError
    assert not isinstance(err, other)
