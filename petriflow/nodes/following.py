"""Path following and the small reactive behaviours, as pure step functions.

The orthogonal-projection path follower of section 4.3.6 (after Mojaev and Zell 2004, with
the velocity law of Huskić, Buck and Zell 2016; equations 4.2-4.5), the behaviours MoveRobot,
MoveToObstacle and PositionToTarget of section 8.1.1, the payload approach of the
truck-trailer AGV (section 6.7, equations 6.28-6.30) and the lift controller of section 8.2.
Every function maps (parameters, state, measurements) to a command and the next state; none
keeps state of its own, so a node wraps one call per firing.

Poses are ``(x, y, theta)`` in a world frame; commands are :class:`Twist` values in the
robot frame (``vx`` forward, ``vy`` left, ``omega`` counter-clockwise) for an
omnidirectional base (the payload approach steers a differential base instead).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
import numpy.typing as npt

from petriflow.errors import ParameterError
from petriflow.geometry import Pose, wrap_angle

__all__ = [
    "STOP",
    "ApproachParams",
    "ApproachStep",
    "FollowStep",
    "FollowerParams",
    "FollowerState",
    "LiftParams",
    "LiftStep",
    "MotionStep",
    "MoveParams",
    "MoveToObstacleParams",
    "PositionParams",
    "Projection",
    "Twist",
    "approach_payload",
    "control_lift",
    "follow_path",
    "move_robot",
    "move_to_obstacle",
    "position_to_target",
    "project_onto_path",
    "wrap_angle",
]

FloatArray = npt.NDArray[np.float64]


def _check_params(obj: object) -> None:
    for f in fields(obj):  # type: ignore[arg-type]
        value = getattr(obj, f.name)
        if not math.isfinite(value) or value < 0:
            raise ParameterError(
                f"{type(obj).__name__}.{f.name} must be a finite number >= 0, got {value!r}",
                parameter=f.name,
            )


@dataclass(frozen=True, slots=True)
class Twist:
    """A velocity command in the robot frame: ``vx``, ``vy`` (m/s), ``omega`` (rad/s)."""

    vx: float
    vy: float
    omega: float


STOP = Twist(0.0, 0.0, 0.0)


@dataclass(frozen=True, slots=True)
class MotionStep:
    """One step of a behaviour: the ``command`` and whether the behaviour is ``done``."""

    command: Twist
    done: bool


def _world_to_robot(vx: float, vy: float, theta: float) -> tuple[float, float]:
    c, s = math.cos(theta), math.sin(theta)
    return c * vx + s * vy, -s * vx + c * vy


@dataclass(frozen=True, slots=True)
class Projection:
    """The orthogonal projection of a position onto a path.

    ``segment`` indexes the path segment (its first vertex), ``point`` is the foot point,
    ``tangent`` the angle ``theta_t`` of the segment, ``lateral`` the signed distance
    ``x_n`` (positive left of the path), ``arc`` the arc length of the foot point and
    ``remaining`` the path length from it to the end.
    """

    segment: int
    point: tuple[float, float]
    tangent: float
    lateral: float
    arc: float
    remaining: float


def _as_path(path: npt.ArrayLike) -> FloatArray:
    p = np.asarray(path, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2 or not np.isfinite(p).all():
        raise ParameterError(
            f"path must be a finite (k, 2) array with k >= 2, got shape {p.shape}", parameter="path"
        )
    return p


def project_onto_path(path: npt.ArrayLike, position: tuple[float, float]) -> Projection:
    """The projection of ``position`` (x, y) onto the nearest point of the polyline ``path``.

    All segments are examined at once; zero-length segments are skipped.

    Examples
    --------
    >>> pr = project_onto_path([[0, 0], [4, 0]], (1.0, 0.5))
    >>> pr.point, pr.lateral, pr.remaining
    ((1.0, 0.0), 0.5, 3.0)
    """
    p = _as_path(path)
    d = np.diff(p, axis=0)
    length = np.linalg.norm(d, axis=1)
    usable = length > 0
    if not usable.any():
        raise ParameterError("path has zero length: all its points coincide", parameter="path")
    q = np.asarray(position, dtype=np.float64)
    safe = np.where(usable, length, 1.0)
    t = np.clip(((q - p[:-1]) * d).sum(axis=1) / safe**2, 0.0, 1.0)
    foot = p[:-1] + t[:, None] * d
    dist = np.where(usable, np.linalg.norm(q - foot, axis=1), np.inf)
    i = int(np.argmin(dist))
    tangent = math.atan2(d[i, 1], d[i, 0])
    rel = q - foot[i]
    lateral = float(-math.sin(tangent) * rel[0] + math.cos(tangent) * rel[1])
    cum = np.concatenate([[0.0], np.cumsum(length)])
    arc = float(cum[i] + t[i] * length[i])
    return Projection(
        i, (float(foot[i, 0]), float(foot[i, 1])), tangent, lateral, arc, float(cum[-1] - arc)
    )


@dataclass(frozen=True, slots=True)
class FollowerParams:
    """Parameters of the path follower (equations 4.2-4.5).

    ``gain`` ``k`` (1/m) sets how fast the approach curve ``x_n = x_n0 exp(-k x_t)``
    converges; ``nominal_speed`` ``v_n``; ``curvature_gain`` ``K_kappa``, ``angular_gain``
    ``K_omega``, ``obstacle_gain`` ``K_o`` and ``goal_gain`` ``K_g`` weight the slow-downs
    of equation 4.5; ``lookahead`` is the arc length over which curvature is summed;
    ``kp``, ``ki``, ``kd`` the heading PID; ``max_omega`` its limit; ``goal_tolerance`` the
    distance at which the goal counts as reached.  The dissertation gives no values.
    """

    gain: float = 2.0
    nominal_speed: float = 0.5
    curvature_gain: float = 0.05
    angular_gain: float = 0.2
    obstacle_gain: float = 0.05
    goal_gain: float = 0.02
    lookahead: float = 1.0
    kp: float = 1.5
    ki: float = 0.0
    kd: float = 0.0
    max_omega: float = 1.0
    goal_tolerance: float = 0.05

    def __post_init__(self) -> None:
        _check_params(self)


@dataclass(frozen=True, slots=True)
class FollowerState:
    """The heading PID's memory: the error ``integral`` and the ``previous`` error."""

    integral: float = 0.0
    previous: float | None = None


