"""Sensor sources and actuator sinks on a shared simulation."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from petriflow.check import Verdict, check_deadlock
from petriflow.compile import compile_graph
from petriflow.errors import GraphError, SimError
from petriflow.graph import Graph, Input, Node, Output
from petriflow.messages import LaserScan, RobotState, StationRequest, StationView
from petriflow.nodes.following import Twist
from petriflow.nodes.generic import StaticValue, first_of
from petriflow.robots import (
    DepthReader,
    LaserReader,
    LaserSource,
    LiftCommand,
    OdometrySource,
    SimLink,
    StationReader,
    StationSignal,
    VelocityCommand,
    bind,
    occupancy_grid,
    run_mission,
)
from petriflow.runtime import Runtime, SimClock
from petriflow.sim import (
    CubeOperators,
    DepthCamera,
    LaserScanner,
    OmniRobot,
    Pose,
    Simulation,
    Wall,
    World,
)
from tests.common_nodes import Collect


def _link() -> SimLink:
    sim = Simulation(World(walls=[Wall((4, -3), (4, 3))]), seed=0)
    sim.add_robot("r", OmniRobot(max_accel=math.inf))
    link = SimLink(sim, dt=0.1)
    link.mount("r", "laser", LaserScanner(angle_min=-0.2, angle_max=0.2,
                                          resolution=0.1))
    link.mount("r", "cam", DepthCamera(columns=4, rows=3))
    return link


def test_sources_read_the_simulation_at_their_rates_on_the_runtime_clock() -> None:
    link = _link()
    g = Graph("sense")
    odom = g.add(bind(OdometrySource, link, "r", rate=5.0), "odom")
    laser = g.add(bind(LaserSource, link, "r", sensor="laser", rate=2.0), "laser")
    cam = g.add(bind(DepthReader, link, "r", sensor="cam"), "cam")
    a, b, c = g.add(Collect, "a"), g.add(Collect, "b"), g.add(Collect, "c")
    g.connect(odom.state, a.x)
    g.connect(odom.state, cam.tick)
    g.connect(cam.frame, c.x)
    g.connect(laser.scan, b.x)
    assert check_deadlock(compile_graph(g, colours=True)).verdict is Verdict.HOLDS
    rt = Runtime(g, clock=SimClock())
    rt.run(duration=2.0)
    states, scans = rt._live["a"].obj.seen, rt._live["b"].obj.seen
    assert len(states) == 11 and len(scans) == 5 and len(rt._live["c"].obj.seen) == 11
    assert all(isinstance(s, RobotState) for s in states)
    scan = scans[0]
    assert isinstance(scan, LaserScan) and scan.ranges.shape == scan.angles.shape == (5,)
    assert scan.ranges[2] == pytest.approx(4.0)
    assert link.sim.time == pytest.approx(2.0)


def test_actuators_drive_the_robot_and_the_lift() -> None:
    link = _link()
    g = Graph("act")
    odom = g.add(bind(OdometrySource, link, "r", rate=10.0), "odom")
    go = g.add(StaticValue, "go", value=Twist(0.5, 0.0, 0.0))
    up = g.add(StaticValue, "up", value=0.01)
    pick = g.add(first_of(1), "pick")
    drive = g.add(bind(VelocityCommand, link, "r"), "drive")
    lift = g.add(bind(LiftCommand, link, "r"), "lift")
    keep = g.add(Collect, "keep")
    g.connect(odom.state, keep.x)
    g.connect(go.out, pick.in0)
    g.connect(pick.out, drive.command)
    g.connect(up.out, lift.speed)
    rates = {"go": 10.0, "up": 10.0}
    rt = Runtime(g, clock=SimClock(), rates=rates)
    rt.run(duration=2.05)
    assert link.sim.robot("r").pose.x == pytest.approx(1.0, abs=0.06)
    assert link.lift == pytest.approx(0.02, abs=1e-3)
    assert rt._live["keep"].obj.seen[-1].lift == pytest.approx(link.lift, abs=2e-3)


class Asker(Node):
    """Signals on every view until the view shows a cube; looks once it has one."""

    view = Input(StationView)
    request = Output(StationRequest)

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.seen: list[StationView] = []

    def process(self, view: StationView) -> StationRequest:
        self.seen.append(view)
        return StationRequest(signal=view.hopper is None, look=view.hopper is not None)


def test_the_operators_serve_a_robot_only_through_the_station_ports() -> None:
    link = _link()
    ops = CubeOperators(Pose(-0.3, 0.0, 0.0), {1: Pose(2.0, 0.0, math.pi),
                                              2: Pose(0.0, 9.0, 0.0)},
                        cubes=[1], known=(2,), service=0.95)
    link.sim.add_operators("r", ops)
    g = Graph("stations")
    odom = g.add(bind(OdometrySource, link, "r", rate=10.0), "odom")
    view = g.add(bind(StationReader, link, "r"), "view")
    ask = g.add(Asker, "ask")
    signal = g.add(bind(StationSignal, link, "r"), "signal")
    g.connect(odom.state, view.tick)
    g.connect(view.view, ask.view)
    g.connect(ask.request, signal.request)
    assert check_deadlock(compile_graph(g, colours=True)).verdict is Verdict.HOLDS
    rt = Runtime(g, clock=SimClock())
    rt.run(duration=1.55)
    seen = rt._live["ask"].obj.seen
    assert all(v.filling == ops.filling for v in seen)
    # served at 1.0 s (the first signal after the service time); the view shows it one
    # message later, when the robot stopped signalling and looked
    assert [(round(v.time, 2), v.hopper) for v in seen[9:13]] == [
        (0.9, None), (1.0, None), (1.1, 1), (1.2, 1)]
    assert ops.hopper == 1 and ops.known == {1, 2}  # the look at 1.1 s saw sign 1
    assert seen[11].signs == ((2, Pose(0.0, 9.0, 0.0)),)
    assert seen[12].signs == ((1, Pose(2.0, 0.0, math.pi)), (2, Pose(0.0, 9.0, 0.0)))


@pytest.mark.parametrize("node_type", [StationReader, StationSignal])
def test_the_station_nodes_bind_only_to_a_robot_with_operators(node_type: type) -> None:
    with pytest.raises(SimError, match="robot 'r' has no station operators in the "
                                       "simulation"):
        bind(node_type, _link(), "r")


def test_binding_refuses_what_the_simulation_does_not_have() -> None:
    link = _link()
    with pytest.raises(SimError, match="no robot 'x'"):
        bind(OdometrySource, link, "x")
    with pytest.raises(GraphError, match=r"no sensor 'sonar'.*its sensors are: laser, cam"):
        bind(LaserReader, link, "r", sensor="sonar")
    with pytest.raises(GraphError, match="rate -1 is not a positive number"):
        bind(OdometrySource, link, "r", rate=-1)
    with pytest.raises(GraphError, match="is not bound to a simulation"):
        OdometrySource()
    with pytest.raises(GraphError, match="needs a Simulation"):
        SimLink("world")  # type: ignore[arg-type]


def test_the_link_follows_a_clock_with_any_origin_and_holds_the_lift_in_range() -> None:
    link = _link()
    link.lift_speed = 1.0
    link.sync(1000.0)
    link.sync(1000.5)
    assert link.sim.time == pytest.approx(0.5)
    assert link.lift == link.lift_max
    link.finish("done")
    link.finish("again")
    assert link.finished and link.log == [(0.5, "done")]


def test_occupancy_grid_marks_cells_near_obstacles() -> None:
    world = World(walls=[Wall((0, 0), (4, 0)), Wall((0, 2), (4, 2))])
    grid, origin = occupancy_grid(world, 0.5, clearance=0.3, height=1.0)
    assert origin == (0.0, 0.0) and grid.shape == (8, 4)
    assert grid[:, 0].all() and grid[:, 3].all() and not grid[:, 1:3].any()


class Stopper(Node):
    """Finishes the mission once the robot passed x = 0.5."""

    state = Input(RobotState)
    out = Output(int, emits="never")
    link: SimLink | None = None

    def process(self, state: RobotState) -> None:
        if state.pose.x > 0.5 and type(self).link is not None:
            type(self).link.finish()  # type: ignore[union-attr]


def test_run_mission_stops_when_the_mission_is_finished() -> None:
    link = _link()
    link.sim.command("r", (1.0, 0.0, 0.0))
    g = Graph("m")
    odom = g.add(bind(OdometrySource, link, "r", rate=10.0), "odom")
    stop = g.add(type("Stopper", (Stopper,), {"link": link}), "stop")
    g.connect(odom.state, stop.state)
    assert run_mission(Runtime(g, clock=SimClock()), link, duration=30.0, chunk=0.25)
    assert link.sim.time < 1.0
    assert np.isclose(link.log[0][0], link.sim.time, atol=0.3)
    assert link.sim.robot("r").pose == link.sim.robot("r").pose.compose(Pose())
