"""The graph model: nodes, connections, graph ports, sub-graphs and FSMs, validated as built.

Every method checks its whole request before it changes anything, so a refused call leaves
the graph as it was.  The rules are those of SEMANTICS.md section 5; each refusal is a
:class:`~petriflow.errors.GraphError` naming the node, the port and the rule.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Literal

from petriflow.errors import GraphError, GraphWarning
from petriflow.graph._fsm import FSM
from petriflow.graph._node import Node, NodeSpec
from petriflow.graph._ports import Event, Input, Output, Slot
from petriflow.graph._ref import PortKind, PortRef
from petriflow.graph._types import is_compatible, type_name

__all__ = ["Connection", "Graph", "GraphPort", "NodeHandle", "NodeInstance", "PortRef"]

Level = Literal["sdf+", "hfg", "afg"]
LEVELS: tuple[Level, ...] = ("sdf+", "hfg", "afg")
_ID = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
#: The graph-port kinds of section 8, and the kind each one acts as inside the graph.
GRAPH_PORT_KINDS: Mapping[str, PortKind] = MappingProxyType(
    {"*O": "output", "*I": "input", "*E": "event", "*S": "slot"})


@dataclass(frozen=True, slots=True, repr=False)
class Connection:
    """A connection ``src -> dst``; ``active`` ones carry activity (AFG only);
    ``pipelined`` ones notify their source as soon as the target took the message
    (SEMANTICS.md section 11; connections into inputs only)."""

    src: PortRef
    dst: PortRef
    active: bool = False
    pipelined: bool = False

    @property
    def id(self) -> str:
        """``src.port->dst.port``: the element name of its places and transitions."""
        return f"{self.src.label}->{self.dst.label}"

    @property
    def is_hybrid(self) -> bool:
        """Whether it joins a synchronous and an asynchronous port (HFG)."""
        return (self.src.kind == "output") != (self.dst.kind == "input")

    def __repr__(self) -> str:
        extra = ", active=True" if self.active else ""
        extra += ", pipelined=True" if self.pipelined else ""
        return f"connect({self.src!r}, {self.dst!r}{extra})"


@dataclass(frozen=True, slots=True, repr=False)
class GraphPort:
    """A port of the graph itself: ``*O`` (data in), ``*I`` (data out), ``*E`` (events in),
    ``*S`` (events out).  An ``init`` port is an ``*E`` that fires once, emitting +1."""

    name: str
    kind: Literal["*O", "*I", "*E", "*S"]
    type: Any = Any
    init: bool = False

    def __repr__(self) -> str:
        method = {"*O": "add_input", "*I": "add_output", "*E": "add_slot", "*S": "add_event"}
        if self.init:
            return f"add_init({self.name!r})"
        tp = "" if self.type is Any else f", {type_name(self.type)}"
        return f"{method[self.kind]}({self.name!r}{tp})"


@dataclass(frozen=True, slots=True, repr=False)
class NodeInstance:
    """A node of a graph: its ``id``, its ``type`` (a node class or a sub-graph), its
    ``spec``, parameters, whether it is initially ``active`` and whether a sub-graph
    ``iterate``\\ s over list inputs."""

    id: str
    type: type[Node] | Graph
    spec: NodeSpec
    params: Mapping[str, Any]
    active: bool = False
    iterate: bool = False

    @property
    def is_subgraph(self) -> bool:
        """Whether the node is a sub-graph used as a node."""
        return isinstance(self.type, Graph)

    def __repr__(self) -> str:
        tp = self.type.name if isinstance(self.type, Graph) else self.type.__name__
        extra = "".join(f", {k}={v!r}" for k, v in self.params.items())
        extra += ", active=True" if self.active else ""
        extra += ", iterate=True" if self.iterate else ""
        return f"add({tp}, {self.id!r}{extra})"


class NodeHandle:
    """What :meth:`Graph.add` returns: its attributes are the node's ports.

    ``handle["name"]`` reaches a port whose name is not an identifier or starts with ``_``.
    """

    __slots__ = ("_graph", "_id")

    def __init__(self, graph: Graph, node_id: str) -> None:
        self._graph = graph
        self._id = node_id

    def __getattr__(self, name: str) -> PortRef:
        if name.startswith("_"):
            raise AttributeError(name)
        return self[name]

    def __getitem__(self, name: str) -> PortRef:
        return self._graph.port(self._id, name)

    def __repr__(self) -> str:
        return f"{self._graph.name}.{self._graph.nodes[self._id]!r}"


def _err(message: str, node: str | None, port: str | None, rule: str) -> GraphError:
    return GraphError(f"{message} [rule: {rule}]", node=node, port=port, rule=rule)


def _graph_spec(graph: Graph, iterate: bool) -> NodeSpec:
    """The node type a sub-graph shows its parent: the complements of its graph ports."""
    def outer(tp: Any) -> Any:
        return list[tp] if iterate else tp

    ports = graph.ports.values()
    return NodeSpec(
        graph.name,
        inputs=tuple(Input(outer(p.type), name=p.name) for p in ports if p.kind == "*O"),
        outputs=tuple(Output(outer(p.type), name=p.name) for p in ports if p.kind == "*I"),
        slots=tuple(Slot(p.type, name=p.name) for p in ports if p.kind == "*E" and not p.init),
        events=tuple(Event(p.type, name=p.name) for p in ports if p.kind == "*S"),
        has_process=any(p.kind in ("*O", "*I") for p in ports),
    )


class Graph:
    """A dataflow graph at level ``"sdf+"``, ``"hfg"`` or ``"afg"``, validated as it is built.

    ``pipelined=True`` makes every connection into an input pipelined unless
    :meth:`connect` says otherwise (SEMANTICS.md section 11): a node is notified as soon as
    its message was taken, so a chain runs at the pace of its slowest stage.

    >>> from petriflow.graph import Input, Node, Output
    >>> class Source(Node):
    ...     out = Output(int)
    ...     def process(self): ...
    >>> class Sink(Node):
    ...     inp = Input(int)
    ...     def process(self, inp): ...
    >>> g = Graph("demo")
    >>> src, dst = g.add(Source, "src"), g.add(Sink, "dst")
    >>> g.connect(src.out, dst.inp)
    connect(src.out, dst.inp)
    >>> g.connect(src.out, dst.nope)
    Traceback (most recent call last):
    ...
    petriflow.errors.GraphError: node 'dst' has no port 'nope'; its inputs are: inp \
