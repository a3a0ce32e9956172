"""Planar geometry: the one pose type of the whole project.

The simulator (:mod:`petriflow.sim`), the robot nodes (:mod:`petriflow.nodes`) and the
examples all pass :class:`Pose` values, so a pose a node computes can go to the simulator
and back without conversion.  It sits beside :mod:`petriflow.errors`, below every package.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from petriflow.errors import GeometryError

__all__ = ["Pose", "wrap_angle"]

FloatArray = NDArray[np.float64]

# the number types a coordinate may be given as (numpy scalars included)
REAL = (int, float, np.integer, np.floating)


def wrap_angle(angle: float) -> float:
    """The angle in radians, wrapped into ``[-pi, pi)``.

    Examples
    --------
    >>> round(wrap_angle(3 * math.pi / 2), 6)
    -1.570796
    """
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True, slots=True)
class Pose:
    """A pose in the plane: position ``x, y`` in metres and heading ``theta`` in radians.

    A pose is also the rigid transform from the frame it defines to the frame it is given in
    (``x`` forward, ``y`` to the left, ``theta`` counter-clockwise).

    Examples
    --------
    >>> robot = Pose(1.0, 2.0, math.pi / 2)
    >>> robot.compose(Pose(0.5, 0.0, 0.0))
    Pose(x=1.0, y=2.5, theta=1.5707963267948966)
    >>> robot.inverse().compose(robot).distance(Pose()) < 1e-12
    True
    """

    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "theta"):
            value = getattr(self, name)
            if not isinstance(value, REAL) or not math.isfinite(value):
                raise GeometryError(f"Pose.{name} must be a finite number, got {value!r}")
            object.__setattr__(self, name, float(value))

    def compose(self, other: Pose) -> Pose:
        """``other`` (given in this pose's frame) expressed in the frame this pose is given in."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return Pose(
            self.x + c * other.x - s * other.y,
            self.y + s * other.x + c * other.y,
            wrap_angle(self.theta + other.theta),
        )

    def relative(self, other: Pose) -> Pose:
        """``other`` expressed in this pose's frame: ``self.inverse().compose(other)``."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        dx, dy = other.x - self.x, other.y - self.y
        return Pose(c * dx + s * dy, -s * dx + c * dy, wrap_angle(other.theta - self.theta))

    def inverse(self) -> Pose:
        """The transform back: ``pose.inverse().compose(pose)`` is the identity."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return Pose(-c * self.x - s * self.y, s * self.x - c * self.y, wrap_angle(-self.theta))

    def apply(self, points: FloatArray) -> FloatArray:
        """Points ``(..., 2)`` given in this pose's frame, expressed in the outer frame."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        out = np.empty_like(points, dtype=np.float64)
        out[..., 0] = self.x + c * points[..., 0] - s * points[..., 1]
        out[..., 1] = self.y + s * points[..., 0] + c * points[..., 1]
        return out

    def distance(self, other: Pose) -> float:
        """The Euclidean distance between the two positions (headings are ignored)."""
        return math.hypot(self.x - other.x, self.y - other.y)
