"""The PATSY AGV container mission of figure 8.4 as an activity flow graph.

A low differential-drive AGV fetches a payload container in :func:`petriflow.sim.
patsy_hall` and brings it to the drop-off.  One source, the odometry (``odom``, 10 Hz),
clocks the whole graph; the laser and the depth camera are read on its ticks.  The
perception of chapter 6 runs all the time: the container detection on the laser
(``payload``, section 6.6) and the obstacle detection on the depth camera (``obstacles``,
section 6.5), whose distance slows the path followers (equation 4.5).  The activity walks
through the mission of figure 8.4:

``*init`` -> ``plan_pickup`` (path to the pick-up pose) -> ``to_pickup`` (path follower)
-> ``approach`` (payload approach, section 6.7, until beneath the container: "Eat
container") -> ``lift_up`` -> ``back_out`` (MoveRobot, 1.6 m back, out between the
wheels) -> ``plan_drop`` -> ``to_drop`` -> ``lift_down`` -> ``mission``
(mission control: the mission is finished).  A planner that finds no path hands the
activity to ``mission`` too, which then reports the failure.

``petriflow run examples/patsy_mission.py --sim-clock --duration 75`` runs it and prints
the mission's progress; ``python examples/patsy_mission.py --plot run.png`` runs it to the
end and draws the trajectory.  ``petriflow check examples/patsy_mission.py --property
deadlock`` proves it deadlock-free over 555,290 markings of the reduced search (about 8
minutes; the tests' ``slow`` proof); ``examples/patsy.py`` stays the small design sketch
the README checks.  ``petriflow deploy examples/patsy_mission.py --parts
examples/patsy_parts.toml -o patsy.yml`` and ``dora run patsy.yml`` run it as two processes,
the AGV with its simulation and its control, on the wall clock (the README's section on
deployment).
"""

from __future__ import annotations

import functools
import math
import sys
from typing import Any

from petriflow.cli import run_mission_main
from petriflow.graph import Graph, Input, Node, slot
from petriflow.messages import RobotState
from petriflow.nodes.following import ApproachParams, FollowerParams, LiftParams, MoveParams
from petriflow.nodes.generic import Throttle, first_of
from petriflow.nodes.robot_nodes import (
    ContainerDetector,
    ControlLift,
    MoveRobot,
    ObstacleDetector,
    PathFollower,
    PathPlanner,
    PayloadApproach,
)
from petriflow.robots import (
    DepthReader,
    LaserReader,
    LiftCommand,
    Mission,
    OdometrySource,
    SimLink,
    VelocityCommand,
    bind,
    occupancy_grid,
)
from petriflow.sim import DepthCamera, DiffDriveRobot, LaserScanner, Simulation, patsy_hall

#: Simulated seconds the mission may take.
MISSION_TIME = 120.0


class MissionControl(Node):
    """Mission control of figure 8.4: reports where the AGV is every ``period`` seconds
    and ends the mission when the activity comes back to it (``complete``)."""

    state = Input(RobotState)
    link: SimLink | None = None

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self._next = 0.0
        self._stage = ""

    def _link(self) -> SimLink:
        link = type(self).link
        if link is None:
            raise AssertionError("MissionControl is bound to no link")
        return link

    @slot
    def complete(self, message: Any) -> None:
        """The last behaviour handed the activity back: the mission is over."""
        if isinstance(message, float):
            self._link().finish(f"container delivered, lift at {message:.3f} m")
        else:
            self._link().finish(f"mission aborted: no path to {message}")

    def process(self, state: RobotState) -> None:
        if state.time >= self._next:
            self._next += 5.0
            self._link().report(f"AGV at ({state.pose.x:5.2f}, {state.pose.y:5.2f}), "
                                f"lift {state.lift:.3f} m")


@functools.cache
def _grids() -> tuple[Any, Any, tuple[float, float]]:
    """The planners' maps of the hall, with the container and (carried) without; computed
    once, since every cell asks the world whether a robot there would collide."""
    hall = patsy_hall()
    with_container, origin = occupancy_grid(hall, 0.2, clearance=0.45, height=0.25)
    carried, _ = occupancy_grid(hall.evolve(containers=()), 0.2, clearance=0.45, height=0.25)
    return with_container, carried, origin