@dataclass(frozen=True, slots=True)
class FollowStep:
    """One follower step: the ``command``, the next ``state``, ``done`` at the goal, and the
    ``projection`` it was computed from."""

    command: Twist
    state: FollowerState
    done: bool
    projection: Projection


def _curvature(p: FloatArray) -> FloatArray:
    """Discrete curvature at every vertex: turning angle over the mean adjacent length."""
    d = np.diff(p, axis=0)
    length = np.linalg.norm(d, axis=1)
    heading = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs((np.diff(heading) + math.pi) % (2 * math.pi) - math.pi)
    mean = 0.5 * (length[:-1] + length[1:])
    kappa = np.zeros(p.shape[0])
    kappa[1:-1] = np.where(mean > 0, turn / np.where(mean > 0, mean, 1.0), 0.0)
    return kappa


def follow_path(
    path: npt.ArrayLike,
    pose: Pose,
    params: FollowerParams = FollowerParams(),
    state: FollowerState = FollowerState(),
    *,
    dt: float,
    obstacle_distance: float = math.inf,
) -> FollowStep:
    """One step of the orthogonal-projection path follower (section 4.3.6).

    With the projection of the robot onto the path (lateral offset ``x_n``, tangent
    ``theta_t``), the robot drives along the approach curve ``x_n0 exp(-k x_t)`` (4.2),
    whose tangent angle at the robot is ``phi_c = atan(-k x_n)`` (4.3: the printed
    ``atan(-k x_t)`` is this slope ``d x_n / d x_t`` written in the curve's parameter), in
    the direction ``alpha = phi_c + theta_t`` with world velocity
    ``(v cos alpha, v sin alpha)`` (4.4).  The heading follows ``theta_t`` by a PID
    controller, independently of the translation, and the speed is

        v = v_n exp(-(K_kappa sum |kappa_i| + K_omega |omega| + K_o / d_o + K_g / d_g))  (4.5)

    summing the curvature from the projected vertex over ``lookahead``, with ``d_o``
    the ``obstacle_distance`` and ``d_g`` the remaining path length.  Within
    ``goal_tolerance`` of the last point the command is :data:`STOP` and ``done`` is set.

    Examples
    --------
    >>> step = follow_path([[0, 0], [5, 0]], Pose(0.0, 1.0, 0.0), dt=0.1)
    >>> step.command.vx > 0 and step.command.vy < 0, step.done
    (True, False)
    """
    p = _as_path(path)
    if not dt > 0:
        raise ParameterError(f"dt must be > 0, got {dt!r}", parameter="dt")
    if not obstacle_distance > 0:
        raise ParameterError(
            f"obstacle_distance must be > 0, got {obstacle_distance!r}",
            parameter="obstacle_distance",
        )
    proj = project_onto_path(p, (pose.x, pose.y))
    goal = p[-1]
    to_goal = math.hypot(goal[0] - pose.x, goal[1] - pose.y)
    if to_goal <= params.goal_tolerance:
        return FollowStep(STOP, FollowerState(), True, proj)

    if proj.remaining <= 0.0:
        # Past the end of the path: the approach curve has nothing left to converge onto.
        alpha = math.atan2(goal[1] - pose.y, goal[0] - pose.x)
        d_goal = to_goal
    else:
        phi_c = math.atan(-params.gain * proj.lateral)  # (4.3)
        alpha = phi_c + proj.tangent
        d_goal = max(proj.remaining, to_goal)

    error = wrap_angle(proj.tangent - pose.theta)
    integral = state.integral + error * dt
    derivative = 0.0 if state.previous is None else wrap_angle(error - state.previous) / dt
    omega = params.kp * error + params.ki * integral + params.kd * derivative
    omega = max(-params.max_omega, min(params.max_omega, omega))

    kappa = _curvature(p)
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    ahead = (arc >= arc[proj.segment]) & (arc <= proj.arc + params.lookahead)
    exponent = (
        params.curvature_gain * float(np.abs(kappa[ahead]).sum())
        + params.angular_gain * abs(omega)
        + params.obstacle_gain / obstacle_distance
        + params.goal_gain / d_goal
    )
    v = params.nominal_speed * math.exp(-exponent)  # (4.5)
    vx, vy = _world_to_robot(v * math.cos(alpha), v * math.sin(alpha), pose.theta)  # (4.4)
    return FollowStep(Twist(vx, vy, omega), FollowerState(integral, error), False, proj)


