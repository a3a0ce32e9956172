"""The sensor messages that robot graphs pass: what a sensor reads and what odometry says.

They sit below :mod:`petriflow.sim` (which produces them) and :mod:`petriflow.nodes`
(whose perception nodes consume them), so that a node written against them runs the same
on simulated and on real sensors, and neither package imports the other.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from petriflow.geometry import Pose

__all__ = ["DepthFrame", "LaserScan", "RobotState"]

FloatArray = NDArray[np.float64]


class DepthFrame(NamedTuple):
    """One depth-camera image: an organised point cloud and its intensity image.

    ``points`` is ``(rows, columns, 3)`` float32, ``NaN`` where nothing returned light;
    ``intensity`` is ``(rows, columns)`` float32, ``0`` there.
    """

    points: NDArray[np.float32]
    intensity: NDArray[np.float32]


@dataclass(frozen=True, slots=True)
class RobotState:
    """Odometry of one robot: ``pose`` (world frame), ``velocity`` (its command space) and
    ``lift`` stroke, at simulation ``time``."""

    time: float
    pose: Pose
    velocity: tuple[float, ...]
    lift: float


@dataclass(frozen=True, slots=True, eq=False)
class LaserScan:
    """One laser scan: ``ranges`` with their beam ``angles`` (scanner frame), the
    scanner's world ``pose`` when it was taken, at simulation ``time``."""

    time: float
    ranges: FloatArray
    angles: FloatArray
    pose: Pose