[rule: unknown-port]
    """

    def __init__(self, name: str, level: Level = "sdf+", *, pipelined: bool = False) -> None:
        if not isinstance(name, str) or not _ID.match(name):
            raise _err(f"graph name {name!r} must be an identifier", None, None, "bad-id")
        if level not in LEVELS:
            raise _err(f"graph {name!r}: level {level!r} is unknown; levels are: "
                       f"{', '.join(LEVELS)}", None, None, "level")
        if not isinstance(pipelined, bool):
            raise _err(f"graph {name!r}: pipelined={pipelined!r} must be True or False",
                       None, None, "pipelined")
        self.name = name
        self.level: Level = level
        #: the default of :meth:`connect`'s ``pipelined`` for connections into inputs
        self.pipelined = pipelined
        self._nodes: dict[str, NodeInstance] = {}
        self._ports: dict[str, GraphPort] = {}
        self._connections: list[Connection] = []
        self._fsms: dict[str, FSM] = {}
        self._into: dict[PortRef, list[Connection]] = {}
        self._out: dict[PortRef, list[Connection]] = {}
        # port-level synchronous edges, kept up to date so that connect stays cheap
        self._sync: dict[str, set[str]] = {}

    def __repr__(self) -> str:
        extra = ", pipelined=True" if self.pipelined else ""
        return f"Graph({self.name!r}, level={self.level!r}{extra})"

    def _repr_mimebundle_(self, include: object = None, exclude: object = None) -> dict[str, str]:
        """A notebook shows the drawing (:func:`petriflow.graph.render.render`), or a text
        listing nodes and connections when Graphviz's ``dot`` is absent."""
        from petriflow._display import graph_bundle

        return graph_bundle(self)

    def _repr_svg_(self) -> str | None:
        """The drawing as SVG text (``None`` without Graphviz's ``dot``)."""
        return self._repr_mimebundle_().get("image/svg+xml")

    # -- reading -----------------------------------------------------------------------

    @property
    def nodes(self) -> Mapping[str, NodeInstance]:
        """The nodes by id, in the order they were added."""
        return MappingProxyType(self._nodes)

    @property
    def ports(self) -> Mapping[str, GraphPort]:
        """The graph's own ports by name."""
        return MappingProxyType(self._ports)

    @property
    def connections(self) -> tuple[Connection, ...]:
        """The connections, in the order they were made."""
        return tuple(self._connections)

    @property
    def fsms(self) -> Mapping[str, FSM]:
        """The finite-state machines accompanying the graph (SDF+ and HFG)."""
        return MappingProxyType(self._fsms)

    def at_least(self, level: Level) -> bool:
        """Whether the graph's level includes ``level`` (``afg`` includes ``hfg``)."""
        return LEVELS.index(self.level) >= LEVELS.index(level)

    def handle(self, node_id: str) -> NodeHandle:
        """The handle of node ``node_id`` (as :meth:`add` returned it)."""
        self._node(node_id)
        return NodeHandle(self, node_id)

    def port(self, owner: str, name: str | None = None) -> PortRef:
        """The port ``name`` of node ``owner``, or the graph port ``*name`` (``owner="*x"``)."""
        if owner.startswith("*"):
            gp = self._ports.get(owner[1:])
            if gp is None:
                raise _err(f"graph {self.name!r} has no graph port {owner!r}; its ports are: "
                           f"{', '.join('*' + p for p in self._ports) or 'none'}",
                           None, owner, "unknown-port")
            return PortRef(self, owner, gp.name, GRAPH_PORT_KINDS[gp.kind], gp.type)
        inst = self._node(owner)
        decl = inst.spec.port(name or "")
        if decl is None:
            raise _err(f"node {owner!r} has no port {name!r}; {inst.spec.describe_ports()}",
                       owner, name, "unknown-port")
        return PortRef(self, owner, decl.name, decl.kind, decl.type)  # type: ignore[arg-type]

    def _node(self, node_id: str) -> NodeInstance:
        inst = self._nodes.get(node_id)
        if inst is None:
            raise _err(f"graph {self.name!r} has no node {node_id!r}; its nodes are: "
                       f"{', '.join(self._nodes) or 'none'}", node_id, None, "unknown-node")
        return inst

    def incoming(self, ref: PortRef) -> tuple[Connection, ...]:
        """The connections into port ``ref``."""
        return tuple(self._into.get(ref, ()))

    def outgoing(self, ref: PortRef) -> tuple[Connection, ...]:
        """The connections out of port ``ref``."""
        return tuple(self._out.get(ref, ()))

    # -- building ----------------------------------------------------------------------

    def _check_new_id(self, ident: object, what: str) -> str:
        if not isinstance(ident, str) or not _ID.match(ident):
            raise _err(f"{what} id {ident!r} must be an identifier (letters, digits, _), "
                       f"so that net names stay readable", str(ident), None, "bad-id")
        if ident in self._nodes or ident in self._fsms:
            raise _err(f"graph {self.name!r} already has a node or FSM {ident!r}; ids must "
                       f"be unique", ident, None, "duplicate-id")
        return ident

    def _contains(self, other: Graph) -> bool:
        return other is self or any(
            isinstance(n.type, Graph) and n.type._contains(other) for n in self._nodes.values())

    def add(self, node_type: type[Node] | Graph, id: str, *, active: bool = False,
            iterate: bool = False, **params: Any) -> NodeHandle:
        """Add a node of ``node_type`` (a :class:`Node` subclass or a sub-graph) as ``id``.

        ``active`` marks it initially active (AFG); ``iterate`` makes a sub-graph run once
        per element of its list inputs; ``params`` set the type's parameters.
        """
        self._check_new_id(id, "node")
        if active and not self.at_least("afg"):
            raise _err(f"node {id!r} is marked active, but activity needs level 'afg'; graph "
                       f"{self.name!r} is level {self.level!r}", id, None, "level-activity")
        if isinstance(node_type, Graph):
            if not self.at_least("hfg"):
                raise _err(f"node {id!r} is a sub-graph, which needs level 'hfg' or 'afg'; "
                           f"graph {self.name!r} is level {self.level!r}", id, None,
                           "level-subgraph")
            if LEVELS.index(node_type.level) > LEVELS.index(self.level):
                raise _err(f"node {id!r}: sub-graph {node_type.name!r} is level "
                           f"{node_type.level!r}, above its parent's {self.level!r}", id, None,
                           "level-subgraph")
            if node_type._contains(self):
                raise _err(f"node {id!r}: graph {node_type.name!r} contains graph "
                           f"{self.name!r}; a graph cannot contain itself", id, None,
                           "recursive-subgraph")
            if active:
                raise _err(f"node {id!r}: a sub-graph has no activity of its own; mark its "
                           f"inner nodes active instead", id, None, "subgraph-activity")
            if params:
                raise _err(f"node {id!r}: a sub-graph has no parameters, got "
                           f"{', '.join(params)}", id, None, "unknown-param")
            if iterate and not any(p.kind == "*O" for p in node_type.ports.values()):
                raise _err(f"node {id!r}: sub-graph {node_type.name!r} has no input to "
                           f"iterate over; add one with add_input", id, None, "iterate")
            spec = _graph_spec(node_type, iterate)
            values: dict[str, Any] = {}
        elif isinstance(node_type, type) and issubclass(node_type, Node):
            if iterate:
                raise _err(f"node {id!r}: only sub-graphs iterate; {node_type.__name__!r} is "
                           f"a node type", id, None, "iterate")
            spec = node_type.spec
            known = [p.name for p in spec.params]
            unknown = [k for k in params if k not in known]
            if unknown:
                raise _err(f"node {id!r}: type {spec.name!r} has no parameter {unknown[0]!r}; "
                           f"its parameters are: {', '.join(known) or 'none'}", id, None,
                           "unknown-param")
            for name, value in params.items():
                spec.check_param(id, name, value)
            values = {p.name: params.get(p.name, p.default) for p in spec.params
                      if p.name in params}
        else:
            raise _err(f"node {id!r}: {node_type!r} is neither a Node subclass nor a Graph",
                       id, None, "node-type")
        inst = NodeInstance(id, node_type, spec, MappingProxyType(values), active, iterate)
        self._nodes[id] = inst
        for a, b in _node_edges(inst):
            self._sync.setdefault(a, set()).add(b)
        return NodeHandle(self, id)

    def _add_port(self, name: str, kind: Literal["*O", "*I", "*E", "*S"], tp: Any,
                  init: bool = False) -> PortRef:
        if not isinstance(name, str) or not _ID.match(name):
            raise _err(f"graph port name {name!r} must be an identifier", None, str(name),
                       "bad-id")
        if not self.at_least("hfg"):
            raise _err(f"graph port {'*' + name!r} needs level 'hfg' or 'afg'; graph "
                       f"{self.name!r} is level {self.level!r}", None, "*" + name,
                       "level-graph-port")
        if init and not self.at_least("afg"):
            raise _err(f"init port {'*' + name!r} emits activity, which needs level 'afg'; "
                       f"graph {self.name!r} is level {self.level!r}", None, "*" + name,
                       "level-activity")
        if name in self._ports:
            raise _err(f"graph {self.name!r} already has a graph port {'*' + name!r}", None,
                       "*" + name, "duplicate-id")
        self._ports[name] = GraphPort(name, kind, tp, init)
        return self.port("*" + name)

    def add_input(self, name: str, type: Any = Any) -> PortRef:
        """A data input of the graph (``*O``: a source inside, an input outside)."""
        return self._add_port(name, "*O", type)

    def add_output(self, name: str, type: Any = Any) -> PortRef:
        """A data output of the graph (``*I``: a sink inside, an output outside)."""
        return self._add_port(name, "*I", type)

    def add_slot(self, name: str, type: Any = Any) -> PortRef:
        """An event input of the graph (``*E``: an event inside, a slot outside)."""
        return self._add_port(name, "*E", type)

    def add_event(self, name: str, type: Any = Any) -> PortRef:
        """An event output of the graph (``*S``: a slot inside, an event outside)."""
        return self._add_port(name, "*S", type)

    def add_init(self, name: str = "init") -> PortRef:
        """An ``init`` event port (AFG): fires exactly once, emitting +1 (section 6.5)."""
        return self._add_port(name, "*E", Any, init=True)

    def _ref(self, ref: object, role: str) -> PortRef:
        if isinstance(ref, str):
            owner, _, port = ref.partition(".")
            return self.port(owner, port or None)
        if not isinstance(ref, PortRef):
            raise _err(f"connect: the {role} {ref!r} is not a port; pass node.port of a node "
                       f"handle or a 'node.port' string", None, None, "port-ref")
        if ref.graph is not self:
            raise _err(f"connect: port {ref.label!r} belongs to graph {ref.graph.name!r}, not "
                       f"{self.name!r}", ref.owner, ref.port, "foreign-port")
        return ref

    def connect(self, src: PortRef | str, dst: PortRef | str, *,
                active: bool = False, pipelined: bool | None = None) -> Connection:
        """Connect an output or event ``src`` to an input or slot ``dst``.

        ``active`` connections carry activity (AFG).  A ``pipelined`` connection into an
        input notifies its source as soon as the target has taken the message, not after
        everything down-stream of the target has finished (SEMANTICS.md section 11); it
        defaults to the graph's ``pipelined``.  A connection into a slot is never
        pipelined: a slot notifies once its handler is done, and notifying before would let
        messages queue on the node's lock.  A refused connection leaves the graph unchanged.
        """
        s, d = self._ref(src, "source"), self._ref(dst, "target")
        label = f"{s.label} -> {d.label}"
        if s.kind not in ("output", "event"):
            raise _err(f"connection {label}: the source {s.label!r} is an {s.kind}; "
                       f"connections go from an output or event to an input or slot",
                       s.owner, s.port, "direction")
        if d.kind not in ("input", "slot"):
            raise _err(f"connection {label}: the target {d.label!r} is an {d.kind}; "
                       f"connections go from an output or event to an input or slot",
                       d.owner, d.port, "direction")
        if pipelined is not None and not isinstance(pipelined, bool):
            raise _err(f"connection {label}: pipelined={pipelined!r} must be True, False or "
                       f"None (the graph's default)", d.owner, d.port, "pipelined")
        if pipelined and d.kind != "input":
            raise _err(f"connection {label} goes into the slot {d.label!r} and cannot be "
                       f"pipelined: a slot notifies once its handler is done, so a pipelined "
                       f"slot would let events queue on the node's lock; only connections "
                       f"into inputs are pipelined (drop pipelined=True)", d.owner, d.port,
                       "pipelined-slot")
        piped = (self.pipelined if pipelined is None else pipelined) and d.kind == "input"
        conn = Connection(s, d, bool(active), piped)
        if conn.is_hybrid and not self.at_least("hfg"):
            raise _err(f"connection {label} joins an {s.kind} to a {d.kind}, a hybrid "
                       f"connection that needs level 'hfg' or 'afg'; graph {self.name!r} is "
                       f"level {self.level!r} (allowed: output -> input, event -> slot)",
                       d.owner, d.port, "level-kinds")
        if active and not self.at_least("afg"):
            raise _err(f"connection {label} is active, but activity needs level 'afg'; graph "
                       f"{self.name!r} is level {self.level!r}", d.owner, d.port,
                       "level-activity")
        if not is_compatible(s.type, d.type):
            raise _err(f"connection {label}: {s.label!r} sends {type_name(s.type)}, "
                       f"{d.label!r} expects {type_name(d.type)}", d.owner, d.port,
                       "type-mismatch")
        if any(c.dst == d for c in self.outgoing(s)):
            raise _err(f"connection {label} exists already", d.owner, d.port,
                       "duplicate-connection")
        if d.kind == "input":
            taken = self.incoming(d)
            if taken:
                raise _err(f"input {d.label!r} already has a connection ({taken[0].id}); an "
                           f"input takes one connection, a slot takes many", d.owner, d.port,
                           "input-fan-in")
        cycle = _closes_cycle(self, conn)
        if cycle is not None:
            raise _err(f"connection {label} closes a synchronous cycle "
                       f"{' -> '.join(cycle)}; a cycle must pass through at least one slot",
                       d.owner, d.port, "sync-cycle")
        self._connections.append(conn)
        self._into.setdefault(d, []).append(conn)
        self._out.setdefault(s, []).append(conn)
        if d.kind == "input":
            self._sync.setdefault(s.label, set()).add(d.label)
        return conn

    def fsm(self, name: str, states: Iterable[str], initial: str,
            final: Iterable[str] = ()) -> FSM:
        """A finite-state machine beside the graph (SDF+, HFG; section 9); returns it to add
        transitions and entry events to."""
        self._check_new_id(name, "FSM")
        if self.at_least("afg"):
            raise _err(f"FSM {name!r}: an AFG expresses state by activity, not by an FSM "
                       f"(translate it with an init port and state nodes)", name, None,
                       "level-fsm")
        machine = FSM(self, name, tuple(states), initial, tuple(final))
        self._fsms[name] = machine
        return machine

    def validate(self) -> None:
        """Check the rules that need the whole graph, sub-graphs included.

        Most rules are checked as the graph is built; this re-checks sub-graphs that were
        changed after being added (a sub-graph is used by reference), and checks what only
        a finished graph can show: every non-optional input (and every graph output port)
        has a connection.  :func:`~petriflow.compile.compile_graph`, the runtime and
        :func:`~petriflow.graph.render` call it.
        """
        for inst in self._nodes.values():
            if isinstance(inst.type, Graph):
                fresh = _graph_spec(inst.type, inst.iterate)
                if fresh != inst.spec:
                    raise _err(f"node {inst.id!r}: sub-graph {inst.type.name!r} changed its "
                               f"ports after it was added", inst.id, None, "subgraph-changed")
                inst.type.validate()
        cycle = find_sync_cycle(self)
        if cycle is not None:
            raise _err(f"graph {self.name!r} has a synchronous cycle {' -> '.join(cycle)}; a "
                       f"cycle must pass through at least one slot", cycle[0].split(".")[0],
                       None, "sync-cycle")
        self._check_inputs_connected()
        self._warn_contract_deadlocks()

    def _warn_contract_deadlocks(self) -> None:
        # Valid, but each run of the event's node that does not trigger the event leaves
        # the joining node waiting on one input while the other holds a token.
        for c, other in _maybe_event_joins(self):
            k, d = c.src.owner, c.dst.owner
            warnings.warn(GraphWarning(
                f"graph {self.name!r}: connection {c.id} can deadlock by its contracts "
                f"alone: event {c.src.label} is maybe (not always=True) and feeds the "
                f"synchronous input {c.dst.label}, whose node {d!r} also takes {other.id}; "
                f"a run of {k!r} that does not trigger {c.src.port!r} leaves {d!r} waiting "
                f"on {c.dst.port!r} for ever.  Declare the event always=True or connect it "
                f"to a slot; the deadlock check decides whether the graph deadlocks",
                connection=c.id, node=d, port=c.dst.port), stacklevel=3)

    def _check_inputs_connected(self) -> None:
        # Unconnected, a required input vanishes from the net: the node would run as a free
        # source and its code would get nothing (SEMANTICS.md section 5).
        for inst in self._nodes.values():
            for decl in inst.spec.inputs:
                if decl.optional or self._into.get(self.port(inst.id, decl.name)):
                    continue
                how = ("(a sub-graph's inputs are never optional)" if inst.is_subgraph else
                       "or declare it optional (Input(..., optional=True), or give the "
                       "function node's argument a default)")
                raise _err(f"graph {self.name!r}: input {inst.id}.{decl.name} is not optional "
                           f"and has no connection, so node {inst.id!r} would run as a free "
                           f"source and get nothing on it; connect an output or event to it "
                           f"({self.name}.connect(<node>.<output>, {inst.id}.{decl.name})) "
                           f"{how}", inst.id, decl.name, "unconnected-input")
        for gp in self._ports.values():
            if gp.kind == "*I" and not self._into.get(self.port("*" + gp.name)):
                raise _err(f"graph {self.name!r}: its output port *{gp.name} has no "
                           f"connection inside, so it would hand out nothing; connect an "
                           f"output to it ({self.name}.connect(<node>.<output>, "
                           f"'*{gp.name}')) or remove the port", None, "*" + gp.name,
                           "unconnected-input")


