"""The sensors: a planar laser scanner and a downward-tilted time-of-flight depth camera.

Both are frozen configurations whose ``read(world, pose, rng=...)`` casts rays into a
:class:`~petriflow.sim.World`; ``pose`` is where the sensor stands on the floor and which
way it looks.  Noise is drawn from the ``numpy.random.Generator`` passed in, so a reading
is a pure function of the world, the pose and the generator's state.

The defaults follow the dissertation's PATSY AGV: a SICK S300 laser scanner with 0.5 degree
resolution (section 6.6; 270 degrees and 30 m are the S300's own field of view and range)
mounted 6 cm above the floor (section 6.3.4: obstacles lower than 6 cm are below the laser
plane), and a Fotonic E70P TOF camera of 160 x 120 pixels (section 6.10.1) mounted 10 cm
high and tilted 15 degrees down (Figure 6.1), with a minimum range of 0.15 m and a maximum
of about 10 m (section 6.4.1).  The 70 degree field of view and the rates (12.5 Hz, 20 Hz)
are typical values, not the dissertation's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from petriflow.errors import SimError
from petriflow.messages import DepthFrame
from petriflow.sim._geometry import INTEGRAL, FloatArray, Pose, check_finite, check_positive
from petriflow.sim._raycast import cast, cull
from petriflow.sim._world import World

__all__ = ["DepthCamera", "DepthFrame", "LaserScanner"]


def _noise_source(
    rng: np.random.Generator | None, noise: float, sensor: str, parameter: str
) -> np.random.Generator | None:
    """The generator to draw noise from, or ``None`` for an ideal reading."""
    if noise == 0.0:
        return None
    if not isinstance(rng, np.random.Generator):
        raise SimError(
            f"{sensor} has {parameter}={noise} but got rng={rng!r}; pass "
            f"rng=numpy.random.default_rng(seed), or set {parameter}=0 for ideal readings",
            element=sensor,
        )
    return rng


def _check_pose(pose: object, sensor: str) -> Pose:
    if not isinstance(pose, Pose):
        raise SimError(f"{sensor} needs the sensor's pose as a Pose, got {pose!r}", element=sensor)
    return pose


def _check_world(world: object, sensor: str) -> World:
    if not isinstance(world, World):
        raise SimError(f"{sensor} needs a World to sense, got {world!r}", element=sensor)
    return world


@dataclass(frozen=True, slots=True)
class LaserScanner:
    """A planar laser range scanner at ``mount_height`` above the floor.

    Beam ``k`` points at ``angle_min + k * resolution`` (radians, counter-clockwise from
    the sensor's heading) up to ``angle_max``.  It sees what crosses its plane: walls,
    boxes and cylinders whose height range contains ``mount_height`` (so a container shows
    only its wheels and a person only their legs).  A beam that hits nothing within
    ``max_range`` reads ``inf``.  ``range_noise`` is the standard deviation (metres) of
    Gaussian noise added to every hit; ``rate`` is the scan rate in Hz.

    Examples
    --------
    >>> from petriflow.sim import Wall, World
    >>> world = World(walls=[Wall((3, -5), (3, 5))])
    >>> laser = LaserScanner(angle_min=-0.5, angle_max=0.5, resolution=0.5)
    >>> laser.scan(world, Pose(0, 0, 0)).round(3).tolist()
    [3.418, 3.0, 3.418]
    """

    angle_min: float = -math.radians(135.0)
    angle_max: float = math.radians(135.0)
    resolution: float = math.radians(0.5)
    max_range: float = 30.0
    mount_height: float = 0.06
    range_noise: float = 0.0
    rate: float = 12.5

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "angle_min", check_finite(self.angle_min, "LaserScanner.angle_min")
        )
        object.__setattr__(
            self, "angle_max", check_finite(self.angle_max, "LaserScanner.angle_max")
        )
        if not self.angle_min <= self.angle_max <= self.angle_min + 2 * math.pi:
            raise SimError(
                f"LaserScanner needs angle_min <= angle_max <= angle_min + 2*pi, got "
                f"angle_min={self.angle_min}, angle_max={self.angle_max}",
                element="LaserScanner",
            )
        for name in ("resolution", "max_range", "mount_height", "rate"):
            value = check_positive(getattr(self, name), f"LaserScanner.{name}")
            object.__setattr__(self, name, value)
        noise = check_positive(self.range_noise, "LaserScanner.range_noise", allow_zero=True)
        object.__setattr__(self, "range_noise", noise)

    @property
    def angles(self) -> FloatArray:
        """The beam angles (radians, in the sensor frame), one per range."""
        count = math.floor((self.angle_max - self.angle_min) / self.resolution + 1e-9) + 1
        return self.angle_min + self.resolution * np.arange(count, dtype=np.float64)

    def scan(
        self, world: World, pose: Pose, *, rng: np.random.Generator | None = None
    ) -> FloatArray:
        """The ranges (metres, ``inf`` for no return) seen from ``pose`` in ``world``."""
        world = _check_world(world, "LaserScanner")
        pose = _check_pose(pose, "LaserScanner")
        noise = _noise_source(rng, self.range_noise, "LaserScanner", "range_noise")
        angles = self.angles + pose.theta
        dirs = np.column_stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)])
        origin = np.array([pose.x, pose.y, self.mount_height])
        dist, _ = cast(cull(world._scene(), origin, dirs, self.max_range), origin, dirs)
        hit = dist <= self.max_range
        if noise is not None:
            noisy = dist + noise.normal(0.0, self.range_noise, size=dist.shape)
            dist = np.where(hit, np.clip(noisy, 0.0, self.max_range), dist)
        return np.where(hit, dist, np.inf)

    def read(
        self, world: World, pose: Pose, *, rng: np.random.Generator | None = None
    ) -> FloatArray:
        """The sensor interface of :class:`~petriflow.sim.Simulation`: :meth:`scan`."""
        return self.scan(world, pose, rng=rng)

    def to_points(self, ranges: FloatArray) -> FloatArray:
        """The scan as points ``(n, 2)`` in the sensor frame; ``NaN`` rows for no return."""
        ranges = np.asarray(ranges, dtype=np.float64)
        angles = self.angles
        if ranges.shape != angles.shape:
            raise SimError(
                f"LaserScanner.to_points expects {len(angles)} ranges, got shape {ranges.shape}",
                element="LaserScanner",
            )
        finite = np.where(np.isfinite(ranges), ranges, np.nan)
        return np.column_stack([finite * np.cos(angles), finite * np.sin(angles)])


@dataclass(frozen=True, slots=True)
class DepthCamera:
    """A pinhole time-of-flight camera ``mount_height`` above the floor, tilted down by ``tilt``.

    ``fov`` is the horizontal field of view; pixels are square, so the vertical one follows
    from ``rows / columns``.  Returned light falls off with the square of the distance and
    with the cosine of the angle of incidence::

        intensity = max_intensity * |cos(incidence)| * (reference_range / distance) ** 2

    (clipped to ``max_intensity``), and a pixel reads ``NaN`` when it is below
    ``min_intensity`` or the distance is outside ``[min_range, max_range]``.  With the
    defaults this reproduces what section 6.4.1 reports of the E70P: the floor, hit at a
    grazing angle, returns only up to about 2 m, a wall facing the camera up to 10 m.

    A hole in the floor gives points *below* the floor (its inner walls and bottom) where
    enough light comes back, and ``NaN`` where it does not (a deep hole seen from afar):
    both are negative obstacles to a detector.

    ``frame="base"`` gives points with ``x`` forward, ``y`` left, ``z`` up and the origin on
    the floor below the lens (so a point's ``z`` is its height above the floor, as the
    obstacle detection of section 6.5 wants); ``frame="optical"`` gives ``x`` right, ``y``
    down, ``z`` along the optical axis from the lens.  ``depth_noise`` is the standard
    deviation (metres) of Gaussian noise along each ray; ``rate`` is the frame rate in Hz.

    Examples
    --------
    >>> from petriflow.sim import World
    >>> camera = DepthCamera(columns=4, rows=3)
    >>> points, intensity = camera.capture(World(), Pose(0, 0, 0))
    >>> points.shape, intensity.shape
    ((3, 4, 3), (3, 4))
    >>> bool(np.allclose(points[2, :, 2], 0.0, atol=1e-6))  # the bottom row sees the floor
    True
    """

    columns: int = 160
    rows: int = 120
    fov: float = math.radians(70.0)
    mount_height: float = 0.10
    tilt: float = math.radians(15.0)
    min_range: float = 0.15
    max_range: float = 10.0
    max_intensity: float = 1024.0
    min_intensity: float = 10.0
    reference_range: float = 1.0
    depth_noise: float = 0.0
    frame: str = "base"
    rate: float = 20.0

    def __post_init__(self) -> None:
        for name in ("columns", "rows"):
            value = getattr(self, name)
            if not isinstance(value, INTEGRAL) or isinstance(value, bool) or value < 1:
                raise SimError(
                    f"DepthCamera.{name} must be a positive int, got {value!r}",
                    element="DepthCamera",
                )
            object.__setattr__(self, name, int(value))
        fov = check_positive(self.fov, "DepthCamera.fov")
        if fov >= math.pi:
            raise SimError(
                f"DepthCamera.fov must be below pi (180 degrees) for a pinhole camera, got {fov}",
                element="DepthCamera",
            )
        object.__setattr__(self, "fov", fov)
        object.__setattr__(self, "tilt", check_finite(self.tilt, "DepthCamera.tilt"))
        for name in (
            "mount_height",
            "max_range",
            "max_intensity",
            "reference_range",
            "rate",
        ):
            object.__setattr__(
                self, name, check_positive(getattr(self, name), f"DepthCamera.{name}")
            )
        for name in ("min_range", "min_intensity", "depth_noise"):
            value = check_positive(getattr(self, name), f"DepthCamera.{name}", allow_zero=True)
            object.__setattr__(self, name, value)
        if self.min_range >= self.max_range:
            raise SimError(
                f"DepthCamera.min_range={self.min_range} must be below max_range={self.max_range}",
                element="DepthCamera",
            )
        if self.frame not in ("base", "optical"):
            raise SimError(
                f"DepthCamera.frame must be 'base' or 'optical', got {self.frame!r}",
                element="DepthCamera",
            )

    @property
    def focal_length(self) -> float:
        """The focal length in pixels (square pixels)."""
        return self.columns / 2 / math.tan(self.fov / 2)

    def rays(self) -> tuple[FloatArray, FloatArray]:
        """Unit pixel rays ``(rows, columns, 3)`` in the optical and in the base frame."""
        f = self.focal_length
        u = (np.arange(self.columns) + 0.5 - self.columns / 2) / f
        v = (np.arange(self.rows) + 0.5 - self.rows / 2) / f
        xo, yo = np.meshgrid(u, v)
        optical = np.stack([xo, yo, np.ones_like(xo)], axis=-1)
        optical /= np.linalg.norm(optical, axis=-1, keepdims=True)
        # optical (x right, y down, z ahead) -> level base (x ahead, y left, z up),
        # then pitch the camera down by the tilt
        fwd, left, up = optical[..., 2], -optical[..., 0], -optical[..., 1]
        c, s = math.cos(self.tilt), math.sin(self.tilt)
        base = np.stack([c * fwd + s * up, left, -s * fwd + c * up], axis=-1)
        return optical, base

    def capture(
        self, world: World, pose: Pose, *, rng: np.random.Generator | None = None
    ) -> DepthFrame:
        """The frame seen from ``pose`` (the point on the floor below the lens) in ``world``."""
        world = _check_world(world, "DepthCamera")
        pose = _check_pose(pose, "DepthCamera")
        noise = _noise_source(rng, self.depth_noise, "DepthCamera", "depth_noise")
        optical, base = self.rays()
        flat = base.reshape(-1, 3)
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        dirs = np.column_stack(
            [c * flat[:, 0] - s * flat[:, 1], s * flat[:, 0] + c * flat[:, 1], flat[:, 2]]
        )
        origin = np.array([pose.x, pose.y, self.mount_height])
        dist, normal = cast(cull(world._scene(), origin, dirs, self.max_range), origin, dirs)
        with np.errstate(divide="ignore", over="ignore"):
            cosine = np.abs(np.sum(normal * dirs, axis=1))
            intensity = self.max_intensity * cosine * (self.reference_range / dist) ** 2
        intensity = np.minimum(intensity, self.max_intensity)
        valid = (
            np.isfinite(dist)
            & (dist >= self.min_range)
            & (dist <= self.max_range)
            & (intensity >= self.min_intensity)
        )
        if noise is not None:
            dist = dist + noise.normal(0.0, self.depth_noise, size=dist.shape)
        shape = (self.rows, self.columns)
        dist_img = np.where(valid, dist, np.nan).reshape(shape)
        if self.frame == "base":
            points = base * dist_img[..., None]
            points[..., 2] += self.mount_height
        else:
            points = optical * dist_img[..., None]
        return DepthFrame(
            points.astype(np.float32),
            np.where(valid, intensity, 0.0).reshape(shape).astype(np.float32),
        )

    def read(
        self, world: World, pose: Pose, *, rng: np.random.Generator | None = None
    ) -> DepthFrame:
        """The sensor interface of :class:`~petriflow.sim.Simulation`: :meth:`capture`."""
        return self.capture(world, pose, rng=rng)
