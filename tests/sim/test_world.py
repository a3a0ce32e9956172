"""Tests of petriflow.sim._world: the world's value types, people and containers."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.errors import SimError
from petriflow.sim import Box, Container, Cylinder, Hole, Person, Pose, Wall, World

PATH = [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0)]  # 4 m east, then 3 m north: 7 m in all


def _distance_to_path(x, y):
    pts = np.array(PATH)
    best = math.inf
    for a, b in itertools.pairwise(pts):
        f = np.clip(np.dot([x, y] - a, b - a) / np.dot(b - a, b - a), 0, 1)
        best = min(best, float(np.hypot(*([x, y] - (a + f * (b - a))))))
    return best


@settings(max_examples=50, deadline=None)
@given(st.floats(0.0, 20.0))
def test_person_follows_its_path_at_its_speed(t):
    person = Person(PATH, speed=1.0, start_time=1.0)
    pose = person.pose(t)
    assert _distance_to_path(pose.x, pose.y) == pytest.approx(0.0, abs=1e-9)
    walked = min(max(0.0, t - 1.0), 7.0)
    assert person.distance_walked(t) == pytest.approx(walked)
    if walked <= 4.0:  # at the corner the person still heads along the first segment
        assert (pose.x, pose.y, pose.theta) == pytest.approx((walked, 0.0, 0.0))
    else:
        assert (pose.x, pose.y, pose.theta) == pytest.approx((4.0, walked - 4.0, math.pi / 2))


def test_person_waits_stops_and_loops():
    person = Person(PATH, speed=2.0, start_time=5.0)
    assert person.pose(0.0) == Pose(0.0, 0.0, 0.0)
    assert (person.pose(100.0).x, person.pose(100.0).y) == pytest.approx((4.0, 3.0))
    looping = Person(PATH, speed=1.0, loop=True)
    assert (looping.pose(9.0).x, looping.pose(9.0).y) == pytest.approx((2.0, 0.0))


def test_person_legs_swing_around_the_hips():
    person = Person([(0.0, 0.0), (10.0, 0.0)], speed=1.0, stride=1.2)
    for t in np.linspace(0.0, 5.0, 11):
        left, right = person.legs(t)
        centre = person.pose(t)
        assert (left + right) / 2 == pytest.approx([centre.x, centre.y])
        assert left[1] - right[1] == pytest.approx(person.hip_width)
        assert abs(left[0] - centre.x) <= person.stride / 4 + 1e-12
    legs, torso = person.cylinders(0.3)[:2], person.cylinders(0.3)[2]
    assert all(leg.height == person.hip_height for leg in legs)
    assert (torso.base, torso.height) == (person.hip_height, person.height)


def test_world_moves_people_with_its_time():
    person = Person([(0.0, 0.0), (10.0, 0.0)], speed=1.0)
    world = World(people=[person])
    later = world.at(2.0)
    x_now = world._scene().cylinders[2, 0]
    x_later = later._scene().cylinders[2, 0]
    assert (x_now, x_later) == pytest.approx((0.0, 2.0))
    assert world.time == 0.0  # values do not change


def test_container_has_four_wheels_under_its_body():
    container = Container(Pose(2.0, 1.0, math.pi / 2), length=1.2, width=0.8, wheel_inset=0.1)
    wheels = container.wheel_positions()
    # front-left, front-right, rear-left, rear-right of a container facing +y
    assert wheels == pytest.approx(np.array([[1.7, 1.5], [2.3, 1.5], [1.7, 0.5], [2.3, 0.5]]))
    body = container.body()
    assert (body.base, body.height) == (container.clearance, container.height)
    assert all(w.height == container.clearance for w in container.wheels())


def test_world_accepts_any_iterables_and_names_its_locations():
    world = World(walls=(Wall((0, 0), (1, 0)) for _ in range(2)), locations=[("a", Pose())])
    assert isinstance(world.walls, tuple) and len(world.walls) == 2
    assert world.location("a") == Pose()
    with pytest.raises(SimError, match="has no location 'b'; its locations are: a"):
        world.location("b")


def test_world_bounds_cover_everything():
    world = World(
        walls=[Wall((0, 0), (5, 0))],
        cylinders=[Cylinder((6, 1), 0.5, height=1)],
        people=[Person([(-2, 3), (0, 3)])],
    )
    assert world.bounds() == (-2.0, 0.0, 6.5, 3.0)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: Wall((0, 0), (0, 0)), "must differ"),
        (lambda: Wall((0, 0), "x"), r"Wall\.end must be a point"),
        (lambda: Box((0, 0), (1, 1), height=0.5, base=0.5), "must be above Box.base"),
        (lambda: Box((0, 0), (0, 1), height=0.5), r"Box\.size\[0\] must be > 0"),
        (lambda: Hole([(0, 0), (1, 1)]), "needs at least 3 points"),
        (lambda: Hole([(0, 0), (1, 1), (2, 2)]), "encloses no area"),
        (lambda: Cylinder((0, 0), -1, height=1), r"Cylinder\.radius must be > 0"),
        (lambda: Container(Pose(), wheel_inset=0.5), "puts the wheels outside"),
        (lambda: Person([(0, 0), (0, 0)]), "repeats the waypoint"),
        (lambda: World(walls=[Box((0, 0), (1, 1), height=1)]), r"World\.walls\[0\] must be a Wall"),
        (lambda: World(locations={"a": (0, 0)}), "must map names to Pose"),
    ],
)
def test_bad_world_elements_are_named(call, message):
    with pytest.raises(SimError, match=message):
        call()


def test_hole_contains_points_of_its_polygon():
    hole = Hole([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    inside = hole.contains(np.array([[0.5, 1.5], [1.5, 1.5], [1.5, 0.5]]))
    assert inside.tolist() == [True, False, True]


@pytest.mark.parametrize(
    ("x", "height", "expected"),
    [
        (0.0, 1.0, False),  # free floor
        (0.75, 1.0, True),  # touching the wall at x = 1
        (0.65, 1.0, False),
        (3.0, 1.0, True),  # inside the box, away from its faces
        (3.0, 0.4, False),  # ... which is an overhang above a low robot
        (5.35, 1.0, True),  # touching the pole
        (7.0, 1.0, True),  # centre over the hole
        (6.5, 1.0, False),  # beside the hole
    ],
)
def test_collides_with_what_is_in_reach(x, height, expected):
    world = World(
        walls=[Wall((1.0, 1.0), (1.0, 3.0))],
        boxes=[Box((3.0, 0.0), (1.0, 1.0), height=1.0, base=0.5)],
        cylinders=[Cylinder((5.6, 0.0), 0.1, height=1.0)],
        holes=[Hole([(6.9, -1), (8, -1), (8, 1), (6.9, 1)])],
    )
    y = 2.0 if x < 1.0 and x > 0.5 else 0.0
    assert world.collides(Pose(x, y), 0.3, height) is expected


_CLUTTER = World(walls=[Wall((0, 0), (6, 0)), Wall((6, 0), (6, 4))],
                 boxes=[Box((2, 2), (0.6, 0.4), yaw=0.5, height=0.5)],
                 cylinders=[Cylinder((4, 1), 0.2, height=1.0)],
                 holes=[Hole([(3, 3), (4, 3), (4, 3.6), (3, 3.6)])],
                 containers=[Container(Pose(1, 3, 0.3))])


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 7), st.floats(-1, 5)), min_size=1, max_size=60),
       st.floats(0.05, 0.8), st.sampled_from([0.25, 0.6, math.inf]))
def test_many_centres_at_once_agree_with_one_at_a_time(
        points: list[tuple[float, float]], radius: float, height: float) -> None:
    many = _CLUTTER.collides_at(points, radius, height)
    assert many.tolist() == [_CLUTTER.collides(Pose(x, y, 0.0), radius, height)
                             for x, y in points]


def test_many_centres_need_finite_pairs() -> None:
    with pytest.raises(SimError, match=r"finite \(N, 2\) points, got shape \(3,\)"):
        _CLUTTER.collides_at([1.0, 2.0, 3.0], 0.2)
    with pytest.raises(SimError, match="finite"):
        _CLUTTER.collides_at([[math.nan, 1.0]], 0.2)
