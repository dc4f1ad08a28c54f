"""The fast JSON encoder writes exactly the bytes of ``json.dumps(..., indent=1)``."""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsim.fast_json import encode
from swarmsim.io import jsonable


def _stdlib(data: Any) -> bytes:
    return (json.dumps(jsonable(data), indent=1, allow_nan=False) + "\n").encode()


# Floats of every magnitude, with the exponents where orjson and repr spell numbers apart.
floats = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.builds(lambda m, e: m * 10.0**e, st.floats(-10, 10), st.integers(-12, 20)),
    st.sampled_from([1e-5, 9.99e-5, 1e-4, 1e-7, -3e-9, 1e16, 1e-10, 0.0, -0.0, 5e-324]),
)
text = st.text(
    st.one_of(st.characters(), st.sampled_from(list('"\\\n\t 0123456789.e-'))), max_size=12
)
scalars = st.one_of(st.none(), st.booleans(), st.integers(-(2**70), 2**70), floats, text)
values = st.recursive(
    scalars,
    lambda kids: st.one_of(
        st.lists(kids, max_size=5),
        st.tuples(kids, kids),
        st.dictionaries(text, kids, max_size=5),
    ),
    max_leaves=30,
)


@given(values)
@settings(max_examples=400, deadline=None)
def test_same_bytes_as_the_standard_library(data: Any) -> None:
    assert encode(data) == _stdlib(data)


@given(st.lists(floats, max_size=40), st.integers(1, 3))
@settings(max_examples=200, deadline=None)
def test_numpy_arrays_as_their_lists(xs: list[float], cols: int) -> None:
    a = np.array(xs + [0.0] * (-len(xs) % cols), dtype=np.float64).reshape(-1, cols)
    data = {"a": a, "b": [{"path": a, "t": np.int64(3)}], "c": a[:0], "flags": a > 0}
    plain = {"a": a.tolist(), "b": [{"path": a.tolist(), "t": 3}], "c": [], "flags": (a > 0)}
    plain["flags"] = plain["flags"].tolist()
    assert encode(data) == _stdlib(plain)


@pytest.mark.parametrize(
    "text",
    ["tol 1e-5 here", 'x": 1e-7', 'a \\" 0.00001', "\u00e9t\u00e9", "del \x7f", "nul \x00"],
)
def test_numbers_in_strings_and_escapes_stay_as_written(text: str) -> None:
    data = {text: [text, 1e-7, {"k": text}], "n": 0.00001}
    assert encode(data) == _stdlib(data)


def test_what_json_cannot_hold_fails_as_in_the_standard_library() -> None:
    @dataclasses.dataclass
    class Point:
        x: float

    for bad in (Point(1.0), {1, 2}, object()):
        with pytest.raises(TypeError):
            encode({"v": bad})
    assert encode({1: "int key", None: 2}) == _stdlib({1: "int key", None: 2})


def test_round_trip_is_exact() -> None:
    rng = np.random.default_rng(0)
    xs = (rng.normal(size=2000) * 10.0 ** rng.uniform(-12, 12, 2000)).tolist()
    back = json.loads(encode(xs))
    assert all(a == b for a, b in zip(xs, back, strict=True))
    assert math.copysign(1.0, json.loads(encode(-0.0))) == -1.0
