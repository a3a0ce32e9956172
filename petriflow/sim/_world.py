"""The world: walls, obstacles with heights, holes in the floor, containers and people.

Everything is a frozen value.  The floor is the plane ``z = 0`` except inside holes; heights
are metres above it.  The obstacle types follow section 6.3.4 of the dissertation: *objects*
reach into the laser plane, *overhanging* obstacles start above it (``Box(base=...)``),
*small* obstacles stay below it, and *negative* obstacles are :class:`Hole` regions.
A person moves with the world's ``time``; :meth:`World.at` gives the world at another time.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from petriflow.errors import SimError
from petriflow.sim._geometry import (
    FloatArray,
    Pose,
    as_point,
    as_points,
    check_finite,
    check_positive,
    points_in_polygon,
)
from petriflow.sim._raycast import Scene, overlaps, overlaps_at

__all__ = ["Box", "Container", "Cylinder", "Hole", "Person", "Wall", "World"]


@dataclass(frozen=True, slots=True)
class Wall:
    """A wall: the vertical strip over the segment ``start``-``end`` from the floor to ``height``.

    Examples
    --------
    >>> Wall((0, 0), (4, 0))
    Wall(start=(0.0, 0.0), end=(4.0, 0.0), height=2.5)
    """

    start: tuple[float, float]
    end: tuple[float, float]
    height: float = 2.5

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", as_point(self.start, "Wall.start"))
        object.__setattr__(self, "end", as_point(self.end, "Wall.end"))
        object.__setattr__(self, "height", check_positive(self.height, "Wall.height"))
        if self.start == self.end:
            raise SimError(
                f"Wall.start and Wall.end must differ, both are {self.start}", element="Wall"
            )


@dataclass(frozen=True, slots=True)
class Box:
    """A box obstacle: footprint ``size = (length, width)`` centred at ``center``, rotated by
    ``yaw``, occupying ``base <= z <= height``.

    ``base > 0`` makes an overhanging obstacle (a table top, a shelf board); a ``height``
    below the laser plane makes a small obstacle only the depth camera sees.

    Examples
    --------
    >>> Box((2, 0), (0.4, 0.4), height=0.3).corners().round(2).tolist()
    [[2.2, 0.2], [1.8, 0.2], [1.8, -0.2], [2.2, -0.2]]
    """

    center: tuple[float, float]
    size: tuple[float, float]
    height: float
    yaw: float = 0.0
    base: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", as_point(self.center, "Box.center"))
        length, width = as_point(self.size, "Box.size")
        check_positive(length, "Box.size[0]")
        check_positive(width, "Box.size[1]")
        object.__setattr__(self, "size", (length, width))
        object.__setattr__(self, "yaw", check_finite(self.yaw, "Box.yaw"))
        object.__setattr__(self, "base", check_positive(self.base, "Box.base", allow_zero=True))
        object.__setattr__(self, "height", check_positive(self.height, "Box.height"))
        if self.height <= self.base:
            raise SimError(
                f"Box.height must be above Box.base, got height={self.height} <= base={self.base}",
                element="Box",
            )

    def corners(self) -> FloatArray:
        """The footprint's corners ``(4, 2)``, counter-clockwise from front-left."""
        half_l, half_w = self.size[0] / 2, self.size[1] / 2
        local = np.array(
            [[half_l, half_w], [-half_l, half_w], [-half_l, -half_w], [half_l, -half_w]]
        )
        return Pose(*self.center, self.yaw).apply(local)


