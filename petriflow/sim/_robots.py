"""Robot bases: an omnidirectional and a differential-drive one, with velocity and
acceleration limits.

A robot is a frozen value; ``robot.step(command, dt)`` returns the robot ``dt`` seconds
later.  A step first clips the command to the velocity limits, then moves the current
velocity towards it by at most the acceleration limit times ``dt``, and then integrates
that velocity exactly over ``dt`` (a constant twist moves the robot along a circular arc),
so driving with constant ``omega`` traces a circle without integration drift.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

from petriflow.errors import SimError
from petriflow.sim._geometry import Pose, check_finite, check_positive, wrap_angle

__all__ = ["DiffDriveRobot", "OmniRobot"]


def _command(command: object, size: int, robot: str, names: str) -> tuple[float, ...]:
    """``command`` as ``size`` finite floats, or a :class:`SimError` saying what was expected."""
    if isinstance(command, str | bytes) or not isinstance(command, Sequence):
        raise SimError(f"{robot} command must be ({names}), got {command!r}", element=robot)
    if len(command) != size:
        raise SimError(
            f"{robot} command must be ({names}): {size} numbers, got {len(command)}", element=robot
        )
    return tuple(check_finite(v, f"{robot} command[{i}]") for i, v in enumerate(command))


def _dt(dt: object, robot: str) -> float:
    return check_positive(dt, f"{robot}.step dt")  # type: ignore[arg-type]


def _approach(current: float, target: float, max_change: float) -> float:
    return current + max(-max_change, min(max_change, target - current))


def _clip(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))


def _move(pose: Pose, vx: float, vy: float, omega: float, dt: float) -> Pose:
    """``pose`` after moving with the body-frame twist ``(vx, vy, omega)`` for ``dt``."""
    angle = omega * dt
    if abs(angle) < 1e-12:
        dx, dy = vx * dt, vy * dt
    else:
        s, c1 = math.sin(angle), 1.0 - math.cos(angle)
        dx = (vx * s - vy * c1) / omega
        dy = (vx * c1 + vy * s) / omega
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    return Pose(pose.x + c * dx - s * dy, pose.y + s * dx + c * dy, wrap_angle(pose.theta + angle))


def _limits(robot: object, names: Sequence[str]) -> None:
    kind = type(robot).__name__
    for name in names:
        value = check_positive(getattr(robot, name), f"{kind}.{name}", allow_inf=True)
        object.__setattr__(robot, name, value)
    if not isinstance(robot.pose, Pose):  # type: ignore[attr-defined]
        raise SimError(f"{kind}.pose must be a Pose, got {robot.pose!r}", element=kind)  # type: ignore[attr-defined]


@dataclass(frozen=True, slots=True)
class OmniRobot:
    """An omnidirectional base, commanded with ``(vx, vy, omega)`` in its own frame.

    The linear speed ``hypot(vx, vy)`` is limited to ``max_speed`` (m/s) and its change to
    ``max_accel`` (m/s^2); ``|omega|`` to ``max_omega`` (rad/s) and its change to
    ``max_alpha`` (rad/s^2).  ``radius`` and ``height`` give the footprint other robots'
    sensors see.  The defaults suit the dissertation's omnidirectional RoboCup robots.

    Examples
    --------
    >>> robot = OmniRobot(max_accel=math.inf)
    >>> robot = robot.step((0.0, 0.5, 0.0), 2.0)   # sideways, 2 s
    >>> robot.pose
    Pose(x=0.0, y=1.0, theta=0.0)
    """

    pose: Pose = field(default_factory=Pose)
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    max_speed: float = 1.0
    max_omega: float = 2.0
    max_accel: float = 1.5
    max_alpha: float = 4.0
    radius: float = 0.3
    height: float = 0.6

    def __post_init__(self) -> None:
        _limits(self, ("max_speed", "max_omega", "max_accel", "max_alpha"))
        for name in ("radius", "height"):
            object.__setattr__(self, name, check_positive(getattr(self, name), f"OmniRobot.{name}"))
        velocity = _command(self.velocity, 3, "OmniRobot.velocity", "vx, vy, omega")
        object.__setattr__(self, "velocity", velocity)

    def step(self, command: Sequence[float], dt: float) -> OmniRobot:
        """The robot ``dt`` seconds later, driving towards ``command = (vx, vy, omega)``."""
        vx, vy, omega = _command(command, 3, "OmniRobot", "vx, vy, omega")
        dt = _dt(dt, "OmniRobot")
        speed = math.hypot(vx, vy)
        if speed > self.max_speed:
            vx, vy = vx * self.max_speed / speed, vy * self.max_speed / speed
        cvx, cvy, comega = self.velocity
        ddx, ddy = vx - cvx, vy - cvy
        change = math.hypot(ddx, ddy)
        if change > self.max_accel * dt:
            ddx, ddy = ddx * self.max_accel * dt / change, ddy * self.max_accel * dt / change
        new = (
            cvx + ddx,
            cvy + ddy,
            _approach(comega, _clip(omega, self.max_omega), self.max_alpha * dt),
        )
        return replace(self, pose=_move(self.pose, *new, dt), velocity=new)

    def halted(self) -> OmniRobot:
        """The robot where it is, standing still (after a collision)."""
        return replace(self, velocity=(0.0, 0.0, 0.0))


@dataclass(frozen=True, slots=True)
class DiffDriveRobot:
    """A differential-drive base, commanded with ``(v, omega)``: forward speed and turn rate.

    ``|v|`` is limited to ``max_speed`` (m/s) and its change to ``max_accel`` (m/s^2);
    ``|omega|`` to ``max_omega`` (rad/s) and its change to ``max_alpha`` (rad/s^2).  The
    defaults suit the dissertation's PATSY AGV: low (``height`` 0.25 m) so that it drives
    beneath a container's body.

    Examples
    --------
    >>> robot = DiffDriveRobot(max_accel=math.inf, max_alpha=math.inf)
    >>> for _ in range(4):
    ...     robot = robot.step((0.5, math.pi / 4), 1.0)   # half a circle of radius 0.64 m
    >>> round(robot.pose.y, 6), round(abs(robot.pose.theta), 6)
    (1.27324, 3.141593)
    """

    pose: Pose = field(default_factory=Pose)
    velocity: tuple[float, float] = (0.0, 0.0)
    max_speed: float = 1.0
    max_omega: float = 1.5
    max_accel: float = 0.8
    max_alpha: float = 2.0
    radius: float = 0.4
    height: float = 0.25

    def __post_init__(self) -> None:
        _limits(self, ("max_speed", "max_omega", "max_accel", "max_alpha"))
        for name in ("radius", "height"):
            value = check_positive(getattr(self, name), f"DiffDriveRobot.{name}")
            object.__setattr__(self, name, value)
        velocity = _command(self.velocity, 2, "DiffDriveRobot.velocity", "v, omega")
        object.__setattr__(self, "velocity", velocity)

    def step(self, command: Sequence[float], dt: float) -> DiffDriveRobot:
        """The robot ``dt`` seconds later, driving towards ``command = (v, omega)``."""
        v, omega = _command(command, 2, "DiffDriveRobot", "v, omega")
        dt = _dt(dt, "DiffDriveRobot")
        cv, comega = self.velocity
        new = (
            _approach(cv, _clip(v, self.max_speed), self.max_accel * dt),
            _approach(comega, _clip(omega, self.max_omega), self.max_alpha * dt),
        )
        return replace(self, pose=_move(self.pose, new[0], 0.0, new[1], dt), velocity=new)

    def halted(self) -> DiffDriveRobot:
        """The robot where it is, standing still (after a collision)."""
        return replace(self, velocity=(0.0, 0.0))
