"""A reference to one port of one graph: what ``connect`` and an FSM take.

Its own module so that the graph model and the FSM, which both hold port references, need
not import each other.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

if TYPE_CHECKING:
    from petriflow.graph._graph import Graph

__all__ = ["PortKind", "PortRef"]

PortKind = Literal["input", "output", "slot", "event"]


@dataclass(frozen=True, slots=True, repr=False)
class PortRef:
    """One port of one node (or a graph port) of one graph, as ``connect`` takes it.

    ``owner`` is the node id, or ``*name`` for a graph port; ``kind`` is the port kind seen
    from inside the graph (a graph port ``*O`` acts as an output there).
    """

    graph: Graph
    owner: str
    port: str
    kind: PortKind
    type: Any

    @property
    def is_graph_port(self) -> bool:
        """Whether this is a port of the graph itself (``*O``, ``*I``, ``*E``, ``*S``)."""
        return self.owner.startswith("*")

    @property
    def label(self) -> str:
        """``node.port``, or ``*port`` for a graph port: how connection ids spell it."""
        return self.owner if self.is_graph_port else f"{self.owner}.{self.port}"

    def __repr__(self) -> str:
        return self.label