def _clip_speed(vx: float, vy: float, limit: float) -> tuple[float, float]:
    norm = math.hypot(vx, vy)
    if norm <= limit or norm == 0.0:
        return vx, vy
    return vx * limit / norm, vy * limit / norm


@dataclass(frozen=True, slots=True)
class MoveParams:
    """MoveRobot: travel ``distance`` metres in ``direction`` (radians, relative to the
    heading at the start), at most ``speed``, slowing by ``gain`` (1/s) near the end but
    never below ``min_speed``, holding the start heading with ``heading_gain``; done within
    ``tolerance``.  The dissertation's uses: 2 m diagonally to explore the centre, 1 m back
    after a delivery (``direction=math.pi``).
    """

    distance: float
    direction: float = 0.0
    speed: float = 0.3
    min_speed: float = 0.05
    gain: float = 1.0
    heading_gain: float = 1.0
    tolerance: float = 0.02

    def __post_init__(self) -> None:
        if not math.isfinite(self.direction):
            raise ParameterError(
                f"MoveParams.direction must be finite, got {self.direction!r}",
                parameter="direction",
            )
        for name in ("distance", "speed", "min_speed", "gain", "heading_gain", "tolerance"):
            value = getattr(self, name)
            if not math.isfinite(value) or value < 0:
                raise ParameterError(
                    f"MoveParams.{name} must be a finite number >= 0, got {value!r}", parameter=name
                )


