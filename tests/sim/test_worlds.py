"""Tests of petriflow.sim._worlds: the ready-made worlds are usable as their docs say."""

from __future__ import annotations

import math

import numpy as np
import pytest

from petriflow.sim import (
    DepthCamera,
    LaserScanner,
    Pose,
    patsy_hall,
    person_corridor,
    robot_day_arena,
)

AHEAD = LaserScanner(angle_min=0.0, angle_max=0.0)


@pytest.mark.parametrize("make", [patsy_hall, person_corridor, robot_day_arena])
def test_worlds_are_closed_rooms(make):
    world = make()
    laser = LaserScanner(angle_min=-math.pi, angle_max=math.pi - 0.01, resolution=0.05)
    for _, pose in world.locations:
        ranges = laser.scan(world, pose)
        assert np.all(np.isfinite(ranges)), f"{make.__name__}: a beam escapes from {pose}"


def test_patsy_hall_container_wheels_are_seen_from_the_pickup_pose():
    hall = patsy_hall()
    pickup = hall.location("pickup")
    laser = LaserScanner()
    points = pickup.apply(laser.to_points(laser.scan(hall, pickup)))
    points = points[np.all(np.isfinite(points), axis=1)]
    container = hall.containers[0]
    for wheel in container.wheel_positions():
        on_wheel = np.abs(np.hypot(*(points - wheel).T) - container.wheel_radius) < 1e-9
        assert on_wheel.sum() >= 2
    assert hall.location("container") == container.pose
    assert pickup.distance(container.pose) == pytest.approx(2.5)


def test_patsy_hall_has_every_obstacle_type():
    hall = patsy_hall()
    laser_height = LaserScanner().mount_height
    assert any(b.base == 0 and b.height > laser_height for b in hall.boxes)  # objects
    assert any(b.base > laser_height for b in hall.boxes)  # overhanging
    assert any(b.height < laser_height for b in hall.boxes)  # small
    assert hall.holes  # negative


def test_person_corridor_person_is_ahead_and_seen_by_the_camera():
    corridor = person_corridor()
    start = corridor.location("start")
    points, _ = DepthCamera().capture(corridor, start)
    person = corridor.people[0].pose(0.0)
    near_person = np.abs(points[..., 0] - (person.x - start.x)) < 0.3
    # a camera 10 cm high tilted down sees the legs of a person 2 m ahead, up to about 0.5 m
    legs = near_person & (points[..., 2] > 0.05)
    assert legs.sum() > 100
    assert 0.4 < np.nanmax(points[..., 2][legs]) < corridor.people[0].hip_height


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_robot_day_stations_face_their_targets_at_a_standoff(k):
    arena = robot_day_arena()
    for kind in ("filling", "delivery"):
        station = arena.location(f"{kind}_{k}")
        assert AHEAD.scan(arena, station)[0] == pytest.approx(0.6, abs=1e-9)
    filling = arena.location(f"filling_{k}")
    assert math.hypot(filling.x, filling.y) < 2.5  # facing the central island
    start = arena.location("start")
    assert start.distance(Pose()) == pytest.approx(4.5)


def test_robot_day_start_faces_a_filling_station():
    arena = robot_day_arena()
    start = arena.location("start")
    facing = min(
        (arena.location(f"filling_{k}") for k in range(1, 5)),
        key=lambda p: p.distance(start),
    )
    assert math.cos(facing.theta - start.theta) == pytest.approx(1.0)
