"""Sensor sources and actuator sinks that connect a graph to a :class:`~petriflow.sim.Simulation`.

A :class:`SimLink` is the one object the nodes of a graph share: it owns the simulation,
steps it up to the runtime's clock whenever a node reads or writes it (so simulated
physics follow the runtime's time, simulated or real), keeps the lift of the PATSY AGV
(the simulation has none) and the mission's progress messages.  :func:`bind` makes the
node types of one robot.  Sources are rated (class attribute ``rate``, Hz on the
runtime's clock): :class:`OdometrySource` (pose, velocity, lift), :class:`LaserSource`,
:class:`DepthSource`; :class:`LaserReader` and :class:`DepthReader` read on the ticks of
another stream instead, so that a robot's graph has one source.  Sinks
(:class:`VelocityCommand`, :class:`LiftCommand`) take their command on an optional
synchronous input and ignore ``⊥`` (no controller in charge).  The station operators of
the simulated world (:class:`~petriflow.sim.CubeOperators`) are reached the same way:
:class:`StationReader` publishes what the robot perceives of them on the ticks of another
stream, :class:`StationSignal` hands them the robot's requests.  Several controllers of one
actuator meet in a :func:`~petriflow.nodes.generic.first_of` node.  (Output -> slot
connections into one actuator would work too, but every one of them is an asynchronous
path that interleaves with all the others in the model: the state space grows by a
factor of four or five per controller.)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, ClassVar, TypeVar

import numpy as np
import numpy.typing as npt

from petriflow.errors import GraphError
from petriflow.geometry import Pose
from petriflow.graph import Input, Node, Output
from petriflow.messages import DepthFrame, LaserScan, RobotState, StationRequest, StationView
from petriflow.nodes.following import Twist
from petriflow.sim import Simulation

__all__ = [
    "DepthReader",
    "DepthSource",
    "LaserReader",
    "LaserSource",
    "LiftCommand",
    "OdometrySource",
    "SimLink",
    "StationReader",
    "StationSignal",
    "VelocityCommand",
    "bind",
    "occupancy_grid",
    "run_mission",
]

FloatArray = npt.NDArray[np.float64]


class SimLink:
    """The simulation a graph's nodes share, stepped along the runtime's clock.

    ``dt`` is the physics step (seconds).  The first :meth:`sync` fixes which clock time
    is the simulation's current time, so a real clock (large ``monotonic`` values) works as
    well as a :class:`~petriflow.runtime.SimClock`.  ``lift`` is the lift's stroke
    (metres), moved at :attr:`lift_speed` and held within ``[0, lift_max]``.  Progress
    messages go to :attr:`log` and, when ``echo`` is given, to ``echo(text)``; the message
    of :meth:`finish` is also kept as :attr:`outcome`.

    Examples
    --------
    >>> from petriflow.sim import OmniRobot, World
    >>> sim = Simulation(World())
    >>> sim.add_robot("r", OmniRobot())
    >>> link = SimLink(sim, dt=0.1)
    >>> link.sync(5.0); link.sync(6.0); round(sim.time, 6)
    1.0
    >>> link.report("halfway"); link.log
    [(1.0, 'halfway')]
    """

    def __init__(self, sim: Simulation, *, dt: float = 0.05, lift_max: float = 0.06,
                 echo: Callable[[str], None] | None = None) -> None:
        if not isinstance(sim, Simulation):
            raise GraphError(f"SimLink needs a Simulation, got {sim!r}", rule="param")
        if not (isinstance(dt, int | float) and dt > 0 and math.isfinite(dt)):
            raise GraphError(f"SimLink dt must be a positive number of seconds, got {dt!r}",
                             rule="param")
        self.sim = sim
        self.dt = float(dt)
        self.lift = 0.0
        self.lift_speed = 0.0
        self.lift_max = float(lift_max)
        self.log: list[tuple[float, str]] = []
        self.sensors: dict[tuple[str, str], Any] = {}
        self._mounts: dict[tuple[str, str], tuple[Pose, np.random.Generator]] = {}
        self.finished = False
        self.outcome: str | None = None
        self._echo = echo
        self._origin: float | None = None

    def __repr__(self) -> str:
        return f"SimLink({self.sim!r}, dt={self.dt!r})"

    def mount(self, robot: str, name: str, sensor: Any, *, mount: Pose | None = None,
              seed: int = 0) -> None:
        """Mount ``sensor`` on ``robot`` at ``mount`` (robot frame) for the source nodes.

        The link reads it when a node asks (:meth:`sense`), not on the simulation's tick
        schedule: ``Simulation.add_sensor`` would ray-cast at the sensor's own rate on
        every step whether a node reads it or not.  ``seed`` seeds its noise.
        """
        self.sim.robot(robot)
        if (robot, name) in self.sensors:
            raise GraphError(f"robot {robot!r} has a sensor {name!r} already", rule="param")
        self.sensors[(robot, name)] = sensor
        self._mounts[(robot, name)] = (Pose() if mount is None else mount,
                                       np.random.default_rng(seed))

    def sense(self, robot: str, name: str) -> tuple[Any, Pose]:
        """A reading of ``robot``'s sensor ``name`` now, and the sensor's world pose."""
        sensor = self.sensors.get((robot, name))
        if sensor is None:
            known = ", ".join(n for r, n in self.sensors if r == robot) or "none"
            raise GraphError(f"robot {robot!r} has no sensor {name!r} mounted through the "
                             f"link; its sensors are: {known}", rule="param")
        mount, rng = self._mounts[(robot, name)]
        pose = self.sim.robot(robot).pose.compose(mount)
        return sensor.read(self.sim.world_for(robot), pose, rng=rng), pose

    def sync(self, now: float) -> None:
        """Step the simulation (and the lift) up to clock time ``now``."""
        if self._origin is None:
            self._origin = now - self.sim.time
        target = now - self._origin
        while self.sim.time + 0.5 * self.dt <= target:
            self.sim.step(self.dt)
            self.lift = min(self.lift_max, max(0.0, self.lift + self.lift_speed * self.dt))

    def report(self, message: str) -> None:
        """Note a step of the mission at the simulation's time."""
        self.log.append((round(self.sim.time, 6), message))
        if self._echo is not None:
            self._echo(f"[t={self.sim.time:7.2f} s] {message}")

    def finish(self, message: str = "mission finished") -> None:
        """Mark the mission as finished (the example's run loop stops on it)."""
        if not self.finished:
            self.finished = True
            self.outcome = message
            self.report(message)


