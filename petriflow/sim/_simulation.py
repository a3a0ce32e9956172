"""Stepping robots, people and sensors through time, deterministically under a seed."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from petriflow.errors import SimError
from petriflow.sim._geometry import INTEGRAL, FloatArray, Pose, check_positive
from petriflow.sim._operators import CubeOperators
from petriflow.sim._world import Cylinder, World

__all__ = ["Reading", "Robot", "Sensor", "Simulation"]

# Sensor ticks within this many seconds of a step's end count as due, so that summing
# floating-point steps (0.1 + 0.1 + 0.1) does not drop a tick.
_TICK_SLACK = 1e-9


@runtime_checkable
class Robot(Protocol):
    """What :class:`Simulation` needs of a robot (:class:`OmniRobot`, :class:`DiffDriveRobot`)."""

    @property
    def pose(self) -> Pose: ...

    @property
    def velocity(self) -> tuple[float, ...]: ...

    @property
    def radius(self) -> float: ...

    @property
    def height(self) -> float: ...

    def step(self, command: Sequence[float], dt: float) -> Any: ...

    def halted(self) -> Any: ...


@runtime_checkable
class Sensor(Protocol):
    """What :class:`Simulation` needs of a sensor (:class:`LaserScanner`, :class:`DepthCamera`)."""

    @property
    def rate(self) -> float: ...

    def read(self, world: World, pose: Pose, *, rng: np.random.Generator | None = None) -> Any: ...


@dataclass(frozen=True, slots=True)
class Reading:
    """One sensor reading: taken at ``time`` by ``sensor`` on ``robot``.

    ``data`` is what the sensor's ``read`` returns (ranges for a laser, a
    :class:`DepthFrame` for a camera), in the sensor's own frame.
    """

    time: float
    robot: str
    sensor: str
    data: Any


@dataclass(slots=True)
class _Mounted:
    sensor: Sensor
    mount: Pose
    period: float
    rng: np.random.Generator
    next_tick: int


class Simulation:
    """A world with robots on it, stepped through time.

    Robots hold their last command (:meth:`command`) until it changes, as actuators do.
    A robot whose step would make it touch an obstacle, a person, another robot or drive
    over a hole stays where it was, halted, and the step is listed in :attr:`collisions`;
    robots move in the order they were added, each against the others as they are by then.
    A robot that already touches something (a person walked into it) is not stopped, so
    that it can get clear.
    Each sensor ticks at its rate on the simulation clock: :meth:`step` returns a
    :class:`Reading` for every sensor with a tick in the step, taken of the world at the
    step's end (a sensor faster than the steps gives one reading per step).  Other robots
    appear to a robot's sensors as cylinders of their ``radius`` and ``height``.  Noise is
    drawn from one generator per sensor, spawned from ``seed`` in the order the sensors
    were added, so equal seeds and equal calls give identical readings.

    Examples
    --------
    >>> from petriflow.sim import DiffDriveRobot, LaserScanner, Wall, World
    >>> sim = Simulation(World(walls=[Wall((5, -5), (5, 5))]), seed=1)
    >>> sim.add_robot("agv", DiffDriveRobot(max_accel=math.inf))
    >>> sim.add_sensor("agv", "front", LaserScanner(angle_min=0, angle_max=0), rate=10.0)
    >>> sim.command("agv", (1.0, 0.0))
    >>> readings = sim.step(0.1)
    >>> [(r.sensor, round(r.time, 3), r.data.round(3).tolist()) for r in readings]
    [('front', 0.1, [4.9])]
    >>> sim.trajectory("agv").round(3).tolist()
    [[0.0, 0.0, 0.0, 0.0], [0.1, 0.1, 0.0, 0.0]]
    """

    def __init__(self, world: World, *, seed: int = 0) -> None:
        if not isinstance(world, World):
            raise SimError(f"Simulation needs a World, got {world!r}", element="Simulation")
        if not isinstance(seed, INTEGRAL) or isinstance(seed, bool) or seed < 0:
            raise SimError(
                f"Simulation seed must be a non-negative int, got {seed!r}", element="Simulation"
            )
        self._world = world
        self._time = world.time
        self._seeds = np.random.SeedSequence(int(seed))
        self._robots: dict[str, Robot] = {}
        self._commands: dict[str, tuple[float, ...]] = {}
        self._sensors: dict[str, dict[str, _Mounted]] = {}
        self._trajectories: dict[str, _Track] = {}
        self._collisions: list[tuple[float, str]] = []
        self._operators: dict[str, CubeOperators] = {}

    def __repr__(self) -> str:
        return f"<Simulation t={self._time:g} robots={list(self._robots)}>"

    @property
    def time(self) -> float:
        """The simulation clock in seconds."""
        return self._time

    @property
    def world(self) -> World:
        """The world (without robots) at the current time."""
        return self._world.at(self._time)

    @property
    def collisions(self) -> tuple[tuple[float, str], ...]:
        """``(time, robot)`` for every step a robot was stopped by a collision."""
        return tuple(self._collisions)

    @property
    def robots(self) -> tuple[str, ...]:
        """The robots' names, in the order they were added."""
        return tuple(self._robots)

    def add_robot(self, name: str, robot: Robot) -> None:
        """Put ``robot`` into the world under ``name``, standing still."""
        if not isinstance(name, str) or not name:
            raise SimError(
                f"a robot's name must be a non-empty str, got {name!r}", element="Simulation"
            )
        if name in self._robots:
            raise SimError(f"the simulation already has a robot {name!r}", element=name)
        if not isinstance(robot, Robot):
            raise SimError(
                f"robot {name!r} must have pose, velocity, radius, height and step(command, dt) "
                f"(an OmniRobot or a DiffDriveRobot), got {robot!r}",
                element=name,
            )
        if self._touches(name, robot, self.world):
            raise SimError(
                f"robot {name!r} at {robot.pose} (radius {robot.radius}) overlaps an obstacle, "
                "a person, a hole or another robot; put it somewhere free",
                element=name,
            )
        self._robots[name] = robot
        self._commands[name] = tuple(0.0 for _ in robot.velocity)
        self._sensors[name] = {}
        self._trajectories[name] = _Track()
        self._trajectories[name].add((self._time, robot.pose.x, robot.pose.y, robot.pose.theta))

    def add_sensor(
        self,
        robot: str,
        name: str,
        sensor: Sensor,
        *,
        mount: Pose | None = None,
        rate: float | None = None,
    ) -> None:
        """Mount ``sensor`` on ``robot`` at ``mount`` (in the robot frame) under ``name``.

        ``mount`` defaults to the robot's origin; ``rate`` (Hz) overrides the sensor's
        own rate.  The first tick is one period after the sensor is added.
        """
        mount = Pose() if mount is None else mount
        sensors = self._sensors_of(robot)
        if not isinstance(name, str) or not name:
            raise SimError(f"a sensor's name must be a non-empty str, got {name!r}", element=robot)
        if name in sensors:
            raise SimError(f"robot {robot!r} already has a sensor {name!r}", element=name)
        if not isinstance(sensor, Sensor):
            raise SimError(
                f"sensor {name!r} must have rate and read(world, pose, rng=...) (a LaserScanner "
                f"or a DepthCamera), got {sensor!r}",
                element=name,
            )
        if not isinstance(mount, Pose):
            raise SimError(f"sensor {name!r} mount must be a Pose, got {mount!r}", element=name)
        hz = check_positive(sensor.rate if rate is None else rate, f"sensor {name!r} rate")
        (child,) = self._seeds.spawn(1)
        period = 1.0 / hz
        sensors[name] = _Mounted(
            sensor, mount, period, np.random.default_rng(child), self._first_tick(period)
        )

    def command(self, robot: str, command: Sequence[float]) -> None:
        """Set ``robot``'s command (held until the next call); checked on the next step."""
        self._robot(robot)
        if isinstance(command, str | bytes) or not isinstance(command, Sequence):
            raise SimError(
                f"robot {robot!r} command must be a sequence of numbers, got {command!r}",
                element=robot,
            )
        expected = len(self._robots[robot].velocity)
        if len(command) != expected:
            raise SimError(
                f"robot {robot!r} takes a command of {expected} numbers, got {len(command)}",
                element=robot,
            )
        self._commands[robot] = tuple(float(v) for v in command)

    def robot(self, name: str) -> Robot:
        """The robot ``name`` as it is now."""
        return self._robot(name)

    def add_operators(self, robot: str, operators: CubeOperators) -> None:
        """Put the station ``operators`` that serve ``robot`` into the world.

        Examples
        --------
        >>> from petriflow.sim import CubeOperators, OmniRobot, World
        >>> sim = Simulation(World())
        >>> sim.add_robot("r", OmniRobot())
        >>> sim.add_operators("r", CubeOperators(Pose(), {1: Pose(5, 0, 0)}, cubes=[1]))
        >>> sim.operators("r").hopper is None
        True
        >>> sim.operators("s")
        Traceback (most recent call last):
        ...
        petriflow.errors.SimError: the simulation has no robot 's'; its robots are: r
        """
        self._robot(robot)
        if not isinstance(operators, CubeOperators):
            raise SimError(f"robot {robot!r}: operators must be CubeOperators, got "
                           f"{operators!r}", element=robot)
        if robot in self._operators:
            raise SimError(f"robot {robot!r} has operators already", element=robot)
        self._operators[robot] = operators

    def operators(self, robot: str) -> CubeOperators:
        """The station operators that serve ``robot`` (:meth:`add_operators`)."""
        self._robot(robot)
        if robot not in self._operators:
            served = ", ".join(self._operators) or "none"
            raise SimError(f"robot {robot!r} has no station operators in the simulation "
                           f"(add them with Simulation.add_operators); the robots served "
                           f"are: {served}", element=robot)
        return self._operators[robot]

    def sensor_pose(self, robot: str, sensor: str) -> Pose:
        """Where ``robot``'s ``sensor`` is now, in the world frame."""
        return self._robot(robot).pose.compose(self._mounted(robot, sensor).mount)

    def world_for(self, robot: str) -> World:
        """The world as ``robot``'s sensors see it now: with the other robots in it."""
        self._robot(robot)
        return self._with_others(robot, self.world)

    def sense(self, robot: str, sensor: str) -> Any:
        """A reading of ``robot``'s ``sensor`` now, off its tick schedule (uses its noise)."""
        mounted = self._mounted(robot, sensor)
        return mounted.sensor.read(
            self.world_for(robot), self.sensor_pose(robot, sensor), rng=mounted.rng
        )

    def step(self, dt: float) -> tuple[Reading, ...]:
        """Advance by ``dt`` seconds; return the readings of the sensors that ticked."""
        dt = check_positive(dt, "Simulation.step dt")
        later = self._world.at(self._time + dt)
        # robots move one after the other, each against the others as they are by then,
        # so that two robots driving at each other stop apart
        for name, robot in self._robots.items():
            new = robot.step(self._commands[name], dt)
            if self._touches(name, new, later) and not self._touches(name, robot, later):
                new = robot.halted()
                self._collisions.append((self._time + dt, name))
            self._robots[name] = new
        self._time += dt
        for name, robot in self._robots.items():
            self._trajectories[name].add(
                (self._time, robot.pose.x, robot.pose.y, robot.pose.theta)
            )
        readings: list[Reading] = []
        for name, sensors in self._sensors.items():
            for sensor_name, mounted in sensors.items():
                if mounted.next_tick * mounted.period > self._time + _TICK_SLACK:
                    continue
                mounted.next_tick = self._first_tick(mounted.period)
                readings.append(
                    Reading(self._time, name, sensor_name, self.sense(name, sensor_name))
                )
        return tuple(readings)

    def trajectory(self, robot: str) -> FloatArray:
        """``robot``'s recorded trajectory ``(K, 4)``: rows ``(time, x, y, theta)``, one a
        step (a long run's at a coarser step: see :class:`_Track`), the last one now."""
        self._robot(robot)
        return np.array(self._trajectories[robot].points(), dtype=np.float64)

    def _with_others(self, name: str, world: World) -> World:
        """``world`` with every robot but ``name`` in it, as a cylinder where it is now."""
        others = [
            Cylinder((r.pose.x, r.pose.y), r.radius, height=r.height)
            for other, r in self._robots.items()
            if other != name
        ]
        return world.evolve(cylinders=(*world.cylinders, *others)) if others else world

    def _touches(self, name: str, robot: Robot, world: World) -> bool:
        """Whether ``robot`` (as ``name``) touches ``world`` or any other robot as it is now."""
        world = self._with_others(name, world)
        return world.collides(robot.pose, robot.radius, robot.height)

    def _first_tick(self, period: float) -> int:
        """The index of the first tick strictly after the current time."""
        return math.floor((self._time + _TICK_SLACK) / period) + 1

    def _robot(self, name: str) -> Robot:
        if name not in self._robots:
            known = ", ".join(self._robots) or "(none)"
            raise SimError(
                f"the simulation has no robot {name!r}; its robots are: {known}", element=name
            )
        return self._robots[name]

    def _sensors_of(self, robot: str) -> dict[str, _Mounted]:
        self._robot(robot)
        return self._sensors[robot]

    def _mounted(self, robot: str, sensor: str) -> _Mounted:
        sensors = self._sensors_of(robot)
        if sensor not in sensors:
            known = ", ".join(sensors) or "(none)"
            raise SimError(
                f"robot {robot!r} has no sensor {sensor!r}; its sensors are: {known}",
                element=sensor,
            )
        return sensors[sensor]


