"""Tests of petriflow.nodes.following: the path follower and the behaviours, in closed loop."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.errors import ParameterError
from petriflow.geometry import Pose
from petriflow.nodes.following import (
    STOP,
    ApproachParams,
    FollowerParams,
    FollowerState,
    LiftParams,
    MoveParams,
    MoveToObstacleParams,
    PositionParams,
    Twist,
    approach_payload,
    control_lift,
    follow_path,
    move_robot,
    move_to_obstacle,
    position_to_target,
    project_onto_path,
    wrap_angle,
)


def _integrate(pose: Pose, cmd: Twist, dt: float) -> Pose:
    """An ideal omnidirectional base: robot-frame velocities for dt."""
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    return Pose(
        pose.x + (c * cmd.vx - s * cmd.vy) * dt,
        pose.y + (s * cmd.vx + c * cmd.vy) * dt,
        wrap_angle(pose.theta + cmd.omega * dt),
    )


@settings(max_examples=20, deadline=None)
@given(st.floats(-1.5, 1.5), st.floats(-math.pi, math.pi))
def test_follower_converges_onto_a_straight_path(offset, heading):
    path = np.array([[0.0, 0.0], [6.0, 3.0]])
    tangent = math.atan2(3.0, 6.0)
    n = np.array([-math.sin(tangent), math.cos(tangent)])
    start = np.array([0.5, 0.25]) + offset * n
    pose, state, dt = Pose(float(start[0]), float(start[1]), heading), FollowerState(), 0.05
    lateral = []
    for _ in range(400):
        step = follow_path(path, pose, state=state, dt=dt)
        lateral.append(abs(step.projection.lateral))
        if step.done:
            break
        pose, state = _integrate(pose, step.command, dt), step.state
    pr = project_onto_path(path, (pose.x, pose.y))
    # After 2 m of path the offset has decayed to millimetres and the heading follows.
    k = next(i for i, lat in enumerate(lateral) if i > 0 and lat < 0.005)
    assert k < 300
    assert max(lateral[k:]) < 0.01
    assert abs(pr.lateral) < 0.01
    assert abs(wrap_angle(pose.theta - tangent)) < 0.05


def test_follower_stops_at_the_goal():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    pose, state = Pose(0.0, 0.1, 0.0), FollowerState()
    for _ in range(2000):
        step = follow_path(path, pose, state=state, dt=0.05)
        if step.done:
            break
        pose, state = _integrate(pose, step.command, 0.05), step.state
    assert step.done and step.command == STOP
    assert math.hypot(pose.x - 1.0, pose.y - 1.0) <= 0.05


def test_speed_law_slows_for_curvature_obstacles_and_the_goal():
    straight = np.array([[0.0, 0.0], [10.0, 0.0]])
    zigzag = np.array([[0.0, 0.0], [0.3, 0.3], [0.6, 0.0], [0.9, 0.3], [10.0, 0.3]])
    pose = Pose(0.0, 0.0, 0.0)

    def speed(path, **kw):
        c = follow_path(path, pose, dt=0.1, **kw).command
        return math.hypot(c.vx, c.vy)

    free = speed(straight)
    assert free < FollowerParams().nominal_speed
    assert speed(zigzag) < free
    assert speed(straight, obstacle_distance=0.2) < free
    assert speed(np.array([[0.0, 0.0], [0.2, 0.0]])) < free
    # Equation 4.5 with omega = 0 and no curvature: v_n exp(-(K_o/d_o + K_g/d_g)).
    p = FollowerParams()
    expected = p.nominal_speed * math.exp(-(p.obstacle_gain / 2.0 + p.goal_gain / 10.0))
    assert abs(speed(straight, obstacle_distance=2.0) - expected) < 1e-12


def test_projection():
    pr = project_onto_path([[0, 0], [2, 0], [2, 2]], (2.5, 1.0))
    assert pr.segment == 1 and pr.point == (2.0, 1.0)
    assert pr.lateral == -0.5 and pr.arc == 3.0 and pr.remaining == 1.0
    with pytest.raises(ParameterError, match="zero length"):
        project_onto_path([[1, 1], [1, 1]], (0.0, 0.0))
    with pytest.raises(ParameterError, match="k >= 2"):
        project_onto_path([[1, 1]], (0.0, 0.0))


def test_move_robot_backs_up_one_metre():
    params = MoveParams(distance=1.0, direction=math.pi)
    start = Pose(2.0, 1.0, 0.5)
    pose = start
    for _ in range(500):
        step = move_robot(params, start, pose)
        if step.done:
            break
        pose = _integrate(pose, step.command, 0.05)
    assert step.done
    travelled = math.hypot(pose.x - start.x, pose.y - start.y)
    assert abs(travelled - 1.0) <= params.tolerance + 1e-9
    # Backwards along the start heading.
    assert (pose.x - start.x) * math.cos(0.5) + (pose.y - start.y) * math.sin(0.5) < 0


def _wall_scan(distance):
    angles = np.radians(np.arange(-90.0, 90.5, 0.5))
    with np.errstate(divide="ignore"):
        ranges = np.where(np.cos(angles) > 1e-9, distance / np.cos(angles), np.inf)
    return ranges, angles


def test_move_to_obstacle_stops_at_the_critical_distance():
    params = MoveToObstacleParams(stop_distance=0.05)
    x, wall = 0.0, 1.2
    for _ in range(2000):
        ranges, angles = _wall_scan(wall - x)
        step = move_to_obstacle(params, ranges, angles)
        if step.done:
            break
        x += step.command.vx * 0.02
    assert step.done
    assert 0.05 - 0.005 <= wall - x <= 0.05 + 1e-9


def test_move_to_obstacle_drives_on_without_a_wall():
    step = move_to_obstacle(MoveToObstacleParams(), [np.inf, 3.0], [0.0, math.pi / 2])
    assert not step.done and step.command.vx == MoveToObstacleParams().speed


@settings(max_examples=20, deadline=None)
@given(st.floats(-1.0, 1.0), st.floats(0.8, 2.0), st.floats(-1.0, 1.0))
def test_position_to_target_reaches_the_standoff_pose(dy, dx, dtheta):
    target = Pose(3.0, 1.0, math.pi)  # a sign on a wall, facing -x
    params = PositionParams(standoff=0.4)
    pose = Pose(3.0 - dx, 1.0 + dy, dtheta)
    for _ in range(1000):
        step = position_to_target(params, pose, target)
        if step.done:
            break
        pose = _integrate(pose, step.command, 0.05)
    assert step.done
    assert math.hypot(pose.x - 2.6, pose.y - 1.0) <= params.tolerance
    assert abs(wrap_angle(pose.theta)) <= params.angle_tolerance


def test_position_to_target_from_a_relative_detection():
    pose = Pose(1.0, 0.0, math.pi / 2)
    detection = Pose(1.0, 0.0, math.pi)  # 1 m ahead, facing the robot
    target = pose.compose(detection)
    assert math.isclose(target.x, 1.0, abs_tol=1e-12) and math.isclose(target.y, 1.0)
    step = position_to_target(PositionParams(standoff=0.5), pose, target)
    assert step.command.vx > 0 and abs(step.command.vy) < 1e-9


def test_lift_goes_up_then_reports_done():
    params = LiftParams()
    h, dt = 0.0, 0.05
    for _ in range(400):
        step = control_lift(params, h)
        if step.done:
            break
        assert 0 < step.speed <= params.max_speed
        h += step.speed * dt
    assert step.done and abs(h - params.up) <= params.tolerance
    down = control_lift(params, h, raise_lift=False)
    assert down.speed < 0 and not down.done


def _truck_trailer(base: Pose, container: Pose, wheelbase=0.5, hitch=1.0, dt=0.05):
    """Drive a car-like base pulling a trailer hinged at its origin until the law is done."""
    trailer_heading = base.theta
    params = ApproachParams()
    for _ in range(4000):
        c, s = math.cos(trailer_heading), math.sin(trailer_heading)
        trailer = Pose(base.x - hitch * c, base.y - hitch * s, trailer_heading)
        step = approach_payload(params, base, trailer, container)
        if step.done:
            return base, trailer_heading
        v, psi = step.speed, step.steering
        assert params.v_min <= v <= params.v_max and abs(psi) <= params.max_steering
        trailer_heading += v / hitch * math.sin(base.theta - trailer_heading) * dt
        base = Pose(
            base.x + v * math.cos(base.theta) * dt,
            base.y + v * math.sin(base.theta) * dt,
            base.theta + v * math.tan(psi) / wheelbase * dt,
        )
    raise AssertionError("the approach did not finish")


@pytest.mark.parametrize(
    "start",
    [Pose(0, 0, 0), Pose(0, 1.5, 0.5), Pose(0.5, -0.5, -0.3), Pose(0, 2.0, 0.0)],
)
def test_payload_approach_ends_beneath_the_container(start):
    container = Pose(8.0, 1.0, 0.3)
    base, trailer_heading = _truck_trailer(start, container)
    rel = container.relative(base)
    assert abs(rel.x) <= ApproachParams().tolerance + 0.01
    assert abs(rel.y) < 0.06
    assert abs(wrap_angle(trailer_heading - container.theta)) < 0.06


def test_payload_approach_switches_to_the_lateral_law_near_the_goal():
    p = ApproachParams()
    container = Pose(0.0, 0.0, 0.0)
    base = Pose(-0.5, 0.1, 0.0)  # closer than the AGV length: case B, psi = k_c e_y
    step = approach_payload(p, base, Pose(-1.5, 0.1, 0.0), container)
    assert math.isclose(step.steering, -p.kc * 0.1)
    assert math.isclose(step.speed, max(p.v_min, min(p.v_max, p.kv * 0.5)))
    assert approach_payload(p, Pose(0.0, 0.1, 0.0), base, container).done


def test_parameters_are_validated():
    with pytest.raises(ParameterError, match="nominal_speed"):
        FollowerParams(nominal_speed=-1.0)
    with pytest.raises(ParameterError, match="above"):
        LiftParams(up=0.0, down=0.1)
    with pytest.raises(ParameterError, match="dt"):
        follow_path([[0, 0], [1, 0]], Pose(0, 0, 0), dt=0.0)