@dataclass(frozen=True, slots=True)
class Cylinder:
    """An upright cylinder (a pole, a leg, a wheel, a robot) over ``base <= z <= height``.

    Examples
    --------
    >>> Cylinder((1, 1), 0.1, height=0.5)
    Cylinder(center=(1.0, 1.0), radius=0.1, height=0.5, base=0.0)
    """

    center: tuple[float, float]
    radius: float
    height: float
    base: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", as_point(self.center, "Cylinder.center"))
        object.__setattr__(self, "radius", check_positive(self.radius, "Cylinder.radius"))
        object.__setattr__(
            self, "base", check_positive(self.base, "Cylinder.base", allow_zero=True)
        )
        object.__setattr__(self, "height", check_positive(self.height, "Cylinder.height"))
        if self.height <= self.base:
            raise SimError(
                f"Cylinder.height must be above Cylinder.base, got height={self.height} "
                f"<= base={self.base}",
                element="Cylinder",
            )


@dataclass(frozen=True, slots=True)
class Hole:
    """A negative obstacle: the floor is missing inside ``polygon`` down to ``depth``.

    An infinite ``depth`` (a descending staircase, a loading dock) has no bottom; the
    depth camera can still see the hole's inner walls below the floor.

    Examples
    --------
    >>> Hole([(0, 0), (1, 0), (1, 1), (0, 1)], depth=0.5).depth
    0.5
    """

    polygon: Sequence[tuple[float, float]]
    depth: float = math.inf

    def __post_init__(self) -> None:
        object.__setattr__(self, "polygon", as_points(self.polygon, "Hole.polygon", at_least=3))
        object.__setattr__(self, "depth", check_positive(self.depth, "Hole.depth", allow_inf=True))
        if _signed_area(np.array(self.polygon)) == 0.0:
            raise SimError(f"Hole.polygon encloses no area: {self.polygon}", element="Hole")

    def contains(self, points: FloatArray) -> NDArray[np.bool_]:
        """Whether each point ``(..., 2)`` lies inside the hole (a boolean array)."""
        return points_in_polygon(points, np.array(self.polygon))


@dataclass(frozen=True, slots=True)
class Container:
    """A payload container: a box body standing on four caster wheels (section 6.6).

    The body spans ``length`` along the container's ``pose`` heading and ``width`` across,
    from ``clearance`` (where an AGV drives beneath it) up to ``height``.  The four wheels
    are cylinders of ``wheel_radius`` from the floor to the body, ``wheel_inset`` in from
    the body's edges: all a laser scanner below ``clearance`` sees of a container.

    Examples
    --------
    >>> Container(Pose(3, 0, 0)).wheel_positions().round(2).tolist()
    [[3.44, 0.29], [3.44, -0.29], [2.56, 0.29], [2.56, -0.29]]
    """

    pose: Pose
    length: float = 1.0
    width: float = 0.7
    clearance: float = 0.3
    height: float = 1.1
    wheel_radius: float = 0.05
    wheel_inset: float = 0.06

    def __post_init__(self) -> None:
        if not isinstance(self.pose, Pose):
            raise SimError(f"Container.pose must be a Pose, got {self.pose!r}", element="Container")
        for name in ("length", "width", "clearance", "height", "wheel_radius", "wheel_inset"):
            object.__setattr__(self, name, check_positive(getattr(self, name), f"Container.{name}"))
        if self.height <= self.clearance:
            raise SimError(
                f"Container.height must be above Container.clearance, got height={self.height} "
                f"<= clearance={self.clearance}",
                element="Container",
            )
        if 2 * self.wheel_inset >= min(self.length, self.width):
            raise SimError(
                f"Container.wheel_inset={self.wheel_inset} puts the wheels outside a "
                f"{self.length} x {self.width} body; it must be below half the smaller side",
                element="Container",
            )

    def wheel_positions(self) -> FloatArray:
        """The wheel centres ``(4, 2)``: front-left, front-right, rear-left, rear-right."""
        dx = self.length / 2 - self.wheel_inset
        dy = self.width / 2 - self.wheel_inset
        local = np.array([[dx, dy], [dx, -dy], [-dx, dy], [-dx, -dy]])
        return self.pose.apply(local)

    def body(self) -> Box:
        """The container's body as a :class:`Box`."""
        return Box(
            (self.pose.x, self.pose.y),
            (self.length, self.width),
            height=self.height,
            yaw=self.pose.theta,
            base=self.clearance,
        )

    def wheels(self) -> tuple[Cylinder, ...]:
        """The four wheels as :class:`Cylinder` values, in :meth:`wheel_positions` order."""
        return tuple(
            Cylinder((float(x), float(y)), self.wheel_radius, height=self.clearance)
            for x, y in self.wheel_positions()
        )


