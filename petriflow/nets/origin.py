"""What a compiled net's transitions are in graph terms: node, port, handler run, connection.

The compiler (:func:`petriflow.compile.compile_graph`) gives every place and transition
its origin as data (SEMANTICS.md section 1): the graph ``element`` (a node ``k``, a
connection ``src.port->dst.port``, an event or slot ``k.e``), the ``role`` and the
bracketed ``arg`` of its name ``element/role[arg]``, and any ``colour``.  This module is
the one place that reads that origin as a :class:`Term`, below both the compiler and the
checker, so that the runtime, the trace explainer (:mod:`petriflow.check`) and the
compiler's own callers share it; :mod:`petriflow.compile` exports the same names.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from petriflow.errors import CompileError
from petriflow.nets._net import Net, Transition

__all__ = ["Term", "arg_of", "connection_ends", "describe", "pipelined_connections", "term_of"]

#: roles whose bracketed argument is a connection id (slot and relay parts)
_CONNECTION_ARG = ("fire", "done")


@dataclass(frozen=True, slots=True)
class Term:
    """What one compiled transition is, in graph terms.

    ``kind`` says what the transition belongs to: ``"node"`` (a node, relay, environment
    port or FSM ``node``: ``ti``, ``to``, ``delta``...), ``"port"`` (a slot or event
    ``port`` of ``node``), ``"group"`` (the exclusive event group ``port`` of ``node``) or
    ``"connection"`` (``i``, ``o``, ``no``, ``ni`` of ``connection``).  ``handler`` is the
    handler run the transition belongs to: ``"process"`` for ``ti``/``to`` of a node,
    ``s[c]`` for the run of slot ``s`` serving connection ``c`` (its ``fire``/``done``, and
    an event's ``fire[s[c]]``).  ``connection`` is the connection of a connection's part
    or the one a slot part serves.  ``arg`` is any other bracketed argument (an FSM
    transition, ``s:c`` of an ``ignore``, a state); ``colour`` the colour binding.
    """

    name: str
    kind: Literal["node", "port", "group", "connection"]
    role: str
    node: str | None = None
    port: str | None = None
    handler: str | None = None
    connection: str | None = None
    arg: str | None = None
    colour: str | None = None


def arg_of(logical: str, element: str) -> str | None:
    """The bracketed argument of a compiled logical name ``element/role[arg]``, or ``None``:
    what the compiler keeps as a place's or transition's ``arg``.

    >>> arg_of("lamp.toggle/fire[b.pressed->lamp.toggle]", "lamp.toggle")
    'b.pressed->lamp.toggle'
    >>> arg_of("cam/ti", "cam") is None, arg_of("k.e/fire[s[c]]", "k.e")
    (True, 's[c]')
    """
    head = f"{element}/"
    if not logical.startswith(head):
        raise CompileError(f"{logical!r} is not named after its element {element!r}; "
                           f"compiled names read 'element/role[arg]'")
    _, bracket, arg = logical[len(head):].partition("[")
    return arg[:-1] if bracket and arg.endswith("]") else None


def connection_ends(connection: str) -> tuple[tuple[str, str], tuple[str, str]]:
    """``((src owner, src port), (dst owner, dst port))`` of a connection id.

    ``k.p`` is port ``p`` of node ``k``; ``*p`` a top-level graph port (owner ``*p``);
    ``v:*p`` the inner side of graph port ``p`` of the sub-graph node ``v`` (owner ``v``).

    >>> connection_ends("cam.image->v:*x")
    (('cam', 'image'), ('v', 'x'))
    """
    src, sep, dst = connection.partition("->")
    if not sep:
        raise CompileError(f"{connection!r} is no connection id; connection ids read "
                           f"'src.port->dst.port'")
    return _end(src), _end(dst)


def _end(label: str) -> tuple[str, str]:
    if "*" in label:
        prefix, _, port = label.partition("*")
        return (prefix[:-1] if prefix else "*" + port), port
    owner, _, port = label.rpartition(".")
    return owner, port


def describe(net: Net, transition: int | str | Transition) -> Term:
    """The graph terms of one transition of a net :func:`compile_graph` made.

    Parameters
    ----------
    net
        A compiled net (at either level).
    transition
        The transition: its index, its name or the :class:`~petriflow.nets.Transition`.

    Examples
    --------
    >>> from petriflow.compile import compile_graph
    >>> from petriflow.graph import Event, Graph, Node, slot
    >>> class Button(Node):
    ...     pressed = Event()
    ...     def process(self): ...
    >>> class Lamp(Node):
    ...     @slot
    ...     def toggle(self, value): ...
    >>> g = Graph("room")
    >>> b, lamp = g.add(Button, "b"), g.add(Lamp, "lamp")
    >>> _ = g.connect(b.pressed, lamp.toggle)
    >>> net = compile_graph(g)
    >>> describe(net, "b.pressed/fire[process]").handler
    'process'
    >>> t = describe(net, "lamp.toggle/done[b.pressed->lamp.toggle]")
    >>> t.node, t.port, t.handler
    ('lamp', 'toggle', 'toggle[b.pressed->lamp.toggle]')
    """
    if type(transition) is int and 0 <= transition < len(net.transitions):
        tr = net.transitions[transition]  # the runtime asks for every index: no checks
    else:
        tr = net.transitions[net.transition_id(transition)]
    element, role, arg = tr.element, tr.role, tr.arg
    if element is None or role is None:
        raise CompileError(f"transition {tr.name!r} has no element and role; describe reads "
                           f"nets that compile_graph made")
    head = f"{element}/{role}"
    if not (tr.logical or tr.name).startswith(head):
        raise CompileError(f"transition {tr.name!r} is not named {head!r}: not a net "
                           f"compile_graph made")
    return term_of(tr.name, element, role, arg, tr.colour)


def term_of(name: str, element: str, role: str, arg: str | None = None,
            colour: str | None = None) -> Term:
    """The :class:`Term` of a transition ``name`` whose origin is ``element``, ``role``,
    ``arg`` and ``colour`` (what :func:`describe` returns, without looking it up).

    >>> term_of("k.e/fire[s[a.x->k.s]]", "k.e", "fire", "s[a.x->k.s]").connection
    'a.x->k.s'
    """
    if "->" in element:
        return Term(name, "connection", role, connection=element, colour=colour)
    owner, dot, port = element.rpartition(".")
    if not dot:
        handler = "process" if role in ("ti", "to") else None
        return Term(name, "node", role, node=element, handler=handler, arg=arg, colour=colour)
    if role == "none":
        return Term(name, "group", role, node=owner, port=port, handler=arg, colour=colour)
    if arg is not None and role in _CONNECTION_ARG and "->" in arg and "[" not in arg:
        return Term(name, "port", role, node=owner, port=port, handler=f"{port}[{arg}]",
                    connection=arg, colour=colour)
    connection = None
    if arg is not None and "[" in arg:
        connection = arg[arg.index("[") + 1:-1]
    return Term(name, "port", role, node=owner, port=port, handler=arg,
                connection=connection, colour=colour)


def pipelined_connections(net: Net) -> frozenset[str]:
    """The connections of a compiled net that are pipelined (SEMANTICS.md section 11): those
    whose ``c/nin`` the target's ``ti`` (or a sub-graph relay's ``to``) produces.

    >>> from petriflow.compile import compile_graph
    >>> from petriflow.graph import Graph, node
    >>> @node
    ... def cam() -> int: ...
    >>> @node
    ... def show(x: int) -> None: ...
    >>> g = Graph("demo", pipelined=True)
    >>> _ = g.connect(g.add(cam, "cam").out, g.add(show, "show").x)
    >>> sorted(pipelined_connections(compile_graph(g)))
    ['cam.out->show.x']
    """
    found = set()
    for p, place in enumerate(net.places):
        if place.role == "nin" and any(net.transitions[t].role in ("ti", "to")
                                       for t in net.producers[p]):
            found.add(place.element or "")
    return frozenset(found)
