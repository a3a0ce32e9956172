"""Tests of petriflow.sim._sensors: the laser scanner and the TOF depth camera."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.errors import SimError
from petriflow.sim import (
    Box,
    Container,
    DepthCamera,
    Hole,
    LaserScanner,
    Person,
    Pose,
    Wall,
    World,
)

# --- laser scanner -------------------------------------------------------------------------


def test_default_laser_is_a_sick_s300():
    laser = LaserScanner()
    assert len(laser.angles) == 541
    assert laser.angles[0] == pytest.approx(-math.radians(135))
    assert laser.angles[-1] == pytest.approx(math.radians(135))


@settings(max_examples=30, deadline=None)
@given(st.floats(0.5, 25.0), st.floats(-math.pi, math.pi))
def test_laser_hits_a_wall_at_the_known_distance(distance, heading):
    # a long wall `distance` ahead of the scanner, whatever way the scanner faces
    c, s = math.cos(heading), math.sin(heading)
    ahead = np.array([c, s]) * distance
    side = np.array([-s, c]) * 100.0
    world = World(walls=[Wall(tuple(ahead - side), tuple(ahead + side))])
    laser = LaserScanner()
    ranges = laser.scan(world, Pose(0.0, 0.0, heading))
    front = np.abs(laser.angles) < math.radians(89)
    expected = distance / np.cos(laser.angles[front])
    hit = expected <= laser.max_range
    assert ranges[front][hit] == pytest.approx(expected[hit], rel=1e-9)
    assert np.all(np.isinf(ranges[front][~hit]))
    # beams facing away from the wall
    assert np.all(np.isinf(ranges[np.abs(laser.angles) > math.radians(90)]))


def test_laser_sees_only_what_crosses_its_plane():
    laser = LaserScanner(angle_min=0.0, angle_max=0.0)
    obstacle = {
        "object": Box((2.0, 0.0), (0.2, 0.2), height=1.0),
        "small": Box((2.0, 0.0), (0.2, 0.2), height=0.04),
        "overhanging": Box((2.0, 0.0), (0.2, 0.2), height=1.0, base=0.5),
    }
    seen = {name: laser.scan(World(boxes=[box]), Pose())[0] for name, box in obstacle.items()}
    assert seen["object"] == pytest.approx(1.9)
    assert seen["small"] == math.inf
    assert seen["overhanging"] == math.inf
    # holes are below the floor: invisible to the laser
    hole = Hole([(1, -1), (3, -1), (3, 1), (1, 1)])
    assert laser.scan(World(holes=[hole]), Pose())[0] == math.inf


def _arcs(points, jump=0.15):
    """Jump-distance segmentation of consecutive finite scan points (section 6.6.1)."""
    arcs, current = [], []
    for p in points:
        if not np.all(np.isfinite(p)):
            if current:
                arcs.append(np.array(current))
            current = []
            continue
        if current and np.hypot(*(p - current[-1])) >= jump:
            arcs.append(np.array(current))
            current = []
        current.append(p)
    if current:
        arcs.append(np.array(current))
    return arcs


def test_container_wheels_are_four_short_arcs_at_the_wheel_positions():
    container = Container(Pose(4.0, 1.0, 0.3))
    world = World(containers=[container])
    # diagonally in front of the container, looking at its centre: all four wheels in view
    spot = container.pose.compose(Pose(2.0, 1.6, 0.0))
    pose = Pose(spot.x, spot.y, math.atan2(container.pose.y - spot.y, container.pose.x - spot.x))
    laser = LaserScanner()
    points = pose.apply(laser.to_points(laser.scan(world, pose)))
    arcs = _arcs(points)
    assert len(arcs) == 4
    wheels = container.wheel_positions()
    matched = set()
    for arc in arcs:
        gaps = np.hypot(*(arc[:, None, :] - wheels[None]).transpose(2, 0, 1))
        k = int(np.argmin(gaps.mean(axis=0)))
        matched.add(k)
        # every point of the arc lies on that wheel's circle ...
        assert gaps[:, k] == pytest.approx(container.wheel_radius, abs=1e-9)
        # ... and the arc is short: at most the visible half of the wheel
        assert len(arc) >= 2
        assert np.ptp(arc, axis=0).max() <= 2 * container.wheel_radius + 1e-9
    assert matched == {0, 1, 2, 3}


def test_person_legs_are_two_arcs():
    # standing still, walking away from the scanner: both legs in view side by side
    person = Person([(3.0, 0.0), (8.0, 0.0)], speed=0.0)
    laser = LaserScanner()
    points = laser.to_points(laser.scan(World(people=[person]), Pose()))
    arcs = _arcs(points)
    assert len(arcs) == 2
    legs = person.legs(0.0)
    for arc in arcs:
        gaps = np.hypot(*(arc[:, None, :] - legs[None]).transpose(2, 0, 1)).min(axis=1)
        assert gaps == pytest.approx(person.leg_radius, abs=1e-9)


def test_laser_noise_is_seeded_and_of_the_configured_size():
    world = World(walls=[Wall((3, -50), (3, 50))])
    laser = LaserScanner(range_noise=0.02)
    a = laser.scan(world, Pose(), rng=np.random.default_rng(7))
    b = laser.scan(world, Pose(), rng=np.random.default_rng(7))
    c = laser.scan(world, Pose(), rng=np.random.default_rng(8))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    ideal = LaserScanner().scan(world, Pose())
    hit = np.isfinite(ideal)
    assert np.array_equal(np.isfinite(a), hit)
    assert np.std(a[hit] - ideal[hit]) == pytest.approx(0.02, rel=0.25)


def test_noise_without_a_generator_is_refused_with_the_fix():
    with pytest.raises(SimError, match=r"range_noise=0\.02 .*default_rng"):
        LaserScanner(range_noise=0.02).scan(World(), Pose())
    with pytest.raises(SimError, match=r"depth_noise"):
        DepthCamera(depth_noise=0.01).capture(World(), Pose())


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"resolution": 0.0}, r"LaserScanner\.resolution must be > 0"),
        ({"angle_min": 1.0, "angle_max": 0.0}, r"angle_min <= angle_max"),
        ({"range_noise": -1.0}, r"range_noise must be >= 0"),
    ],
)
def test_laser_rejects_bad_configurations(kwargs, message):
    with pytest.raises(SimError, match=message):
        LaserScanner(**kwargs)


def test_to_points_checks_the_scan_length():
    with pytest.raises(SimError, match="expects 541 ranges"):
        LaserScanner().to_points(np.zeros(3))


# --- depth camera --------------------------------------------------------------------------


def test_camera_frame_shape_and_types():
    points, intensity = DepthCamera().capture(World(), Pose())
    assert points.shape == (120, 160, 3) and points.dtype == np.float32
    assert intensity.shape == (120, 160) and intensity.dtype == np.float32
    missing = np.isnan(points[..., 0])
    assert np.array_equal(missing, np.isnan(points[..., 2]))
    assert np.all(intensity[missing] == 0) and np.all(intensity[~missing] > 0)


def test_empty_floor_is_flat_and_returns_light_only_up_to_its_predicted_range():
    camera = DepthCamera()
    points, _ = camera.capture(World(), Pose(1.0, 2.0, 0.7))
    floor = points[np.isfinite(points[..., 0])]
    assert np.abs(floor[:, 2]).max() < 1e-5  # z is height above the floor
    # a floor point at distance d returns max_intensity * h / d**3 (reference range 1 m)
    reach = (camera.max_intensity * camera.mount_height / camera.min_intensity) ** (1 / 3)
    ranges = np.linalg.norm(floor - [0.0, 0.0, camera.mount_height], axis=1)
    assert ranges.max() <= reach
    assert ranges.max() > reach - 0.1
    assert 1.9 < reach < 2.5  # section 6.4.1: the floor is seen up to about 2 m


def test_camera_sees_a_wall_up_to_max_range_only():
    camera = DepthCamera()

    def wall_points(x):
        world = World(walls=[Wall((x, -50), (x, 50))])
        points, _ = camera.capture(world, Pose())
        return points[np.isfinite(points[..., 0]) & (points[..., 2] > 0.05)]

    near = wall_points(8.0)
    assert len(near) > 100 and near[:, 0] == pytest.approx(8.0, abs=1e-4)
    assert len(wall_points(camera.max_range + 1.0)) == 0


def test_a_box_appears_at_its_position_and_height():
    camera = DepthCamera()
    box = Box((1.5, 0.1), (0.2, 0.4), height=0.3)
    points, _ = camera.capture(World(boxes=[box]), Pose())
    valid = points[np.isfinite(points[..., 0])]
    on_box = valid[valid[:, 2] > 1e-4]
    assert len(on_box) > 50
    # the front face at x = 1.4, across the box's width, up to its top
    assert on_box[:, 0] == pytest.approx(1.4, abs=1e-5)
    assert on_box[:, 1].min() >= -0.1 - 1e-5 and on_box[:, 1].max() <= 0.3 + 1e-5
    pixel = 1.45 / camera.focal_length  # a pixel's footprint at the face, in metres
    assert 0.3 - 2 * pixel <= on_box[:, 2].max() <= 0.3 + 1e-5
    # and nothing is seen behind the box in its shadow
    assert not np.any((valid[:, 0] > 1.41) & (np.abs(valid[:, 1] - 0.1) < 0.15))


def test_a_box_seen_from_a_rotated_pose_lands_in_the_camera_frame():
    # the same scene turned by 90 degrees about the world origin gives the same cloud
    camera = DepthCamera(columns=40, rows=30)
    box = Box((1.5, 0.1), (0.2, 0.4), height=0.3)
    turned = Box((-0.1, 1.5), (0.2, 0.4), height=0.3, yaw=math.pi / 2)
    a, _ = camera.capture(World(boxes=[box]), Pose())
    b, _ = camera.capture(World(boxes=[turned]), Pose(0.0, 0.0, math.pi / 2))
    assert np.allclose(a, b, atol=1e-4, equal_nan=True)


def test_a_hole_gives_points_below_the_floor_or_no_return():
    camera = DepthCamera()
    square = [(0.8, -0.5), (1.6, -0.5), (1.6, 0.5), (0.8, 0.5)]
    for depth in (0.3, math.inf):
        points, _ = camera.capture(World(holes=[Hole(square, depth=depth)]), Pose())
        flat_pts, _ = camera.capture(World(), Pose())
        valid = np.isfinite(points[..., 0])
        below = valid & (points[..., 2] < -1e-4)
        assert below.sum() > 50
        assert points[..., 2][valid].min() >= -depth - 1e-4
        # where the empty floor was seen well inside the hole, now nothing is at floor level
        xy = flat_pts[..., :2]
        inside = (xy[..., 0] > 0.85) & (xy[..., 0] < 1.55) & (np.abs(xy[..., 1]) < 0.45)
        assert inside.sum() > 100
        assert np.all(~valid[inside] | (points[..., 2][inside] < -1e-4))


def test_optical_and_base_frames_agree():
    box = World(boxes=[Box((2.0, 0.0), (0.5, 0.5), height=0.6)])
    base, _ = DepthCamera(columns=32, rows=24).capture(box, Pose())
    optical, _ = DepthCamera(columns=32, rows=24, frame="optical").capture(box, Pose())
    lens = np.array([0.0, 0.0, 0.1], dtype=np.float32)
    assert np.allclose(
        np.linalg.norm(base - lens, axis=-1),
        np.linalg.norm(optical, axis=-1),
        atol=1e-5,
        equal_nan=True,
    )
    assert np.nanmin(optical[..., 2]) > 0
    # image rows go down: the top row looks higher than the bottom row
    assert np.nanmean(optical[0, :, 1]) < np.nanmean(optical[-1, :, 1])


def test_camera_depth_noise_is_seeded():
    camera = DepthCamera(columns=32, rows=24, depth_noise=0.01)
    world = World(walls=[Wall((3, -50), (3, 50))])
    a = camera.capture(world, Pose(), rng=np.random.default_rng(1))
    b = camera.capture(world, Pose(), rng=np.random.default_rng(1))
    c = camera.capture(world, Pose(), rng=np.random.default_rng(2))
    assert np.array_equal(a.points, b.points, equal_nan=True)
    assert not np.array_equal(a.points, c.points, equal_nan=True)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"columns": 0}, r"DepthCamera\.columns must be a positive int"),
        ({"fov": math.pi}, r"fov must be below pi"),
        ({"frame": "robot"}, r"'base' or 'optical'"),
        ({"min_range": 20.0}, r"min_range=20\.0 must be below max_range"),
    ],
)
def test_camera_rejects_bad_configurations(kwargs, message):
    with pytest.raises(SimError, match=message):
        DepthCamera(**kwargs)


def test_sensors_name_what_they_need():
    with pytest.raises(SimError, match="needs a World"):
        LaserScanner().scan("hall", Pose())  # type: ignore[arg-type]
    with pytest.raises(SimError, match="as a Pose"):
        DepthCamera().capture(World(), (0, 0, 0))  # type: ignore[arg-type]
