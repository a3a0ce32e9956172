"""A mission (:mod:`petriflow.robots.mission`) deployed in parts.

The simulation of a mission is one object in one process: the part that holds it is the
part of the nodes *bound* to its :class:`~petriflow.robots.SimLink` (a node whose type or
parameters hold the link or its simulation: the sensor sources and actuator sinks that
:func:`~petriflow.robots.bind` makes, and the mission control that calls
:meth:`~petriflow.robots.SimLink.finish`).  Every bound node must be in that one part; a
node of another part reaches the simulation only through connections, as its messages.
Every part imports the graph file and so builds a simulation of its own, but only the
simulation part's is ever stepped: the others hold no node that reads or writes theirs.

Time is the wall clock in every part, and the simulation part's link steps the physics
up to it (as ``petriflow run`` without ``--sim-clock`` does): a simulated clock moves when
nothing else can happen *in its process*, which says nothing of the tokens the other parts
are working on, so it cannot hold across parts (:func:`check_clock`).  The mission ends in
the simulation part, when its link is finished or the mission's time is up; that part's
end goes to every other part as the end of the run.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

from petriflow.deploy._partition import Partition
from petriflow.errors import DeployError
from petriflow.graph import Graph

__all__ = ["bound_nodes", "check_clock", "mission_of", "simulation_part"]


def _holds(value: Any, targets: tuple[object, ...]) -> bool:
    return any(value is t for t in targets)


def _members(graph: Graph, top: str | None = None) -> Iterator[tuple[str, Any]]:
    """Every node instance of ``graph`` and its sub-graphs, with its top-level node id."""
    for k, inst in graph.nodes.items():
        if isinstance(inst.type, Graph):
            yield from _members(inst.type, top or k)
        else:
            yield top or k, inst


def mission_of(namespace: Mapping[str, Any], graph: Graph) -> tuple[Any, float]:
    """The link and the time of the mission a graph file's ``namespace`` declares
    (``MISSION``, a :class:`petriflow.robots.Mission`), when ``graph`` is the graph it
    prepared; ``(None, 0.0)`` otherwise.  (Asked of the object, not imported: the
    deployment layer stays below the robots'.)

    >>> mission_of({"graph": Graph("plain")}, Graph("plain"))
    (None, 0.0)
    """
    declared: Any = namespace.get("MISSION")
    if declared is None or getattr(declared, "prepared", None) is not graph:
        return None, 0.0
    return declared.prepared_link, float(declared.time)


def bound_nodes(graph: Graph, link: Any) -> list[str]:
    """The top-level nodes of ``graph`` whose type (a class attribute along its MRO) or
    parameters hold ``link`` or ``link.sim``: the nodes that talk to the simulation.

    >>> from petriflow.robots import OdometrySource, SimLink, bind
    >>> from petriflow.sim import OmniRobot, Simulation, World
    >>> from petriflow.nodes.generic import Throttle
    >>> link = SimLink(Simulation(World())); link.sim.add_robot("r", OmniRobot())
    >>> g = Graph("g")
    >>> odom = g.add(bind(OdometrySource, link, "r"), "odom")
    >>> _ = g.connect(odom.state, g.add(Throttle, "every_other", n=2).value)
    >>> bound_nodes(g, link)
    ['odom']
    """
    if link is None:
        return []
    targets = (link, getattr(link, "sim", link))
    found: dict[str, None] = {}
    for top, inst in _members(graph):
        attrs = (v for cls in inst.type.__mro__ for v in vars(cls).values())
        if any(_holds(v, targets) for v in (*attrs, *inst.params.values())):
            found[top] = None
    return list(found)


def simulation_part(graph: Graph, split: Partition, link: Any) -> str | None:
    """The part of ``split`` that holds ``link``'s simulation (``None`` when no node of
    ``graph`` is bound to it).

    Raises :class:`~petriflow.errors.DeployError` naming a bound node and the two parts
    when the bound nodes are in more than one part.
    """
    bound = bound_nodes(graph, link)
    if not bound:
        return None
    home = split.node_part[bound[0]]
    for k in bound[1:]:
        part = split.node_part[k]
        if part != home:
            together = [b for b in bound if split.node_part[b] == home]
            raise DeployError(f"node {k!r} of part {part!r} talks to the mission's "
                              f"simulation, as {', '.join(map(repr, together))} of part "
                              f"{home!r} do: the simulation is one object in one process, "
                              f"so every node bound to its link ({', '.join(bound)}) goes "
                              f"into one part, and the other parts reach it through "
                              f"connections", node=k, part=part)
    return home


def check_clock(split: Partition, sim_clock: bool) -> None:
    """Refuse ``--sim-clock`` for a deployment of more than one part.

    A part's simulated clock jumps ahead whenever nothing can fire in its own process,
    also while another part is still working on the tokens it sent: the clocks of two
    parts would drift apart, and a simulation would step on while its controllers compute.
    One part is one process, where the clock holds.

    >>> from petriflow.graph import node
    >>> from petriflow.deploy import partition
    >>> @node
    ... def a() -> int:
    ...     return 1
    >>> @node
    ... def b(x: int) -> None: ...
    >>> g = Graph("g"); _ = g.connect(g.add(a, "a").out, g.add(b, "b").x)
    >>> check_clock(partition(g, {"p": ["a", "b"]}), True)
    >>> check_clock(partition(g, {"p": ["a"], "q": ["b"]}), True)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    petriflow.errors.DeployError: --sim-clock: a simulated clock cannot hold across the 2 ...
    """
    if sim_clock and len(split.parts) > 1:
        raise DeployError(f"--sim-clock: a simulated clock cannot hold across the "
                          f"{len(split.parts)} parts {', '.join(split.parts)}: each part's "
                          f"clock would jump ahead whenever its own process has nothing to "
                          f"fire, while the others still work on its tokens; a deployment of "
                          f"several parts runs on the wall clock (a mission's simulation is "
                          f"paced in real time), so leave --sim-clock out, or deploy one "
                          f"part, or run the graph in one process with petriflow run FILE "
                          f"--sim-clock", option="--sim-clock")
