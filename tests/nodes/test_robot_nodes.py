"""Perception and control nodes on the simulated worlds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from petriflow.check import Verdict, check_deadlock
from petriflow.compile import compile_graph
from petriflow.geometry import Pose
from petriflow.graph import Graph
from petriflow.messages import LaserScan, RobotState
from petriflow.nodes.following import LiftParams, MoveParams, Twist
from petriflow.nodes.robot_nodes import (
    ContainerDetector,
    ControlLift,
    MoveRobot,
    PathFollower,
    PathPlanner,
    PayloadApproach,
    PersonDetector,
    diff_drive,
)
from petriflow.runtime import Runtime, SimClock
from petriflow.sim import LaserScanner, patsy_hall, person_corridor


def _scan(world: object, pose: Pose) -> LaserScan:
    laser = LaserScanner(max_range=8.0)
    ranges = laser.scan(world, pose)  # type: ignore[arg-type]
    return LaserScan(0.0, ranges, laser.angles, Pose(pose.x, pose.y, pose.theta))


def test_container_detector_finds_the_container_from_the_pickup_pose() -> None:
    hall = patsy_hall()
    found = ContainerDetector().process(_scan(hall, hall.location("pickup")))
    truth = hall.location("container")
    assert found is not None
    assert math.hypot(found.x - truth.x, found.y - truth.y) < 0.1
    assert abs(math.sin(found.theta - truth.theta)) < 0.1
    empty = hall.evolve(containers=())
    assert ContainerDetector().process(_scan(empty, hall.location("pickup"))) is None


def test_person_detector_finds_the_legs_ahead() -> None:
    corridor = person_corridor()
    person = corridor.people[0].pose(0.0)
    found = PersonDetector().process(_scan(corridor, corridor.location("start")))
    assert found is not None and math.hypot(found.x - person.x, found.y - person.y) < 0.15


def _state(x: float, y: float, theta: float = 0.0, lift: float = 0.0) -> RobotState:
    return RobotState(0.0, Pose(x, y, theta), (0.0, 0.0, 0.0), lift)


class _Active:
    """Stands in for the runtime: the behaviour is active, triggers are recorded."""

    def __init__(self, node: object) -> None:
        self.events: list[tuple[str, object]] = []
        node.is_active = lambda: True  # type: ignore[attr-defined]
        node.trigger = lambda e, v=None: self.events.append((e, v))  # type: ignore[attr-defined]


def test_planner_plans_around_obstacles_and_reports_no_path() -> None:
    grid = np.zeros((20, 20), dtype=bool)
    grid[10, :15] = True
    planner = PathPlanner(goal=(1.5, 0.5), grid=grid, resolution=0.1, standoff=0.0)
    seen = _Active(planner)
    path = planner.process(_state(0.5, 0.5))
    assert path is not None and np.allclose(path[0], [0.5, 0.5])
    assert np.allclose(path[-1], [1.5, 0.5]) and path[:, 1].max() > 1.5
    grid[10, :] = True
    blocked = PathPlanner(goal=(1.5, 0.5), grid=grid, resolution=0.1)
    seen = _Active(blocked)
    assert blocked.process(_state(0.5, 0.5)) is None and seen.events[0][0] == "no_path"
    forward = PathPlanner(goal=(0.0, 0.5), grid=np.zeros((20, 20), dtype=bool),
                          resolution=0.1, forward_only=True)
    seen = _Active(forward)
    assert forward.process(_state(1.0, 0.5)) is None and seen.events[0][0] == "no_path"


def test_follower_steers_along_the_path_until_done_or_preempted() -> None:
    f = PathFollower()
    seen = _Active(f)
    path = np.array([[0.0, 0.0], [2.0, 0.0]])
    cmd = f.process(_state(0.0, 0.2), path)
    assert cmd is not None and cmd.vx > 0 and cmd.vy < 0
    assert f.process(_state(2.0, 0.0)) == Twist(0.0, 0.0, 0.0)
    assert seen.events == [("done", (2.0, 0.0))]
    f.process(_state(0.0, 0.0), path)
    f.preempt("stop")
    assert f.process(_state(0.5, 0.0)) is None and seen.events[-1][0] == "done"


def test_diff_drive_turns_before_driving() -> None:
    assert diff_drive(Twist(1.0, 0.0, 0.0)) == Twist(1.0, 0.0, 0.0)
    back = diff_drive(Twist(-1.0, 0.0, 0.0))
    assert back.vx == 0.0 and back.omega == 1.0


def test_approach_lift_and_move_finish_their_task() -> None:
    a = PayloadApproach()
    seen = _Active(a)
    # a detection built on the far wheel pair points at the robot: it is turned round
    cmd = a.process(_state(0.0, 0.0), Pose(3.0, 0.0, math.pi))
    assert cmd is not None and cmd.vx > 0 and abs(cmd.omega) < 1e-9
    assert a.process(_state(3.0, 0.0)) == Twist(0.0, 0.0, 0.0) and seen.events[0][0] == "done"
    lift = ControlLift(lift=LiftParams(up=0.05))
    seen = _Active(lift)
    assert lift.process(_state(0, 0, lift=0.0)) > 0 and not seen.events
    lift.process(_state(0, 0, lift=0.05))
    assert seen.events[0][0] == "done"
    move = MoveRobot(move=MoveParams(distance=1.0, direction=math.pi))
    seen = _Active(move)
    assert move.process(_state(0.0, 0.0)).vx < 0
    move.process(_state(-1.0, 0.0))
    assert seen.events[0][0] == "done"


def test_behaviours_hand_on_the_activity_in_a_graph() -> None:
    from petriflow.nodes.generic import StaticValue, first_of
    from petriflow.robots import OdometrySource, SimLink, VelocityCommand, bind
    from petriflow.sim import OmniRobot, Simulation, World

    sim = Simulation(World())
    sim.add_robot("r", OmniRobot(max_accel=math.inf))
    link = SimLink(sim, dt=0.1)
    g = Graph("moves", level="afg")
    g.add_init()
    odom = g.add(bind(OdometrySource, link, "r", rate=10.0), "odom")
    ahead = g.add(MoveRobot, "ahead", move=MoveParams(distance=1.0, speed=0.5))
    back = g.add(MoveRobot, "back", move=MoveParams(distance=0.5, direction=math.pi))
    lift = g.add(ControlLift, "lift")
    pick = g.add(first_of(2), "pick")
    drive = g.add(bind(VelocityCommand, link, "r"), "drive")
    _ = g.add(StaticValue, "unused", value=1)
    for b in (ahead, back, lift):
        g.connect(odom.state, b.state)
    g.connect(ahead.command, pick.in0)
    g.connect(back.command, pick.in1)
    g.connect(pick.out, drive.command)
    g.connect("*init", ahead.start, active=True)
    g.connect(ahead.done, back.start, active=True)
    g.connect(back.done, lift.start, active=True)
    assert check_deadlock(compile_graph(g, colours=True)).verdict is Verdict.HOLDS
    rt = Runtime(g, clock=SimClock(), rates={"unused": 1.0})
    rt.run(duration=8.0)
    assert rt.active_nodes() == {"lift"}
    assert sim.robot("r").pose.x == pytest.approx(0.5, abs=0.1)