def occupancy_grid(world: Any, resolution: float, *, clearance: float,
                   height: float) -> tuple[npt.NDArray[np.bool_], tuple[float, float]]:
    """The static occupancy grid of ``world`` for a robot of ``clearance`` and ``height``.

    A cell is occupied when a disc of radius ``clearance`` at its centre touches the world
    (``World.collides_at``), so the planner may treat the robot as a point.  Returns the grid
    (``grid[ix, iy]``, the convention of :mod:`petriflow.nodes.planning`) and its origin.

    Examples
    --------
    >>> from petriflow.sim import Wall, World
    >>> w = World(walls=[Wall((0, 0), (0, 2)), Wall((2, 0), (2, 2))])
    >>> grid, origin = occupancy_grid(w, 0.5, clearance=0.3, height=1.0)
    >>> grid.shape, bool(grid[0, 1]), bool(grid[1, 1]), origin
    ((4, 4), True, False, (0.0, 0.0))
    """
    x0, y0, x1, y1 = world.bounds()
    nx = max(1, math.ceil((x1 - x0) / resolution))
    ny = max(1, math.ceil((y1 - y0) / resolution))
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    centres = np.stack((x0 + (ix.ravel() + 0.5) * resolution,
                        y0 + (iy.ravel() + 0.5) * resolution), axis=1)
    return world.collides_at(centres, clearance, height).reshape(nx, ny), (x0, y0)


class _SimNode(Node):
    """A node that talks to the simulation of its link about one robot (see :func:`bind`)."""

    sim_link: ClassVar[SimLink | None] = None
    robot_name: ClassVar[str] = ""
    sensor_name: ClassVar[str] = ""
    #: whether the node talks to the robot's station operators (checked by :func:`bind`)
    needs_operators: ClassVar[bool] = False

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        if self.sim_link is None:
            raise GraphError(f"node type {self.spec.name!r} is not bound to a simulation; "
                             f"make the type with bind({self.spec.name}, link, robot)",
                             node=self.spec.name, rule="unbound")

    def _synced(self) -> SimLink:
        link = self.sim_link
        if link is None:
            raise AssertionError(f"node type {self.spec.name!r} lost its link")
        link.sync(self.clock.now())
        return link


N = TypeVar("N", bound=_SimNode)


