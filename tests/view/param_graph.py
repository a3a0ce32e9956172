"""A graph for the view's tests: a source publishes its parameter ``gain``."""

from petriflow import Graph, node


@node
def level(*, gain: float = 0.5) -> float:
    """Publish the current gain."""
    return gain


@node
def show(x: float) -> None:
    """Take the gain."""


graph = Graph("gains")
graph.connect(graph.add(level, "level").out, graph.add(show, "show").x)
