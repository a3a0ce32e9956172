"""Traces and markings told in graph terms: nodes, connections, slots and events.

A compiled net names its places and transitions after SEMANTICS.md section 1 and sets
their ``role`` (the part of the name after ``/``, without a ``[...]`` suffix) and
``element`` (a node ``k``, a connection ``src.port->dst.port``, or ``k.e`` / ``k.s`` for
an event or slot of ``k``).  The functions here read those back; where a place or
transition has no role, its name is split the same way, and where that gives nothing
known (a PNML model), the plain names are used.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

from petriflow.check._result import Trace
from petriflow.nets import Net, Place, Transition

__all__ = ["explain_marking", "explain_trace"]

_NODE_PLACES = frozenset({"enabled", "lock", "busy", "sent", "notify"})
_CONNECTION_PLACES = frozenset({"in", "enabled", "buf", "out", "nin", "nback", "nout"})


@dataclass(frozen=True, slots=True)
class _Part:
    """What a place or transition is in graph terms."""

    role: str | None
    element: str | None
    detail: str | None  # the ``[...]`` of the logical name: a connection or a handler


def _part(item: Place | Transition) -> _Part:
    logical = item.logical or item.name
    head, slash, tail = logical.rpartition("/")
    detail = None
    if "[" in tail and tail.endswith("]"):
        tail, _, rest = tail.partition("[")
        detail = rest[:-1]
    role = item.role or (tail if slash else None)
    element = item.element or (head if slash else None)
    return _Part(role, element, detail)


def _is_connection(element: str) -> bool:
    return "->" in element


def _target_node(connection: str) -> str:
    return connection.split("->", 1)[1].rpartition(".")[0] or connection


def _source_node(connection: str) -> str:
    return connection.split("->", 1)[0].rpartition(".")[0] or connection


def _is_event_handler(detail: str) -> bool:
    # An event's ``fire[h]`` names a handler (``process`` or ``s[c]``); a slot's
    # ``fire[c]`` names the connection it serves.
    return detail == "process" or "[" in detail or not _is_connection(detail)


def _step(transition: Transition) -> str | None:
    part = _part(transition)
    role, element, detail = part.role, part.element, part.detail
    if role is None or element is None:
        return None
    if _is_connection(element):
        phrases = {
            "i": f"connection {element} took the message",
            "o": f"connection {element} delivered",
            "no": f"connection {element} passed a notification back",
            "ni": f"connection {element} notified {_source_node(element)}",
        }
        return phrases.get(role)
    if role == "fire" and detail is not None:
        if _is_event_handler(detail):
            return f"event {element} triggered (by {detail})"
        return f"slot {element} took the message of connection {detail}"
    phrases = {
        "ti": f"{element} started processing",
        "to": f"{element} processed",
        "no": f"{element} was notified",
        "ni": f"{element} notified its inputs",
        "done": f"slot {element} finished" + (f" for connection {detail}" if detail else ""),
        "notified": f"event {element} was notified",
    }
    return phrases.get(role)


def explain_trace(trace: Trace) -> list[str]:
    """One line per step of ``trace``, in graph terms where the net says them.

    >>> from petriflow.nets import NetBuilder
    >>> b = NetBuilder()
    >>> for p in ("cam/busy", "cam/lock"):
    ...     _ = b.place(p, role=p.split("/")[1], element="cam")
    >>> _ = b.transition("cam/to", role="to", element="cam"); _ = b.transition("t")
    >>> b.arc("cam/busy", "cam/to"); b.arc("cam/to", "cam/lock")
    >>> net = b.build()
    >>> explain_trace(Trace(net, (0, 1), net.marking(["cam/lock"])))
    ['1. cam processed  (cam/to)', '2. t fired']
    """
    lines = []
    for i, t in enumerate(trace.transitions, 1):
        transition = trace.net.transitions[t]
        phrase = _step(transition)
        colour = f" [{transition.colour}]" if transition.colour else ""
        if phrase is None:
            lines.append(f"{i}. {transition.name} fired")
        else:
            lines.append(f"{i}. {phrase}{colour}  ({transition.name})")
    return lines


def _names(items: Sequence[str]) -> str:
    return ", ".join(dict.fromkeys(items))


def explain_marking(net: Net, marking: Sequence[int]) -> list[str]:
    """What ``marking`` means for each node, connection, slot and event of ``net``.

    Per node: processing, running a slot, waiting for notifications (and from which nodes),
    waiting for input (on which connections), or ready; per connection: a message waiting
    to enter, the connection full, a message delivered, a notification on its way back.
    Marked places that belong to nothing known are listed with their token counts.

    >>> net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, initial={"p": 1})
    >>> explain_marking(net, net.initial)
    ['place p holds 1 token']
    """
    parts = [_part(p) for p in net.places]
    by_element: dict[str, dict[str, list[int]]] = defaultdict(lambda: defaultdict(list))
    for i, part in enumerate(parts):
        if part.role is not None and part.element is not None:
            by_element[part.element][part.role].append(i)
    nodes = [e for e, roles in by_element.items()
             if not _is_connection(e) and "lock" in roles]
    explained: set[int] = set()

    def marked(element: str, role: str) -> bool:
        return any(marking[i] for i in by_element[element].get(role, ()))

    def own(element: str, roles: frozenset[str]) -> None:
        for role in roles:
            explained.update(by_element[element].get(role, ()))

    def missing(transition: str, role: str) -> list[str]:
        """The elements of the empty input places of ``role`` that ``transition`` needs."""
        if transition not in net.transition_index:
            return []
        t = net.transition_index[transition]
        places = [p for p, _ in net.pre[t]] + [p for p, _ in net.read[t]]
        return [e for p in places if not marking[p] and parts[p].role == role
                for e in [parts[p].element] if e is not None]

    lines: list[str] = []
    for k in nodes:
        own(k, _NODE_PLACES)
        states = []
        slots = [(e, parts[i].detail) for e in by_element if e.startswith(f"{k}.")
                 for i in by_element[e].get("busy", ()) if marking[i]]
        if marked(k, "busy"):
            states.append("is processing")
        states += [f"runs slot {e.rpartition('.')[2]} for connection {c}" for e, c in slots]
        if marked(k, "sent"):
            waits = missing(f"{k}/no", "nout")
            whom = _names([_target_node(c) for c in waits])
            states.append(f"waits for notifications from {whom}" if whom
                          else "is about to be notified")
        if marked(k, "notify"):
            states.append("is about to notify its inputs")
        if marked(k, "enabled") and marked(k, "lock") and f"{k}/ti" in net.transition_index:
            inputs = missing(f"{k}/ti", "out")
            events = missing(f"{k}/ti", "enabled")
            if inputs:
                states.append(f"holds its lock and waits for input on {_names(inputs)}")
            if events:
                states.append(f"waits until event {_names(events)} may fire again")
            if not inputs and not events:
                states.append("is ready to process")
        if not states:
            states.append("holds its lock" if marked(k, "lock") else "is idle")
        lines.append(f"node {k} " + "; ".join(states))
    for e, roles in by_element.items():
        if _is_connection(e):
            own(e, _CONNECTION_PLACES)
            states = []
            if marked(e, "in"):
                states.append("has a message waiting to enter")
            if marked(e, "buf"):
                states.append("is full")
            if marked(e, "out"):
                states.append(f"delivered; the message waits at {e.split('->', 1)[1]}")
            if marked(e, "nin") or marked(e, "nback"):
                states.append(f"carries a notification back to {_source_node(e)}")
            if marked(e, "nout"):
                states.append(f"has notified {_source_node(e)}")
            if states:
                lines.append(f"connection {e} " + "; ".join(states))
        elif e not in nodes and ("sent" in roles or "busy" in roles):
            own(e, frozenset({"enabled", "sent", "busy"}))
            if marked(e, "sent"):
                lines.append(f"event {e} waits for its notification")
    for i, n in enumerate(marking):
        if n and i not in explained:
            lines.append(f"place {net.places[i].name} holds {n} token{'s' if n != 1 else ''}")
    return lines
