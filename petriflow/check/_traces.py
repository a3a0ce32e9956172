"""Traces and markings told in graph terms: nodes, connections, slots and events.

A compiled net gives every place and transition its origin as data (SEMANTICS.md section
1): the ``role`` (the part of the name after ``/``), the ``element`` (a node ``k``, a
connection ``src.port->dst.port``, or ``k.e`` / ``k.s`` for an event or slot of ``k``) and
the bracketed ``arg``; :mod:`petriflow.nets.origin` reads a transition's origin as a
:class:`~petriflow.nets.origin.Term`, for the runtime and the compiler's callers as for
this explainer.  A net built by hand with names of that form but no origin is read by its
names; where that gives nothing known (a PNML model), the plain names are used.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

from petriflow.check._result import Trace
from petriflow.nets import Net, Place, Transition
from petriflow.nets.origin import arg_of, connection_ends, term_of

__all__ = ["explain_marking", "explain_trace"]

_NODE_PLACES = frozenset({"enabled", "lock", "busy", "sent", "notify", "running", "active",
                          "inactive"})
_CONNECTION_PLACES = frozenset({"in", "enabled", "buf", "out", "nin", "nback", "nout"})


#: What a marked place of a node's contract says (SEMANTICS.md section 7): an ``always``
#: event still owed by a run, or paid; an exclusive group not yet decided, or decided.
_CONTRACT = {
    "due": "node {node} still owes event {name} in this run of {run} (declared always)",
    "paid": "node {node} has triggered event {name} in this run of {run}",
    "open": "node {node} has not yet chosen from group {name} in this run of {run}",
    "closed": "node {node} has chosen from group {name} in this run of {run}",
}


@dataclass(frozen=True, slots=True)
class _Part:
    """What a place or transition is in graph terms."""

    role: str | None
    element: str | None
    detail: str | None  # its ``arg``: a connection, a handler run, an FSM state


def _part(item: Place | Transition) -> _Part:
    """The origin the compiler gave ``item``; what a net built by hand leaves out, its
    name ``element/role[arg]`` says."""
    logical = item.logical or item.name
    head, slash, tail = logical.rpartition("/")
    role = item.role or (tail.partition("[")[0] if slash else None)
    element = item.element or (head if slash else None)
    arg = item.arg
    if arg is None and element is not None and logical.startswith(f"{element}/"):
        arg = arg_of(logical, element)
    return _Part(role, element, arg)


def _is_connection(element: str) -> bool:
    return "->" in element


def _target_node(connection: str) -> str:
    return connection_ends(connection)[1][0]


def _source_node(connection: str) -> str:
    return connection_ends(connection)[0][0]


def _port(connection: str, end: int) -> str:
    """The port name at end 0 (source) or 1 (target) of a connection id."""
    return connection.split("->", 1)[end].rpartition(".")[2]


def _touched(net: Net, arcs: Sequence[tuple[int, int]], *roles: str) -> list[Place]:
    return [net.places[p] for p, _ in arcs if _part(net.places[p]).role in roles]


def _carried(places: Sequence[Place], end: int) -> str:
    """``B on a, ⊥ on b``: the colour each port takes or sends, port by port."""
    return _names([f"{p.colour} on {_port(_part(p).element or '', end)}" for p in places])


def _node_step(net: Net, t: int, role: str, node: str) -> str:
    """``k/ti`` and ``k/to`` at the colour level: what came in, what went out, and why.

    The variant's own places say it: the ``c/out`` colours it takes, whether it fills
    ``k/busy[⊥]`` (``fk`` is skipped), the ``c/in`` colours it sends, and a change between
    ``k/active`` and ``k/inactive``.
    """
    pre, post = net.pre[t], net.post[t]
    transition = net.transitions[t]
    if role == "ti":
        taken = _carried(_touched(net, pre, "out"), 1)
        busy = _touched(net, post, "busy")
        if busy and busy[0].colour == "⊥":
            phrase = f"{node} took {taken} and skips processing"
        else:
            phrase = f"{node} started processing" + (f", taking {taken}" if taken else "")
    else:
        sent = _carried(_touched(net, post, "in"), 0)
        busy = _touched(net, pre, "busy")
        if (transition.colour or "").partition(";")[0].endswith(":pruned"):
            phrase = f"{node} dropped the ⊥ (pruning): nothing goes down-stream"
        elif busy and busy[0].colour == "⊥":
            phrase = f"{node} passed the ⊥ on" + (f", sending {sent}" if sent else "")
        else:
            phrase = f"{node} processed" + (f", sending {sent}" if sent else "")
    was = {_part(p).role for p in _touched(net, pre, "active", "inactive")}
    now = {_part(p).role for p in _touched(net, post, "active", "inactive")}
    if was and now and was != now:
        phrase += f"; {node} becomes {next(iter(now))}"
    return phrase


def _pipelined(net: Net, t: int) -> str:
    """``; notified s at once (pipelined)`` for the inputs a ``ti`` notifies itself: a
    pipelined connection is notified when its target takes the message (section 11)."""
    conns = [p.element or "" for p in _touched(net, net.post[t], "nin")]
    if not conns:
        return ""
    return f"; notified {_names([_source_node(c) for c in conns])} at once (pipelined)"


def _fsm_step(net: Net, t: int, role: str, fsm: str, detail: str | None) -> str | None:
    """An FSM's ``delta[...]``, ``ignore[s:c]``, ``start`` and ``enter[s]`` (section 9)."""
    def states(arcs: Sequence[tuple[int, int]]) -> str:
        return _names([_part(p).detail or p.name for p in _touched(net, arcs, "state", "final")])

    events = _names([(p.element or "").split("->", 1)[0]
                     for p in _touched(net, net.pre[t], "out")])
    on = f" on event {events}" if events else ""
    if role == "delta":
        src, dst = states(net.pre[t]), states(net.post[t])
        named = "" if detail is None or detail == f"{src}->{dst}" else f" ({detail})"
        return f"FSM {fsm} went from {src} to {dst}{on}{named}"
    if role == "ignore":
        state = states(net.read[t]) or (detail or "").partition(":")[0]
        return f"FSM {fsm} ignored{on or ' an event'} in state {state}"
    if role == "enter":
        return f"FSM {fsm} entered its initial state {detail}"
    return f"FSM {fsm} started" if role == "start" else None


