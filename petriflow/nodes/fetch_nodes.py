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

The human operators of the competition, who put a cube into the hopper of a robot that
signals at a filling station and take it out at a delivery station when the label
matches, are part of the simulated world (:class:`petriflow.sim.CubeOperators`), not of
the graph.  The station behaviours (:class:`FetchCube`, :class:`FindDelivery`,
:class:`DeliverCube`) reach them through ports only: they read a
:class:`~petriflow.messages.StationView` on ``view`` (the hopper, the signs on the map)
beside the odometry, and send a :class:`~petriflow.messages.StationRequest` on
``request`` (signal, or look for signs).  A request travels over a connection, so what
came of it shows in the next view: a behaviour notices that it was served, or that a
sign is found, one odometry message later than the operators acted.
"""

from __future__ import annotations

import math
from typing import Any

from petriflow.errors import GraphError
from petriflow.geometry import Pose
from petriflow.graph import Event, Input, Node, Output, Param, slot
from petriflow.messages import RobotState, StationRequest, StationView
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
    "DeliverCube",
    "Explore",
    "FetchCube",
    "FindDelivery",
    "GoSignal",
    "behaviour_switch",
]


#: The request of a robot waiting at a station, and of one looking for signs.
SIGNAL, LOOK = StationRequest(signal=True), StationRequest(look=True)

#: One step of a behaviour: its command, its request to the stations (or ``None``), and
#: when it is done the event to trigger with its message (else ``None, None``).
Step = tuple[Twist, StationRequest | None, str | None, Any]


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

    def _step(self, state: RobotState, view: StationView | None) -> Step:
        """One step on odometry ``state`` (and the ``view`` of the stations, for the
        behaviours that perceive them)."""
        raise AssertionError(f"{type(self).__name__} defines no step")

    def _run(self, state: RobotState, view: StationView | None,
             ) -> tuple[Twist | None, StationRequest | None]:
        """The step while armed (``⊥`` for both outputs otherwise); its exit, if any."""
        if not self._armed:
            return None, None
        command, request, event, message = self._step(state, view)
        if event is not None:
            self._armed = False
            self.trigger(event, message)
        return command, request

    def process(self, state: RobotState) -> Twist | None:
        """The behaviour's command (``⊥`` while not armed)."""
        return self._run(state, None)[0]


class _Perceiving(_Behaviour):
    """A behaviour that perceives the stations (``view``) and asks them (``request``)."""

    view = Input(StationView)
    request = Output(StationRequest, emits="maybe")

    def process(self, state: RobotState,  # type: ignore[override]
                view: StationView) -> tuple[Twist | None, StationRequest | None]:
        """The behaviour's command and request (``⊥`` while not armed)."""
        return self._run(state, view)


def _view(node: Node, view: StationView | None) -> StationView:
    if not isinstance(view, StationView):
        raise AssertionError(f"{type(node).__name__} stepped without a view of the stations")
    return view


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

    def _step(self, state: RobotState, view: StationView | None) -> Step:
        done = state.time >= self.params["after"]
        return STOP, None, ("go" if done else None), state.time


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

    def _step(self, state: RobotState, view: StationView | None) -> Step:
        if self._from is None:
            self._from = state.pose
        step = move_robot(self.params["move"], self._from, state.pose)
        return (step.command, None, ("done" if step.done else None),
                (state.pose.x, state.pose.y))