def move_robot(params: MoveParams, start: Pose, pose: Pose) -> MotionStep:
    """One step of MoveRobot (section 8.1.1): drive a fixed distance in a fixed direction.

    The progress is the displacement from ``start`` projected onto the commanded
    direction; the command points along that direction in the robot's current frame.

    Examples
    --------
    >>> p = MoveParams(distance=1.0, direction=math.pi)
    >>> move_robot(p, Pose(0, 0, 0), Pose(-0.5, 0, 0)).command.vx < 0
    True
    >>> move_robot(p, Pose(0, 0, 0), Pose(-1.0, 0, 0)).done
    True
    """
    heading = start.theta + params.direction
    travelled = math.cos(heading) * (pose.x - start.x) + math.sin(heading) * (pose.y - start.y)
    remaining = params.distance - travelled
    if remaining <= params.tolerance:
        return MotionStep(STOP, True)
    speed = max(params.min_speed, min(params.speed, params.gain * remaining))
    vx, vy = _world_to_robot(speed * math.cos(heading), speed * math.sin(heading), pose.theta)
    omega = params.heading_gain * wrap_angle(start.theta - pose.theta)
    return MotionStep(Twist(vx, vy, omega), False)


@dataclass(frozen=True, slots=True)
class MoveToObstacleParams:
    """MoveToObstacle: drive forward until the nearest point in the corridor of
    ``half_width`` ahead is ``stop_distance`` from the robot's front (``front`` metres
    ahead of the scanner); speed ``gain`` times the remaining distance, within
    [``min_speed``, ``speed``].  Section 4.3: stop 5 cm before the wall.
    """

    stop_distance: float = 0.05
    front: float = 0.0
    half_width: float = 0.25
    speed: float = 0.2
    min_speed: float = 0.02
    gain: float = 1.0

    def __post_init__(self) -> None:
        _check_params(self)


def move_to_obstacle(
    params: MoveToObstacleParams, ranges: npt.ArrayLike, angles: npt.ArrayLike
) -> MotionStep:
    """One step of MoveToObstacle (section 8.1.1) from a laser scan in the robot frame.

    With no point in the corridor ahead the robot drives at full speed.

    Examples
    --------
    >>> p = MoveToObstacleParams()
    >>> move_to_obstacle(p, [1.0, 1.0], [-0.1, 0.1]).command.vx
    0.2
    >>> move_to_obstacle(p, [0.04], [0.0]).done
    True
    """
    r = np.asarray(ranges, dtype=np.float64)
    a = np.asarray(angles, dtype=np.float64)
    if r.shape != a.shape or r.ndim != 1:
        raise ParameterError(
            f"ranges and angles must be 1-D of the same length, got shapes {r.shape} and {a.shape}",
            parameter="angles",
        )
    ok = np.isfinite(r) & (r > 0)
    r = np.where(ok, r, 0.0)
    x, y = r * np.cos(a), r * np.sin(a)
    ahead = ok & (x > 0) & (np.abs(y) <= params.half_width)
    if not ahead.any():
        return MotionStep(Twist(params.speed, 0.0, 0.0), False)
    remaining = float(x[ahead].min()) - params.front - params.stop_distance
    if remaining <= 0:
        return MotionStep(STOP, True)
    speed = max(params.min_speed, min(params.speed, params.gain * remaining))
    return MotionStep(Twist(speed, 0.0, 0.0), False)


@dataclass(frozen=True, slots=True)
class PositionParams:
    """PositionToTarget: stand ``standoff`` metres in front of the target, facing it.

    The target's orientation is its normal pointing away from the wall.  Proportional
    control with ``gain`` and ``angular_gain``, speeds limited to ``max_speed`` and
    ``max_omega``; done within ``tolerance`` metres and ``angle_tolerance`` radians.
    """

    standoff: float = 0.5
    gain: float = 1.0
    angular_gain: float = 1.5
    max_speed: float = 0.3
    max_omega: float = 0.8
    tolerance: float = 0.02
    angle_tolerance: float = 0.03

    def __post_init__(self) -> None:
        _check_params(self)