def bind(node_type: type[N], link: SimLink, robot: str, *, sensor: str | None = None,
         rate: float | None = None) -> type[N]:
    """The node type ``node_type`` talking to ``link``'s simulation about ``robot``.

    ``sensor`` names the sensor a source reads (mounted with :meth:`SimLink.mount`);
    ``rate`` (Hz) overrides a source's rate.  Binding makes a subclass, so the graph file
    declares what it simulates once and ``petriflow run`` needs no extra options.

    Examples
    --------
    >>> from petriflow.sim import OmniRobot, World
    >>> link = SimLink(Simulation(World()))
    >>> link.sim.add_robot("r", OmniRobot())
    >>> Odom = bind(OdometrySource, link, "r", rate=50.0)
    >>> Odom.rate, Odom.robot_name, Odom.__name__
    (50.0, 'r', 'OdometrySource')
    >>> bind(OdometrySource, link, "nobody")
    Traceback (most recent call last):
    ...
    petriflow.errors.SimError: the simulation has no robot 'nobody'; its robots are: r
    """
    if not (isinstance(node_type, type) and issubclass(node_type, _SimNode)):
        raise GraphError(f"bind: {node_type!r} is not a simulation node type",
                         rule="param")
    if not isinstance(link, SimLink):
        raise GraphError(f"bind({node_type.__name__}, ...): the link must be a SimLink, got "
                         f"{link!r}", node=node_type.__name__, rule="param")
    link.sim.robot(robot)
    if node_type.needs_operators:
        link.sim.operators(robot)
    ns: dict[str, Any] = {"sim_link": link, "robot_name": robot, "__doc__": node_type.__doc__,
                          "__module__": node_type.__module__}
    if sensor is not None:
        if (robot, sensor) not in link.sensors:
            known = ", ".join(n for r, n in link.sensors if r == robot) or "none"
            raise GraphError(f"bind({node_type.__name__}, ...): robot {robot!r} has no "
                             f"sensor {sensor!r} mounted through the link; its sensors are: "
                             f"{known}", node=node_type.__name__, rule="param")
        ns["sensor_name"] = sensor
    if rate is not None:
        if not (isinstance(rate, int | float) and rate > 0 and math.isfinite(rate)):
            raise GraphError(f"bind({node_type.__name__}, ...): rate {rate!r} is not a "
                             f"positive number of Hz", node=node_type.__name__, rule="param")
        ns["rate"] = float(rate)
    return type(node_type.__name__, (node_type,), ns)


class OdometrySource(_SimNode):
    """The robot's pose, velocity and lift stroke, at ``rate`` Hz.

    Examples
    --------
    >>> OdometrySource.rate, OdometrySource.spec.outputs[0]
    (20.0, Output(RobotState))
    """

    rate: float | None = 20.0
    state = Output(RobotState)

    def process(self) -> RobotState:
        """The robot as it is now."""
        link = self._synced()
        r = link.sim.robot(self.robot_name)
        return RobotState(link.sim.time, r.pose, tuple(r.velocity), link.lift)


class LaserSource(_SimNode):
    """Scans of the robot's laser ``sensor`` (mounted with :meth:`SimLink.mount`), at
    ``rate`` Hz on the runtime's clock.

    Examples
    --------
    >>> LaserSource.rate
    10.0
    """

    rate: float | None = 10.0
    scan = Output(LaserScan)

    def process(self) -> LaserScan:
        """A scan taken now."""
        return self._scan()

    def _scan(self) -> LaserScan:
        link = self._synced()
        ranges, pose = link.sense(self.robot_name, self.sensor_name)
        laser = link.sensors[(self.robot_name, self.sensor_name)]
        return LaserScan(link.sim.time, np.asarray(ranges, dtype=np.float64), laser.angles,
                         pose)


class LaserReader(LaserSource):
    """The laser read once per message on ``tick`` instead of at a rate of its own: the
    scan is synchronous with another stream (the odometry, say), which keeps a graph with
    one source per robot, and its state space small.

    Examples
    --------
    >>> LaserReader.spec.inputs[0].name, LaserReader.rate
    ('tick', None)
    """

    rate = None
    tick = Input(Any)

    def process(self, tick: Any) -> LaserScan:  # type: ignore[override]
        """A scan taken now."""
        return self._scan()


class DepthSource(_SimNode):
    """Frames of the robot's depth camera ``sensor``, at ``rate`` Hz (keep the camera's
    resolution low: a frame is ray-cast per pixel).

    Examples
    --------
    >>> DepthSource.rate
    5.0
    """

    rate: float | None = 5.0
    frame = Output(DepthFrame)

    def process(self) -> DepthFrame:
        """A frame taken now."""
        link = self._synced()
        frame, _ = link.sense(self.robot_name, self.sensor_name)
        return frame  # type: ignore[no-any-return]