#: The most points a robot's trajectory keeps (a point a step of a long run would grow
#: without bound: an hour at 100 steps a second is 360,000 points).
TRACK_POINTS = 20_000


class _Track:
    """A trajectory in bounded memory: every step's pose until :data:`TRACK_POINTS` are
    held, then every second one of them and of the steps to come, and so on, so a run of
    any length keeps its whole track at the finest step that fits; the latest pose is
    always kept.

    >>> track = _Track(limit=4)
    >>> for i in range(9):
    ...     track.add((float(i), 0.0, 0.0, 0.0))
    >>> [p[0] for p in track.points()]
    [0.0, 4.0, 8.0]
    """

    def __init__(self, limit: int = TRACK_POINTS) -> None:
        self.limit = limit
        self.kept: list[tuple[float, float, float, float]] = []
        self.stride = 1
        self.seen = 0
        self.last: tuple[float, float, float, float] | None = None

    def add(self, point: tuple[float, float, float, float]) -> None:
        if self.seen % self.stride == 0:
            self.kept.append(point)
            if len(self.kept) > self.limit:
                self.kept = self.kept[::2]
                self.stride *= 2
        self.seen += 1
        self.last = point

    def points(self) -> list[tuple[float, float, float, float]]:
        if self.last is not None and (not self.kept or self.kept[-1] is not self.last):
            return [*self.kept, self.last]
        return list(self.kept)
