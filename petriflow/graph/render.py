"""Drawing a graph in the notation of the dissertation (figures 3.18, 5.6, 7.4), explained.

- a node is a rounded box named by its id (its type, its rate and its parameters
  underneath); a sub-graph node has a double border, an initially active node (AFG) is
  filled;
- with ``ports=True`` (the default) each node lists its ports: inputs on the left,
  outputs on the right (``⊥?`` marks an output that may send ⊥, ``⊥`` one that only does),
  slots (``◇``) under the inputs and events (``◆``) under the outputs, each with its
  message type, and every connection is one arc from its source port to its destination
  port, so that crossing arcs can be told apart; ``ports=False`` is the simplified
  notation of the figures, where several connections between the same two nodes of the
  same kind are one arc (labelled with their count);
- synchronous data flow (output -> input) is a dark arc and sets the left-to-right layout;
  asynchronous flow (event -> slot) is a light arc that does not; hybrid connections are
  dashed, dark where they end in an input and light where they end in a slot;
- active connections are drawn doubly lined, as in figure 7.4;
- pipelined connections (SEMANTICS.md section 11, not in the dissertation) have a double
  arrowhead: the source may send its next message as soon as the target took this one;
- graph ports are small circles ``*x``; an FSM is a box of its states (the initial one
  marked by an arrow from a dot, final ones doubly circled) with its transitions labelled
  by the events they wait for;
- a legend (``legend=True``) names each kind of arc the drawing has and the marks it uses.

Only the ``graphviz`` Python package is needed for the DOT source; images need ``dot``.
"""

from __future__ import annotations

from collections.abc import Iterable
from html import escape as _html
from typing import Any

import graphviz

from petriflow.graph._graph import Connection, Graph, NodeInstance, PortRef
from petriflow.graph._ports import Output, Port
from petriflow.graph._types import type_name

__all__ = ["render"]

_DARK, _LIGHT = "black", "gray60"
_HIGHLIGHT = "#c0392b"
#: The marks of the port list: a slot, an event, an output that may send ⊥ / only sends ⊥.
_SLOT, _EVENT, _MAYBE, _NEVER = "◇", "◆", "⊥?", "⊥"
#: Longest parameter value shown in a node (longer ones are cut with an ellipsis).
_VALUE_WIDTH = 24


def _style(conn: Connection) -> dict[str, str]:
    sync_end = conn.dst.kind == "input"
    colour = _DARK if sync_end else _LIGHT
    attrs = {"color": colour}
    if conn.is_hybrid:
        attrs["style"] = "dashed"
    if not sync_end:
        attrs["constraint"] = "false"
    if conn.active:
        attrs["color"] = f"{colour}:invis:{colour}"
    if conn.pipelined:
        attrs["arrowhead"] = "normalnormal"
    return attrs


def _port_id(kind: str, name: str) -> str:
    # inputs and outputs of one node may share a name with a slot or event: keep them apart
    return f"{kind[0]}_{name}"


def _used_ports(graph: Graph) -> set[tuple[str, str]]:
    used = {(end.owner, end.port) for c in graph.connections for end in (c.src, c.dst)}
    for machine in graph.fsms.values():
        used |= {(ref.owner, ref.port) for refs in machine.entry.values() for ref in refs}
        used |= {(t.on.owner, t.on.port) for t in machine.transitions if t.on is not None}
    return used


def _port_cell(port: Port, align: str, used: bool) -> str:
    mark = ""
    if isinstance(port, Output) and port.emits != "always":
        mark = f" {_MAYBE if port.emits == 'maybe' else _NEVER}"
    elif port.kind == "slot":
        mark = f"{_SLOT} "
    elif port.kind == "event":
        mark = f" {_EVENT}"
    text = _html(port.name)
    if port.type is not Any:
        text += f"<font color='gray35' point-size='8'>: {_html(type_name(port.type))}</font>"
    text = f"{mark}{text}" if align == "left" else f"{text}{mark}"
    colour = "" if used else " color='gray55'"
    return (f"<td port='{_port_id(port.kind, port.name)}' align='{align}'{colour}>"
            f"{text}</td>")


def _shown_value(value: object) -> str:
    text = repr(value)
    return text if len(text) <= _VALUE_WIDTH else text[: _VALUE_WIDTH - 1] + "…"


