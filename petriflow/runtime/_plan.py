"""What the runtime reads off a compiled net, once, before it plays the token game.

Everything comes from the graph terms :func:`petriflow.compile.describe` gives each
transition (SEMANTICS.md section 1) and from the graph's public model: which transition
belongs to which node and handler, which data places a firing moves a message between,
which ``to`` variant matches which choice of messages, which ``fire[h]`` variants an event
has.  The hot path then only
indexes tuples.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

from petriflow.compile import Term, connection_ends, describe
from petriflow.graph import Graph, GraphPort, Node, NodeSpec
from petriflow.nets import Net

__all__ = ["Fused", "Plan", "PlanNode", "follower", "fused_steps", "make_plan", "parse_end",
           "split_connection"]

BOTTOM = "⊥"
_DATA = ("in", "buf", "out")

#: transition kinds: fired freely / calls process / calls a slot / fired when armed
FREE, TI, SLOT, CTRL = 0, 1, 2, 3


def parse_end(label: str) -> tuple[str, str]:
    """``(owner, port)`` of one side of a connection id (see
    :func:`petriflow.compile.connection_ends`)."""
    return connection_ends(f"{label}->{label}")[0]


def split_connection(conn: str) -> tuple[tuple[str, str], tuple[str, str]]:
    """The two ends of connection id ``src->dst``."""
    return connection_ends(conn)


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
    #: (activity place or -1, choice of "B"/"⊥" per out port) -> to variants (several
    #: when the run's busy place has variants: a node forwarding activity)
    to_variants: dict[tuple[int, tuple[str, ...]], list[int]] = field(default_factory=dict)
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
    #: (exclusive group, handler key) -> its "none" transition (no member triggered)
    group_none: dict[tuple[str, str], int] = field(default_factory=dict)
    #: transitions that start a handler (ti into busy[B], slot fire of a message)
    starts: list[int] = field(default_factory=list)
    #: an iterating sub-graph node (a relay running its inner graph once per element)
    iterate: bool = False
    #: iterating relay: ti variant -> ((input port, place, is ⊥), ...) of the outer lists
    iter_ti: dict[int, tuple[tuple[str, int, bool], ...]] = field(default_factory=dict)
    #: iterating relay: next -> ((inner place, input port), ...) it puts an element on
    iter_next: dict[int, tuple[tuple[int, str], ...]] = field(default_factory=dict)
    #: iterating relay: gather variant -> ((inner place, output port, is ⊥), ...)
    iter_gather: dict[int, tuple[tuple[int, str, bool], ...]] = field(default_factory=dict)
    #: iterating relay: to -> ((outer place, output port), ...) it puts a gathered list on
    iter_to: dict[int, tuple[tuple[int, str], ...]] = field(default_factory=dict)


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
            yield PlanNode(nid, "relay", inst.spec, iterate=inst.iterate)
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

    for t in range(len(net.transitions)):
        term = describe(net, t)
        pre, post = data(net.pre[t]), data(net.post[t])
        kind = FREE
        if term.kind == "connection" and term.role == "i" and term.connection is not None:
            conn_inputs.setdefault(term.connection, []).append((t, _colour(net, post[0][0])))
        pn = nodes.get(term.node) if term.node is not None else None
        handled = False
        if pn is not None and pn.kind in ("node", "env"):
            handled, kind = _node_transition(net, pn, t, term, pre, post)
        elif pn is not None and pn.iterate and term.kind == "node":
            handled, kind = _iteration_transition(net, pn, t, term.role, pre, post)
        if handled:
            moves.append(())
        else:
            moves.append(_free_moves(pre, post, none_slot))
        kinds.append(kind)
    return Plan(net, nodes, kinds, moves, conn_inputs, connections)


def _node_transition(net: Net, pn: PlanNode, t: int, term: Term,
                     pre: list[tuple[int, str, str]], post: list[tuple[int, str, str]],
                     ) -> tuple[bool, int]:
    """Record transition ``t`` of node ``pn``; ``(handled, kind)``."""
    places, role = net.places, term.role
    act = -1
    if pn.activity is not None:
        act = next((p for p, _ in net.pre[t] if p in pn.activity), -1)
    if term.kind == "node":
        if role == "ti":
            busy = [p for p, _ in net.post[t] if places[p].role == "busy"]
            if pn.kind == "env" and pn.port is not None and pn.port.kind == "*E":
                return False, FREE
            if not busy or places[busy[0]].colour == BOTTOM:
                return False, FREE
            pn.ti_inputs[t] = tuple((connection_ends(e)[1][1], p, places[p].colour == BOTTOM)
                                    for p, e, r in pre if r == "out")
            pn.starts.append(t)
            controlled = pn.kind == "env" and not pn.ti_inputs[t]
            return True, CTRL if controlled else TI
        if role == "to":
            busy = [p for p, _ in net.pre[t] if places[p].role == "busy"]
            if not busy or places[busy[0]].colour == BOTTOM:
                return False, FREE
            produced = [(p, connection_ends(e)[0][1], places[p].colour == BOTTOM)
                        for p, e, r in post if r == "in"]
            ports = tuple(sorted({port for _, port, _ in produced}))
            if pn.out_ports and pn.out_ports != ports:
                raise AssertionError(f"node {pn.id!r}: to variants disagree on the ports "
                                     f"{pn.out_ports} and {ports}")
            pn.out_ports = ports
            choice = tuple(BOTTOM if any(b for _, q, b in produced if q == port) else "B"
                           for port in ports)
            pn.to_variants.setdefault((act, choice), []).append(t)
            pn.to_places[t] = tuple((p, port) for p, port, b in produced if not b)
            return True, CTRL
        if role == "fire" and pn.kind == "env":
            # a top-level event port: init fires by itself, the others when sent
            pn.event_places[t] = tuple(p for p, _, r in post if r == "in")
            return True, FREE if pn.port is not None and pn.port.init else CTRL
        return False, FREE
    port, h = term.port or "", term.handler or ""
    if term.kind == "group":
        pn.group_none[(port, h)] = t
        return True, CTRL
    decl = pn.spec.port(port) if pn.spec is not None else None
    if role == "fire" and decl is not None and decl.kind == "event":
        pn.events.setdefault((port, h), []).append((act, t))
        pn.event_places[t] = tuple(p for p, _, r in post if r == "in")
        return True, CTRL
    if role == "fire":
        msg = next(p for p, _, r in pre if r == "out")
        if places[msg].colour == BOTTOM:
            return False, FREE
        pn.slot_fires[t] = (port, h, msg)
        pn.starts.append(t)
        return True, SLOT
    if role == "done":
        pn.slot_done[h] = t
        return True, CTRL
    return False, FREE


def _iteration_transition(net: Net, pn: PlanNode, t: int, role: str,
                          pre: list[tuple[int, str, str]], post: list[tuple[int, str, str]],
                          ) -> tuple[bool, int]:
    """Record transition ``t`` of the iterating relay ``pn``; ``(handled, kind)``.

    ``next`` and ``to`` wait for the runtime (kind ``CTRL``): it arms ``next`` while the
    lists have elements left and ``to`` once they are used up."""
    bottom = [net.places[p].colour == BOTTOM for p, _, _ in pre]
    if role == "ti":
        pn.iter_ti[t] = tuple((connection_ends(e)[1][1], p, b)
                              for (p, e, r), b in zip(pre, bottom, strict=True) if r == "out")
        return True, FREE
    if role == "next":
        pn.iter_next[t] = tuple((p, connection_ends(e)[0][1]) for p, e, r in post if r == "in")
        return True, CTRL
    if role == "gather":
        pn.iter_gather[t] = tuple((p, connection_ends(e)[1][1], b)
                                  for (p, e, r), b in zip(pre, bottom, strict=True)
                                  if r == "out")
        return True, FREE
    if role == "to":
        pn.iter_to[t] = tuple((p, connection_ends(e)[0][1]) for p, e, r in post if r == "in")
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
            start = connection_ends(conn)[0]
            src = next((p for p, c, r in pre if r == "out" and connection_ends(c)[1] == start),
                       none_slot)
        moves.append((src, q))
    return tuple(moves)


@dataclass(frozen=True, slots=True)
class Fused:
    """One fused step: a transition and the bookkeeping that always follows it.

    ``seq`` is the firing sequence it stands for (the head first); ``post`` the places the
    whole sequence marks in the end, ``inner`` the places it marks and unmarks on the way
    (empty before the step in a 1-safe net), ``moves`` the message moves of its members
    in order, and ``clears`` the places those moves emptied (:func:`cleared`).  The head's
    ``pre`` is the step's.
    """

    seq: tuple[int, ...]
    post: tuple[int, ...]
    inner: tuple[int, ...]
    moves: tuple[tuple[int, int], ...]
    clears: tuple[int, ...]
    #: ``len(seq)``, read on every firing of the step
    size: int


def cleared(net: Net, seq: Sequence[int], moves: list[tuple[tuple[int, int], ...]],
            ) -> tuple[int, ...]:
    """The places whose message firing ``seq`` moved away and whose token it consumed
    without marking them again: the runtime lets go of those messages at once, so that a
    message is held once, where its token is, and not also where it was (a camera frame
    per connection, otherwise, until the next one overwrites it).

    >>> from petriflow.nets import Net
    >>> n = Net.from_arcs(pre={"t": ["a"], "u": ["b"]}, post={"t": ["b"], "u": ["c"]},
    ...                   initial={"a": 1})
    >>> a, b, c = (n.place_index[x] for x in "abc")
    >>> moves = [((a, b),), ((b, c),)]
    >>> cleared(n, [0], moves) == (a,), cleared(n, [0, 1], moves) == (a, b)
    (True, True)
    """
    last: dict[int, bool] = {}  # place -> whether the sequence left it marked
    for t in seq:
        last.update((p, False) for p, _ in net.pre[t])
        last.update((p, True) for p, _ in net.post[t])
    return tuple(sorted({s for t in seq for s, _ in moves[t] if last.get(s) is False}))


def follower(net: Net, free: list[bool], p: int) -> int:
    """The transition that must fire once place ``p`` is marked, or -1.

    It is the only transition that consumes or reads ``p``, ``p`` is its only input (weight
    1, nothing read), and no node code, clock or environment waits on it (``free``): once
    ``p`` is marked it is enabled, nothing else can take the token, and firing it at once
    is a choice no other firing can disable.

    >>> from petriflow.nets import Net
    >>> n = Net.from_arcs(pre={"t": ["a"], "u": ["b"]}, post={"t": ["b"]}, initial={"a": 1})
    >>> b = n.place_index["b"]
    >>> follower(n, [True, True], b), follower(n, [True, False], b)
    (1, -1)
    """
    consumers, readers = net.consumers[p], net.readers[p]
    if len(consumers) != 1 or readers:
        return -1
    t = consumers[0]
    if not free[t] or net.read[t] or len(net.pre[t]) != 1 or net.pre[t][0][1] != 1:
        return -1
    return t


def _follow(net: Net, free: list[bool], t: int, seq: list[int],
            inner: set[tuple[int, int]]) -> None:
    """Add the followers of ``t`` to ``seq``, depth first, and their arcs to ``inner``."""
    for p, _ in net.post[t]:
        f = follower(net, free, p)
        if f >= 0 and f not in seq:
            seq.append(f)
            inner.add((t, p))
            _follow(net, free, f, seq, inner)


def fused_steps(net: Net, free: list[bool], heads: list[bool],
                moves: list[tuple[tuple[int, int], ...]]) -> list[Fused | None]:
    """Per transition: its fused step, or ``None`` when no bookkeeping always follows it.

    A transition that may head a step (``heads``: no hook runs when it fires) takes along
    the :func:`follower` of each place it marks, then theirs, depth first in the order of
    the arcs; a transition is taken once (a cycle of followers ends where it closes).  The
    step's places are marked in the order the members would mark them one by one, so that
    the runtime's enabled list ends up the same either way.
    """
    steps: list[Fused | None] = []
    for u in range(len(net.transitions)):
        if not heads[u]:
            steps.append(None)
            continue
        seq: list[int] = [u]
        inner: set[tuple[int, int]] = set()
        _follow(net, free, u, seq, inner)
        if len(seq) == 1:
            steps.append(None)
            continue
        steps.append(Fused(tuple(seq),
                           tuple(p for t in seq for p, _ in net.post[t] if (t, p) not in inner),
                           tuple(p for _, p in sorted(inner)),
                           tuple(m for t in seq for m in moves[t]), cleared(net, seq, moves),
                           len(seq)))
    return steps