def _maybe_event_joins(graph: Graph) -> Iterable[tuple[Connection, Connection]]:
    """Each maybe event into an input, with one other input connection of the same target
    from the event's node (SEMANTICS.md section 5, the contract-only deadlock)."""
    for c in graph.connections:
        if (c.src.kind != "event" or c.dst.kind != "input" or c.src.is_graph_port
                or c.dst.is_graph_port):
            continue
        decl = graph.nodes[c.src.owner].spec.port(c.src.port)
        if getattr(decl, "always", False):
            continue
        others = (o for p in graph.nodes[c.dst.owner].spec.inputs if p.name != c.dst.port
                  for o in graph.incoming(graph.port(c.dst.owner, p.name))
                  if o.src.owner == c.src.owner)
        other = next(others, None)
        if other is not None:
            yield c, other


def _node_edges(inst: NodeInstance) -> list[tuple[str, str]]:
    """The synchronous edges through one node: from each input to what processing emits."""
    if isinstance(inst.type, Graph):
        inner = _sync_edges(inst.type, inst.type.connections)
        return [(f"{inst.id}.{p.name}", f"{inst.id}.{q.name}") for p in inst.spec.inputs
                for q in inst.spec.outputs if _reaches(inner, "*" + p.name, "*" + q.name)]
    outs = [f"{inst.id}.{p.name}" for p in inst.spec.outputs]
    outs += [f"{inst.id}.{e.name}" for e in inst.spec.events
             if "process" in inst.spec.triggers(e)]
    return [(f"{inst.id}.{p.name}", b) for p in inst.spec.inputs for b in outs]


