"""The behaviours of the fetch-and-delivery robot (sections 4.3.7 and 8.1) as graph nodes.

The robot of the SICK Robot Day 2014 (:func:`petriflow.sim.robot_day_arena`) fetches
labelled cubes at a filling station and brings each to the delivery station of its label.
Each behaviour here is one state of the high-level control of figure 4.9 (or the node of
figure 8.3 that replaces it): :class:`GoSignal` ("wait for go signal"), :class:`Explore`
("explore centre"), :class:`FetchCube` (the meta state of figure 4.10),
:class:`FindDelivery` ("find delivery for N") and :class:`DeliverCube`.

A behaviour is *armed* by a message on its slot ``start`` and runs on every odometry
message until it is done; then it triggers one of its events (its *exits*) and disarms.
The same behaviours serve both control structures of the dissertation.  In an activity
flow graph each is a node: the active connection into ``start`` activates it and the exit
hands the activity on; the types declare the ``"state"`` contract (exits only while
active), which holds because a node is armed exactly while it is active.  Beside an SDF+
graph, where the FSM's states command the robot (chapter 4), :func:`behaviour_switch`
runs them inside one node: the FSM's state arms its behaviour through a slot on entry and
waits for the node's exits.

The human operators of the competition are :class:`CubeOperators`: they put a cube into
the hopper of a robot that signals at a filling station, and take it out at a delivery
station when the label matches; the stations' signs are discovered when the robot comes
near them (the sign detection and mapping of section 4.3, reduced to a range test).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from petriflow.errors import GraphError
from petriflow.geometry import Pose
from petriflow.graph import Event, Input, Node, Output, Param, slot
from petriflow.messages import RobotState
from petriflow.nodes.following import (
    STOP,
    MoveParams,
    PositionParams,
    Twist,
    move_robot,
    position_to_target,
    wrap_angle,
)

__all__ = [
    "CubeOperators",
    "DeliverCube",
    "Delivery",
    "Explore",
    "FetchCube",
    "FindDelivery",
    "GoSignal",
    "behaviour_switch",
]


@dataclass(frozen=True, slots=True)
class Delivery:
    """A cube taken out of the hopper: its ``label``, where the robot stood (``pose``) and
    when (``time``, simulated seconds)."""

    label: int
    pose: Pose
    time: float


class CubeOperators:
    """The operators at the stations, and what the robot has seen of the arena.

    ``filling`` is the pose of the filling station's sign, ``delivery`` the signs of the
    delivery stations by label (a sign's pose is on the wall, its angle the normal away
    from the wall).  ``cubes`` are the labels of the cubes handed out, in order.  A robot
    that signals (:meth:`signal`) within ``reach`` metres of a sign is served after
    ``service`` seconds; a sign becomes known (:meth:`look`) within ``sight`` metres.

    Examples
    --------
    >>> ops = CubeOperators(Pose(0, 0, 0), {1: Pose(5, 0, math.pi)}, cubes=[1])
    >>> ops.signal(Pose(0.3, 0, math.pi), 0.0), ops.signal(Pose(0.3, 0, math.pi), 3.0)
    (False, True)
    >>> ops.hopper, ops.look(Pose(3.0, 0, 0)), ops.known
    (1, [1], {1})
    """

    def __init__(self, filling: Pose, delivery: dict[int, Pose], *, cubes: list[int],
                 known: tuple[int, ...] = (), reach: float = 0.5, sight: float = 2.5,
                 service: float = 2.0) -> None:
        unknown = [n for n in (*cubes, *known) if n not in delivery]
        if unknown:
            raise GraphError(f"CubeOperators: label {unknown[0]!r} has no delivery station; "
                             f"the stations are: {', '.join(map(str, delivery))}",
                             rule="param")
        self.filling = filling
        self.delivery = dict(delivery)
        self.cubes = list(cubes)
        self.known = set(known)
        self.reach, self.sight, self.service = reach, sight, service
        self.hopper: int | None = None
        self.delivered: list[Delivery] = []
        self._since: float | None = None

    def __repr__(self) -> str:
        return (f"CubeOperators(hopper={self.hopper!r}, known={sorted(self.known)!r}, "
                f"delivered={len(self.delivered)})")

    def _near(self, pose: Pose, sign: Pose) -> bool:
        return math.hypot(pose.x - sign.x, pose.y - sign.y) <= self.reach

    def signal(self, pose: Pose, time: float) -> bool:
        """The robot at ``pose`` signals at ``time``; whether an operator served it (put
        a cube in at the filling station, or took the cube out at its delivery station)."""
        if self._since is None:
            self._since = time
        if time - self._since < self.service:
            return False
        self._since = None
        if self.hopper is None and self.cubes and self._near(pose, self.filling):
            self.hopper = self.cubes.pop(0)
            return True
        if self.hopper is not None and self._near(pose, self.delivery[self.hopper]):
            self.delivered.append(Delivery(self.hopper, pose, time))
            self.hopper = None
            return True
        return False

    def look(self, pose: Pose) -> list[int]:
        """The delivery signs newly seen from ``pose``."""
        seen = [n for n, sign in self.delivery.items() if n not in self.known
                and math.hypot(pose.x - sign.x, pose.y - sign.y) <= self.sight]
        self.known.update(seen)
        return seen


class _Behaviour(Node):
    """Armed by ``start``, commands the robot on every odometry message while armed."""

    activity = "state"
    state = Input(RobotState)
    command = Output(Twist, emits="maybe")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self._armed = False

    @slot
    def start(self, message: Any) -> None:
        """Where the control hands over (FSM entry, or activity): run from now on."""
        self._armed = True
        self._begin(message)

    def _begin(self, message: Any) -> None:
        """Prepare a run (the message that armed the behaviour)."""

    def _step(self, state: RobotState) -> tuple[Twist, str | None, Any]:
        """One step: the command and, when done, the event to trigger with its message."""
        raise AssertionError(f"{type(self).__name__} defines no step")

    def process(self, state: RobotState) -> Twist | None:
        """The behaviour's command (``⊥`` while not armed)."""
        if not self._armed:
            return None
        command, event, message = self._step(state)
        if event is not None:
            self._armed = False
            self.trigger(event, message)
        return command


