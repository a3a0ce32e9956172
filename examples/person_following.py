"""The person-following robot of figures 8.10 and 8.11 as an activity flow graph.

An omnidirectional robot follows a person down :func:`petriflow.sim.person_corridor`.
Perception runs all the time: a laser scan gives the person's legs (``detect``).  The
activity circulates through the high-level control of figure 8.11:

* ``track`` (an activity gate; "initially, the Person Detection node is activated", so it
  starts active) forwards the person it tracks; the one message it forwards while active
  hands the activity to ``fast_plan``;
* **Follow Fast** (figure 8.10b, flattened: ``fast_plan`` -> ``fast_follow``, with
  ``fast_delay``) plans a forward-only path towards the person and follows it at speed,
  until its end or until the delay preempts it after 1.5 s; then ``E_done,F`` returns the
  activity to ``track``;
* when no forward path exists, ``E_no path,F`` hands the activity to **Follow Slow**
  (``slow_plan`` -> ``slow_follow``, with ``slow_delay``), which plans in every direction
  and drives slower, until its path's end or its delay (:data:`SLOW_HOLD`); its ``done``
  and ``no_path`` return the activity to ``track``.

The two delays' events interleave freely in the model (tens of thousands of markings,
half a minute of search); ``petriflow check`` proves the graph deadlock-free and 1-safe
in a few seconds without exploring: no solution of the state equation is a dead marking,
and place invariants bound every place by one token.  The mission ends when the robot is
within 3 m of the corridor's end; ``petriflow run examples/person_following.py
--sim-clock`` runs it to that end (``--plot run.png`` draws the trajectory), as does
``python examples/person_following.py --plot run.png``.  ``build(heading=2.0)`` starts
the robot with its back half turned on the person: Follow Fast finds no path and
Follow Slow takes over until its delay preempts it.
"""

from __future__ import annotations

import functools
import math
import sys
from typing import Any

from petriflow.cli import run_mission_main
from petriflow.geometry import Pose
from petriflow.graph import Graph, Input, Node, Output, Param, slot
from petriflow.messages import RobotState
from petriflow.nodes.following import FollowerParams
from petriflow.nodes.generic import Delay, first_of
from petriflow.nodes.robot_nodes import PathFollower, PathPlanner, PersonDetector
from petriflow.robots import (
    LaserReader,
    Mission,
    OdometrySource,
    SimLink,
    VelocityCommand,
    bind,
    occupancy_grid,
)
from petriflow.sim import LaserScanner, OmniRobot, Simulation, person_corridor

#: Simulated seconds the mission may take (the person needs about 23 s to the end).
MISSION_TIME = 45.0

#: Seconds Follow Slow drives along a path before its delay preempts it.
SLOW_HOLD = 1.0


class Tracker(Node):
    """Object tracking of figure 8.11: keeps the last person seen and forwards it (an
    activity gate: only while active, so one message hands the activity on)."""

    activity = "gate"
    person = Input(Pose, optional=True)
    target = Output(Pose, emits="maybe")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self._last: Pose | None = None

    @slot
    def resume(self, message: Any) -> None:
        """Where the activity comes back from a Follow Person."""

    def process(self, person: Pose | None = None) -> Pose | None:
        if person is not None:
            self._last = person
        return self._last


class MissionWatch(Node):
    """Watches the robot: reports its progress and ends the mission near ``goal_x``."""

    goal_x = Param(26.0)
    state = Input(RobotState)
    link: SimLink | None = None

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self._next_report = 0.0

    def process(self, state: RobotState) -> None:
        link = type(self).link
        if link is None:
            raise AssertionError("MissionWatch is bound to no link")
        if state.time >= self._next_report:
            link.report(f"robot at x={state.pose.x:5.2f} m, y={state.pose.y:5.2f} m")
            self._next_report += 5.0
        if state.pose.x >= self.params["goal_x"]:
            link.finish(f"reached the corridor's end at x={state.pose.x:.2f} m")


@functools.cache
def _grid() -> tuple[Any, tuple[float, float]]:
    """The planners' map of the corridor (without the person); computed once."""
    return occupancy_grid(person_corridor().evolve(people=()), 0.1, clearance=0.35,
                          height=0.6)


def build(echo: Any = None, *, heading: float = 0.0) -> tuple[Graph, SimLink]:
    """A fresh simulation and the graph that drives it; the robot starts at ``heading``
    (radians; at 2.0 it sees the person behind its side, where Follow Fast finds no
    forward path)."""
    world = person_corridor()
    sim = Simulation(world, seed=1)
    start = world.location("start")
    sim.add_robot("robot", OmniRobot(pose=Pose(start.x, start.y, heading), max_speed=1.6))
    link = SimLink(sim, dt=0.05, echo=echo)
    link.mount("robot", "laser", LaserScanner(resolution=math.radians(0.5), max_range=10.0))
    grid, origin = _grid()
    mission = type("MissionWatch", (MissionWatch,), {"link": link, "__module__": __name__})

    g = Graph("person_following", level="afg")
    odom = g.add(bind(OdometrySource, link, "robot", rate=10.0), "odom")
    laser = g.add(bind(LaserReader, link, "robot", sensor="laser"), "laser")
    drive = g.add(bind(VelocityCommand, link, "robot"), "drive")
    motion = g.add(first_of(2), "motion")  # one of the followers is in charge
    g.connect(motion.out, drive.command)
    detect = g.add(PersonDetector, "detect")
    track = g.add(Tracker, "track", active=True)  # "initially ... activated"
    watch = g.add(mission, "mission")
    g.connect(odom.state, laser.tick)
    g.connect(laser.scan, detect.scan)
    g.connect(detect.person, track.person)
    g.connect(odom.state, watch.state)
    follow = {"fast": FollowerParams(nominal_speed=1.3, goal_tolerance=0.3, max_omega=1.5),
              "slow": FollowerParams(nominal_speed=0.5, goal_tolerance=0.3)}
    hold = {"fast": 1.5, "slow": SLOW_HOLD}
    plan = {}
    for mode, params in follow.items():
        planner = g.add(PathPlanner, f"{mode}_plan", grid=grid, origin=origin,
                        resolution=0.1, standoff=1.2, forward_only=mode == "fast")
        follower = g.add(PathFollower, f"{mode}_follow", follower=params, dt=0.1)
        g.connect(odom.state, planner.state)
        g.connect(odom.state, follower.state)
        g.connect(planner.path, follower.path, active=True)
        # figure 8.10b: the delay takes the planner's path and preempts the follower
        delay = g.add(Delay, f"{mode}_delay", seconds=hold[mode])
        g.connect(planner.path, delay.start)
        g.connect(delay.elapsed, follower.preempt)
        g.connect(follower.done, track.resume, active=True)
        g.connect(follower.command, motion[f"in{len(plan)}"])
        plan[mode] = planner
    g.connect(track.target, plan["fast"].in_goal, active=True)
    g.connect(track.target, plan["slow"].in_goal)
    g.connect(plan["fast"].no_path, plan["slow"].start, active=True)
    g.connect(plan["slow"].no_path, track.resume, active=True)
    return g, link


MISSION = Mission(build, MISSION_TIME)
graph, link = MISSION.prepare()


def main(argv: list[str] | None = None) -> int:
    """Run the mission to its end; ``--plot FILE`` draws the trajectory."""
    return run_mission_main(MISSION, __doc__ or "", argv)


if __name__ == "__main__":
    sys.exit(main())
