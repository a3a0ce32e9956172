"""What the view shows, as functions over values: no server, no browser, no threads.

The server (:mod:`petriflow.view._server`) turns each answer into JSON for the page; every
function here is also tested on its own.  The names the page uses for graph elements are
the element names of the compiled net: a node's id, a connection's ``src.port->dst.port``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
from collections.abc import Mapping, Sequence
from typing import Any

from petriflow.errors import CheckError, GraphError
from petriflow.graph import Graph
from petriflow.graph._types import type_name
from petriflow.nets import Marking, Net, NetBuilder
from petriflow.nets._firing import fire

__all__ = [
    "describe_graph",
    "edge_of",
    "marking_view",
    "message_view",
    "missing_inputs",
    "param_widget",
    "parse_param",
    "rates",
    "read_check_json",
    "step_markings",
    "subnet",
]

#: The longest array a message view carries to the page (longer ones are thinned out).
SPARK_POINTS = 200


def edge_of(connection: str) -> str:
    """The arc of the simplified drawing that shows ``connection``: ``src->dst`` (the
    drawing joins the connections between two nodes into one arc, titled so).

    >>> edge_of("split.a->relay.x")
    'split->relay'
    >>> edge_of("*frame->show.image")
    '*frame->show'
    """
    src, dst = connection.split("->", 1)
    return f"{_owner(src)}->{_owner(dst)}"


def _owner(end: str) -> str:
    # "*port" is a graph port (its own node in the drawing); "k.port" belongs to node k
    return end if end.startswith("*") else end.rsplit(".", 1)[0]


def param_widget(tp: object) -> str:
    """The widget the page shows for a parameter of declared type ``tp``: ``bool``,
    ``int``, ``float``, ``str`` or ``json`` (a text field holding any JSON value; a value
    JSON cannot carry is ``shown`` only, see :func:`describe_graph`).

    >>> param_widget(bool), param_widget(float), param_widget(list[int])
    ('bool', 'float', 'json')
    """
    for kind in (bool, int, float, str):
        if tp is kind:
            return kind.__name__
    return "json"


def parse_param(raw: Any, widget: str) -> Any:
    """The Python value a widget's JSON value stands for: a ``float`` widget's whole
    number is a float, a ``json`` widget's text is parsed; anything else is passed on
    unchanged (the runtime's type check then refuses what does not conform).

    >>> parse_param(2, "float"), parse_param("[1, 2]", "json"), parse_param("x", "int")
    (2.0, [1, 2], 'x')
    >>> parse_param("[1,", "json")
    Traceback (most recent call last):
    ...
    petriflow.errors.GraphError: '[1,' is no JSON value: Expecting value (column 4); \
give a number, a string in quotes, true/false, null, a list [...] or an object {...}
    """
    if widget == "float" and isinstance(raw, int) and not isinstance(raw, bool):
        return float(raw)
    if widget == "json" and isinstance(raw, str):
        try:
            return json.loads(raw)
        except json.JSONDecodeError as error:
            raise GraphError(f"{raw!r} is no JSON value: {error.msg} (column {error.colno}); "
                             f"give a number, a string in quotes, true/false, null, a list "
                             f"[...] or an object {{...}}", rule="param-type") from None
    return raw


def _jsonable(value: Any) -> Any:
    """``value`` as JSON can carry it (a default, a parameter's current value)."""
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else str(value)
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    return repr(value)


def _plain(value: Any) -> bool:
    """Whether ``value`` is plain JSON (so a page's widget can give it back unchanged)."""
    if value is None or isinstance(value, bool | int | str):
        return True
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, list):
        return all(_plain(v) for v in value)
    if isinstance(value, dict):
        return all(isinstance(k, str) and _plain(v) for k, v in value.items())
    return False


def describe_graph(graph: Graph, values: Mapping[str, Mapping[str, Any]] | None = None
                   ) -> dict[str, Any]:
    """Everything the page shows of ``graph``: per node its type, ports (with their kind,
    type and contract), parameters (declared type, widget, value) and flags; per
    connection its ends, the arc that draws it and what kind of flow it is.

    ``values`` gives the parameters' current values (a running graph's); the graph's own
    values otherwise.

    >>> from petriflow.graph import node
    >>> @node
    ... def tick(*, gain: float = 0.5) -> int: ...
    >>> @node
    ... def sink(x: int) -> None: ...
    >>> g = Graph("demo")
    >>> _ = g.connect(g.add(tick, "a").out, g.add(sink, "b").x)
    >>> d = describe_graph(g)
    >>> d["nodes"]["a"]["params"]
    [{'name': 'gain', 'type': 'float', 'widget': 'float', 'default': 0.5, 'value': 0.5}]
    >>> d["connections"][0]["id"], d["connections"][0]["edge"]
    ('a.out->b.x', 'a->b')
    """
    nodes: dict[str, Any] = {}
    for nid, inst in graph.nodes.items():
        spec = inst.spec
        ports = []
        for port in spec.ports():
            contract = []
            for attr in ("emits", "optional", "always", "group", "triggered_by", "deactivates"):
                got = getattr(port, attr, None)
                if got not in (None, False) and not (attr == "emits" and got == "always"
                                                     and port.kind != "output"):
                    shown = ",".join(got) if isinstance(got, tuple) else got
                    contract.append(f"{attr}={shown}")
            ports.append({"name": port.name, "kind": port.kind, "type": type_name(port.type),
                          "contract": contract})
        current = (values or {}).get(nid, inst.params)
        params = []
        for p in spec.params:
            value = current.get(p.name, p.default)
            # a value JSON cannot carry (an array, a dataclass) is shown, not edited
            params.append({"name": p.name, "type": type_name(p.type),
                           "widget": param_widget(p.type) if _plain(value) else "shown",
                           "default": _jsonable(p.default), "value": _jsonable(value)})
        kind = inst.type.name if isinstance(inst.type, Graph) else inst.type.__name__
        nodes[nid] = {
            "id": nid, "type": kind, "subgraph": inst.is_subgraph, "active": inst.active,
            "ports": ports, "params": params,
            "contract": {"essential": spec.essential, "activity": spec.activity,
                         "has_process": spec.has_process,
                         "forwards_activity": spec.forwards_activity},
        }
    connections = [{"id": c.id, "src": str(c.src.owner), "dst": str(c.dst.owner),
                    "edge": edge_of(c.id), "active": c.active, "hybrid": c.is_hybrid,
                    "flow": "data" if c.dst.kind == "input" else "event"}
                   for c in graph.connections]
    outer = [{"name": name, "kind": gp.kind, "type": type_name(gp.type), "init": gp.init}
             for name, gp in graph.ports.items()]
    return {"name": graph.name, "level": graph.level, "nodes": nodes,
            "connections": connections, "ports": outer}


def step_markings(net: Net, transitions: Sequence[int | str]) -> list[Marking]:
    """The markings a firing sequence passes through: the initial one, then one after
    each firing (``len(transitions) + 1`` in all).

    >>> net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, initial={"p": 1})
    >>> [net.describe_marking(m) for m in step_markings(net, ["t"])]
    [{'p': 1}, {'q': 1}]
    """
    markings = [Marking(net.initial)]
    for t in transitions:
        markings.append(fire(net, markings[-1], t))
    return markings


#: The roles of a node's places the page draws, in the words it uses for them.
_NODE_ROLES = {"lock": "lock", "busy": "busy", "running": "running", "sent": "waiting",
               "notify": "notifying", "active": "active"}
_CONNECTION_ROLES = ("in", "buf", "out")


def marking_view(net: Net, marking: Sequence[int]) -> dict[str, Any]:
    """``marking`` in graph terms, for drawing it on the graph: per node the marked roles
    (``lock``: it holds its lock, ``busy``/``running``: it processes, ``waiting``: it has
    sent and waits for notifications, ``notifying``, ``active``), per connection where its
    message is (``in``, ``buf``, ``out`` with the token's colour, ``⊥`` for no message) and
    whether a notification travels back (``notifying``) or has arrived (``notified``).

    >>> net = Net.from_arcs(pre={"c/i": ["c/in"]}, post={"c/i": ["c/buf"]},
    ...                     initial={"c/in": 1})
    >>> marking_view(net, net.initial)["places"]
    {'c/in': 1}

    ``waits`` gives :func:`missing_inputs`: the connections a ready node waits for.
    """
    nodes: dict[str, list[str]] = {}
    connections: dict[str, dict[str, Any]] = {}
    for i, place in enumerate(net.places):
        element = place.element
        if not marking[i] or element is None or place.role is None:
            continue
        if "->" in element:
            conn = connections.setdefault(element, {"stage": None, "colour": None,
                                                    "notify": None})
            if place.role in _CONNECTION_ROLES:
                conn["stage"], conn["colour"] = place.role, place.colour
            elif place.role in ("nin", "nback"):
                conn["notify"] = "notifying"
            elif place.role == "nout" and conn["notify"] is None:
                conn["notify"] = "notified"
        elif place.role in _NODE_ROLES:
            # an event's or slot's places (element k.e) belong to node k in the drawing
            owner = element.split(".", 1)[0]
            roles = nodes.setdefault(owner, [])
            word = _NODE_ROLES[place.role]
            if word not in roles:
                roles.append(word)
    return {"nodes": nodes, "connections": connections,
            "places": net.describe_marking(marking), "waits": missing_inputs(net, marking)}


def missing_inputs(net: Net, marking: Sequence[int]) -> dict[str, list[str]]:
    """Per node that is ready to process (its ``enabled`` place marked), the connections
    into it that hold no message: what it waits for (in a dead marking, forever).

    >>> from petriflow.compile import compile_graph
    >>> from petriflow.graph import node
    >>> @node
    ... def tick() -> int: ...
    >>> @node
    ... def sink(x: int) -> None: ...
    >>> g = Graph("demo")
    >>> _ = g.connect(g.add(tick, "a").out, g.add(sink, "b").x)
    >>> net = compile_graph(g)
    >>> missing_inputs(net, net.initial)
    {'b': ['a.out->b.x']}
    """
    waits: dict[str, list[str]] = {}
    for t, transition in enumerate(net.transitions):
        k = transition.element
        if transition.role != "ti" or k is None:
            continue
        ready = any(marking[p] for p, place in enumerate(net.places)
                    if place.element == k and place.role == "enabled")
        if not ready:
            continue
        for p, _ in (*net.pre[t], *net.read[t]):
            place = net.places[p]
            conn = place.element
            if place.role != "out" or conn is None:
                continue
            held = any(marking[q] for q, other in enumerate(net.places)
                       if other.element == conn and other.role == "out")
            if not held and conn not in waits.setdefault(k, []):
                waits[k].append(conn)
    return {k: conns for k, conns in waits.items() if conns}


def message_view(value: Any) -> dict[str, Any]:
    """One tapped message as the page draws it: ``none`` (``⊥``), ``number``, ``bool``,
    ``array`` (numbers, at most :data:`SPARK_POINTS` of them, for a sparkline; for a
    dataclass message its first array ``field``, and its ``text``), ``pose``
    (``x``, ``y``, ``theta``; for a message with a ``pose`` attribute also its ``text``) or
    ``text`` (its ``repr``, cut to 200 characters).

    >>> message_view(3)
    {'kind': 'number', 'value': 3.0}
    >>> message_view([1, 2.5])["values"]
    [1.0, 2.5]
    >>> message_view(None)
    {'kind': 'none'}
    """
    if value is None:
        return {"kind": "none"}
    if isinstance(value, bool):
        return {"kind": "bool", "value": value}
    if isinstance(value, numbers.Real):
        number = float(value)
        return {"kind": "number", "value": number if math.isfinite(number) else str(number)}
    flat = _numbers(value)
    if flat:
        return _array(flat)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        # a message of a class (a laser scan): drawn as its first array of 8+ numbers
        for f in dataclasses.fields(value):
            inner = _numbers(getattr(value, f.name, None))
            if inner and len(inner) >= 8:  # a signal, not a small vector (a velocity)
                return {**_array(inner), "field": f.name, "text": repr(value)[:200]}
    # a pose, or a message carrying one (a robot state): drawn as its pose
    for holder in (value, getattr(value, "pose", None)):
        pose = [getattr(holder, a, None) for a in ("x", "y", "theta")]
        if all(isinstance(v, numbers.Real) for v in pose):
            shown = {"kind": "pose", "x": float(pose[0]), "y": float(pose[1]),  # type: ignore[arg-type]
                     "theta": float(pose[2])}  # type: ignore[arg-type]
            if holder is not value:
                shown["text"] = repr(value)[:200]
            return shown
    return {"kind": "text", "text": repr(value)[:200]}


def _array(flat: list[float]) -> dict[str, Any]:
    stride = max(1, math.ceil(len(flat) / SPARK_POINTS))
    kept = [v if math.isfinite(v) else None for v in flat[::stride]]
    return {"kind": "array", "length": len(flat), "values": kept}


def _numbers(value: Any) -> list[float] | None:
    """The numbers of a flat list, tuple or numeric array, or ``None`` for anything else."""
    tolist = getattr(value, "tolist", None)
    if callable(tolist) and getattr(value, "ndim", None) is not None:
        value = tolist()
        if not isinstance(value, list):
            return None
        if value and isinstance(value[0], list):  # an image or a matrix: its first row
            value = [v for row in value for v in (row if isinstance(row, list) else [row])]
    if not isinstance(value, list | tuple):
        return None
    if not all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in value):
        return None
    return [float(v) for v in value]


