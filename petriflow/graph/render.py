"""Drawing a graph in the simplified notation of the dissertation (figures 3.18, 5.6, 7.4).

- a node is a box named by its id (its type underneath); a sub-graph node has a double
  border, an initially active node (AFG) is filled;
- ports are not drawn, and several connections between the same two nodes of the same kind
  are one arc (labelled with their count);
- synchronous data flow (output -> input) is a dark arc and sets the left-to-right layout;
  asynchronous flow (event -> slot) is a light arc that does not; hybrid connections are
  dashed, dark where they end in an input and light where they end in a slot;
- active connections are drawn doubly lined, as in figure 7.4;
- pipelined connections (SEMANTICS.md section 11, not in the dissertation) have a double
  arrowhead: the source may send its next message as soon as the target took this one;
- graph ports are small circles ``*x``; an FSM is a box of its states (the initial one
  marked by an arrow from a dot, final ones doubly circled) with its transitions labelled
  by the events they wait for.

Only the ``graphviz`` Python package is needed for the DOT source; images need ``dot``.
"""

from __future__ import annotations

import graphviz

from petriflow.graph._graph import Connection, Graph

__all__ = ["render"]

_DARK, _LIGHT = "black", "gray60"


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


def render(graph: Graph) -> graphviz.Digraph:
    """The simplified drawing of ``graph`` as a :class:`graphviz.Digraph`.

    The graph is validated first (:meth:`Graph.validate`): an invalid graph is refused with
    the :class:`~petriflow.errors.GraphError` that compiling it would raise.

    Examples
    --------
    >>> from petriflow.graph import Graph, node
    >>> @node
    ... def camera() -> int: ...
    >>> @node
    ... def show(image: int) -> None: ...
    >>> g = Graph("demo")
    >>> _ = g.connect(g.add(camera, "cam").out, g.add(show, "show").image)
    >>> "cam -> show [color=black]" in render(g).source
    True
    """
    graph.validate()
    dot = graphviz.Digraph(name=graph.name)
    dot.attr(rankdir="LR", fontname="Helvetica", fontsize="11", label=graphviz.escape(
        f"{graph.name} ({graph.level})"), labelloc="t")
    dot.attr("node", fontname="Helvetica", fontsize="10")
    dot.attr("edge", arrowsize="0.6")
    for nid, inst in graph.nodes.items():
        kind = inst.type.name if isinstance(inst.type, Graph) else inst.type.__name__
        attrs = {"shape": "box", "style": "rounded"}
        if inst.is_subgraph:
            attrs["peripheries"] = "2"
        if inst.active:
            attrs["style"] = "rounded,filled"
            attrs["fillcolor"] = "lightyellow"
        label = nid if kind == nid else f"{nid}\\n{kind}"
        dot.node(nid, label, **attrs)
    for name, port in graph.ports.items():
        label = f"*{name}" + (" (init)" if port.init else "")
        dot.node("*" + name, graphviz.escape(label), shape="circle", width="0.3",
                 fontsize="9")
    arcs: dict[tuple[str, str, bool, bool, bool, bool], list[Connection]] = {}
    for c in graph.connections:
        key = (c.src.owner, c.dst.owner, c.dst.kind == "input", c.is_hybrid, c.active,
               c.pipelined)
        arcs.setdefault(key, []).append(c)
    for (src, dst, *_), conns in arcs.items():
        attrs = _style(conns[0])
        if len(conns) > 1:
            attrs["label"] = str(len(conns))
        dot.edge(src, dst, **attrs)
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
                dot.edge(f"{fname}/{state}", ref.owner, color=_LIGHT,
                         constraint="false", style="dotted")
    return dot