def position_to_target(params: PositionParams, pose: Pose, target: Pose) -> MotionStep:
    """One step of PositionToTarget (section 8.1.1): approach the pose in front of a target.

    ``target`` is the target sign's pose in the frame of ``pose``; a detection relative
    to the robot becomes one with ``pose.compose(detection)``.

    Examples
    --------
    >>> p = PositionParams(standoff=0.5)
    >>> position_to_target(p, Pose(0.5, 0.0, math.pi), Pose(0.0, 0.0, 0.0)).done
    True
    >>> position_to_target(p, Pose(1.5, 0.0, math.pi), Pose(0.0, 0.0, 0.0)).command.vx > 0
    True
    """
    desired = Pose(
        target.x + params.standoff * math.cos(target.theta),
        target.y + params.standoff * math.sin(target.theta),
        target.theta + math.pi,
    )
    err = pose.relative(desired)
    if math.hypot(err.x, err.y) <= params.tolerance and abs(err.theta) <= params.angle_tolerance:
        return MotionStep(STOP, True)
    vx, vy = _clip_speed(params.gain * err.x, params.gain * err.y, params.max_speed)
    omega = max(-params.max_omega, min(params.max_omega, params.angular_gain * err.theta))
    return MotionStep(Twist(vx, vy, omega), False)


@dataclass(frozen=True, slots=True)
class LiftParams:
    """The lifting unit (section 8.2): positions ``down`` and ``up`` (metres of stroke),
    proportional ``gain`` (1/s), speed within [``min_speed``, ``max_speed``] while moving,
    done within ``tolerance``.
    """

    up: float = 0.05
    down: float = 0.0
    gain: float = 2.0
    max_speed: float = 0.02
    min_speed: float = 0.002
    tolerance: float = 0.001

    def __post_init__(self) -> None:
        _check_params(self)
        if self.up <= self.down:
            raise ParameterError(
                f"LiftParams.up ({self.up}) must be above down ({self.down})", parameter="up"
            )


@dataclass(frozen=True, slots=True)
class LiftStep:
    """The lift ``speed`` command (m/s, positive up) and whether the target is reached."""

    speed: float
    done: bool


def control_lift(params: LiftParams, position: float, *, raise_lift: bool = True) -> LiftStep:
    """One step of the Control Lift node (section 8.2): drive the lift up (or down).

    The node stays active until the lift has reached its end position, then forwards the
    activity: ``done``.

    Examples
    --------
    >>> control_lift(LiftParams(), 0.0)
    LiftStep(speed=0.02, done=False)
    >>> control_lift(LiftParams(), 0.0495).done
    True
    """
    if not math.isfinite(position):
        raise ParameterError(f"position must be finite, got {position!r}", parameter="position")
    error = (params.up if raise_lift else params.down) - position
    if abs(error) <= params.tolerance:
        return LiftStep(0.0, True)
    speed = max(params.min_speed, min(params.max_speed, params.gain * abs(error)))
    return LiftStep(math.copysign(speed, error), False)


@dataclass(frozen=True, slots=True)
class ApproachParams:
    """The payload approach of section 6.7 (defaults: the dissertation's gains).

    ``ka``, ``kb`` weight the base and trailer terms of equation 6.28 (0.7, 1.8), ``kc`` the
    lateral error of 6.29 (0.6), ``kv`` the speed of 6.30; speeds within [``v_min``,
    ``v_max``]; ``delta_min`` ``delta_min`` is the least distance of a desired point from the
    vehicle point it is chosen for; ``length`` ``l_a`` the AGV length that switches from
    the approach (case A) to the final positioning (case B); ``goal_offset`` places the
    final base pose along the container axis from its centre; ``max_steering`` limits the
    command; done within ``tolerance`` of the final pose along the axis.
    """

    ka: float = 0.7
    kb: float = 1.8
    kc: float = 0.6
    kv: float = 0.5
    v_min: float = 0.05
    v_max: float = 0.4
    delta_min: float = 0.5
    length: float = 1.2
    goal_offset: float = 0.0
    max_steering: float = 0.8
    tolerance: float = 0.02

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not math.isfinite(value) or (f.name != "goal_offset" and value < 0):
                raise ParameterError(
                    f"ApproachParams.{f.name} must be a finite number"
                    f"{'' if f.name == 'goal_offset' else ' >= 0'}, got {value!r}",
                    parameter=f.name,
                )
        if self.v_min > self.v_max or self.delta_min <= 0:
            raise ParameterError(
                f"ApproachParams needs v_min <= v_max and delta_min > 0, got v_min={self.v_min},"
                f" v_max={self.v_max}, delta_min={self.delta_min}",
                parameter="v_min" if self.v_min > self.v_max else "delta_min",
            )