@dataclass(frozen=True, slots=True)
class Person:
    """A person walking along the polyline ``path`` at ``speed``, starting at ``start_time``.

    The person waits at the first waypoint until ``start_time`` and stops at the last one
    (or starts over when ``loop`` is true).  Seen from a laser plane below the hips, a
    person is two legs (cylinders ``hip_width`` apart that swing by a quarter of ``stride``
    back and forth while walking); above the hips a torso cylinder up to ``height``.

    Examples
    --------
    >>> p = Person([(0, 0), (10, 0)], speed=1.0)
    >>> p.pose(2.5)
    Pose(x=2.5, y=0.0, theta=0.0)
    """

    path: Sequence[tuple[float, float]]
    speed: float = 1.2
    start_time: float = 0.0
    loop: bool = False
    leg_radius: float = 0.07
    hip_width: float = 0.22
    hip_height: float = 0.85
    stride: float = 1.2
    torso_radius: float = 0.2
    height: float = 1.75
    _lengths: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", as_points(self.path, "Person.path", at_least=1))
        object.__setattr__(
            self, "speed", check_positive(self.speed, "Person.speed", allow_zero=True)
        )
        object.__setattr__(self, "start_time", check_finite(self.start_time, "Person.start_time"))
        for name in ("leg_radius", "hip_width", "hip_height", "stride", "torso_radius", "height"):
            object.__setattr__(self, name, check_positive(getattr(self, name), f"Person.{name}"))
        if self.height <= self.hip_height:
            raise SimError(
                f"Person.height={self.height} must be above Person.hip_height={self.hip_height}",
                element="Person",
            )
        for i in range(1, len(self.path)):
            if self.path[i] == self.path[i - 1]:
                raise SimError(
                    f"Person.path repeats the waypoint {self.path[i]} at index {i}; "
                    "consecutive waypoints must differ",
                    element="Person",
                )
        steps = np.hypot(*np.diff(np.array(self.path), axis=0).T)
        object.__setattr__(self, "_lengths", tuple(float(v) for v in np.cumsum(steps)))

    def distance_walked(self, time: float) -> float:
        """Metres walked along the path by ``time`` (the arc length reached)."""
        if not self._lengths:
            return 0.0
        total = self._lengths[-1]
        walked = max(0.0, time - self.start_time) * self.speed
        if self.loop:
            return walked % total
        return min(walked, total)

    def pose(self, time: float) -> Pose:
        """Where the person is at ``time``, heading along the current path segment."""
        if not self._lengths:
            return Pose(*self.path[0], 0.0)
        s = self.distance_walked(time)
        i = min(int(np.searchsorted(self._lengths, s, side="left")), len(self._lengths) - 1)
        start = self._lengths[i - 1] if i > 0 else 0.0
        (x0, y0), (x1, y1) = self.path[i], self.path[i + 1]
        f = (s - start) / (self._lengths[i] - start)
        return Pose(x0 + f * (x1 - x0), y0 + f * (y1 - y0), math.atan2(y1 - y0, x1 - x0))

    def legs(self, time: float) -> FloatArray:
        """The two leg centres ``(2, 2)`` at ``time``: left leg first."""
        phase = 2.0 * math.pi * self.distance_walked(time) / self.stride
        swing = self.stride / 4.0 * math.sin(phase)
        local = np.array([[swing, self.hip_width / 2], [-swing, -self.hip_width / 2]])
        return self.pose(time).apply(local)

    def cylinders(self, time: float) -> tuple[Cylinder, ...]:
        """The person at ``time`` as cylinders: left leg, right leg, torso."""
        legs = tuple(
            Cylinder((float(x), float(y)), self.leg_radius, height=self.hip_height)
            for x, y in self.legs(time)
        )
        where = self.pose(time)
        torso = Cylinder((where.x, where.y), self.torso_radius, self.height, base=self.hip_height)
        return (*legs, torso)


