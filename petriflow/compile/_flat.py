"""The flat view of a graph the compiler works on: sub-graphs inlined, ids made global.

A node ``k`` of a sub-graph node ``vG`` becomes ``vG:k``; the sub-graph node itself stays as
a *relay* that owns the outer ports (``side="outer"``) and the inner graph ports
(``side="inner"``).  Graph ports of the top-level graph become *environment* nodes ``*x``;
FSMs are nodes of their own kind.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, Literal

from petriflow.graph import FSM, Graph, GraphPort, Input, NodeSpec, Output, PortRef, Slot

__all__ = ["End", "FlatConn", "FlatGraph", "FlatNode", "Side", "flatten", "fsm_port"]

Side = Literal["node", "outer", "inner", "env", "fsm"]


@dataclass(frozen=True, slots=True)
class End:
    """One end of a flat connection: ``(owner, port, side)``."""

    owner: str
    port: str
    side: Side


@dataclass(frozen=True, slots=True)
class FlatConn:
    """A connection of the flat graph; ``src_kind`` is ``output``/``event``, ``dst_kind``
    ``input``/``slot``; a ``pipelined`` one is notified when its target takes the message
    (SEMANTICS.md section 11)."""

    id: str
    src: End
    dst: End
    src_kind: str
    dst_kind: str
    active: bool
    pipelined: bool = False


@dataclass(frozen=True, slots=True)
class FlatNode:
    """A node of the flat graph: ``kind`` is ``node``, ``relay``, ``env`` or ``fsm``."""

    id: str
    kind: Literal["node", "relay", "env", "fsm"]
    spec: NodeSpec
    active: bool = False
    iterate: bool = False
    env: GraphPort | None = None
    fsm: FSM | None = None


@dataclass(slots=True)
class FlatGraph:
    """Nodes and connections after inlining, in a stable order."""

    nodes: dict[str, FlatNode] = field(default_factory=dict)
    conns: list[FlatConn] = field(default_factory=list)
    _index: tuple[int, dict[End, list[FlatConn]], dict[End, list[FlatConn]]] | None = None

    def _ends(self) -> tuple[dict[End, list[FlatConn]], dict[End, list[FlatConn]]]:
        # Rebuilt when connections were added since, so lookups stay linear overall.
        if self._index is None or self._index[0] != len(self.conns):
            into: dict[End, list[FlatConn]] = {}
            out: dict[End, list[FlatConn]] = {}
            for c in self.conns:
                into.setdefault(c.dst, []).append(c)
                out.setdefault(c.src, []).append(c)
            self._index = (len(self.conns), into, out)
        return self._index[1], self._index[2]

    def into(self, owner: str, port: str, side: Side = "node") -> list[FlatConn]:
        """The connections into ``owner.port`` on ``side``."""
        return list(self._ends()[0].get(End(owner, port, side), ()))

    def out_of(self, owner: str, port: str, side: Side = "node") -> list[FlatConn]:
        """The connections out of ``owner.port`` on ``side``."""
        return list(self._ends()[1].get(End(owner, port, side), ()))

    def plain_nodes(self) -> Iterator[FlatNode]:
        """The nodes of kind ``node``."""
        return (n for n in self.nodes.values() if n.kind == "node")


def _env_spec(port: GraphPort) -> NodeSpec:
    tp: Any = port.type
    if port.kind == "*O":
        return NodeSpec("*O", outputs=(Output(tp, name=port.name),))
    if port.kind == "*I":
        return NodeSpec("*I", inputs=(Input(tp, name=port.name),))
    if port.kind == "*S":
        return NodeSpec("*S", slots=(Slot(tp, name=port.name),), has_process=False)
    return NodeSpec("*E", has_process=False)


def fsm_port(ref: PortRef) -> str:
    """The FSM-side port name for a graph port the FSM listens to or emits into."""
    return ref.label.replace("*", "").replace(".", "_")


def flatten(graph: Graph) -> FlatGraph:
    """Inline every sub-graph of ``graph``."""
    flat = FlatGraph()
    for port in graph.ports.values():
        flat.nodes["*" + port.name] = FlatNode("*" + port.name, "env", _env_spec(port), env=port)
    _inline(graph, "", None, flat)
    return flat


def _inline(graph: Graph, prefix: str, relay: str | None, flat: FlatGraph) -> None:
    for inst in graph.nodes.values():
        nid = prefix + inst.id
        if isinstance(inst.type, Graph):
            flat.nodes[nid] = FlatNode(nid, "relay", inst.spec, iterate=inst.iterate)
            _inline(inst.type, nid + ":", nid, flat)
        else:
            flat.nodes[nid] = FlatNode(nid, "node", inst.spec, active=inst.active)

    if relay is not None:
        # an init port fires once wherever its graph sits, so inside it stays the environment
        for gp in graph.ports.values():
            if gp.init:
                pid = f"{prefix}*{gp.name}"
                flat.nodes[pid] = FlatNode(pid, "env", _env_spec(gp), env=gp)

    def end(ref: PortRef) -> End:
        if ref.is_graph_port:
            if relay is None or graph.ports[ref.port].init:
                return End(prefix + ref.owner, ref.port, "env")
            return End(relay, ref.port, "inner")
        inst = graph.nodes[ref.owner]
        side: Side = "outer" if isinstance(inst.type, Graph) else "node"
        return End(prefix + ref.owner, ref.port, side)

    for c in graph.connections:
        flat.conns.append(FlatConn(prefix + c.src.label + "->" + prefix + c.dst.label,
                                   end(c.src), end(c.dst), c.src.kind, c.dst.kind, c.active,
                                   c.pipelined))
    for machine in graph.fsms.values():
        fid = prefix + machine.name
        flat.nodes[fid] = FlatNode(fid, "fsm", NodeSpec(machine.name, has_process=False),
                                   fsm=machine)
        for ref in machine.triggers():
            port = fsm_port(ref)
            flat.conns.append(FlatConn(f"{prefix}{ref.label}->{fid}.{port}", end(ref),
                                       End(fid, port, "fsm"), "event", "slot", False))
        for ref in machine.emits():
            port = fsm_port(ref)
            flat.conns.append(FlatConn(f"{fid}.{port}->{prefix}{ref.label}",
                                       End(fid, port, "fsm"), end(ref), "event", "slot", False))