def _sync_edges(graph: Graph, connections: Iterable[Connection]) -> dict[str, set[str]]:
    """Port-level edges along which a token must pass before the next one is accepted."""
    edges: dict[str, set[str]] = {}
    for c in connections:
        if c.dst.kind == "input":
            edges.setdefault(c.src.label, set()).add(c.dst.label)
    for inst in graph.nodes.values():
        for a, b in _node_edges(inst):
            edges.setdefault(a, set()).add(b)
    return edges


def _closes_cycle(graph: Graph, conn: Connection) -> list[str] | None:
    """The cycle ``conn`` would close (as :func:`find_sync_cycle` spells it), or ``None``.

    Only a connection into an input adds a synchronous edge, and it closes a cycle exactly
    when its source is reachable from its target.
    """
    if conn.dst.kind != "input":
        return None
    edges = graph._sync
    start, goal = conn.dst.label, conn.src.label
    parent: dict[str, str] = {start: start}
    todo = [start]
    while todo and goal not in parent:
        v = todo.pop()
        for w in sorted(edges.get(v, ())):
            if w not in parent:
                parent[w] = v
                todo.append(w)
    if goal not in parent:
        return None
    back = [goal]
    while back[-1] != start:
        back.append(parent[back[-1]])
    return [goal, *reversed(back)]


def _reaches(edges: Mapping[str, set[str]], start: str, goal: str) -> bool:
    seen, todo = {start}, [start]
    while todo:
        for nxt in edges.get(todo.pop(), ()):
            if nxt == goal:
                return True
            if nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return False


def find_sync_cycle(graph: Graph, extra: Connection | None = None) -> list[str] | None:
    """A cycle of synchronous connections (port labels, first repeated last), or ``None``.

    ``extra`` is a connection to consider as if it were made.
    """
    conns = list(graph.connections) + ([extra] if extra is not None else [])
    edges = {v: sorted(ws) for v, ws in _sync_edges(graph, conns).items()}
    done: set[str] = set()
    for root in sorted(edges):
        if root in done:
            continue
        # iterative depth-first search: long pipelines must not hit the recursion limit
        path, on_path = [root], {root}
        todo = [iter(edges.get(root, ()))]
        while todo:
            w = next(todo[-1], None)
            if w is None:
                finished = path.pop()
                on_path.discard(finished)
                done.add(finished)
                todo.pop()
                continue
            if w in on_path:
                return [*path[path.index(w):], w]
            if w not in done:
                path.append(w)
                on_path.add(w)
                todo.append(iter(edges.get(w, ())))
    return None