@dataclass(frozen=True, init=False)
class World:
    """A 2D world with heights: the value every sensor ray-casts against.

    Every argument takes any iterable (stored as a tuple).  ``locations`` names poses of
    interest (a start pose, a drop-off place, a filling station) for missions and tests,
    as a mapping or ``(name, pose)`` pairs; :meth:`location` looks one up.  ``time`` is
    when the world is seen: people are where their path puts them at that time.

    Examples
    --------
    >>> w = World(walls=[Wall((0, -1), (0, 1))], locations={"start": Pose(2, 0, 0)})
    >>> w.location("start")
    Pose(x=2.0, y=0.0, theta=0.0)
    >>> w.at(3.0).time
    3.0
    """

    walls: tuple[Wall, ...]
    boxes: tuple[Box, ...]
    cylinders: tuple[Cylinder, ...]
    holes: tuple[Hole, ...]
    containers: tuple[Container, ...]
    people: tuple[Person, ...]
    locations: tuple[tuple[str, Pose], ...]
    time: float

    def __init__(
        self,
        walls: Iterable[Wall] = (),
        boxes: Iterable[Box] = (),
        cylinders: Iterable[Cylinder] = (),
        holes: Iterable[Hole] = (),
        containers: Iterable[Container] = (),
        people: Iterable[Person] = (),
        locations: Mapping[str, Pose] | Iterable[tuple[str, Pose]] = (),
        time: float = 0.0,
    ) -> None:
        given: dict[str, tuple[object, type]] = {
            "walls": (walls, Wall),
            "boxes": (boxes, Box),
            "cylinders": (cylinders, Cylinder),
            "holes": (holes, Hole),
            "containers": (containers, Container),
            "people": (people, Person),
        }
        for name, (value, kind) in given.items():
            items = _as_tuple(value, f"World.{name}")
            for i, item in enumerate(items):
                if not isinstance(item, kind):
                    raise SimError(
                        f"World.{name}[{i}] must be a {kind.__name__}, got {item!r}",
                        element=f"World.{name}",
                    )
            object.__setattr__(self, name, items)
        object.__setattr__(self, "locations", _as_locations(locations))
        object.__setattr__(self, "time", check_finite(time, "World.time"))

    def location(self, name: str) -> Pose:
        """The pose named ``name`` in :attr:`locations`."""
        for key, pose in self.locations:
            if key == name:
                return pose
        known = ", ".join(key for key, _ in self.locations) or "(none)"
        raise SimError(
            f"the world has no location {name!r}; its locations are: {known}", element=name
        )

    def at(self, time: float) -> World:
        """This world seen at ``time``."""
        return replace(self, time=time)

    def evolve(self, **changes: Any) -> World:
        """A copy with ``changes`` applied (``world.evolve(boxes=...)``)."""
        return replace(self, **changes)

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of everything in the world (people's whole paths)."""
        pts: list[FloatArray] = [np.array([w.start, w.end]) for w in self.walls]
        pts += [b.corners() for b in self.boxes]
        pts += [
            np.array([c.center]) + c.radius * np.array([[-1, -1], [1, 1]]) for c in self.cylinders
        ]
        pts += [np.array(h.polygon) for h in self.holes]
        pts += [c.body().corners() for c in self.containers]
        pts += [np.array(p.path) for p in self.people]
        pts += [np.array([[pose.x, pose.y]]) for _, pose in self.locations]
        if not pts:
            return (-1.0, -1.0, 1.0, 1.0)
        every = np.concatenate(pts)
        lo, hi = every.min(axis=0), every.max(axis=0)
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    def collides(self, pose: Pose, radius: float, height: float = math.inf) -> bool:
        """Whether a round robot of ``radius`` and ``height`` at ``pose`` touches an obstacle.

        It touches walls, obstacles, wheels, people's legs and container bodies that start
        below ``height`` (an AGV lower than a container's clearance drives under it), and
        it collides with a hole when its centre is over it.

        Examples
        --------
        >>> from petriflow.sim import Container
        >>> world = World(containers=[Container(Pose(2, 0, 0))])
        >>> world.collides(Pose(2, 0, 0), 0.2, height=0.25)   # under the body, between wheels
        False
        >>> world.collides(Pose(2, 0, 0), 0.2, height=0.5)
        True
        """
        if not isinstance(pose, Pose):
            raise SimError(f"World.collides needs a Pose, got {pose!r}", element="World")
        radius = check_positive(radius, "World.collides radius")
        height = check_positive(height, "World.collides height", allow_inf=True)
        return overlaps(self._scene(), pose.x, pose.y, radius, height)

    def collides_at(self, points: ArrayLike, radius: float,
                    height: float = math.inf) -> NDArray[np.bool_]:
        """:meth:`collides` for many robot centres at once: ``points`` is ``(N, 2)`` of
        ``x, y``; one answer per point (what occupancy grids are made of).

        >>> world = World(walls=[Wall((0, 0), (0, 2))])
        >>> world.collides_at([[0.1, 1.0], [1.0, 1.0]], 0.2).tolist()
        [True, False]
        """
        xy = np.asarray(points, dtype=np.float64)
        if xy.ndim != 2 or xy.shape[1] != 2 or not np.isfinite(xy).all():
            raise SimError(f"World.collides_at needs finite (N, 2) points, got shape "
                           f"{xy.shape}", element="World")
        radius = check_positive(radius, "World.collides_at radius")
        height = check_positive(height, "World.collides_at height", allow_inf=True)
        return overlaps_at(self._scene(), xy, radius, height)

    def _scene(self) -> Scene:
        """The world at :attr:`time` as ray-casting primitives (for the sensors)."""
        boxes = list(self.boxes) + [c.body() for c in self.containers]
        cylinders = list(self.cylinders) + [w for c in self.containers for w in c.wheels()]
        cylinders += [part for p in self.people for part in p.cylinders(self.time)]
        return Scene.build(
            walls=[(w.start, w.end, 0.0, w.height) for w in self.walls],
            boxes=[(b.center, b.size, b.yaw, b.base, b.height) for b in boxes],
            cylinders=[(c.center, c.radius, c.base, c.height) for c in cylinders],
            holes=[(np.array(h.polygon), h.depth) for h in self.holes],
        )


def _as_tuple(value: object, what: str) -> tuple[Any, ...]:
    if isinstance(value, str | bytes | Mapping) or not isinstance(value, Iterable):
        raise SimError(f"{what} must be a sequence, got {value!r}", element=what)
    return tuple(value)


def _as_locations(value: object) -> tuple[tuple[str, Pose], ...]:
    pairs = value.items() if isinstance(value, Mapping) else _as_tuple(value, "World.locations")
    out: list[tuple[str, Pose]] = []
    seen: set[str] = set()
    for pair in pairs:
        if (
            not isinstance(pair, tuple)
            or len(pair) != 2
            or not isinstance(pair[0], str)
            or not isinstance(pair[1], Pose)
        ):
            raise SimError(
                f"World.locations must map names to Pose values, got {pair!r}",
                element="World.locations",
            )
        if pair[0] in seen:
            raise SimError(f"World.locations names {pair[0]!r} twice", element=pair[0])
        seen.add(pair[0])
        out.append((pair[0], pair[1]))
    return tuple(out)


def _signed_area(polygon: FloatArray) -> float:
    x, y = polygon[:, 0], polygon[:, 1]
    return float(0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
