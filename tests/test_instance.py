"""Instance validation: error types and messages naming the robot / hole, and valid edge cases."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import shapely
import strategies as S
from hypothesis import given
from hypothesis import strategies as st

from swarmsim import Domain, Instance, InvalidInstanceError, SwarmsimError, UnreachableError

NAN, INF = float("nan"), float("inf")
ROOM = Domain(
    [(0, 0), (10, 0), (10, 10), (0, 10)],
    [[(4, 4), (6, 4), (6, 6), (4, 6)], [(1, 7), (2, 7), (2, 8), (1, 8)]],
)
# Two 4 x 4 rooms joined by a corridor of width 1.
TWO_ROOMS = Domain(
    [(0, 0), (4, 0), (4, 1.5), (5, 1.5), (5, 0), (9, 0), (9, 4), (5, 4), (5, 2.5), (4, 2.5), (4, 4),
     (0, 4)]
)  # fmt: skip


def _raises(match: str, *args, cls=InvalidInstanceError, **kw):
    with pytest.raises(cls, match=match) as info:
        Instance(*args, **kw)
    assert isinstance(info.value, SwarmsimError) and isinstance(info.value, ValueError)
    return info.value


# -- robots -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("positions", "radius", "match"),
    [
        ([(1, 1), (11, 5)], 0.0, r"^robot 1 at \(11, 5\) is outside the domain$"),
        ([(1, 1), (-0.001, 5)], 0.0, r"^robot 1 at \(-0\.001, 5\) is outside the domain$"),
        ([(1, 1), (2, 2), (5, 5)], 0.0, r"^robot 2 at \(5, 5\) is inside hole 0$"),
        ([(1, 1), (2, 2), (1.5, 7.5)], 0.0, r"^robot 2 at \(1\.5, 7\.5\) is inside hole 1$"),
        ([(5.5, 4.5), (1, 1)], 0.0, r"^robot 0 at \(5\.5, 4\.5\) is inside hole 0$"),
        # closer than r to a wall: the outer ring, a hole's edge, a hole's corner
        (
            [(1, 1), (0.5, 3)],
            1.0,
            r"^robot 1 at \(0\.5, 3\) is 0\.5 from a wall, closer than its radius 1$",
        ),
        ([(1, 1), (3.25, 5)], 1.0, r"^robot 1 at \(3\.25, 5\) is 0\.75 from a wall"),
        ([(3.5, 3.5), (1, 1)], 1.0, r"^robot 0 at \(3\.5, 3\.5\) is 0\.707107 from a wall"),
        ([(2, 2), (8, 8), (9, 1), (9, 0.5)], 1.0, r"^robot 3 .* closer than its radius 1$"),
        # discs overlapping: both robots named
        (
            [(1, 1), (3, 3), (1, 2.5)],
            1.0,
            r"^robots 0 and 2 overlap: centres 1\.5 apart, less than 2r = 2$",
        ),
        ([(8, 2), (2, 2), (8, 8), (8, 3.9)], 1.0, r"^robots 0 and 3 overlap"),
        ([(2, 2), (2, 2)], 0.5, r"^robots 0 and 1 overlap: centres 0 apart"),
        # shape and values
        ([], 0.0, r"^positions must be a non-empty list of \[x, y\] pairs, got shape \(0,\)$"),
        (
            [(1, 1, 1)],
            0.0,
            r"^positions must be a non-empty list of \[x, y\] pairs, got shape \(1, 3\)$",
        ),
        ([(1, 1), (NAN, 1)], 0.0, r"^robot 1 has a non-finite coordinate \[nan, 1\.0\]$"),
        ([(1, 1), (2, 2), (3, INF)], 0.0, r"^robot 2 has a non-finite coordinate \[3\.0, inf\]$"),
        ([("a", 1)], 0.0, r"^positions must be a list of \[x, y\] pairs$"),
    ],
)
def test_bad_robots_are_named(positions, radius: float, match: str) -> None:
    _raises(match, ROOM, positions, radius=radius)


# -- awake set, radius, speed ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("awake", "match"),
    [
        ((3,), r"^awake index 3 is out of range for 3 robots$"),
        ((0, 7), r"^awake index 7 is out of range for 3 robots$"),
        ((-1,), r"^awake index -1 is out of range for 3 robots$"),
        ((0, 2, 0), r"^awake index 0 is repeated$"),
        ((), r"^awake must name at least one robot$"),
        ([], r"^awake must name at least one robot$"),
        ((0.0,), r"^awake index 0\.0 is not an integer$"),
        ((True,), r"^awake index True is not an integer$"),
        (("0",), r"^awake index '0' is not an integer$"),
        (5, r"^awake must be a list of robot indices$"),
    ],
)
def test_bad_awake_sets(awake, match: str) -> None:
    _raises(match, ROOM, [(1, 1), (2, 2), (3, 3)], awake=awake)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"radius": -1}, r"^radius must be a finite number >= 0, got -1\.0$"),
        ({"radius": -1e-300}, r"^radius must be a finite number >= 0"),
        ({"radius": NAN}, r"^radius must be a finite number >= 0, got nan$"),
        ({"radius": INF}, r"^radius must be a finite number >= 0, got inf$"),
        ({"speed": 0}, r"^speed must be a finite number > 0, got 0\.0$"),
        ({"speed": -0.0}, r"^speed must be a finite number > 0, got -0\.0$"),
        ({"speed": -2}, r"^speed must be a finite number > 0, got -2\.0$"),
        ({"speed": NAN}, r"^speed must be a finite number > 0, got nan$"),
        ({"speed": INF}, r"^speed must be a finite number > 0, got inf$"),
        ({"speed": "fast"}, r"^radius and speed must be numbers$"),
        ({"radius": None}, r"^radius and speed must be numbers$"),
    ],
)
def test_bad_radius_and_speed(kw, match: str) -> None:
    _raises(match, ROOM, [(1, 1)], **kw)


def test_domain_must_be_a_domain() -> None:
    _raises(r"^domain must be a swarmsim\.Domain", "not a domain", [(1, 1)])
    _raises(r"^domain must be a swarmsim\.Domain", ROOM.polygon, [(1, 1)])


# -- reachability ---------------------------------------------------------------------------------


def test_unreachable_robots_are_listed() -> None:
    pts = [(2, 2), (7, 2), (1, 1), (8, 3)]
    err = _raises(
        r"^robots 1, 3 cannot be reached from any awake robot: they lie in a part of the free "
        r"space cut off from every awake robot$",
        TWO_ROOMS,
        pts,
        radius=0.6,
        cls=UnreachableError,
    )
    assert err.robots == (1, 3)
    assert isinstance(err, InvalidInstanceError)
    one = _raises(r"^robot 1 cannot be reached .* it lies in", TWO_ROOMS, pts[:2], radius=0.6,
                  cls=UnreachableError)  # fmt: skip
    assert one.robots == (1,)
    # Waking one robot in each room makes every robot reachable.
    inst = Instance(TWO_ROOMS, pts, awake=(0, 1), radius=0.6)
    assert inst.awake == (0, 1)
    # With a smaller radius the corridor is open.
    Instance(TWO_ROOMS, pts, radius=0.4)
    # The error is raised for the awake set, not the robot order.
    err = _raises(r"^robots 0, 2 cannot", TWO_ROOMS, pts, awake=(1,), radius=0.6,
                  cls=UnreachableError)  # fmt: skip
    assert err.robots == (0, 2)


def test_many_unreachable_robots_are_abbreviated() -> None:
    # Two 10 x 10 rooms joined by a corridor of width 1; 12 robots in the far room.
    big = Domain(
        [(0, 0), (10, 0), (10, 4.5), (11, 4.5), (11, 0), (21, 0), (21, 10), (11, 10), (11, 5.5),
         (10, 5.5), (10, 10), (0, 10)]
    )  # fmt: skip
    far = [(12.0 + 1.5 * (k % 4), 2.0 + 2.0 * (k // 4)) for k in range(12)]
    err = _raises(
        r"^robots 1, 2, 3, 4, 5, 6, 7, 8, 9, 10 \.\.\. cannot be reached",
        big,
        [(5.0, 5.0), *far],
        radius=0.6,
        cls=UnreachableError,
    )
    assert err.robots == tuple(range(1, 13))


# -- valid edge cases --------------------------------------------------------------------------


def test_touching_is_allowed() -> None:
    r = 1.0
    corner = (4 - r / math.sqrt(2), 4 - r / math.sqrt(2))  # exactly r from the hole's corner
    pts = [(1, 1), (3, 1), (9, 9), (3, 6.5), corner]  # walls at exactly r, a neighbour at 2r
    inst = Instance(ROOM, pts, radius=r)
    assert inst.n_robots == 5
    assert (inst.free_space.components_of(inst.positions) >= 0).all()


def test_point_robots_on_the_boundary_and_coincident() -> None:
    pts = [(0, 0), (10, 5), (4, 4), (5, 4), (1, 7.5), (1, 1), (1, 1)]
    inst = Instance(ROOM, pts)
    assert inst.n_robots == 7 and inst.radius == 0.0


def test_robot_at_a_pinch_point() -> None:
    # Two squares touching at (1, 1): a point robot may stand on the pinch point itself and
    # in either gap beside it, all in one component of F (the way round the squares).
    dom = Domain(
        [(-2, -2), (4, -2), (4, 4), (-2, 4)],
        [[(0, 0), (1, 0), (1, 1), (0, 1)], [(1, 1), (2, 1), (2, 2), (1, 2)]],
    )
    pts = [(1, 1), (0.5, 1.5), (1.5, 0.5)]
    inst = Instance(dom, pts)
    assert inst.positions.tolist() == [[1.0, 1.0], [0.5, 1.5], [1.5, 0.5]]
    comp = inst.free_space.components_of(inst.positions)
    assert comp.tolist() == [comp[0]] * 3 and comp[0] >= 0
    # A hair off the pinch point into either square is inside that square.
    _raises(r"^robot 0 at \(0\.999, 0\.999\) is inside hole 0$", dom, [(0.999, 0.999), *pts[1:]])
    _raises(r"^robot 0 at \(1\.001, 1\.001\) is inside hole 1$", dom, [(1.001, 1.001), *pts[1:]])
    # A disc cannot stand there: the pinch point is on both squares' walls.
    _raises(r"^robot 0 at \(1, 1\) is 0 from a wall, closer than its radius 0\.1$", dom, pts,
            radius=0.1)  # fmt: skip


def test_defaults_and_values() -> None:
    inst = Instance(ROOM, np.array([[1, 1], [2, 2], [3, 3]]), awake=[np.int64(2), 0])
    assert inst.awake == (2, 0)
    assert all(type(a) is int for a in inst.awake)
    assert inst.radius == 0.0 and inst.speed == 1.0
    assert inst.positions.dtype == np.float64 and not inst.positions.flags.writeable
    assert inst.sleeping.tolist() == [1]
    assert inst.free_space is ROOM.free_space(0.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        inst.radius = 2.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        inst.positions[0, 0] = 5.0
    default = Instance(ROOM, [(1, 1), (2, 2)])
    assert default.awake == (0,)
    src = np.array([[1.0, 1.0]])
    copy = Instance(ROOM, src)
    src[0] = (5, 5)
    assert copy.positions.tolist() == [[1.0, 1.0]]


def test_equality_hash_and_replace() -> None:
    a = Instance(ROOM, [(1, 1), (2, 2)], radius=0.5, speed=2)
    b = Instance(ROOM, [[1.0, 1.0], [2.0, 2.0]], awake=[0], radius=0.5, speed=2.0)
    assert a == b and hash(a) == hash(b)
    assert a != a.replace(speed=3)
    assert a != a.replace(awake=(1,))
    assert a.replace(speed=3).speed == 3.0 and a.replace(speed=3).positions.tolist() == [
        [1, 1],
        [2, 2],
    ]
    with pytest.raises(InvalidInstanceError, match="speed must be"):
        a.replace(speed=0)
    with pytest.raises(InvalidInstanceError, match=r"robots 0 and 1 overlap"):
        a.replace(radius=1.0)
    assert (a == "x") is False
    assert "robots=2" in repr(a) and "radius=0.5" in repr(a)


@S.examples(60)
@given(st.data())
def test_valid_random_instances(data: st.DataObject) -> None:
    """Robots anywhere in P (vertices and edges included) make a valid point instance;
    moved just outside P they are named as outside or inside the right hole."""
    dom, pts = data.draw(S.scenes(max_points=6))
    inst = Instance(dom, pts)
    assert inst.n_robots == len(pts)
    # Push one robot out of P through a hole or the shell: the error names it and the ring.
    i = data.draw(st.integers(0, len(pts) - 1))
    k = data.draw(st.integers(-1, len(dom.holes) - 1))
    ring = dom.outer if k < 0 else dom.holes[k]
    inside = shapely.Polygon(ring).representative_point()
    far = np.array([dom.bounds[2] + 1.0, dom.bounds[3] + 1.0])
    bad = far if k < 0 else np.array([inside.x, inside.y])
    moved = pts.copy()
    moved[i] = bad
    where = "outside the domain" if k < 0 else f"inside hole {k}"
    with pytest.raises(InvalidInstanceError, match=rf"^robot {i} at .* is {where}$"):
        Instance(dom, moved)