def _node_label(nid: str, inst: NodeInstance, used: set[tuple[str, str]]) -> str:
    spec = inst.spec
    kind = inst.type.name if isinstance(inst.type, Graph) else inst.type.__name__
    rate = getattr(inst.type, "rate", None)
    sub = [] if kind == nid else [_html(kind)]
    if isinstance(rate, int | float) and not isinstance(rate, bool):
        sub.append(f"{rate:g} Hz")
    head = f"<b>{_html(nid)}</b>"
    if sub:
        head += f"<br/><font point-size='8'>{' · '.join(sub)}</font>"
    # a parameter's in_/out_ ports are listed only when something is connected to them
    param_ports = {f"{side}_{p.name}" for p in spec.params for side in ("in", "out")}

    def shown(port: Port) -> bool:
        return port.name not in param_ports or (nid, port.name) in used

    left = [p for p in (*spec.inputs, *spec.slots) if shown(p)]
    right = [p for p in (*spec.outputs, *spec.events) if shown(p)]
    rows = [f"<tr><td colspan='2' cellpadding='3'>{head}</td></tr>"]
    for i in range(max(len(left), len(right))):
        cells = [_port_cell(side[i], align, (nid, side[i].name) in used) if i < len(side)
                 else "<td></td>" for side, align in ((left, "left"), (right, "right"))]
        rows.append(f"<tr>{''.join(cells)}</tr>")
    for p in spec.params:
        value = inst.params.get(p.name, p.default)
        tp = "" if p.type is Any else f": {type_name(p.type)}"
        rows.append(f"<tr><td colspan='2' align='left'><font point-size='8'>"
                    f"{_html(p.name + tp)} = {_html(_shown_value(value))}</font></td></tr>")
    return (f"<<table border='0' cellborder='0' cellspacing='0' cellpadding='1'>"
            f"{''.join(rows)}</table>>")


def _end(ref: PortRef, ports: bool, head: bool) -> str:
    if not ports or ref.is_graph_port:
        return ref.owner
    return f"{ref.owner}:{_port_id(ref.kind, ref.port)}:{'w' if head else 'e'}"


def _legend(dot: graphviz.Digraph, graph: Graph, ports: bool) -> None:
    """A box of one sample arc per kind of arc the drawing has, and the marks it uses."""
    present = {(c.dst.kind == "input", c.is_hybrid, c.active) for c in graph.connections}
    kinds = [("data: output → input", {"color": _DARK})]
    if any(not sync and not hybrid for sync, hybrid, _ in present):
        kinds.append(("event → slot", {"color": _LIGHT}))
    if any(sync and hybrid for sync, hybrid, _ in present):
        kinds.append(("event → input (hybrid)", {"color": _DARK, "style": "dashed"}))
    if any(not sync and hybrid for sync, hybrid, _ in present):
        kinds.append(("output → slot (hybrid)", {"color": _LIGHT, "style": "dashed"}))
    if any(active for _, _, active in present):
        kinds.append(("active connection", {"color": f"{_DARK}:invis:{_DARK}"}))
    if any(c.pipelined for c in graph.connections):
        kinds.append(("pipelined: notified when taken", {"color": _DARK,
                                                         "arrowhead": "normalnormal"}))
    if graph.fsms:
        kinds.append(("FSM state entry → slot", {"color": _LIGHT, "style": "dotted"}))
    with dot.subgraph(name="cluster_legend") as box:
        box.attr(label="legend", style="rounded", color=_LIGHT, fontsize="9")
        box.attr("node", shape="plaintext", fontsize="8", height="0.2", width="0.2",
                 margin="0")
        for i, (text, attrs) in enumerate(kinds):
            box.node(f"legend/{i}a", "")
            box.node(f"legend/{i}b", graphviz.escape(text))
            box.edge(f"legend/{i}a", f"legend/{i}b", **attrs)
        marks = [f"{_MAYBE} may send ⊥ (no message)", f"{_NEVER} sends only ⊥"]
        if ports:
            marks = [f"{_SLOT} slot", f"{_EVENT} event", *marks]
        if any(inst.active for inst in graph.nodes.values()):
            marks.append("filled: initially active")
        if any(inst.is_subgraph for inst in graph.nodes.values()):
            marks.append("double border: sub-graph")
        box.node("legend/marks", "".join(graphviz.escape(m) + "\\l" for m in marks))


