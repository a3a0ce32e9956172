"""Tests of petriflow.nodes.laser: segmentation and container detection on simulated scans."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.errors import ParameterError
from petriflow.nodes.laser import (
    ContainerModel,
    filter_scan,
    filter_segments,
    find_container,
    jump_distance_labels,
    scan_points,
    segment_midrange,
    segment_scan,
)

MODEL = ContainerModel(width=0.6, length=0.8, wheel_width=0.05, wheel_length=0.1)
ANGLES = np.radians(np.arange(-135.0, 135.0 + 1e-9, 0.5))  # a 0.5 degree scanner


def _boxes(pose, model):
    """The four wheel boxes (centre, half extents, angle) of a container at pose."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    ax = 0.5 * (model.length - model.wheel_length)
    ay = 0.5 * (model.width - model.wheel_width)
    out = []
    for sx in (-1, 1):
        for sy in (-1, 1):
            ox, oy = sx * ax, sy * ay
            out.append(
                (
                    (x + c * ox - s * oy, y + s * ox + c * oy),
                    (0.5 * model.wheel_length, 0.5 * model.wheel_width),
                    th,
                )
            )
    return out


def simulated_scan(boxes, wall=6.0, angles=ANGLES):
    """Ranges of a scanner at the origin seeing oriented boxes in front of a wall x = wall."""
    d = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    with np.errstate(divide="ignore"):
        ranges = np.where(d[:, 0] > 0, wall / d[:, 0], np.inf)
    for (cx, cy), (hx, hy), th in boxes:
        c, s = math.cos(th), math.sin(th)
        # Ray origin and direction in the box frame, then a slab test.
        o = np.array([c * -cx + s * -cy, -s * -cx + c * -cy])
        db = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            t1 = (np.array([-hx, -hy]) - o) / db
            t2 = (np.array([hx, hy]) - o) / db
        t_in = np.minimum(t1, t2).max(axis=1)
        t_out = np.maximum(t1, t2).min(axis=1)
        hit = (t_in <= t_out) & (t_in > 0)
        ranges = np.where(hit, np.minimum(ranges, t_in), ranges)
    return ranges


def _angle_diff_mod_pi(a, b):
    d = (a - b) % math.pi
    return min(d, math.pi - d)


@pytest.mark.parametrize(
    "pose",
    [(2.0, 0.3, 0.4), (1.5, -0.8, -0.9), (2.5, 0.0, 0.0), (1.2, 1.0, 2.0)],
)
def test_container_at_a_known_pose_is_found(pose):
    ranges = simulated_scan(_boxes(pose, MODEL))
    points = scan_points(ranges, ANGLES)
    segments = filter_segments(segment_scan(points, 0.15), max_length=0.3, max_range=5.0)
    found = find_container(points, segments, MODEL)
    assert found is not None
    # The wheel mid-ranges are those of the visible faces, off the wheel centres by up to
    # half a wheel, differently for the two wheels of a turned container: within 6 cm and
    # 6 degrees (orientation modulo the container's symmetry).
    assert math.hypot(found.x - pose[0], found.y - pose[1]) < 0.06
    assert _angle_diff_mod_pi(found.theta, pose[2]) < math.radians(6)
    if pose[2] == 0.0:
        assert _angle_diff_mod_pi(found.theta, pose[2]) < math.radians(0.5)
    assert found.outliers < MODEL.max_outliers
    assert 0.0 < found.confidence <= 1.0


@settings(max_examples=40, deadline=None)
@given(st.floats(1.0, 3.5), st.floats(-1.0, 1.0), st.floats(-math.pi, math.pi))
def test_container_anywhere_in_front_is_found(distance, bearing, theta):
    pose = (distance * math.cos(bearing), distance * math.sin(bearing), theta)
    ranges = simulated_scan(_boxes(pose, MODEL))
    points = scan_points(ranges, ANGLES)
    segments = filter_segments(segment_scan(points, 0.15), max_length=0.3, max_range=5.0)
    found = find_container(points, segments, MODEL)
    assert found is not None
    assert math.hypot(found.x - pose[0], found.y - pose[1]) < 0.06
    assert _angle_diff_mod_pi(found.theta, pose[2]) < math.radians(6)


def test_the_container_points_away_from_the_wheels_seen_first():
    pose = (2.0, 0.0, 0.0)
    ranges = simulated_scan(_boxes(pose, MODEL))
    points = scan_points(ranges, ANGLES)
    segments = filter_segments(segment_scan(points, 0.15), max_length=0.3)
    found = find_container(points, segments, MODEL)
    assert found is not None
    assert abs(math.remainder(found.theta, 2 * math.pi)) < math.radians(3)


def test_no_container_in_a_bare_room():
    ranges = simulated_scan([])
    points = scan_points(ranges, ANGLES)
    assert find_container(points, segment_scan(points, 0.15), MODEL) is None