def _step(net: Net, t: int) -> str | None:
    transition = net.transitions[t]
    part = _part(transition)
    role, element, detail = part.role, part.element, part.detail
    if role is None or element is None:
        return None
    term = term_of(transition.name, element, role, detail, transition.colour)
    if term.kind == "connection":
        phrases = {
            "i": f"connection {element} took the message",
            "o": f"connection {element} delivered",
            "no": f"connection {element} passed a notification back",
            "ni": f"connection {element} notified {_source_node(element)}",
        }
        return phrases.get(role)
    if role == "fire" and detail is None and element.startswith("*"):
        # an ``*E`` port of the top-level graph: the environment raises the event
        return f"the environment raised graph event {element}"
    if role == "fire" and detail is not None:
        # A slot's ``fire[c]`` serves connection ``c``; an event's ``fire[h]`` names the
        # handler run that triggered it (``process``, or a slot's ``s[c]``).
        if term.connection == detail:
            return f"slot {element} took the message of connection {detail}"
        return f"event {element} triggered (by {detail})"
    if role == "ti":
        phrase = (_node_step(net, t, role, element) if transition.colour is not None
                  else f"{element} started processing")
        return phrase + _pipelined(net, t)
    if role == "to" and transition.colour is not None:
        return _node_step(net, t, role, element)
    if role in ("delta", "ignore", "start", "enter"):
        return _fsm_step(net, t, role, element, detail)
    phrases = {
        "to": f"{element} processed",
        "no": f"{element} was notified",
        "ni": f"{element} notified its inputs",
        "done": f"slot {element} finished" + (f" for connection {detail}" if detail else ""),
        "notified": f"event {element} was notified",
    }
    if role == "none":  # an exclusive group's choice of no member (section 7)
        node, _, group = element.rpartition(".")
        return f"{node} triggered no event of group {group}" + (f" (by {detail})"
                                                                 if detail else "")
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
        phrase = _step(trace.net, t)
        # A node's ti/to variant says its colours in words; other steps show the binding.
        worded = transition.role in ("ti", "to") and not _is_connection(transition.element or "")
        colour = f" [{transition.colour}]" if transition.colour and not worded else ""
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
    # A sub-graph node is a relay: no lock, but ``running`` while its inner graph works.
    nodes = [e for e, roles in by_element.items()
             if not _is_connection(e) and ("lock" in roles or "running" in roles)]
    explained: set[int] = set()

    def marked(element: str, role: str) -> bool:
        return any(marking[i] for i in by_element[element].get(role, ()))

    def own(element: str, roles: frozenset[str]) -> None:
        for role in roles:
            explained.update(by_element[element].get(role, ()))

    variants: dict[str, list[int]] = defaultdict(list)
    for t, transition in enumerate(net.transitions):
        variants[transition.logical or transition.name].append(t)

    def missing(transition: str, role: str) -> list[str]:
        """The elements whose places of ``role`` ``transition`` needs and finds empty.

        At the colour level ``transition`` is the logical name of several variants: an
        element is missing when none of its colour variants is marked.
        """
        places = [p for t in variants.get(transition, ())
                  for p, _ in (*net.pre[t], *net.read[t]) if parts[p].role == role]
        return [e for e in dict.fromkeys(parts[p].element for p in places)
                if e is not None and not marked(e, role)]

    lines: list[str] = []
    for k in nodes:
        own(k, _NODE_PLACES)
        states = []
        slots = [(e, parts[i].detail) for e in by_element if e.startswith(f"{k}.")
                 for i in by_element[e].get("busy", ()) if marking[i]]
        relay = "lock" not in by_element[k]
        if marked(k, "busy"):
            states.append("is processing")
        if marked(k, "running"):
            inner = missing(f"{k}/to", "out")
            states.append("runs its sub-graph" + (f", which has not yet delivered on "
                                                  f"{_names(inner)}" if inner else ""))
        states += [f"runs slot {e.rpartition('.')[2]} for connection {c}" for e, c in slots]
        if marked(k, "sent"):
            waits = missing(f"{k}/no", "nout")
            whom = _names([_target_node(c) for c in waits])
            states.append(f"waits for notifications from {whom}" if whom
                          else "is about to be notified")
        if marked(k, "notify"):
            states.append("is about to notify its inputs")
        if marked(k, "enabled") and (relay or marked(k, "lock")) and f"{k}/ti" in variants:
            inputs = missing(f"{k}/ti", "out")
            events = missing(f"{k}/ti", "enabled")
            if inputs:
                holds = "" if relay else "holds its lock and "
                states.append(f"{holds}waits for input on {_names(inputs)}")
            if events:
                states.append(f"waits until event {_names(events)} may fire again")
            if not inputs and not events:
                states.append("is ready to process")
        if not states:
            states.append("holds its lock" if marked(k, "lock") else "is idle")
        if marked(k, "active"):
            states.append("is active")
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
                held = _names([net.places[i].colour or "" for i in by_element[e]["out"]
                               if marking[i]])
                what = f"delivered {held}; it" if held else "delivered; the message"
                states.append(f"{what} waits at {e.split('->', 1)[1]}")
            if marked(e, "nin") or marked(e, "nback"):
                states.append(f"carries a notification back to {_source_node(e)}")
            if marked(e, "nout"):
                states.append(f"has notified {_source_node(e)}")
            if states:
                lines.append(f"connection {e} " + "; ".join(states))
        elif "state" in roles or "final" in roles:
            own(e, frozenset({"state", "final"}))
            for role, kind in (("state", "state"), ("final", "final state")):
                lines += [f"FSM {e} is in {kind} {parts[i].detail}"
                          for i in roles.get(role, ()) if marking[i]]
        elif e not in nodes and ("sent" in roles or "busy" in roles):
            own(e, frozenset({"enabled", "sent", "busy"}))
            if marked(e, "sent"):
                lines.append(f"event {e} waits for its notification")
    for e, roles in by_element.items():  # a node's contract (section 7): what a run owes
        for role, phrase in _CONTRACT.items():
            for i in roles.get(role, ()):
                if marking[i]:
                    explained.add(i)
                    node, _, name = e.rpartition(".")
                    lines.append(phrase.format(node=node, name=name,
                                               run=parts[i].detail or "its handler"))
    for i, n in enumerate(marking):
        if n and i not in explained:
            lines.append(f"place {net.places[i].name} holds {n} token{'s' if n != 1 else ''}")
    return lines
