"""Tests of petriflow.sim._robots: exact motion integration and velocity/acceleration limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.errors import SimError
from petriflow.sim import DiffDriveRobot, OmniRobot, Pose

speeds = st.floats(-3.0, 3.0, allow_nan=False)
steps = st.floats(0.01, 0.5)


@pytest.mark.parametrize("dt", [0.01, 0.1, 0.37])
def test_diff_drive_with_constant_omega_drives_a_circle(dt):
    v, omega = 0.6, 0.5
    robot = DiffDriveRobot(pose=Pose(1.0, -2.0, 0.3), max_accel=math.inf, max_alpha=math.inf)
    radius = v / omega
    # the centre is to the left of the start pose
    centre = np.array([1.0 - radius * math.sin(0.3), -2.0 + radius * math.cos(0.3)])
    period = 2 * math.pi / omega
    n = round(period / dt)
    for _ in range(n):
        robot = robot.step((v, omega), dt)
        assert math.hypot(robot.pose.x - centre[0], robot.pose.y - centre[1]) == pytest.approx(
            radius, abs=1e-9
        )
    # after n steps the heading has turned by omega * n * dt exactly
    assert math.cos(robot.pose.theta - (0.3 + omega * n * dt)) == pytest.approx(1.0)


def test_omni_translating_while_turning_is_still_a_circle():
    # constant body twist (vx, vy, omega): the robot's origin circles with r = |v| / omega
    robot = OmniRobot(max_accel=math.inf, max_alpha=math.inf)
    vx, vy, omega = 0.3, 0.4, 1.0
    xs = []
    for _ in range(200):
        robot = robot.step((vx, vy, omega), 0.05)
        xs.append((robot.pose.x, robot.pose.y))
    pts = np.array(xs)
    centre = np.array([-vy / omega, vx / omega])  # the start velocity turned left by 90 degrees
    assert np.hypot(*(pts - centre).T) == pytest.approx(0.5, abs=1e-9)


def test_omni_moves_in_its_own_frame():
    robot = OmniRobot(pose=Pose(0.0, 0.0, math.pi / 2), max_accel=math.inf)
    robot = robot.step((0.0, 1.0, 0.0), 1.0)  # "left" of a robot facing +y is -x
    assert (robot.pose.x, robot.pose.y) == pytest.approx((-1.0, 0.0))


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(speeds, speeds, steps), min_size=1, max_size=30))
def test_diff_drive_respects_its_limits(commands):
    robot = DiffDriveRobot()
    for v, omega, dt in commands:
        before = robot
        robot = robot.step((v, omega), dt)
        nv, nomega = robot.velocity
        assert abs(nv) <= robot.max_speed + 1e-12
        assert abs(nomega) <= robot.max_omega + 1e-12
        assert abs(nv - before.velocity[0]) <= robot.max_accel * dt + 1e-12
        assert abs(nomega - before.velocity[1]) <= robot.max_alpha * dt + 1e-12
        assert robot.pose.distance(before.pose) <= robot.max_speed * dt + 1e-12


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(speeds, speeds, speeds, steps), min_size=1, max_size=30))
def test_omni_respects_its_limits(commands):
    robot = OmniRobot()
    for vx, vy, omega, dt in commands:
        before = robot
        robot = robot.step((vx, vy, omega), dt)
        nvx, nvy, nomega = robot.velocity
        bvx, bvy, bomega = before.velocity
        assert math.hypot(nvx, nvy) <= robot.max_speed + 1e-12
        assert abs(nomega) <= robot.max_omega + 1e-12
        assert math.hypot(nvx - bvx, nvy - bvy) <= robot.max_accel * dt + 1e-12
        assert abs(nomega - bomega) <= robot.max_alpha * dt + 1e-12
        assert robot.pose.distance(before.pose) <= robot.max_speed * dt + 1e-12


def test_speed_limit_keeps_the_direction_and_acceleration_ramps_up():
    robot = OmniRobot(max_speed=1.0, max_accel=math.inf).step((3.0, 4.0, 0.0), 0.1)
    assert robot.velocity[:2] == pytest.approx((0.6, 0.8))
    ramp = DiffDriveRobot(max_accel=0.5)
    speeds_seen = []
    for _ in range(5):
        ramp = ramp.step((1.0, 0.0), 0.5)
        speeds_seen.append(ramp.velocity[0])
    assert speeds_seen == pytest.approx([0.25, 0.5, 0.75, 1.0, 1.0])


def test_robots_are_values():
    robot = DiffDriveRobot()
    moved = robot.step((0.5, 0.0), 1.0)
    assert robot.pose == Pose() and moved.pose != Pose()
    with pytest.raises(AttributeError):
        robot.pose = Pose(1, 1)  # type: ignore[misc]


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: DiffDriveRobot().step((1.0,), 0.1), r"\(v, omega\): 2 numbers, got 1"),
        (lambda: OmniRobot().step("fast", 0.1), r"must be \(vx, vy, omega\)"),
        (lambda: OmniRobot().step((0, 0, math.nan), 0.1), r"command\[2\] must be a finite"),
        (lambda: DiffDriveRobot().step((0, 0), 0.0), r"dt must be > 0"),
        (lambda: DiffDriveRobot(max_speed=-1.0), r"DiffDriveRobot\.max_speed must be > 0"),
        (lambda: OmniRobot(pose=(0, 0, 0)), r"OmniRobot\.pose must be a Pose"),
    ],
)
def test_bad_commands_and_limits_are_named(call, message):
    with pytest.raises(SimError, match=message):
        call()
