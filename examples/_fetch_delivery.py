"""What the two fetch-and-delivery graphs share: the arena, the robot, the operators and
the data flow around the control (``fetch_delivery_sdf.py``, ``fetch_delivery_afg.py``).

The robot (omnidirectional, 0.3 m radius) starts at ``"start"`` of
:func:`petriflow.sim.robot_day_arena`.  The operators hand out one cube, labelled 1, at
``"filling_1"``; its delivery station ``"delivery_1"`` is not on the robot's map at the
start, so the robot has to find it.  The operators are part of the simulated world
(:meth:`petriflow.sim.Simulation.add_operators`); the mission is over when the operator at
the delivery station has taken the cube out of the hopper (:class:`Watch`, the referee,
who looks at the world).

Both mission graphs start from :func:`mission`: the odometry source (10 Hz), the
velocity actuator, the robot's view of the stations (read on each odometry message) and
the watch; each file adds the behaviours of :mod:`petriflow.nodes.fetch_nodes`, the sinks
of their requests to the stations (:func:`station_signal`) and its control (an FSM, or
activity).

:func:`control_graph` builds the *control sub-graph*: each behaviour replaced by its
:func:`stand_in` (its slot and its exits, no data flow), wired by the same function that
wires the control of the file's mission graph.  ``petriflow equiv`` compares the mission
graphs themselves (``examples/fetch_delivery.toml``; decided in seconds by the
tau-confluence reduction, where the full search of some 10^6 markings does not finish);
the control sub-graphs give the same verdicts from a few hundred markings, the small example
to read the traces on.
"""

from __future__ import annotations

import math
from typing import Any

from petriflow.geometry import Pose
from petriflow.graph import Event, Graph, Input, Node, NodeHandle, slot
from petriflow.messages import RobotState
from petriflow.nodes.fetch_nodes import (
    DeliverCube,
    Explore,
    FetchCube,
    FindDelivery,
    GoSignal,
)
from petriflow.robots import (
    OdometrySource,
    SimLink,
    StationReader,
    StationSignal,
    VelocityCommand,
    bind,
)
from petriflow.sim import CubeOperators, OmniRobot, Simulation, robot_day_arena

#: Simulated seconds the mission may take (it needs about 42 s).
MISSION_TIME = 120.0

#: The behaviours by node id, in the order of figure 4.9.
BEHAVIOURS: dict[str, type[Node]] = {
    "wait": GoSignal,
    "explore": Explore,
    "fetch": FetchCube,
    "find": FindDelivery,
    "deliver": DeliverCube,
}


class Watch(Node):
    """Reports where the robot is every 5 s and ends the mission at the first delivery:
    the referee, who sees the world's operators (``link``'s), not the robot's view."""

    state = Input(RobotState)
    link: SimLink | None = None

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self._next = 0.0

    def process(self, state: RobotState) -> None:
        link = type(self).link
        if link is None:
            raise AssertionError("Watch is bound to no link")
        ops = link.sim.operators("robot")
        if state.time >= self._next:
            self._next += 5.0
            link.report(f"robot at ({state.pose.x:5.2f}, {state.pose.y:5.2f}), "
                        f"hopper {ops.hopper}, known stations {sorted(ops.known)}")
        if ops.delivered:
            d = ops.delivered[-1]
            link.finish(f"cube {d.label} delivered at ({d.pose.x:.2f}, {d.pose.y:.2f})")


def sign(pose: Pose, standoff: float = 0.6) -> Pose:
    """The sign a station pose (``standoff`` in front of it, facing it) looks at: on the
    wall, its angle the normal away from the wall."""
    return Pose(pose.x + standoff * math.cos(pose.theta),
                pose.y + standoff * math.sin(pose.theta), pose.theta + math.pi)


def mission(name: str, level: str, *, echo: Any = None,
            ) -> tuple[Graph, SimLink, NodeHandle, NodeHandle, NodeHandle]:
    """A fresh simulation with its operators, and the data flow every mission graph has:
    the odometry source, the velocity actuator, the robot's view of the stations (a
    reader ticked by the odometry) and the watch; ``(graph, link, odometry, actuator,
    view)``.  The requests to the stations go to the sinks of :func:`station_signal`."""
    arena = robot_day_arena()
    sim = Simulation(arena, seed=3)
    sim.add_robot("robot", OmniRobot(pose=arena.location("start"), max_speed=1.0))
    sim.add_operators("robot", CubeOperators(
        sign(arena.location("filling_1")),
        {n: sign(arena.location(f"delivery_{n}")) for n in range(1, 5)},
        cubes=[1], known=(2, 3)))
    link = SimLink(sim, dt=0.05, echo=echo)
    g = Graph(name, level=level)  # type: ignore[arg-type]
    odom = g.add(bind(OdometrySource, link, "robot", rate=10.0), "odom")
    drive = g.add(bind(VelocityCommand, link, "robot"), "drive")
    view = g.add(bind(StationReader, link, "robot"), "stations")
    g.connect(odom.state, view.tick)
    watch = type("Watch", (Watch,), {"link": link, "__module__": __name__})
    g.connect(odom.state, g.add(watch, "watch").state)
    return g, link, odom, drive, view


def station_signal(g: Graph, link: SimLink, node_id: str) -> NodeHandle:
    """A sink in ``g`` for the robot's requests to the stations (signal, look)."""
    return g.add(bind(StationSignal, link, "robot"), node_id)


def stand_in(node_type: type[Node], level: str) -> type[Node]:
    """What the control sees of ``node_type``: a node with its slots and its events, and
    no data ports.

    A node with one slot and one event (a behaviour with one exit) leaves by the event
    from the slot at once (an always event: what the behaviour does before is data flow,
    internal to both models).  Any other node is a source that may trigger one of its
    events on each run (only while active, in an AFG): the node decides, and until it
    does it keeps running; a slot that had to choose at once could choose none and lose
    the control.
    """
    slots, events = node_type.spec.slots, node_type.spec.events
    ns: dict[str, Any] = {s.name: slot(lambda self, message: None) for s in slots}
    ns.update(__module__=__name__, __doc__=f"The control's view of {node_type.__name__}.")
    if len(slots) == 1 and len(events) == 1:
        ns[events[0].name] = Event(events[0].type, triggered_by=slots[0].name, always=True)
    else:
        ns["activity"] = "state" if level == "afg" else "agnostic"
        ns["process"] = lambda self: None
        ns.update({e.name: Event(e.type, triggered_by="process", group="exit")
                   for e in events})
    return type(node_type.__name__, (Node,), ns)


def control_graph(name: str, level: str, nodes: dict[str, type[Node]],
                  ) -> tuple[Graph, dict[str, NodeHandle]]:
    """The stand-ins of ``nodes`` (by id) in a graph of ``level``."""
    g = Graph(name, level=level)  # type: ignore[arg-type]
    return g, {k: g.add(stand_in(t, level), k) for k, t in nodes.items()}
