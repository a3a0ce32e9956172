"""A small mission for the deployment tests: an omnidirectional robot told to drive on at
0.5 m/s by a controller (``ahead``), whose mission control (``control``) finishes the
mission once the robot is 0.4 m out, about a second after the start."""

from __future__ import annotations

from typing import Any

from petriflow.graph import Graph, Input, Node, Output
from petriflow.messages import RobotState
from petriflow.nodes.following import Twist
from petriflow.robots import Mission, OdometrySource, SimLink, VelocityCommand, bind
from petriflow.sim import OmniRobot, Simulation, World

#: where the mission is over (metres along x)
GOAL = 0.4


class Ahead(Node):
    """Drive on along x."""

    state = Input(RobotState)
    command = Output(Twist)

    def process(self, state: RobotState) -> Twist:
        return Twist(0.5, 0.0, 0.0)


class Control(Node):
    """Finish the mission once the robot is :data:`GOAL` out."""

    state = Input(RobotState)
    link: SimLink | None = None

    def process(self, state: RobotState) -> None:
        link = type(self).link
        if link is not None and state.pose.x >= GOAL:
            link.finish(f"out at x = {state.pose.x:.2f} m")


def build(echo: Any = None) -> tuple[Graph, SimLink]:
    """The simulation and the graph that drives its robot."""
    link = SimLink(Simulation(World()), dt=0.05, echo=echo)
    link.sim.add_robot("r", OmniRobot())
    control = type("Control", (Control,), {"link": link, "__module__": __name__})
    g = Graph("tiny_mission")
    odom = g.add(bind(OdometrySource, link, "r", rate=20.0), "odom")
    drive = g.add(bind(VelocityCommand, link, "r"), "drive")
    ahead = g.add(Ahead, "ahead")
    g.connect(odom.state, ahead.state)
    g.connect(ahead.command, drive.command)
    g.connect(odom.state, g.add(control, "control").state)
    return g, link


MISSION = Mission(build, 30.0)
graph, link = MISSION.prepare(echo=None)
