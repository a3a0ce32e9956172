"""The argument checks every value type of the world shares."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from petriflow.errors import SimError
from petriflow.geometry import REAL, FloatArray, Pose, wrap_angle

__all__ = ["REAL", "FloatArray", "Pose", "wrap_angle"]

INTEGRAL = (int, np.integer)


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