@dataclass(frozen=True, slots=True)
class ApproachStep:
    """The ``speed`` (m/s) and ``steering`` angle ``psi`` (radians, positive left) for the
    AGV base, and whether the final pose is reached (``done``: the Eat container event)."""

    speed: float
    steering: float
    done: bool


def _line_target(container: Pose, point: Pose, delta_min: float) -> Pose:
    """The desired point for ``point`` on the container's centre line: the nearest one, or
    the one ahead at distance ``delta_min`` if that is nearer (6.7: ``||e|| > delta_min``)."""
    rel = container.relative(point)
    ahead = math.sqrt(max(0.0, delta_min * delta_min - rel.y * rel.y))
    return container.compose(Pose(rel.x + ahead, 0.0, 0.0))


def _bearing(frame: Pose, target: Pose) -> float:
    rel = frame.relative(target)
    return math.atan2(rel.y, rel.x)


def approach_payload(
    params: ApproachParams, base: Pose, trailer: Pose, container: Pose
) -> ApproachStep:
    """One step of the switching control law that steers the AGV beneath a container.

    ``base`` is the pose of the AGV's base, ``trailer`` that of the rear-most point of its
    trailer, ``container`` the detected container pose (x along the container, away from
    the wheels the AGV drives in between), all in the odometry frame.  The errors are
    taken from the vehicle to its desired point (the dissertation writes ``e = b - b~``;
    with that sign the steering would turn away from the line).  While the base is farther
    than ``length`` from its final pose (case A) the steering is

        psi_a = k_a atan2(e_b,y, e_b,x) + k_b atan2(e_t,y, e_t,x)               (6.28)

    with the desired points of base and trailer on the centre line, each error in its own
    vehicle frame; closer (case B) it is ``psi_b = k_c e_b,y`` (6.29) with ``e_b,y`` the
    lateral error in the container frame.  The speed is
    ``max(v_min, min(v_max, k_v e_x))`` (6.30) with ``e_x`` the distance left to the final
    pose along the container axis.

    Examples
    --------
    >>> c = Pose(3.0, 0.0, 0.0)
    >>> step = approach_payload(ApproachParams(), Pose(0.0, 0.3, 0.0), Pose(-1.0, 0.3, 0.0), c)
    >>> step.steering < 0, step.done
    (True, False)
    """
    goal = container.compose(Pose(params.goal_offset, 0.0, 0.0))
    to_goal = container.relative(goal).x - container.relative(base).x
    if to_goal <= params.tolerance:
        return ApproachStep(0.0, 0.0, True)
    if math.hypot(goal.x - base.x, goal.y - base.y) >= params.length:
        b_target = _line_target(container, base, params.delta_min)
        t_target = _line_target(container, trailer, params.delta_min)
        steering = params.ka * _bearing(base, b_target) + params.kb * _bearing(
            trailer, t_target
        )  # (6.28)
    else:
        lateral = -container.relative(base).y
        steering = params.kc * lateral  # (6.29)
    steering = max(-params.max_steering, min(params.max_steering, steering))
    speed = max(params.v_min, min(params.v_max, params.kv * to_goal))  # (6.30)
    return ApproachStep(speed, steering, False)
