"""A top-down picture of a simulation as a PNG, drawn by a tiny numpy rasteriser.

matplotlib is not a dependency of petriflow (the simulator may import numpy only, see
DESIGN.md), and a map of lines, polygons and discs needs little: shapes are rasterised by
testing pixel centres, and the PNG is written with ``zlib`` and ``struct``.
"""

from __future__ import annotations

import itertools
import math
import os
import struct
import zlib
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from petriflow.errors import SimError
from petriflow.sim._geometry import REAL, FloatArray, points_in_polygon
from petriflow.sim._simulation import Simulation

__all__ = ["plot_trajectory", "write_png"]

Color = tuple[int, int, int]

_BACKGROUND: Color = (255, 255, 255)
_WALL: Color = (0, 0, 0)
_HOLE: Color = (70, 70, 70)
_OBJECT: Color = (150, 165, 205)
_OVERHANG: Color = (205, 215, 240)
_POLE: Color = (110, 120, 150)
_CONTAINER: Color = (150, 95, 40)
_PERSON: Color = (200, 0, 160)
_LOCATION: Color = (0, 150, 0)
# one colour per robot, cycled
_ROBOTS: tuple[Color, ...] = ((220, 30, 30), (30, 90, 230), (240, 150, 0), (0, 160, 160))


def write_png(path: str | os.PathLike[str], image: NDArray[np.uint8]) -> Path:
    """Write an ``(H, W, 3)`` uint8 RGB image as a PNG file; return its path.

    Examples
    --------
    >>> import tempfile
    >>> out = write_png(Path(tempfile.mkdtemp()) / "dot.png", np.zeros((2, 3, 3), np.uint8))
    >>> out.read_bytes()[:8]
    b'\\x89PNG\\r\\n\\x1a\\n'
    """
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8 or 0 in image.shape:
        raise SimError(
            f"write_png needs a non-empty (H, W, 3) uint8 image, got shape {image.shape} "
            f"dtype {image.dtype}",
            element="write_png",
        )
    height, width = image.shape[:2]
    raw = b"".join(b"\x00" + image[row].tobytes() for row in range(height))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        )

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    out = Path(path)
    out.write_bytes(
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw, 9))
        + chunk(b"IEND", b"")
    )
    return out


class _Canvas:
    """World coordinates (metres, y up) onto an image (pixels, y down)."""

    def __init__(self, bounds: tuple[float, float, float, float], size: int) -> None:
        xmin, ymin, xmax, ymax = bounds
        self.scale = size / max(xmax - xmin, ymax - ymin)
        self.xmin, self.ymax = xmin, ymax
        width = max(1, math.ceil((xmax - xmin) * self.scale))
        height = max(1, math.ceil((ymax - ymin) * self.scale))
        self.image = np.full((height, width, 3), _BACKGROUND, dtype=np.uint8)

    def _pixels(self, points: FloatArray) -> FloatArray:
        points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        return np.column_stack(
            [(points[:, 0] - self.xmin) * self.scale, (self.ymax - points[:, 1]) * self.scale]
        )

    def _window(self, lo: FloatArray, hi: FloatArray) -> tuple[slice, slice, FloatArray] | None:
        """The pixel window covering ``lo..hi`` and its pixel centres ``(h, w, 2)``."""
        height, width = self.image.shape[:2]
        c0, r0 = max(0, math.floor(lo[0])), max(0, math.floor(lo[1]))
        c1, r1 = min(width, math.ceil(hi[0]) + 1), min(height, math.ceil(hi[1]) + 1)
        if c0 >= c1 or r0 >= r1:
            return None
        cols, rows = np.meshgrid(np.arange(c0, c1) + 0.5, np.arange(r0, r1) + 0.5)
        return slice(r0, r1), slice(c0, c1), np.stack([cols, rows], axis=-1)

    def polygon(self, points: FloatArray, color: Color) -> None:
        pix = self._pixels(points)
        window = self._window(pix.min(axis=0), pix.max(axis=0))
        if window is not None:
            rows, cols, centres = window
            self.image[rows, cols][points_in_polygon(centres, pix)] = color

    def disc(self, center: FloatArray, radius: float, color: Color, *, min_px: float = 1.5) -> None:
        (c,) = self._pixels(center)
        r = max(radius * self.scale, min_px)
        window = self._window(c - r, c + r)
        if window is not None:
            rows, cols, centres = window
            inside = np.sum((centres - c) ** 2, axis=-1) <= r * r
            self.image[rows, cols][inside] = color

    def polyline(self, points: FloatArray, color: Color, *, width: float = 2.0) -> None:
        pix = self._pixels(points)
        half = width / 2
        for a, b in itertools.pairwise(pix):
            window = self._window(np.minimum(a, b) - half, np.maximum(a, b) + half)
            if window is None:
                continue
            rows, cols, centres = window
            seg = b - a
            length2 = float(seg @ seg)
            f = np.zeros(centres.shape[:2]) if length2 == 0 else (centres - a) @ seg / length2
            nearest = a + np.clip(f, 0.0, 1.0)[..., None] * seg
            close = np.sum((centres - nearest) ** 2, axis=-1) <= half * half
            self.image[rows, cols][close] = color