def rates(before: Mapping[str, int], after: Mapping[str, int], seconds: float
          ) -> dict[str, float]:
    """Per key, how many per second ``after``'s count grew over ``before``'s in
    ``seconds`` (0 where ``seconds`` is not positive).

    >>> rates({"c": 10}, {"c": 30, "d": 5}, 2.0)
    {'c': 10.0, 'd': 2.5}
    """
    if seconds <= 0:
        return dict.fromkeys(after, 0.0)
    return {k: (n - before.get(k, 0)) / seconds for k, n in after.items()}


def read_check_json(text: str) -> dict[str, Any]:
    """The first violated record with a trace in the output of ``petriflow check --json``
    (one JSON object a line), plus the nodes its trace prunes (``prune``: transitions
    ``k/to[...:pruned]`` exist only in a net compiled with ``--prune k``).

    >>> line = ('{"net": "n", "property": "deadlock", "verdict": "violated", '
    ...         '"trace": ["relay/to[⊥:pruned]"]}')
    >>> read_check_json(line)["prune"]
    ['relay']
    >>> read_check_json('{"net": "n", "property": "safe", "verdict": "holds", "trace": null}')
    Traceback (most recent call last):
    ...
    petriflow.errors.CheckError: the check result holds no violation with a trace \
(its records: n safe holds); give the output of petriflow check --json of a violated property
    """
    records = []
    for number, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError as error:
            raise CheckError(f"line {number} of the check result is no JSON: {error.msg}; "
                             f"give the output of petriflow check --json") from None
        if not isinstance(record, dict) or "verdict" not in record:
            raise CheckError(f"line {number} of the check result is no record of petriflow "
                             f"check --json (it has no verdict)")
        records.append(record)
    for record in records:
        trace = record.get("trace")
        if record["verdict"] == "violated" and isinstance(trace, list) and \
                all(isinstance(t, str) for t in trace):
            pruned = [t.split("/", 1)[0] for t in trace if ":pruned]" in t]
            return {**record, "prune": list(dict.fromkeys(pruned))}
    seen = ", ".join(f"{r.get('net')} {r.get('property')} {r['verdict']}" for r in records)
    raise CheckError(f"the check result holds no violation with a trace (its records: "
                     f"{seen or 'none'}); give the output of petriflow check --json of a "
                     f"violated property")