def _operators(node: Node) -> CubeOperators:
    ops = node.params["operators"]
    if not isinstance(ops, CubeOperators):
        raise GraphError(f"node type {node.spec.name!r}: parameter 'operators' must be "
                         f"CubeOperators, got {ops!r}", node=node.spec.name, port="operators",
                         rule="param")
    return ops


class GoSignal(_Behaviour):
    """"Wait for go signal" of figure 4.9: the remote control's go arrives ``after``
    seconds of simulated time; the robot stands still until then.

    Examples
    --------
    >>> GoSignal.spec.events[0].name, GoSignal.spec.activity
    ('go', 'state')
    """

    after = Param(1.0)
    go = Event(float, triggered_by="process")

    def _step(self, state: RobotState) -> tuple[Twist, str | None, Any]:
        return STOP, ("go" if state.time >= self.params["after"] else None), state.time


class Explore(_Behaviour):
    """"Explore centre" of figure 4.9, MoveRobot of section 8.1.1: drive ``move`` (a
    :class:`~petriflow.nodes.MoveParams`, 2 m diagonally by default) so that the map
    shows the centre; ``done`` at the end.

    Examples
    --------
    >>> Explore().params["move"].distance
    2.0
    """

    move = Param(MoveParams(distance=2.0, direction=math.pi / 4, speed=0.6))
    done = Event(Any, triggered_by="process")

    def _begin(self, message: Any) -> None:
        self._from: Pose | None = None

    def _step(self, state: RobotState) -> tuple[Twist, str | None, Any]:
        if self._from is None:
            self._from = state.pose
        step = move_robot(self.params["move"], self._from, state.pose)
        return step.command, ("done" if step.done else None), (state.pose.x, state.pose.y)


