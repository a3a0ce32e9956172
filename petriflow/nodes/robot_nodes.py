"""Perception and control nodes: the algorithm modules of this package as graph nodes.

Perception nodes (agnostic: they run whether active or not) turn sensor messages of
:mod:`petriflow.robots.sim_nodes` into detections in the world frame:
:class:`ContainerDetector` (section 6.6), :class:`PersonDetector` (legs in a laser scan),
:class:`ObstacleDetector` (the depth-camera classification of section 6.5).

Control nodes are the *behaviours* of an activity flow graph (chapter 8): ``activity =
"state"`` nodes that command the robot only while active and hand the activity on by an
event when they are done.  Each takes the odometry :class:`~petriflow.robots.sim_nodes.
RobotState` and emits a :class:`~petriflow.nodes.Twist` (``⊥`` while inactive) for a
:class:`~petriflow.robots.sim_nodes.VelocityCommand`.  A behaviour is activated through an
active connection into its slot ``start`` (or, for the follower, by the planner's path).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from petriflow.geometry import Pose
from petriflow.graph import Event, Input, Node, Output, Param, slot
from petriflow.messages import DepthFrame, LaserScan, RobotState
from petriflow.nodes.following import (
    ApproachParams,
    FollowerParams,
    FollowerState,
    LiftParams,
    MoveParams,
    Twist,
    approach_payload,
    control_lift,
    follow_path,
    move_robot,
)
from petriflow.nodes.laser import (
    ContainerModel,
    filter_segments,
    find_container,
    scan_points,
    segment_midrange,
    segment_scan,
)
from petriflow.nodes.obstacles import ObstacleParams, PointClass, classify_points
from petriflow.nodes.planning import (
    cells_to_points,
    cost_map,
    find_path,
    interpolate_path,
    simplify_path,
)

__all__ = [
    "ContainerDetector",
    "ControlLift",
    "MoveRobot",
    "ObstacleDetector",
    "PathFollower",
    "PathPlanner",
    "PayloadApproach",
    "PersonDetector",
    "diff_drive",
]

FloatArray = npt.NDArray[np.float64]


def diff_drive(twist: Twist, *, gain: float = 1.5, max_omega: float = 1.0) -> Twist:
    """An omnidirectional command for a differential base: turn towards the commanded
    direction of travel, drive forward as far as the heading allows.

    Examples
    --------
    >>> turn = diff_drive(Twist(0.0, 0.5, 0.0))
    >>> round(turn.vx, 6), turn.omega
    (0.0, 1.0)
    """
    speed = math.hypot(twist.vx, twist.vy)
    if speed == 0.0:
        return Twist(0.0, 0.0, twist.omega)
    bearing = math.atan2(twist.vy, twist.vx)
    omega = max(-max_omega, min(max_omega, gain * bearing))
    return Twist(max(0.0, speed * math.cos(bearing)), 0.0, omega)


def _world(scan: LaserScan, xy: FloatArray) -> FloatArray:
    c, s = math.cos(scan.pose.theta), math.sin(scan.pose.theta)
    return np.stack([scan.pose.x + c * xy[..., 0] - s * xy[..., 1],
                     scan.pose.y + s * xy[..., 0] + c * xy[..., 1]], axis=-1)


class ContainerDetector(Node):
    """The laser-based payload detection of section 6.6: the container's pose in the
    world frame, or ``⊥`` when none is seen.

    ``model`` is the :class:`~petriflow.nodes.ContainerModel`; ``threshold`` the jump
    distance that splits the scan into segments; ``max_range`` drops farther segments.

    Examples
    --------
    >>> ContainerDetector.spec.outputs[0]
    Output(Pose, emits='maybe')
    """

    model = Param(ContainerModel(width=0.7, length=1.0, wheel_width=0.12, wheel_length=0.12,
                                 min_inliers=4))
    threshold = Param(0.1)
    max_range = Param(6.0)
    scan = Input(LaserScan)
    container = Output(Pose, emits="maybe")

    def process(self, scan: LaserScan) -> Pose | None:
        """The detected container, or ``⊥``."""
        points = scan_points(scan.ranges, scan.angles)
        finite = points[np.isfinite(points).all(axis=1)]
        segments = filter_segments(segment_scan(points, self.params["threshold"]),
                                   max_length=0.25, max_range=self.params["max_range"])
        found = find_container(finite, segments, self.params["model"])
        if found is None:
            return None
        (x, y), = _world(scan, np.array([[found.x, found.y]]))
        return Pose(float(x), float(y), scan.pose.theta + found.theta)


class PersonDetector(Node):
    """A person as two legs in a laser scan: the midpoint of the nearest pair of small
    segments (2 cm to ``leg_size`` long, ``max_gap`` apart) within ``max_range``, in the
    world frame, or ``⊥``.

    Examples
    --------
    >>> PersonDetector.spec.describe_ports().startswith('its inputs are: scan')
    True
    """

    leg_size = Param(0.25)
    max_gap = Param(0.6)
    max_range = Param(8.0)
    threshold = Param(0.1)
    scan = Input(LaserScan)
    person = Output(Pose, emits="maybe")

    def process(self, scan: LaserScan) -> Pose | None:
        """The nearest person, or ``⊥``."""
        p = self.params
        points = scan_points(scan.ranges, scan.angles)
        # a single return (a wall at a grazing angle) has length 0 and is no leg
        legs = filter_segments(segment_scan(points, p["threshold"]), min_length=0.02,
                               max_length=p["leg_size"], max_range=p["max_range"])
        if len(legs) < 2:
            return None
        centres = np.stack([segment_midrange(s) for s in legs])
        gap = np.linalg.norm(centres[:, None] - centres[None], axis=-1)
        i, j = np.nonzero(np.triu(gap <= p["max_gap"], 1))
        if not len(i):
            return None
        mid = 0.5 * (centres[i] + centres[j])
        best = int(np.argmin(np.linalg.norm(mid, axis=1)))
        (x, y), = _world(scan, mid[best:best + 1])
        return Pose(float(x), float(y), 0.0)


class ObstacleDetector(Node):
    """The obstacle detection of section 6.5 on depth frames: the distance (m) from the
    camera to the nearest obstacle or negative-obstacle point within ``half_width`` of the
    robot's path ahead (``inf`` when there is none).

    Examples
    --------
    >>> import numpy as np
    >>> from petriflow.messages import DepthFrame
    >>> cloud = np.zeros((4, 2, 3)); cloud[..., 0] = np.arange(1.0, 5.0)[::-1, None]
    >>> ObstacleDetector().process(DepthFrame(cloud, np.full((4, 2), 100.0)))
    inf
    """

    obstacle_params = Param(ObstacleParams())
    half_width = Param(0.5)
    frame = Input(DepthFrame)
    distance = Output(float)

    def process(self, frame: DepthFrame) -> float:
        """The distance to the nearest obstacle ahead."""
        result = classify_points(frame.points, frame.intensity, self.params["obstacle_params"])
        hits = [result.of(PointClass.OBSTACLE), result.of(PointClass.NEGATIVE)]
        pts = np.concatenate(hits)
        pts = pts[(np.abs(pts[:, 1]) <= self.params["half_width"]) & (pts[:, 0] > 0)]
        return float(np.hypot(pts[:, 0], pts[:, 1]).min()) if len(pts) else math.inf


class PathPlanner(Node):
    """Plans a path from the robot to ``goal`` on a static occupancy ``grid`` (section
    4.3.6) once per activation: while active it publishes the path (so an active
    connection hands the activity to the follower) or triggers ``no_path``; while
    inactive it publishes ``⊥``.

    ``grid``, ``origin`` and ``resolution`` describe the map
    (:func:`~petriflow.robots.sim_nodes.occupancy_grid`); ``goal`` is ``(x, y)`` or a
    :class:`~petriflow.nodes.Pose` (set it from the data flow through ``in_goal``: an
    active connection there both sets the goal and activates the planner).  The path
    stops ``standoff`` metres short of the goal (to follow a person, not run into them);
    ``forward_only`` planners fail (``no_path``) for a goal behind the robot, as the fast
    follower of figure 8.11 does.

    Examples
    --------
    >>> PathPlanner.spec.activity, PathPlanner.spec.events[0].name
    ('state', 'no_path')
    """

    activity = "state"
    goal = Param((0.0, 0.0))
    grid = Param(None)
    origin = Param((0.0, 0.0))
    resolution = Param(0.1)
    spacing = Param(0.2)
    standoff = Param(0.0)
    forward_only = Param(False)
    state = Input(RobotState)
    path = Output(np.ndarray, emits="maybe")
    no_path = Event(Any, triggered_by="process")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self._cost: FloatArray | None = None

    @slot
    def start(self, message: Any) -> None:
        """Where activity comes in (the planner plans on its next run)."""

    def _cell(self, x: float, y: float) -> tuple[int, int]:
        res, (ox, oy) = self.params["resolution"], self.params["origin"]
        grid = self.params["grid"]
        return (min(grid.shape[0] - 1, max(0, int((x - ox) / res))),
                min(grid.shape[1] - 1, max(0, int((y - oy) / res))))

    def process(self, state: RobotState) -> FloatArray | None:
        """The planned path (k, 2) in the world frame, or ``⊥``."""
        if not self.is_active():
            return None
        p = self.params
        goal = p["goal"]
        gx, gy = (goal.x, goal.y) if isinstance(goal, Pose) else (float(goal[0]), float(goal[1]))
        here = state.pose
        dx, dy = gx - here.x, gy - here.y
        distance = math.hypot(dx, dy)
        if distance > p["standoff"] > 0:
            gx, gy = gx - dx * p["standoff"] / distance, gy - dy * p["standoff"] / distance
        bearing = (math.atan2(dy, dx) - here.theta + math.pi) % (2 * math.pi) - math.pi
        if self._cost is None:
            self._cost = cost_map(p["grid"], p["resolution"], max_distance=1.0, scale=5.0)
        cells = None if p["forward_only"] and abs(bearing) > math.pi / 2 else find_path(
            self._cost, self._cell(here.x, here.y), self._cell(gx, gy))
        if cells is None:
            self.trigger("no_path", (gx, gy))
            return None
        corners = simplify_path(cells, self._cost, max_cost=2.5)
        points = cells_to_points(corners, p["resolution"], p["origin"])
        points[0] = (here.x, here.y)
        points[-1] = (gx, gy)
        return interpolate_path(points, p["spacing"])


class PathFollower(Node):
    """The orthogonal-projection path follower (section 4.3.6) as a behaviour.

    It keeps the last path it received; while active it steers along it and triggers
    ``done`` at its end, or on its next run after a message reached ``preempt`` (the
    ``E_preempt`` of a delay, figure 8.10; a preemption while inactive is dropped).
    ``follower`` is the :class:`~petriflow.nodes.FollowerParams`; ``differential``
    turns the command into one for a differential base (:func:`diff_drive`).
    ``obstacle`` (optional) is the distance to the nearest obstacle ahead, which slows
    the robot (equation 4.5).

    Examples
    --------
    >>> PathFollower.spec.activity
    'state'
    """

    activity = "state"
    follower = Param(FollowerParams(nominal_speed=0.6, goal_tolerance=0.15))
    differential = Param(False)
    dt = Param(0.05)
    state = Input(RobotState)
    path = Input(np.ndarray, optional=True)
    obstacle = Input(float, optional=True)
    command = Output(Twist, emits="maybe")
    done = Event(Any, triggered_by="process")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self._path: FloatArray | None = None
        self._pid = FollowerState()
        self._preempted = False

    @slot
    def preempt(self, message: Any) -> None:
        """Stop following on the next run (if active)."""
        self._preempted = self.is_active()

    def process(self, state: RobotState, path: FloatArray | None = None,
                obstacle: float | None = None) -> Twist | None:
        """The command along the path, ``⊥`` while inactive or without a path."""
        if path is not None:
            self._path, self._pid, self._preempted = path, FollowerState(), False
        if not self.is_active() or self._path is None:
            return None
        if self._preempted:
            self._path, self._preempted = None, False
            self.trigger("done", (state.pose.x, state.pose.y))
            return None
        p = self.params
        distance = obstacle if obstacle is not None and obstacle > 0 else math.inf
        step = follow_path(self._path, state.pose, p["follower"], self._pid, dt=p["dt"],
                           obstacle_distance=distance)
        self._pid = step.state
        if step.done:
            self._path = None
            self.trigger("done", (state.pose.x, state.pose.y))
            return Twist(0.0, 0.0, 0.0)
        return diff_drive(step.command) if p["differential"] else step.command


class PayloadApproach(Node):
    """Steers the AGV beneath the detected container (section 6.7) as a behaviour.

    It keeps the last container pose it received while active (until the base is within
    the approach's ``length`` of it); while active it drives by the switching
    law of :func:`~petriflow.nodes.approach_payload` and triggers ``done`` (figure 8.4's
    "Eat container") once beneath it.  The AGV has no trailer in the simulation, so the
    trailer point is ``trailer`` metres behind the base; the steering angle becomes a
    turn rate through the ``wheelbase``.

    Examples
    --------
    >>> PayloadApproach.spec.events[0].name
    'done'
    """

    activity = "state"
    approach = Param(ApproachParams(v_max=0.3, length=1.0, tolerance=0.05))
    trailer = Param(0.6)
    wheelbase = Param(0.6)
    state = Input(RobotState)
    container = Input(Pose, optional=True)
    command = Output(Twist, emits="maybe")
    done = Event(Any, triggered_by="process")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self._target: Pose | None = None

    @slot
    def start(self, message: Any) -> None:
        """Where activity comes in."""

    def process(self, state: RobotState, container: Pose | None = None) -> Twist | None:
        """The approach command, ``⊥`` while inactive or before a container was seen."""
        p = self.params
        base = state.pose
        # beneath the container the laser sees its wheels from the side and the detection
        # degrades: the target is kept once the base is within the approach length
        far = self._target is None or math.hypot(self._target.x - base.x,
                                                 self._target.y - base.y) > p["approach"].length
        if container is not None and self.is_active() and far:
            # the container is symmetric: the approach wants its axis pointing away from
            # the base, whichever wheel pair the detection was built on
            if container.relative(base).x > 0:
                container = Pose(container.x, container.y, container.theta + math.pi)
            self._target = container
        if not self.is_active() or self._target is None:
            return None
        trailer = base.compose(Pose(-p["trailer"], 0.0, 0.0))
        step = approach_payload(p["approach"], base, trailer, self._target)
        if step.done:
            self.trigger("done", self._target)
            return Twist(0.0, 0.0, 0.0)
        return Twist(step.speed, 0.0, step.speed * math.tan(step.steering) / p["wheelbase"])


class ControlLift(Node):
    """The lift controller of section 8.2 as a behaviour: while active it drives the lift
    up (``raise_lift``) or down and triggers ``done`` at the end position.

    Examples
    --------
    >>> ControlLift.spec.outputs[0]
    Output(float, emits='maybe')
    """

    activity = "state"
    lift = Param(LiftParams())
    raise_lift = Param(True)
    state = Input(RobotState)
    speed = Output(float, emits="maybe")
    done = Event(Any, triggered_by="process")

    @slot
    def start(self, message: Any) -> None:
        """Where activity comes in."""

    def process(self, state: RobotState) -> float | None:
        """The lift speed, ``⊥`` while inactive."""
        if not self.is_active():
            return None
        step = control_lift(self.params["lift"], state.lift,
                            raise_lift=self.params["raise_lift"])
        if step.done:
            self.trigger("done", state.lift)
        return step.speed


class MoveRobot(Node):
    """MoveRobot of section 8.1.1 as a behaviour: on activation it notes the robot's pose,
    then drives ``move.distance`` metres in ``move.direction`` (relative to the heading
    at the start; ``math.pi`` backs up) and triggers ``done``.

    The command points along the direction in the robot frame, so straight forward or
    backward moves suit a differential base too.

    Examples
    --------
    >>> MoveRobot(move=MoveParams(distance=1.0)).params["move"].distance
    1.0
    """

    activity = "state"
    move = Param(MoveParams(distance=1.0))
    state = Input(RobotState)
    command = Output(Twist, emits="maybe")
    done = Event(Any, triggered_by="process")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self._start: Pose | None = None

    @slot
    def start(self, message: Any) -> None:
        """Where activity comes in: the move starts from the next pose."""
        self._start = None

    def process(self, state: RobotState) -> Twist | None:
        """The move's command, ``⊥`` while inactive."""
        if not self.is_active():
            return None
        if self._start is None:
            self._start = state.pose
        step = move_robot(self.params["move"], self._start, state.pose)
        if step.done:
            self._start = None
            self.trigger("done", (state.pose.x, state.pose.y))
        return step.command