class _Station(_Perceiving):
    """The station routine of figure 4.10: go to the sign (``travel``), drive to the wall
    (``dock``), signal and wait for the operator (at most ``patience`` seconds), back up
    (``travel`` again)."""

    travel = Param(PositionParams(standoff=0.7, max_speed=0.8, tolerance=0.05,
                                  angle_tolerance=0.05))
    dock = Param(PositionParams(standoff=0.35, max_speed=0.2, tolerance=0.02))
    patience = Param(6.0)

    def _begin(self, message: Any) -> None:
        self._phase = "go"
        self._signalled = 0.0

    def _sign(self, view: StationView) -> Pose:
        raise AssertionError(f"{type(self).__name__} has no sign")

    def _served(self, view: StationView) -> bool:
        raise AssertionError(f"{type(self).__name__} has no service")

    def _finish(self, view: StationView) -> tuple[str | None, Any]:
        raise AssertionError(f"{type(self).__name__} has no end")

    def _step(self, state: RobotState, view: StationView | None) -> Step:
        p, view = self.params, _view(self, view)
        sign = self._sign(view)
        if self._phase == "signal":
            if self._served(view):
                self._phase = "back"
                return STOP, None, None, None
            # keep signalling; give up (and retry) after ``patience`` seconds
            if state.time - self._signalled > p["patience"]:
                self._phase = "back"
            return STOP, SIGNAL, None, None
        step = position_to_target(p["dock" if self._phase == "dock" else "travel"],
                                  state.pose, sign)
        if not step.done:
            return step.command, None, None, None
        if self._phase == "go":
            self._phase = "dock"
        elif self._phase == "dock":
            self._phase, self._signalled = "signal", state.time
        else:
            event, message = self._finish(view)
            if event is None:
                self._phase = "go"  # the routine failed: retry from the start
            return STOP, None, event, message
        return STOP, None, None, None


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
    >>> [p.name for p in FetchCube.spec.inputs[:2]], FetchCube.spec.outputs[:2]
    (['state', 'view'], (Output(Twist, emits='maybe'), Output(StationRequest, emits='maybe')))
    """

    known = Event(tuple, triggered_by="process", group="lookup")
    unknown = Event(int, triggered_by="process", group="lookup")

    def _sign(self, view: StationView) -> Pose:
        return view.filling

    def _served(self, view: StationView) -> bool:
        return view.hopper is not None

    def _finish(self, view: StationView) -> tuple[str | None, Any]:
        if view.hopper is None:
            return None, None
        sign = view.sign(view.hopper)
        return ("unknown", view.hopper) if sign is None else ("known", (view.hopper, sign))


class DeliverCube(_Station):
    """"Deliver cube" of figure 4.9: the station routine of :class:`FetchCube` at the
    delivery station of the cube in the hopper; ``delivered`` (its label) once the
    operator took it out.

    Examples
    --------
    >>> DeliverCube.spec.events[0].name
    'delivered'
    """

    delivered = Event(int, triggered_by="process")

    def _begin(self, message: Any) -> None:
        super()._begin(message)
        # the station is the hopper's, not the message's: an FSM's entry carries no data;
        # the hopper shows in the first view the run sees
        self._label: int | None = None

    def _sign(self, view: StationView) -> Pose:
        if self._label is None:
            self._label = view.hopper
        sign = view.sign(self._label)
        if sign is None:
            raise AssertionError(f"node {self.node_id!r}: delivering cube {self._label!r} "
                                 f"to a station not on the map")
        return sign

    def _served(self, view: StationView) -> bool:
        return view.hopper is None

    def _finish(self, view: StationView) -> tuple[str | None, Any]:
        return ("delivered", self._label) if self._served(view) else (None, None)


class FindDelivery(_Perceiving):
    """"Find delivery for N" of figure 4.9: drive counter-clockwise around the arena's
    centre on a circle of ``radius`` at ``speed``, looking for signs, until the station of
    the cube in the hopper is on the map; ``found`` (N, the pose of its sign).

    Examples
    --------
    >>> FindDelivery().params["radius"]
    4.3
    """

    radius = Param(4.3)
    speed = Param(0.8)
    gain = Param(1.0)
    found = Event(tuple, triggered_by="process")

    def _step(self, state: RobotState, view: StationView | None) -> Step:
        p, pose, view = self.params, state.pose, _view(self, view)
        sign = view.sign(view.hopper)
        if sign is not None:
            return STOP, None, "found", (view.hopper, sign)
        r, bearing = math.hypot(pose.x, pose.y), math.atan2(pose.y, pose.x)
        # tangential (counter-clockwise) plus a radial correction towards the circle
        vr = max(-p["speed"], min(p["speed"], p["gain"] * (p["radius"] - r)))
        vt = math.sqrt(max(0.0, p["speed"] ** 2 - vr ** 2))
        wx = vr * math.cos(bearing) - vt * math.sin(bearing)
        wy = vr * math.sin(bearing) + vt * math.cos(bearing)
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        heading = wrap_angle(bearing + math.pi / 2 - pose.theta)
        return Twist(c * wx + s * wy, -s * wx + c * wy, heading), LOOK, None, None


def behaviour_switch(**behaviours: type[Node]) -> type[Node]:
    """One node that runs the behaviour its FSM chose: the SDF+ control of chapter 4,
    where the FSM's states command the robot.

    A slot per behaviour (named by the keyword) arms it and disarms the others; the node's
    events are the behaviours' exits, one group (one exit per run).  The behaviours are
    the types of this module, run inside the node with its parameters' defaults.  When one
    of them perceives the stations, the node has their ports too: the input ``view`` and
    the output ``request`` (``⊥`` while a behaviour that asks nothing runs).

    Examples
    --------
    >>> Control = behaviour_switch(wait=GoSignal, explore=Explore)
    >>> [s.name for s in Control.spec.slots], [e.name for e in Control.spec.events]
    (['wait', 'explore'], ['go', 'done'])
    >>> [p.name for p in behaviour_switch(wait=GoSignal, find=FindDelivery).spec.inputs]
    ['state', 'view']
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
    perceives = any(issubclass(t, _Perceiving) for t in behaviours.values())

    def __init__(self: Any, **params: Any) -> None:
        Node.__init__(self, **params)
        self._behaviours = {k: t() for k, t in behaviours.items()}

    def run(self: Any, state: RobotState, view: StationView | None,
            ) -> tuple[Twist | None, StationRequest | None]:
        for b in self._behaviours.values():
            if b._armed:
                command, request, event, message = b._step(state, view)
                if event is not None:
                    b._armed = False
                    self.trigger(event, message)
                return command, request
        return None, None

    def process_seeing(self: Any, state: RobotState, view: StationView,
                       ) -> tuple[Twist | None, StationRequest | None]:
        return run(self, state, view)

    def process_blind(self: Any, state: RobotState) -> Twist | None:
        return run(self, state, None)[0]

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
    ns.update(state=Input(RobotState), command=Output(Twist, emits="maybe"),
              __init__=__init__, process=process_seeing if perceives else process_blind,
              __module__=__name__, __doc__=f"Runs the armed one of: {', '.join(behaviours)}.")
    if perceives:
        ns.update(view=Input(StationView), request=Output(StationRequest, emits="maybe"))
    return type("BehaviourSwitch", (Node,), ns)