class _Station(_Behaviour):
    """The station routine of figure 4.10: go to the sign (``travel``), drive to the wall
    (``dock``), signal and wait for the operator, back up (``travel`` again)."""

    operators = Param(None)
    travel = Param(PositionParams(standoff=0.7, max_speed=0.8, tolerance=0.05,
                                  angle_tolerance=0.05))
    dock = Param(PositionParams(standoff=0.35, max_speed=0.2, tolerance=0.02))

    def _begin(self, message: Any) -> None:
        self._phase = "go"
        self._served = False
        self._signalled = 0.0

    def _sign(self) -> Pose:
        raise AssertionError(f"{type(self).__name__} has no sign")

    def _finish(self, state: RobotState, served: bool) -> tuple[str | None, Any]:
        raise AssertionError(f"{type(self).__name__} has no end")

    def _step(self, state: RobotState) -> tuple[Twist, str | None, Any]:
        p, sign = self.params, self._sign()
        if self._phase == "signal":
            self._served = _operators(self).signal(state.pose, state.time)
            if self._served or state.time - self._signalled > 3 * _operators(self).service:
                self._phase = "back"
            return STOP, None, None
        step = position_to_target(p["dock" if self._phase == "dock" else "travel"],
                                  state.pose, sign)
        if not step.done:
            return step.command, None, None
        if self._phase == "go":
            self._phase = "dock"
        elif self._phase == "dock":
            self._phase, self._signalled = "signal", state.time
        else:
            event, message = self._finish(state, self._served)
            if event is None:
                self._phase = "go"  # the routine failed: retry from the start
            return STOP, event, message
        return STOP, None, None


class FetchCube(_Station):
    """"Fetch cube", the meta state of figure 4.10: go to the free filling station,
    position to its sign and drive to the wall, signal and wait for the operator, back
    up, evaluate the hopper.  No cube: retry from the start ("did not get a cube").  A
    cube with label N: ``known`` (N, the pose of its station's sign) when the sign map has
    station N, else ``unknown`` (N): the map lookup of figure 8.2 made the sub-state's
    two exits.

    Examples
    --------
    >>> [e.name for e in FetchCube.spec.events]
    ['known', 'unknown']
    """

    known = Event(tuple, triggered_by="process", group="lookup")
    unknown = Event(int, triggered_by="process", group="lookup")

    def _sign(self) -> Pose:
        return _operators(self).filling

    def _finish(self, state: RobotState, served: bool) -> tuple[str | None, Any]:
        ops = _operators(self)
        if ops.hopper is None:
            return None, None
        if ops.hopper in ops.known:
            return "known", (ops.hopper, ops.delivery[ops.hopper])
        return "unknown", ops.hopper


class DeliverCube(_Station):
    """"Deliver cube" of figure 4.9: the station routine of :class:`FetchCube` at the
    delivery station of the cube in the hopper; ``delivered`` once the operator took it.

    Examples
    --------
    >>> DeliverCube.spec.events[0].name
    'delivered'
    """

    delivered = Event(int, triggered_by="process")

    def _begin(self, message: Any) -> None:
        super()._begin(message)
        # the station is the hopper's, not the message's: an FSM's entry carries no data
        ops = _operators(self)
        if ops.hopper is None:
            raise AssertionError(f"node {self.node_id!r}: delivering without a cube")
        self._station = ops.delivery[ops.hopper]

    def _sign(self) -> Pose:
        return self._station

    def _finish(self, state: RobotState, served: bool) -> tuple[str | None, Any]:
        ops = _operators(self)
        return ("delivered", ops.delivered[-1].label) if served else (None, None)