def plot_trajectory(
    sim: Simulation, path: str | os.PathLike[str], *, size: int = 800, margin: float = 0.5
) -> Path:
    """Draw the world and every robot's trajectory top-down into the PNG file ``path``.

    Walls are black, holes dark grey, obstacles blue (lighter when overhanging),
    containers brown with their wheels, people magenta (their path and where they are
    now), named locations green, and each robot's trajectory in its own colour ending in
    its footprint and heading.  ``size`` is the image's longer side in pixels; ``margin``
    (metres) is added around the world's bounds.

    Examples
    --------
    >>> import tempfile
    >>> from petriflow.sim import OmniRobot, person_corridor
    >>> sim = Simulation(person_corridor())
    >>> sim.add_robot("robot", OmniRobot(pose=sim.world.location("start")))
    >>> sim.command("robot", (0.8, 0.0, 0.0))
    >>> for _ in range(20):
    ...     _ = sim.step(0.1)
    >>> out = plot_trajectory(sim, Path(tempfile.mkdtemp()) / "run.png", size=200)
    >>> out.suffix
    '.png'
    """
    if not isinstance(sim, Simulation):
        raise SimError(
            f"plot_trajectory needs a Simulation, got {sim!r}", element="plot_trajectory"
        )
    if not isinstance(size, int) or isinstance(size, bool) or not 16 <= size <= 8192:
        raise SimError(
            f"plot_trajectory size must be an int in 16..8192 pixels, got {size!r}",
            element="plot_trajectory",
        )
    if not isinstance(margin, REAL) or not 0 <= margin < math.inf:
        raise SimError(
            f"plot_trajectory margin must be a finite number >= 0, got {margin!r}",
            element="plot_trajectory",
        )
    world = sim.world
    trajectories = {name: sim.trajectory(name) for name in sim.robots}
    xmin, ymin, xmax, ymax = world.bounds()
    for name, traj in trajectories.items():
        r = sim.robot(name).radius
        xmin, ymin = min(xmin, traj[:, 1].min() - r), min(ymin, traj[:, 2].min() - r)
        xmax, ymax = max(xmax, traj[:, 1].max() + r), max(ymax, traj[:, 2].max() + r)
    canvas = _Canvas((xmin - margin, ymin - margin, xmax + margin, ymax + margin), size)

    for hole in world.holes:
        canvas.polygon(np.array(hole.polygon), _HOLE)
    for box in world.boxes:
        canvas.polygon(box.corners(), _OVERHANG if box.base > 0 else _OBJECT)
    for cylinder in world.cylinders:
        canvas.disc(np.array(cylinder.center), cylinder.radius, _POLE)
    for container in world.containers:
        corners = container.body().corners()
        canvas.polyline(np.vstack([corners, corners[:1]]), _CONTAINER)
        for wheel in container.wheel_positions():
            canvas.disc(wheel, container.wheel_radius, _CONTAINER, min_px=2.5)
    for wall in world.walls:
        canvas.polyline(np.array([wall.start, wall.end]), _WALL, width=3.0)
    for person in world.people:
        if len(person.path) > 1:
            canvas.polyline(np.array(person.path), _PERSON, width=1.0)
        where = person.pose(world.time)
        canvas.disc(np.array([where.x, where.y]), person.torso_radius, _PERSON)
    for _, pose in world.locations:
        size_m = 4.0 / canvas.scale
        for dx, dy in ((1, 1), (1, -1)):
            ends = np.array(
                [
                    [pose.x - dx * size_m, pose.y - dy * size_m],
                    [pose.x + dx * size_m, pose.y + dy * size_m],
                ]
            )
            canvas.polyline(ends, _LOCATION, width=2.0)
    for i, (name, traj) in enumerate(trajectories.items()):
        color = _ROBOTS[i % len(_ROBOTS)]
        canvas.polyline(traj[:, 1:3], color, width=2.0)
        robot = sim.robot(name)
        pose = robot.pose
        ring = np.linspace(0.0, 2 * math.pi, 33)
        circle = np.column_stack(
            [pose.x + robot.radius * np.cos(ring), pose.y + robot.radius * np.sin(ring)]
        )
        canvas.polyline(circle, color, width=2.0)
        tip = [
            pose.x + robot.radius * math.cos(pose.theta),
            pose.y + robot.radius * math.sin(pose.theta),
        ]
        canvas.polyline(np.array([[pose.x, pose.y], tip]), color, width=2.0)
    return write_png(path, canvas.image)
