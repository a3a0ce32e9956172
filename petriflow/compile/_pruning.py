"""Execution pruning (dissertation section 3.3.7, SEMANTICS.md section 6).

For every node ``k`` of the flat graph:

- *essential*: its contract says it must see ``⊥`` (``essential = True`` on the type);
- *required*: an essential node lies strictly down-stream of ``k``;
- *has siblings*: a node strictly down-stream of ``k`` also takes an input from a node
  that is neither ``k`` nor down-stream of it, so it joins ``k``'s stream with another one
  (figure 3.17).  A diamond that splits and joins below ``k`` is no join of streams.

Down-stream follows output-to-input connections only: ``⊥`` never travels on events, and
a slot notifies at once whatever it receives.  But every connection *into an input* is a
stream the joining node waits for, an event-to-input connection of an HFG included: the
joining node waits for the event's message, so dropping the ``⊥`` on the other stream
deadlocks it exactly as in figure 3.17.  Every essential node down-stream makes ``k``
required, not only the first one found.  A node that is neither required nor has siblings
may drop a ``⊥`` it receives.
"""

from __future__ import annotations

from dataclasses import dataclass

from petriflow.compile._flat import FlatGraph, flatten
from petriflow.graph import Graph

__all__ = ["PruningInfo", "analyse_pruning", "pruning_of"]


@dataclass(frozen=True, slots=True)
class PruningInfo:
    """The three characteristics of equations 3.6-3.8 for one node."""

    essential: bool
    required: bool
    has_siblings: bool

    @property
    def may_prune(self) -> bool:
        """Whether the node may drop a ``⊥`` it receives instead of forwarding it."""
        return not (self.essential or self.required or self.has_siblings)


def pruning_of(flat: FlatGraph) -> dict[str, PruningInfo]:
    """The analysis over a flat graph (ids as the compiled net spells them)."""
    succ: dict[str, set[str]] = {n: set() for n in flat.nodes}
    preds: dict[str, set[str]] = {n: set() for n in flat.nodes}
    for c in flat.conns:
        if c.dst_kind != "input":
            continue
        # the join waits for an event's message as for an output's (SEMANTICS.md section 6)
        preds[c.dst.owner].add(c.src.owner)
        if c.src_kind == "output":
            succ[c.src.owner].add(c.dst.owner)
    result = {}
    for k, node in flat.nodes.items():
        if node.kind != "node":
            continue
        down: set[str] = set()
        todo = list(succ[k])
        while todo:
            n = todo.pop()
            if n not in down:
                down.add(n)
                todo.extend(succ[n])
        down.discard(k)
        essential = node.spec.essential
        required = any(flat.nodes[d].kind == "node" and flat.nodes[d].spec.essential
                       for d in down)
        siblings = any(p != k and p not in down for d in down for p in preds[d])
        result[k] = PruningInfo(essential, required, siblings)
    return result


def analyse_pruning(graph: Graph) -> dict[str, PruningInfo]:
    """Whether each node of ``graph`` may drop ``⊥`` tokens, and why not.

    Nodes of sub-graphs appear as ``sub:node``.

    >>> from petriflow.graph import Graph, node
    >>> @node(emits="maybe")
    ... def detect(image: int) -> int: ...
    >>> @node
    ... def show(mask: int) -> None: ...
    >>> g = Graph("demo")
    >>> d, s = g.add(detect, "detect"), g.add(show, "show")
    >>> _ = g.connect(d.out, s.mask)
    >>> analyse_pruning(g)["detect"]
    PruningInfo(essential=False, required=False, has_siblings=False)
    """
    return pruning_of(flatten(graph))
