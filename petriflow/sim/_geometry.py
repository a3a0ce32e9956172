"""Planar poses and the argument checks every value type of the world shares."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from petriflow.errors import SimError

__all__ = ["Pose", "wrap_angle"]

FloatArray = NDArray[np.float64]

# the number types a coordinate or a limit may be given as (numpy scalars included)
REAL = (int, float, np.integer, np.floating)
INTEGRAL = (int, np.integer)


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
                raise SimError(
                    f"Pose.{name} must be a finite number, got {value!r}", element="Pose"
                )
            object.__setattr__(self, name, float(value))

    def compose(self, other: Pose) -> Pose:
        """``other`` (given in this pose's frame) expressed in the frame this pose is given in."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return Pose(
            self.x + c * other.x - s * other.y,
            self.y + s * other.x + c * other.y,
            wrap_angle(self.theta + other.theta),
        )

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


def as_point(value: object, what: str) -> tuple[float, float]:
    """``value`` as a finite 2D point, or a :class:`SimError` naming ``what``."""
    try:
        x, y = (float(v) for v in value)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise SimError(f"{what} must be a point (x, y), got {value!r}", element=what) from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise SimError(f"{what} must be finite, got {value!r}", element=what)
    return (x, y)


def as_points(
    values: Sequence[object], what: str, *, at_least: int
) -> tuple[tuple[float, float], ...]:
    """``values`` as a tuple of at least ``at_least`` finite 2D points."""
    if isinstance(values, str | bytes):
        raise SimError(f"{what} must be a sequence of points (x, y), got {values!r}", element=what)
    points = tuple(as_point(v, f"{what}[{i}]") for i, v in enumerate(values))
    if len(points) < at_least:
        raise SimError(f"{what} needs at least {at_least} points, got {len(points)}", element=what)
    return points


def check_positive(
    value: float, what: str, *, allow_zero: bool = False, allow_inf: bool = False
) -> float:
    """``value`` as a float that is ``> 0`` (or ``>= 0``), or a :class:`SimError`."""
    if not isinstance(value, REAL) or math.isnan(value):
        raise SimError(f"{what} must be a number, got {value!r}", element=what)
    if math.isinf(value) and not allow_inf:
        raise SimError(f"{what} must be finite, got {value!r}", element=what)
    if value < 0 or (value == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise SimError(f"{what} must be {bound}, got {value!r}", element=what)
    return float(value)


def check_finite(value: float, what: str) -> float:
    """``value`` as a finite float, or a :class:`SimError`."""
    if not isinstance(value, REAL) or not math.isfinite(value):
        raise SimError(f"{what} must be a finite number, got {value!r}", element=what)
    return float(value)


def points_in_polygon(points: FloatArray, polygon: FloatArray) -> NDArray[np.bool_]:
    """Even-odd test of points ``(..., 2)`` against a simple polygon ``(E, 2)``."""
    px = points[..., 0, None]
    py = points[..., 1, None]
    x0, y0 = polygon[:, 0], polygon[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    straddles = (y0 > py) != (y1 > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = x0 + (py - y0) * (x1 - x0) / (y1 - y0)
    crossings = straddles & (px < x_cross)
    return np.asarray(np.count_nonzero(crossings, axis=-1) % 2 == 1)
