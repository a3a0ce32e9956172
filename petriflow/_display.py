"""How graphs, nets and check results show themselves in Jupyter, and the trace drawing.

Nothing here is imported before it is used: ``_repr_*_`` methods import this module when a
notebook first displays an object, and this module imports ``graphviz`` and the renderers
only then.  Without Graphviz's ``dot`` program a drawing cannot be made: the objects then
show a text that says so and how to get it, with what they can say without a picture.
"""

from __future__ import annotations

from html import escape
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import graphviz

    from petriflow.check._result import Result
    from petriflow.graph._graph import Graph
    from petriflow.nets._net import Net

__all__ = ["graph_bundle", "net_bundle", "result_html", "svg", "trace_caption",
           "trace_drawing"]

#: What a notebook shows in place of a drawing when ``dot`` is missing.
NO_DOT = ("(no drawing: Graphviz's 'dot' program is not on PATH; install Graphviz, "
          "e.g. apt-get install graphviz, to see it)")


def svg(drawing: graphviz.Digraph) -> str | None:
    """The SVG text of ``drawing``, or ``None`` when ``dot`` is absent or fails."""
    import graphviz

    try:
        data: bytes = drawing.pipe(format="svg")
    except (graphviz.ExecutableNotFound, graphviz.CalledProcessError):
        return None
    return data.decode("utf-8")


def _bundle(drawing: graphviz.Digraph, text: str) -> dict[str, str]:
    picture = svg(drawing)
    if picture is None:
        return {"text/plain": f"{text}\n{NO_DOT}"}
    return {"image/svg+xml": picture, "text/plain": text}


def graph_bundle(graph: Graph) -> dict[str, str]:
    """The MIME bundle of ``graph``: its drawing (:func:`petriflow.graph.render.render`)
    and a text that lists its nodes and connections.

    >>> from petriflow.graph import Graph
    >>> graph_bundle(Graph("empty"))["text/plain"].splitlines()[0]
    "Graph('empty', level='sdf+'): 0 nodes, 0 connections"
    """
    from petriflow.errors import GraphError
    from petriflow.graph.render import render

    lines = [f"{graph!r}: {len(graph.nodes)} nodes, {len(graph.connections)} connections"]
    lines += [f"  node {k}: {i.spec.name}" for k, i in graph.nodes.items()]
    lines += [f"  {c.id}{' (active)' if c.active else ''}" for c in graph.connections]
    try:
        drawing = render(graph)
    except GraphError as error:  # a graph still being built: say why it is not drawn
        return {"text/plain": "\n".join([*lines, f"(not drawn: {error})"])}
    return _bundle(drawing, "\n".join(lines))


def net_bundle(net: Net) -> dict[str, str]:
    """The MIME bundle of ``net``: its drawing in the initial marking
    (:func:`petriflow.nets.render.render`, enabled transitions green) and its sizes."""
    from petriflow.nets.render import render

    return _bundle(render(net, highlight_enabled=True), repr(net))


def trace_caption(name: str, result: Result) -> str:
    """The caption of the drawing of ``result``'s final marking: net, property, verdict and
    steps, and what is red.

    >>> from petriflow.check import check_deadlock
    >>> from petriflow.nets import Net
    >>> net = Net.from_arcs(pre={"t": ["p"]}, initial={"p": 1})
    >>> trace_caption("n", check_deadlock(net))
    'n: deadlock violated after 1 step; the dead marking, its waiting elements in red'
    """
    steps = 0 if result.trace is None else len(result.trace)
    ending = "the dead marking" if result.property == "deadlock" else "the final marking"
    return (f"{name}: {result.property} {result.verdict.value} after {steps} step"
            f"{'' if steps == 1 else 's'}; {ending}, its waiting elements in red")


def trace_drawing(net: Net, name: str, result: Result) -> graphviz.Digraph:
    """The net in the marking ``result``'s trace ends in, captioned, with the elements that
    marking leaves waiting in red (:func:`petriflow.nets.render.waiting_elements`)."""
    from petriflow.errors import CheckError
    from petriflow.nets.render import render, waiting_elements

    if result.trace is None:
        raise CheckError(f"net {name!r}: {result.property} {result.verdict.value} has no "
                         f"trace to draw; only a violation found by a search has one")
    final = result.trace.final
    return render(net, marking=final, highlight=waiting_elements(net, final),
                  caption=trace_caption(name, result))


def result_html(result: Result, name: str | None = None) -> str:
    """The HTML of ``result`` in a notebook: the verdict, how it was decided, and for a
    violation the trace and the final marking in graph terms, with their drawing.

    >>> from petriflow.check import check_deadlock
    >>> from petriflow.nets import Net
    >>> html = result_html(check_deadlock(Net.from_arcs(pre={"t": ["p"]}, initial={"p": 1})))
    >>> "deadlock" in html and "violated" in html and "<ol>" in html
    True
    """
    from petriflow.check._traces import explain_marking, explain_trace

    stats = result.stats
    colour = {"holds": "#1e8449", "violated": "#c0392b"}.get(result.verdict.value, "#b9770e")
    head = (f"<b>{escape(result.property)}</b> <b style='color:{colour}'>"
            f"{escape(result.verdict.value)}</b>")
    how = f"{stats.method}, {stats.states} states, {stats.seconds:.2f} s"
    parts = [f"<p>{head} ({escape(how)})</p>"]
    if result.reason:
        parts.append(f"<p>{escape(result.reason)}</p>")
    trace = result.trace
    if trace is not None:
        steps = "".join(f"<li>{escape(line)}</li>" for line in explain_trace(trace))
        ending = "dead marking" if result.property == "deadlock" else "final marking"
        marking = "".join(f"<li>{escape(line)}</li>"
                          for line in explain_marking(trace.net, trace.final))
        parts.append(f"<p>the trace, {len(trace)} steps:</p><ol>{steps}</ol>"
                     f"<p>{ending}:</p><ul>{marking}</ul>")
        picture = svg(trace_drawing(trace.net, name or trace.net.name, result))
        if picture is not None:  # inline in HTML: the <svg> element without the XML prologue
            picture = picture[picture.find("<svg"):]
        parts.append(f"<details><summary>drawing of the {ending}</summary>{picture}</details>"
                     if picture is not None else f"<p><i>{escape(NO_DOT)}</i></p>")
    return "<div class='petriflow-result'>" + "".join(parts) + "</div>"