def render(graph: Graph, *, ports: bool = True, legend: bool = True,
           highlight: Iterable[str] = ()) -> graphviz.Digraph:
    """The drawing of ``graph`` as a :class:`graphviz.Digraph`.

    The graph is validated first (:meth:`Graph.validate`): an invalid graph is refused with
    the :class:`~petriflow.errors.GraphError` that compiling it would raise.

    Parameters
    ----------
    graph
        The graph to draw.
    ports
        List each node's ports (with types, rates and parameters) and draw every
        connection from port to port; ``False`` draws the simplified notation of the
        dissertation's figures (ports not drawn, parallel connections merged).
    legend
        Add a box naming the kinds of arcs the drawing has and the marks it uses.
    highlight
        Node ids and connection ids (``src.port->dst.port``) to draw in red, e.g. the
        nodes and connections a dead marking leaves waiting.

    Examples
    --------
    >>> from petriflow.graph import Graph, node
    >>> @node
    ... def camera() -> int: ...
    >>> @node
    ... def show(image: int) -> None: ...
    >>> g = Graph("demo")
    >>> _ = g.connect(g.add(camera, "cam").out, g.add(show, "show").image)
    >>> "cam -> show [color=black]" in render(g, ports=False).source
    True
    >>> source = render(g).source
    >>> "cam:o_out:e -> show:i_image:w" in source and "cluster_legend" in source
    True
    """
    graph.validate()
    marked = set(highlight)
    dot = graphviz.Digraph(name=graph.name)
    dot.attr(rankdir="LR", fontname="Helvetica", fontsize="11", label=graphviz.escape(
        f"{graph.name} ({graph.level})"), labelloc="t")
    dot.attr("node", fontname="Helvetica", fontsize="10")
    dot.attr("edge", arrowsize="0.6")
    used = _used_ports(graph)
    for nid, inst in graph.nodes.items():
        kind = inst.type.name if isinstance(inst.type, Graph) else inst.type.__name__
        attrs = {"shape": "box", "style": "rounded"}
        if inst.is_subgraph:
            attrs["peripheries"] = "2"
        if inst.active:
            attrs["style"] = "rounded,filled"
            attrs["fillcolor"] = "lightyellow"
        if nid in marked:
            attrs.update(color=_HIGHLIGHT, penwidth="2.5")
        if ports:
            attrs["margin"] = "0.04"
            label = _node_label(nid, inst, used)
        else:
            label = nid if kind == nid else f"{nid}\\n{kind}"
        dot.node(nid, label, **attrs)
    for name, port in graph.ports.items():
        label = f"*{name}" + (" (init)" if port.init else "")
        tp = "" if port.type is Any or not ports else f"\n{type_name(port.type)}"
        dot.node("*" + name, graphviz.escape(label + tp), shape="circle", width="0.3",
                 fontsize="9")
    arcs: dict[tuple[str, ...], list[Connection]] = {}
    for c in graph.connections:
        key: tuple[str, ...] = (c.id,) if ports else (
            c.src.owner, c.dst.owner, str(c.dst.kind == "input"), str(c.is_hybrid),
            str(c.active), str(c.pipelined))
        arcs.setdefault(key, []).append(c)
    for conns in arcs.values():
        attrs = _style(conns[0])
        if len(conns) > 1:
            attrs["label"] = str(len(conns))
        if any(c.id in marked for c in conns):
            attrs["color"] = attrs["color"].replace(_DARK, _HIGHLIGHT).replace(_LIGHT, _HIGHLIGHT)
            attrs["penwidth"] = "2"
        if ports:
            attrs["tooltip"] = graphviz.escape(conns[0].id)
        dot.edge(_end(conns[0].src, ports, False), _end(conns[0].dst, ports, True), **attrs)
    for fname, machine in graph.fsms.items():
        with dot.subgraph(name=f"cluster_{fname}") as box:
            box.attr(label=graphviz.escape(fname), style="rounded", color=_LIGHT)
            box.node(f"{fname}/start", "", shape="point")
            for s in machine.states:
                shape = "doublecircle" if s in machine.final else "circle"
                box.node(f"{fname}/{s}", graphviz.escape(s), shape=shape, fontsize="9")
            box.edge(f"{fname}/start", f"{fname}/{machine.initial}")
            for t in machine.transitions:
                label = "" if t.on is None else t.on.label
                box.edge(f"{fname}/{t.src}", f"{fname}/{t.dst}", label=graphviz.escape(label),
                         fontsize="8")
        for state, refs in machine.entry.items():
            for ref in refs:
                dot.edge(f"{fname}/{state}", _end(ref, ports, True), color=_LIGHT,
                         constraint="false", style="dotted")
    if legend:
        _legend(dot, graph, ports)
    return dot
