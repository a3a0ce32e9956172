"""The sensor messages that robot graphs pass: what a sensor reads and what odometry says,
what a robot perceives of the stations' operators and what it asks of them.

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

__all__ = ["DepthFrame", "LaserScan", "RobotState", "StationRequest", "StationView"]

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


@dataclass(frozen=True, slots=True)
class StationView:
    """What a robot perceives of the cube stations at simulation ``time``: the label of
    the cube in its ``hopper`` (``None`` when empty), the pose of the ``filling`` station's
    sign and the delivery ``signs`` on its map, ``(label, pose)`` by label.

    Examples
    --------
    >>> view = StationView(0.0, 1, Pose(0, 0, 0), ((1, Pose(5, 0, 0)),))
    >>> view.sign(1), view.sign(2), view.sign(None)
    (Pose(x=5.0, y=0.0, theta=0.0), None, None)
    """

    time: float
    hopper: int | None
    filling: Pose
    signs: tuple[tuple[int, Pose], ...]

    def sign(self, label: int | None) -> Pose | None:
        """The pose of delivery sign ``label`` if it is on the map, else ``None``."""
        return next((pose for n, pose in self.signs if n == label), None)


@dataclass(frozen=True, slots=True)
class StationRequest:
    """What a robot asks of the stations: ``signal`` (its lamp is on: an operator near it
    should serve it) and ``look`` (map the delivery signs in sight).

    Examples
    --------
    >>> StationRequest(signal=True)
    StationRequest(signal=True, look=False)
    """

    signal: bool = False
    look: bool = False