def _belongs(element: str | None, target: str) -> bool:
    return element is not None and (element == target or element.startswith(target + "."))


def subnet(net: Net, element: str) -> Net:
    """The part of ``net`` that compiles one node or connection: the places and
    transitions of ``element`` (with its events' and slots' parts ``element.e``) and the
    places of its neighbours that its transitions touch, with the arcs between them.

    Raises :class:`~petriflow.errors.GraphError` naming the valid elements when ``net``
    has none called ``element``.

    >>> from petriflow.compile import compile_graph
    >>> from petriflow.graph import node
    >>> @node
    ... def tick() -> int: ...
    >>> @node
    ... def sink(x: int) -> None: ...
    >>> g = Graph("demo")
    >>> _ = g.connect(g.add(tick, "a").out, g.add(sink, "b").x)
    >>> sorted({p.element for p in subnet(compile_graph(g), "b").places})
    ['a.out->b.x', 'b']
    >>> subnet(compile_graph(g), "c")
    Traceback (most recent call last):
    ...
    petriflow.errors.GraphError: net 'demo' has no node or connection 'c'; its elements are: \
a, a.out->b.x, b
    """
    own_t = [t for t, tr in enumerate(net.transitions) if _belongs(tr.element, element)]
    if not own_t and not any(_belongs(p.element, element) for p in net.places):
        known = sorted({e for e in (*(p.element for p in net.places),
                                    *(t.element for t in net.transitions))
                        if e is not None and ("->" in e or "." not in e)})
        raise GraphError(f"net {net.name!r} has no node or connection {element!r}; its "
                         f"elements are: {', '.join(known)}", node=element,
                         rule="unknown-element")
    kept = {p for p, place in enumerate(net.places) if _belongs(place.element, element)}
    for t in own_t:
        kept.update(p for table in (net.pre, net.post, net.read) for p, _ in table[t])
    builder = NetBuilder(f"{net.name}: {element}")
    for p in sorted(kept):
        place = net.places[p]
        builder.place(place.name, tokens=net.initial[p], role=place.role, element=place.element,
                      logical=place.logical, colour=place.colour, arg=place.arg)
    for t in own_t:
        tr = net.transitions[t]
        builder.transition(tr.name, role=tr.role, element=tr.element, logical=tr.logical,
                           colour=tr.colour, arg=tr.arg)
        for p, w in net.pre[t]:
            builder.arc(net.places[p].name, tr.name, w)
        for p, w in net.post[t]:
            builder.arc(tr.name, net.places[p].name, w)
        for p, w in net.read[t]:
            builder.read_arc(net.places[p].name, tr.name, w)
    return builder.build()