def build(echo: Any = None) -> tuple[Graph, SimLink]:
    """A fresh simulation of the hall and the mission graph that drives the AGV in it."""
    hall = patsy_hall()
    sim = Simulation(hall, seed=2)
    sim.add_robot("agv", DiffDriveRobot(pose=hall.location("start"), radius=0.18))
    link = SimLink(sim, dt=0.1, echo=echo)
    link.mount("agv", "laser", LaserScanner(max_range=8.0))
    link.mount("agv", "camera", DepthCamera(columns=24, rows=18, tilt=math.radians(20)))
    with_container, carried, origin = _grids()
    pickup, drop = hall.location("pickup"), hall.location("drop_off")
    control = type("MissionControl", (MissionControl,), {"link": link,
                                                          "__module__": __name__})

    g = Graph("patsy_mission", level="afg")
    g.add_init()
    odom = g.add(bind(OdometrySource, link, "agv", rate=10.0), "odom")
    laser = g.add(bind(LaserReader, link, "agv", sensor="laser"), "laser")
    camera = g.add(bind(DepthReader, link, "agv", sensor="camera"), "camera")
    drive = g.add(bind(VelocityCommand, link, "agv"), "drive")
    lift = g.add(bind(LiftCommand, link, "agv"), "lift")
    # the behaviours of which (by activity) one is in charge meet before the actuators
    motion, lifting = g.add(first_of(4), "motion"), g.add(first_of(2), "lifting")
    g.connect(motion.out, drive.command)
    g.connect(lifting.out, lift.speed)
    payload = g.add(ContainerDetector, "payload")
    obstacles = g.add(ObstacleDetector, "obstacles", half_width=0.3)
    mission = g.add(control, "mission")
    g.connect(odom.state, laser.tick)
    # the camera runs at a third of the odometry's rate: ⊥ ticks skip it (and the
    # obstacle detection), the followers keep going without an obstacle distance
    every_third = g.add(Throttle, "every_third", n=3)
    g.connect(odom.state, every_third.value)
    g.connect(every_third.out, camera.tick)
    g.connect(laser.scan, payload.scan)
    g.connect(camera.frame, obstacles.frame)
    g.connect(odom.state, mission.state)

    follow = FollowerParams(nominal_speed=0.6, goal_tolerance=0.2, obstacle_gain=0.1)
    legs = {"pickup": ((pickup.x, pickup.y), with_container),
            "drop": ((drop.x, drop.y), carried)}
    followers = {}
    for name, (goal, grid) in legs.items():
        planner = g.add(PathPlanner, f"plan_{name}", goal=goal, grid=grid, origin=origin,
                        resolution=0.2)
        follower = g.add(PathFollower, f"to_{name}", follower=follow, differential=True,
                         dt=0.1)
        g.connect(odom.state, planner.state)
        g.connect(odom.state, follower.state)
        g.connect(obstacles.distance, follower.obstacle)
        g.connect(planner.path, follower.path, active=True)
        g.connect(follower.command, motion[f"in{len(followers)}"])
        g.connect(planner.no_path, mission.complete, active=True)
        followers[name] = (planner, follower)
    approach = g.add(PayloadApproach, "approach", approach=ApproachParams(
        v_max=0.2, length=1.5, kc=3.0, tolerance=0.05), trailer=0.4, wheelbase=0.3)
    lift_up = g.add(ControlLift, "lift_up", lift=LiftParams(up=0.05))
    back_out = g.add(MoveRobot, "back_out", move=MoveParams(distance=1.6, direction=math.pi,
                                                            speed=0.2))
    g.connect(odom.state, back_out.state)
    g.connect(back_out.command, motion.in3)
    lift_down = g.add(ControlLift, "lift_down", lift=LiftParams(up=0.05), raise_lift=False)
    g.connect(odom.state, approach.state)
    g.connect(payload.container, approach.container)
    g.connect(approach.command, motion.in2)
    for i, controller in enumerate((lift_up, lift_down)):
        g.connect(odom.state, controller.state)
        g.connect(controller.speed, lifting[f"in{i}"])

    g.connect("*init", followers["pickup"][0].start, active=True)
    g.connect(followers["pickup"][1].done, approach.start, active=True)
    g.connect(approach.done, lift_up.start, active=True)
    g.connect(lift_up.done, back_out.start, active=True)
    g.connect(back_out.done, followers["drop"][0].start, active=True)
    g.connect(followers["drop"][1].done, lift_down.start, active=True)
    g.connect(lift_down.done, mission.complete, active=True)
    return g, link


MISSION = Mission(build, MISSION_TIME)
graph, link = MISSION.prepare()


def main(argv: list[str] | None = None) -> int:
    """Run the mission to its end; ``--plot FILE`` draws the trajectory."""
    return run_mission_main(MISSION, __doc__ or "", argv)


if __name__ == "__main__":
    sys.exit(main())