class FindDelivery(_Behaviour):
    """"Find delivery for N" of figure 4.9: drive counter-clockwise around the arena's
    centre on a circle of ``radius`` at ``speed`` until the station of the cube in the
    hopper is seen; ``found`` (N, the pose of its sign).

    Examples
    --------
    >>> FindDelivery().params["radius"]
    4.3
    """

    operators = Param(None)
    radius = Param(4.3)
    speed = Param(0.8)
    gain = Param(1.0)
    found = Event(tuple, triggered_by="process")

    def _step(self, state: RobotState) -> tuple[Twist, str | None, Any]:
        ops, p, pose = _operators(self), self.params, state.pose
        ops.look(pose)
        if ops.hopper in ops.known:
            return STOP, "found", (ops.hopper, ops.delivery[ops.hopper])
        r, bearing = math.hypot(pose.x, pose.y), math.atan2(pose.y, pose.x)
        # tangential (counter-clockwise) plus a radial correction towards the circle
        vr = max(-p["speed"], min(p["speed"], p["gain"] * (p["radius"] - r)))
        vt = math.sqrt(max(0.0, p["speed"] ** 2 - vr ** 2))
        wx = vr * math.cos(bearing) - vt * math.sin(bearing)
        wy = vr * math.sin(bearing) + vt * math.cos(bearing)
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        heading = wrap_angle(bearing + math.pi / 2 - pose.theta)
        return Twist(c * wx + s * wy, -s * wx + c * wy, heading), None, None


def behaviour_switch(**behaviours: type[Node]) -> type[Node]:
    """One node that runs the behaviour its FSM chose: the SDF+ control of chapter 4,
    where the FSM's states command the robot.

    A slot per behaviour (named by the keyword) arms it and disarms the others; the node's
    events are the behaviours' exits, one group (one exit per run).  The behaviours are
    the types of this module, run inside the node (their ``operators`` parameter is the
    node's).

    Examples
    --------
    >>> Control = behaviour_switch(wait=GoSignal, explore=Explore)
    >>> [s.name for s in Control.spec.slots], [e.name for e in Control.spec.events]
    (['wait', 'explore'], ['go', 'done'])
    """
    if not behaviours or not all(isinstance(t, type) and issubclass(t, _Behaviour)
                                 for t in behaviours.values()):
        raise GraphError(f"behaviour_switch needs behaviours of {__name__} by name, got "
                         f"{behaviours!r}", rule="param")
    exits: dict[str, Event] = {}
    for t in behaviours.values():
        for e in t.spec.events:
            if e.name in exits or e.name in behaviours:
                raise GraphError(f"behaviour_switch: exit {e.name!r} of {t.__name__} names "
                                 f"another exit or a behaviour; rename one", rule="param")
            exits[e.name] = Event(e.type, triggered_by="process", group="exit")

    def __init__(self: Any, **params: Any) -> None:
        Node.__init__(self, **params)
        self._behaviours = {
            k: t(**({"operators": params["operators"]} if "operators" in params
                    and any(p.name == "operators" for p in t.spec.params) else {}))
            for k, t in behaviours.items()}

    def process(self: Any, state: RobotState) -> Twist | None:
        for b in self._behaviours.values():
            if b._armed:
                command: Twist
                command, event, message = b._step(state)
                if event is not None:
                    b._armed = False
                    self.trigger(event, message)
                return command
        return None

    def arm(name: str) -> Any:
        def handler(self: Any, message: Any) -> None:
            for k, b in self._behaviours.items():
                b._armed = False
                if k == name:
                    b.start(message)
        handler.__doc__ = f"The FSM entered the state of {name}: run it."
        return slot(handler)

    ns: dict[str, Any] = {k: arm(k) for k in behaviours}
    ns.update(exits)
    ns.update(operators=Param(None), state=Input(RobotState),
              command=Output(Twist, emits="maybe"), __init__=__init__, process=process,
              __module__=__name__,
              __doc__=f"Runs the armed one of: {', '.join(behaviours)}.")
    return type("BehaviourSwitch", (Node,), ns)