def test_an_object_between_the_wheels_rejects_the_hypothesis():
    pose = (2.0, 0.0, 0.0)
    clutter = ((2.0, 0.0), (0.1, 0.1), 0.0)
    ranges = simulated_scan([*_boxes(pose, MODEL), clutter])
    points = scan_points(ranges, ANGLES)
    segments = filter_segments(segment_scan(points, 0.15), max_length=0.3)
    found = find_container(points, segments, MODEL)
    # The box model has no negative evidence against other pairs (the far wheels with a
    # container beyond them), but the true pose is rejected.
    assert found is None or math.hypot(found.x - pose[0], found.y - pose[1]) > 0.3
    # Without the clutter the same container is found.
    ranges = simulated_scan(_boxes(pose, MODEL))
    points = scan_points(ranges, ANGLES)
    segments = filter_segments(segment_scan(points, 0.15), max_length=0.3)
    assert find_container(points, segments, MODEL) is not None


def test_from_beneath_the_container_all_pairs_are_tried():
    # The scanner inside the footprint: the wheels ahead are the container's far wheels.
    pose = (0.2, 0.0, 0.0)
    ranges = simulated_scan(_boxes(pose, MODEL))
    points = scan_points(ranges, ANGLES)
    segments = filter_segments(segment_scan(points, 0.15), max_length=0.3)
    found = find_container(points, segments, MODEL)
    assert found is not None
    assert math.hypot(found.x - pose[0], found.y - pose[1]) < 0.06


def test_wrongly_spaced_wheels_are_rejected():
    wide = ContainerModel(width=1.2, length=0.8, wheel_width=0.05, wheel_length=0.1)
    ranges = simulated_scan(_boxes((2.0, 0.0, 0.0), MODEL))
    points = scan_points(ranges, ANGLES)
    segments = filter_segments(segment_scan(points, 0.15), max_length=0.3)
    assert find_container(points, segments, wide) is None


def test_jump_distance_splits_at_jumps_only():
    ranges = [1.0, 1.02, 1.04, 1.5, 1.52, np.inf, 1.53, 3.0]
    assert jump_distance_labels(ranges, 0.1).tolist() == [0, 0, 0, 1, 1, -1, 2, 3]


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.tuples(st.floats(0.5, 8.0), st.integers(1, 10)), min_size=1, max_size=12),
    st.floats(0.05, 0.3),
)
def test_segments_are_the_runs_between_jumps(runs, threshold):
    # Piecewise constant ranges with a small ramp inside each run.
    values, expected = [], []
    label = -1
    previous = None
    for level, n in runs:
        ramp = level + np.arange(n) * threshold * 0.1
        if previous is None or abs(ramp[0] - previous) >= threshold:
            label += 1
        values.extend(ramp.tolist())
        expected.extend([label] * n)
        previous = ramp[-1]
    assert jump_distance_labels(values, threshold).tolist() == expected


def test_segment_scan_on_points():
    pts = np.array([[1.0, 0.0], [1.0, 0.1], [np.nan, np.nan], [1.0, 0.3], [2.0, 0.3]])
    segs = segment_scan(pts, 0.15)
    assert [s.tolist() for s in segs] == [[[1.0, 0.0], [1.0, 0.1]], [[1.0, 0.3]], [[2.0, 0.3]]]


def test_filter_scan_removes_a_robot_but_keeps_the_wall():
    # A wall at 3 m, a robot of 0.4 m standing 1 m in front of it.
    angles = np.radians(np.arange(-60.0, 60.0, 0.5))
    ranges = 3.0 / np.cos(angles)
    robot = np.abs(np.tan(angles)) < 0.2  # |y| < 0.2 at x = 1
    ranges = np.where(robot, 1.0 / np.cos(angles), ranges)
    out = filter_scan(ranges, angles, threshold=0.1, min_length=1.2)
    assert np.isnan(out[robot]).all()
    assert np.isfinite(out[~robot]).all()


def test_midrange_is_the_bounding_box_centre():
    assert segment_midrange([[0.0, 0.0], [0.1, 0.0], [1.0, 2.0]]).tolist() == [0.5, 1.0]


def test_bad_input_raises_parameter_error():
    with pytest.raises(ParameterError, match="threshold"):
        jump_distance_labels([1.0, 2.0], 0.0)
    with pytest.raises(ParameterError, match="same length"):
        scan_points([1.0], [0.0, 1.0])
    with pytest.raises(ParameterError, match="smaller than the container"):
        ContainerModel(width=0.5, length=0.8, wheel_width=0.6, wheel_length=0.1)
    with pytest.raises(ParameterError, match=r"\(N, 2\)"):
        find_container(np.zeros((3, 3)), [], MODEL)