class DepthReader(DepthSource):
    """The depth camera read once per message on ``tick`` (see :class:`LaserReader`).

    Examples
    --------
    >>> DepthReader.spec.inputs[0].name, DepthReader.rate
    ('tick', None)
    """

    rate = None
    tick = Input(Any)

    def process(self, tick: Any) -> DepthFrame:  # type: ignore[override]
        """A frame taken now."""
        return super().process()


class VelocityCommand(_SimNode):
    """The robot's velocity actuator: a :class:`~petriflow.nodes.Twist` on ``command`` is
    sent to the simulation (``(vx, vy, omega)`` for an omnidirectional robot,
    ``(vx, omega)`` for a differential one) and held until the next; ``⊥`` changes
    nothing.  Several controllers feed it through a
    :func:`~petriflow.nodes.generic.first_of` node.

    Examples
    --------
    >>> VelocityCommand.spec.inputs
    (Input(Twist, optional=True),)
    """

    command = Input(Twist, optional=True)

    def process(self, command: Twist | None = None) -> None:
        """Drive the robot with ``command``."""
        if command is None:
            return
        link = self._synced()
        robot = self.robot_name
        size = len(link.sim.robot(robot).velocity)
        values = (command.vx, command.vy, command.omega) if size == 3 else \
            (command.vx, command.omega)
        link.sim.command(robot, values)


class LiftCommand(_SimNode):
    """The lift actuator: a speed (m/s, positive up) on ``speed`` moves the lift of the
    link until the next one; ``⊥`` changes nothing.

    Examples
    --------
    >>> LiftCommand.spec.inputs
    (Input(float, optional=True),)
    """

    speed = Input(float, optional=True)

    def process(self, speed: float | None = None) -> None:
        """Move the lift at ``speed``."""
        if speed is not None:
            self._synced().lift_speed = float(speed)


class StationReader(_SimNode):
    """What the robot perceives of the station operators of the simulation
    (:meth:`~petriflow.sim.Simulation.add_operators`), once per message on ``tick``: a
    :class:`~petriflow.messages.StationView` (the hopper, the filling station's sign, the
    delivery signs on the robot's map).

    Examples
    --------
    >>> StationReader.spec.inputs[0].name, StationReader.spec.outputs
    ('tick', (Output(StationView),))
    """

    needs_operators = True
    tick = Input(Any)
    view = Output(StationView)

    def process(self, tick: Any) -> StationView:
        """The stations as the robot perceives them now."""
        link = self._synced()
        ops = link.sim.operators(self.robot_name)
        return StationView(link.sim.time, ops.hopper, ops.filling, ops.signs())


class StationSignal(_SimNode):
    """The robot's requests to the station operators: a
    :class:`~petriflow.messages.StationRequest` on ``request`` signals them (they serve a
    robot near a station after their service time) and looks for signs from where the
    robot is now; ``⊥`` asks nothing.  What came of it shows on the next
    :class:`StationReader` message.

    Examples
    --------
    >>> StationSignal.spec.inputs
    (Input(StationRequest, optional=True),)
    """

    needs_operators = True
    request = Input(StationRequest, optional=True)

    def process(self, request: StationRequest | None = None) -> None:
        """Hand ``request`` to the operators."""
        if request is None:
            return
        link = self._synced()
        ops = link.sim.operators(self.robot_name)
        pose = link.sim.robot(self.robot_name).pose
        if request.signal:
            ops.signal(pose, link.sim.time)
        if request.look:
            ops.look(pose)


def run_mission(runtime: Any, link: SimLink, *, duration: float, chunk: float = 0.5) -> bool:
    """Run ``runtime`` until ``link``'s mission is finished or ``duration`` seconds of its
    clock have passed; whether the mission finished.

    The run goes in ``chunk``-second pieces and stops at the first piece's end after
    :meth:`SimLink.finish` (or when nothing can fire any more).

    Examples
    --------
    >>> from petriflow.graph import Graph
    >>> from petriflow.runtime import Runtime, SimClock
    >>> from petriflow.sim import OmniRobot, World
    >>> link = SimLink(Simulation(World()))
    >>> link.sim.add_robot("r", OmniRobot())
    >>> g = Graph("idle")
    >>> _ = g.add(bind(OdometrySource, link, "r"), "odom")
    >>> run_mission(Runtime(g, clock=SimClock()), link, duration=2.0), round(link.sim.time, 2)
    (False, 1.95)
    """
    clock = runtime.clock
    end = clock.now() + duration
    while not link.finished:
        left = end - clock.now()
        if left <= 0:
            break
        report = runtime.run(duration=min(chunk, left))
        if report.reason in ("dead", "stopped"):
            break
    return link.finished
