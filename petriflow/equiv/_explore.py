"""How one side of a comparison is explored, decided, and told back in its own terms.

``_explore`` compiles a graph and explores its net (reduced so that it stays branching
bisimilar under the observed labels: first the partial-order reduction on a small budget,
then the tau-confluence reduction), ``_decide`` compares two LTSs by the chosen equivalence,
and ``_graph_lines`` turns a distinguishing label trace back into real firings of the
graph's net, explained in graph terms.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from petriflow.check import (
    LTS,
    REDUCED,
    ReachabilityGraph,
    Result,
    Stats,
    Trace,
    branching_bisimilar,
    explain_trace,
    reachability_graph,
    reduced_graph,
    tau_reduce,
    trace_equivalent,
    weakly_bisimilar,
)
from petriflow.check._confluence import CONFLUENT, confluent_graph, expand_path
from petriflow.compile import compile_graph
from petriflow.equiv._observe import _codes, _holders, _lts, observe
from petriflow.errors import CheckError
from petriflow.graph import Graph
from petriflow.nets import Net, fire_sequence

__all__ = ["EQUIVALENCES", "Equivalence"]

Equivalence = Literal["branching", "weak", "trace"]
EQUIVALENCES: tuple[Equivalence, ...] = ("branching", "weak", "trace")
_DECIDE: dict[str, Callable[[LTS, LTS], Result]] = {
    "branching": branching_bisimilar,
    "weak": weakly_bisimilar,
    "trace": trace_equivalent,
}
#: The markings the partial-order reduction may explore before the confluence reduction
#: takes over.
_POR_PROBE = 5_000


def _equivalence(name: str) -> Callable[[LTS, LTS], Result]:
    if name not in _DECIDE:
        raise CheckError(f"equivalence {name!r} is unknown; choose one of: "
                         f"{', '.join(EQUIVALENCES)}")
    return _DECIDE[name]


def _decide(name: str, left: LTS, right: LTS) -> Result:
    """Compare; for the coarser equivalences first divide out branching bisimilarity (which
    implies both), as their subset and saturation constructions grow with the states."""
    if name != "branching" and left.complete and right.complete:
        left, right = tau_reduce(left), tau_reduce(right)
    return _equivalence(name)(left, right)


def _whole(path: Sequence[int]) -> tuple[list[int], int]:
    """A path of an unreduced graph: its own firing sequence."""
    return list(path), len(path)


@dataclass(frozen=True, slots=True)
class _Side:
    """One graph of a comparison, explored: its net, reachability graph and labels."""

    graph: Graph
    net: Net
    space: ReachabilityGraph
    codes: np.ndarray
    labels: tuple[str, ...]
    #: a path of ``space`` (its transitions) -> the firing sequence of ``net`` it stands for
    expand: Callable[[Sequence[int]], tuple[list[int], int]] = _whole
    #: what the reduction did (see the ``reduce`` parameter of :func:`check_fsm_equivalence`)
    reduction: Mapping[str, object] | None = None

    @property
    def lts(self) -> LTS:
        return _lts(self.space, self.codes, self.labels)


def _left(deadline: float | None) -> float | None:
    """The seconds left before ``deadline`` (at least a millisecond), or ``None``."""
    return None if deadline is None else max(deadline - time.monotonic(), 1e-3)


def _explore(graph: Graph, specs: Mapping[str, Sequence[str]], max_states: int | None,
             deadline: float | None, reduce: bool, activity: bool = False) -> _Side:
    """Compile ``graph`` and explore it, reduced (keeping branching bisimilarity under the
    labels of ``specs``) when ``reduce``; ``activity``: the activity invariant will be
    checked on the states found, so steps that move activity are never taken eagerly.
    ``deadline`` (of :func:`time.monotonic`) bounds the whole exploration."""
    if not isinstance(graph, Graph):
        raise CheckError(f"expected a Graph; got {type(graph).__name__}")
    net = compile_graph(graph, colours=True)
    seen = {label: frozenset().union(*(observe(net, s) for s in group))
            for label, group in specs.items()}
    codes, labels = _codes(net, seen)
    if not reduce:
        if deadline is None:
            space = reachability_graph(net, max_states=max_states, progress=False)
        else:
            # the vectorised explorer builds its graph after the budget has run out,
            # which can take longer than the exploration did; this search stops on time
            space, _ = confluent_graph(net, (), max_states=max_states,
                                       timeout=_left(deadline))
        return _Side(graph, net, space, codes, labels)
    watched = {h[0] for h in _holders(graph, net)} if activity else set()
    moves = np.zeros(len(net.transitions), dtype=np.bool_)
    for p in watched:
        moves[list(net.consumers[p]) + list(net.producers[p])] = True
    invisible = np.flatnonzero((codes == 0) & ~moves).tolist()
    sizes = {"places": len(net.places), "transitions": len(net.transitions)}
    # First the partial-order reduction, on a small budget: where nodes idle while others
    # hold the activity it is the smaller graph.  Then the confluence reduction, which
    # takes a compiled graph's bookkeeping eagerly, with what is left.
    probe = _POR_PROBE if max_states is None else min(_POR_PROBE, max_states)
    left = _left(deadline)
    space = reduced_graph(net, invisible, max_states=probe,
                          timeout=None if left is None else left / 4)
    tried = [{"method": "partial-order", "states": len(space), "complete": space.complete}]
    if space.complete:
        return _Side(graph, net, space, codes, labels,
                     reduction={**sizes, "method": "partial-order", "tried": tried})
    space, confluence = confluent_graph(net, invisible, max_states=max_states,
                                        timeout=_left(deadline))
    tried.append({"method": "tau-confluence", "states": len(space),
                  "complete": space.complete})

    def expand(path: Sequence[int]) -> tuple[list[int], int]:
        return expand_path(confluence, path)

    return _Side(graph, net, space, codes, labels, expand,
                 {**sizes, "method": "tau-confluence", "confluent": confluence.confluent,
                  "explored_transitions": len(net.transitions) - confluence.confluent,
                  "tried": tried})


def _stats(result: Result, started: float, *sides: _Side) -> Stats:
    """The explorations' sizes; the method of the decision, ``+reduced`` when the state
    spaces were reduced."""
    reduced = any(s.space.space.method in (REDUCED, CONFLUENT) for s in sides)
    return Stats(states=sum(len(s.space) for s in sides),
                 edges=sum(len(s.space.sources) for s in sides),
                 seconds=time.perf_counter() - started,
                 peak_bytes=max(s.space.space.peak_bytes for s in sides),
                 method=result.stats.method + ("+reduced" if reduced else ""))


def _realize(graph: ReachabilityGraph, codes: np.ndarray, labels: tuple[str, ...],
             trace: Sequence[str]) -> tuple[list[int], int, int]:
    """A shortest firing sequence showing the longest prefix of ``trace`` the graph can do:
    ``(transitions, how many labels it shows, final state)``."""
    index = {name: i for i, name in enumerate(labels)}
    want = [index.get(label, -1) for label in trace]
    start = (graph.initial, 0)
    parent: dict[tuple[int, int], tuple[tuple[int, int], int] | None] = {start: None}
    best, queue = start, deque([start])
    while queue:
        state, done = queue.popleft()
        if done > best[1]:
            best = (state, done)
        if done == len(want):
            break
        for t, nxt in graph.successors(state):
            code = int(codes[t])
            step = done if code == 0 else done + 1 if code == want[done] else -1
            if step >= 0 and (nxt, step) not in parent:
                parent[(nxt, step)] = ((state, done), t)
                queue.append((nxt, step))
    path: list[int] = []
    at = parent[best]
    while at is not None:
        previous, t = at
        path.append(t)
        at = parent[previous]
    return path[::-1], best[1], best[0]


def _offers(side: _Side, state: int) -> list[str]:
    """The visible labels the graph can do from ``state`` after internal steps only."""
    seen, todo, found = {state}, [state], set()
    while todo:
        for t, nxt in side.space.successors(todo.pop()):
            code = int(side.codes[t])
            if code:
                found.add(side.labels[code])
            elif nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return sorted(found)


def _trace(side: _Side, path: list[int], final: int) -> Trace:
    """The firing sequence of the original net behind ``path`` of the explored graph,
    replayed on the net (a reduced graph's edges stand for longer sequences)."""
    fired, cut = side.expand(path)
    if tuple(fire_sequence(side.net, fired)) != tuple(side.space.marking(final)):
        raise AssertionError(f"graph {side.graph.name!r}: the firings behind a path of the "
                             f"reduced graph end elsewhere than the path")
    return Trace(side.net, tuple(fired[:cut]), fire_sequence(side.net, fired[:cut]))


def _graph_lines(side: _Side, trace: Sequence[str]) -> tuple[Trace, list[str], list[str] | None]:
    """The graph's firings along ``trace`` (as far as it can follow), told in graph terms,
    and the labels it offers where it stops (``None`` when it follows all of it)."""
    path, shown, final = _realize(side.space, side.codes, side.labels, trace)
    found = _trace(side, path, final)
    offers = None if shown == len(trace) else _offers(side, final)
    return found, explain_trace(found), offers
