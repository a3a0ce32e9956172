"""What the runtime reads off a compiled net, once, before it plays the token game.

Everything comes from the names, roles and elements the compiler attaches (SEMANTICS.md
section 1) and from the graph's public model: which transition belongs to which node and
handler, which data places a firing moves a message between, which ``to`` variant matches
which choice of messages, which ``fire[h]`` variants an event has.  The hot path then only
indexes tuples.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, Literal

from petriflow.graph import Graph, GraphPort, Node, NodeSpec
from petriflow.nets import Net

__all__ = ["Plan", "PlanNode", "make_plan", "parse_end", "split_connection"]

BOTTOM = "⊥"
_DATA = ("in", "buf", "out")

#: transition kinds: fired freely / calls process / calls a slot / fired when armed
FREE, TI, SLOT, CTRL = 0, 1, 2, 3


def parse_end(label: str) -> tuple[str, str]:
    """``(owner, port)`` of one side of a connection id.

    ``k.p`` is port ``p`` of node ``k``; ``*p`` a top-level graph port (owner ``*p``);
    ``v:*p`` the inner side of graph port ``p`` of the sub-graph node ``v``.
    """
    if "*" in label:
        prefix, _, port = label.partition("*")
        return (prefix[:-1] if prefix else "*" + port), port
    owner, _, port = label.rpartition(".")
    return owner, port


def split_connection(conn: str) -> tuple[tuple[str, str], tuple[str, str]]:
    """The two ends of connection id ``src->dst``."""
    src, _, dst = conn.partition("->")
    return parse_end(src), parse_end(dst)


@dataclass(slots=True)
class PlanNode:
    """One node of the flattened graph as the runtime drives it."""

    id: str
    kind: Literal["node", "env", "relay", "fsm"]
    spec: NodeSpec | None = None
    type: type[Node] | None = None
    params: dict[str, Any] = field(default_factory=dict)
    port: GraphPort | None = None
    #: ``k/active`` and ``k/inactive`` place indices, when the node has activity
    activity: tuple[int, int] | None = None
    #: ti variant -> ((input port, place, is ⊥), ...)
    ti_inputs: dict[int, tuple[tuple[str, int, bool], ...]] = field(default_factory=dict)
    #: connected output ports, in the order of the choice tuples below
    out_ports: tuple[str, ...] = ()
    #: (activity place or -1, choice of "B"/"⊥" per out port) -> to variant
    to_variants: dict[tuple[int, tuple[str, ...]], int] = field(default_factory=dict)
    #: to variant -> ((data place, output port), ...) of the messages it produces
    to_places: dict[int, tuple[tuple[int, str], ...]] = field(default_factory=dict)
    #: (event, handler key) -> ((activity place or -1, fire variant), ...)
    events: dict[tuple[str, str], list[tuple[int, int]]] = field(default_factory=dict)
    #: event fire variant -> message places it produces
    event_places: dict[int, tuple[int, ...]] = field(default_factory=dict)
    #: slot fire variant -> (slot, handler key, message place)
    slot_fires: dict[int, tuple[str, str, int]] = field(default_factory=dict)
    #: handler key "s[c]" -> done transition
    slot_done: dict[str, int] = field(default_factory=dict)
    #: transitions that start a handler (ti into busy[B], slot fire of a message)
    starts: list[int] = field(default_factory=list)


@dataclass(slots=True)
class Plan:
    """The static tables of one net (see the module docstring)."""

    net: Net
    nodes: dict[str, PlanNode]
    kinds: list[int]
    #: per transition: ((source place or the none-slot, target place), ...)
    moves: list[tuple[tuple[int, int], ...]]
    #: connection id -> its i transitions and their colours
    conn_inputs: dict[str, list[tuple[int, str]]]
    connections: tuple[str, ...]


def _walk(graph: Graph, prefix: str) -> Iterator[PlanNode]:
    for inst in graph.nodes.values():
        nid = prefix + inst.id
        if isinstance(inst.type, Graph):
            yield PlanNode(nid, "relay", inst.spec)
            yield from _walk(inst.type, nid + ":")
        else:
            yield PlanNode(nid, "node", inst.spec, inst.type, dict(inst.params))
    for machine in graph.fsms.values():
        yield PlanNode(prefix + machine.name, "fsm")


def _colour(net: Net, place: int) -> str:
    return net.places[place].colour or "B"


def make_plan(graph: Graph, net: Net) -> Plan:
    """The tables of ``net``, compiled from ``graph`` at the colour level."""
    nodes = {"*" + p.name: PlanNode("*" + p.name, "env", port=p) for p in graph.ports.values()}
    nodes.update((n.id, n) for n in _walk(graph, ""))
    places = net.places
    for i, p in enumerate(places):
        if p.role in ("active", "inactive") and p.element in nodes:
            holder = nodes[p.element]
            act = holder.activity or (-1, -1)
            holder.activity = (i, act[1]) if p.role == "active" else (act[0], i)
    connections = tuple(sorted({p.element for p in places
                                if p.role == "enabled" and p.element and "->" in p.element}))
    none_slot = len(places)
    kinds: list[int] = []
    moves: list[tuple[tuple[int, int], ...]] = []
    conn_inputs: dict[str, list[tuple[int, str]]] = {}

    def data(indices: Any) -> list[tuple[int, str, str]]:
        return [(p, places[p].element or "", places[p].role or "") for p, _ in indices
                if places[p].role in _DATA and "->" in (places[p].element or "")]

    for t, tr in enumerate(net.transitions):
        element, role = tr.element or "", tr.role or ""
        pre, post = data(net.pre[t]), data(net.post[t])
        kind, who = FREE, None
        if "->" in element:
            if role == "i":
                conn_inputs.setdefault(element, []).append((t, _colour(net, post[0][0])))
        elif element in nodes:
            who = element
        else:
            base = element.rpartition(".")[0]
            who = base if base in nodes else None
        pn = nodes.get(who) if who is not None else None
        handled = False
        if pn is not None and pn.kind in ("node", "env"):
            handled, kind = _node_transition(net, pn, t, element, role, pre, post)
        if handled:
            moves.append(())
        else:
            moves.append(_free_moves(pre, post, none_slot))
        kinds.append(kind)
    return Plan(net, nodes, kinds, moves, conn_inputs, connections)


def _node_transition(net: Net, pn: PlanNode, t: int, element: str, role: str,
                     pre: list[tuple[int, str, str]], post: list[tuple[int, str, str]],
                     ) -> tuple[bool, int]:
    """Record transition ``t`` of node ``pn``; ``(handled, kind)``."""
    places = net.places
    act = -1
    if pn.activity is not None:
        act = next((p for p, _ in net.pre[t] if p in pn.activity), -1)
    if element == pn.id:
        if role == "ti":
            busy = [p for p, _ in net.post[t] if places[p].role == "busy"]
            if pn.kind == "env" and pn.port is not None and pn.port.kind == "*E":
                return False, FREE
            if not busy or places[busy[0]].colour == BOTTOM:
                return False, FREE
            pn.ti_inputs[t] = tuple((split_connection(e)[1][1], p, places[p].colour == BOTTOM)
                                    for p, e, r in pre if r == "out")
            pn.starts.append(t)
            controlled = pn.kind == "env" and not pn.ti_inputs[t]
            return True, CTRL if controlled else TI
        if role == "to":
            busy = [p for p, _ in net.pre[t] if places[p].role == "busy"]
            if not busy or places[busy[0]].colour == BOTTOM:
                return False, FREE
            produced = [(p, split_connection(e)[0][1], places[p].colour == BOTTOM)
                        for p, e, r in post if r == "in"]
            ports = tuple(sorted({port for _, port, _ in produced}))
            if pn.out_ports and pn.out_ports != ports:
                raise AssertionError(f"node {pn.id!r}: to variants disagree on the ports "
                                     f"{pn.out_ports} and {ports}")
            pn.out_ports = ports
            choice = tuple(BOTTOM if any(b for _, q, b in produced if q == port) else "B"
                           for port in ports)
            pn.to_variants[(act, choice)] = t
            pn.to_places[t] = tuple((p, port) for p, port, b in produced if not b)
            return True, CTRL
        if role == "fire" and pn.kind == "env":
            # a top-level event port: init fires by itself, the others when sent
            pn.event_places[t] = tuple(p for p, _, r in post if r == "in")
            return True, FREE if pn.port is not None and pn.port.init else CTRL
        return False, FREE
    port = element.rpartition(".")[2]
    logical = net.transitions[t].logical or net.transitions[t].name
    decl = pn.spec.port(port) if pn.spec is not None else None
    if role == "fire" and decl is not None and decl.kind == "event":
        h = logical[logical.index("/fire[") + 6:-1]
        pn.events.setdefault((port, h), []).append((act, t))
        pn.event_places[t] = tuple(p for p, _, r in post if r == "in")
        return True, CTRL
    if role == "fire":
        conn = logical[logical.index("/fire[") + 6:-1]
        msg = next(p for p, _, r in pre if r == "out")
        if places[msg].colour == BOTTOM:
            return False, FREE
        pn.slot_fires[t] = (port, f"{port}[{conn}]", msg)
        pn.starts.append(t)
        return True, SLOT
    if role == "done":
        name = net.transitions[t].name
        conn = name[name.index("/done[") + 6:-1]
        pn.slot_done[f"{port}[{conn}]"] = t
        return True, CTRL
    return False, FREE


def _free_moves(pre: list[tuple[int, str, str]], post: list[tuple[int, str, str]],
                none_slot: int) -> tuple[tuple[int, int], ...]:
    """Where each message a free transition produces comes from.

    Along a connection (``i``, ``o``) the message moves on; through a relay it moves from
    the consumed place whose connection ends at the same relay port; anything else (``⊥``,
    an FSM's events, a pruned firing) carries no message.
    """
    moves = []
    for q, conn, role in post:
        src = none_slot
        if role in ("buf", "out"):
            want = "in" if role == "buf" else "buf"
            src = next((p for p, c, r in pre if c == conn and r == want), none_slot)
        else:
            start = split_connection(conn)[0]
            src = next((p for p, c, r in pre if r == "out" and split_connection(c)[1] == start),
                       none_slot)
        moves.append((src, q))
    return tuple(moves)
