"""Model against model: does a graph behave as its FSM, or as another graph? (SEMANTICS.md 9)

Both sides become labelled transition systems: an FSM directly (:func:`fsm_lts`, one label
per transition), a graph through the reachability graph of its colour-level net, where an
*observation* names the firings an observer sees.  The LTSs are then compared with an
equivalence of :mod:`petriflow.check.equivalence` (branching bisimulation by default).

This module sits above :mod:`petriflow.graph`, :mod:`petriflow.compile` and
:mod:`petriflow.check` because it needs all three (an FSM, its compiled AFG, the
equivalences), which none of them may import together.

**FSM equivalence** (:func:`check_fsm_equivalence`).  Against an AFG, label ``δ`` is observed
when the firing puts the activity token (a ``+1`` token) onto the connection of ``δ``: the
emission is the moment the state is left, so between it and the target's slot the token is
"in transit into the target's node".  A firing that puts ``+1`` onto several mapped
connections at once is observed as their labels joined by ``" & "``, a step no FSM makes.
When the LTSs are equivalent, every reachable pair (marking, FSM state) of their product is
checked: exactly one holder of activity, and it is the node of the current state, or a
``+1`` token on a connection into that node, or an init port whose connections all lead
into it.  Against the SDF+ or HFG graph the FSM belongs to, label ``δ`` is the FSM's own
firing ``F/delta[δ]``.

**Observations** of :func:`check_equivalent`, one string each (the mapping file format of
``petriflow equiv`` uses the same strings):

``fsm:F.t``
    FSM ``F`` takes transition ``t``;
``enter:F.s``
    FSM ``F`` enters state ``s`` (a transition into ``s``, or its start);
``activate:k``
    node ``k`` becomes active;
``activity:C``
    a ``+1`` token is put onto connection ``C``;
``message:C``
    connection ``C`` takes a message (not ``⊥``);
``transition:NAME``
    the net transition ``NAME``, or every colour variant of the logical name ``NAME``.

A violated answer's ``details`` hold the distinguishing trace in both models' terms; its
``trace`` is the graph's firing sequence (:class:`~petriflow.check.Trace`).
"""

from __future__ import annotations

import json
import time
import tomllib
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from petriflow.check import (
    LTS,
    REDUCED,
    TAU,
    ReachabilityGraph,
    Result,
    Stats,
    Trace,
    Verdict,
    branching_bisimilar,
    explain_trace,
    reachability_graph,
    reduced_graph,
    tau_reduce,
    trace_equivalent,
    weakly_bisimilar,
)
from petriflow.check._confluence import CONFLUENT, confluent_graph, expand_path
from petriflow.compile import FsmMapping, compile_graph, connection_ends, fsm_afg_mapping
from petriflow.errors import CheckError
from petriflow.graph import FSM, Graph
from petriflow.nets import Net, fire_sequence

__all__ = [
    "EQUIVALENCES",
    "Observation",
    "check_equivalent",
    "check_fsm_equivalence",
    "fsm_lts",
    "load_mapping",
    "observe",
]

Equivalence = Literal["branching", "weak", "trace"]
EQUIVALENCES: tuple[Equivalence, ...] = ("branching", "weak", "trace")
_DECIDE: dict[str, Callable[[LTS, LTS], Result]] = {
    "branching": branching_bisimilar,
    "weak": weakly_bisimilar,
    "trace": trace_equivalent,
}
_KINDS = ("fsm", "enter", "activate", "activity", "message", "transition")
JOIN = " & "
#: The markings the partial-order reduction may explore before the confluence reduction
#: takes over.
_POR_PROBE = 5_000

#: label -> (observations in model a, observations in model b)
Observation = Mapping[str, tuple[str | Sequence[str], str | Sequence[str]]]


def fsm_lts(fsm: FSM) -> LTS:
    """The LTS of ``fsm``: its states in order (state ``i`` is ``fsm.states[i]``), the
    initial one initial, a transition labelled ``t.name`` per FSM transition ``t``.

    >>> from petriflow.graph import Graph
    >>> fsm = Graph("spec").fsm("ctl", states=["idle", "run"], initial="idle")
    >>> _ = fsm.transition("idle", "run"), fsm.transition("run", "idle", name="stop")
    >>> fsm_lts(fsm)
    LTS.from_transitions([(0, 'idle->run', 1), (1, 'stop', 0)], n_states=2, initial=0)
    """
    if not isinstance(fsm, FSM):
        raise CheckError(f"fsm_lts needs an FSM (made by Graph.fsm); got {type(fsm).__name__}")
    index = {s: i for i, s in enumerate(fsm.states)}
    return LTS.from_transitions([(index[t.src], t.name, index[t.dst]) for t in fsm.transitions],
                                n_states=len(fsm.states), initial=index[fsm.initial])


# -- observations ------------------------------------------------------------------------

def _logical(net: Net, i: int) -> str:
    t = net.transitions[i]
    return t.logical or t.name


def _place_logical(net: Net, p: int) -> str:
    place = net.places[p]
    return place.logical or place.name


def _plus(net: Net, p: int) -> bool:
    colour = net.places[p].colour
    return colour is not None and colour.endswith("+")


def _known(what: str, name: str, known: Sequence[str], net: Net) -> CheckError:
    shown = ", ".join(sorted(known)[:12]) + (", ..." if len(known) > 12 else "")
    return CheckError(f"observation names {what} {name!r}, which net {net.name!r} does not "
                      f"have; it has: {shown or 'none'}")


def observe(net: Net, spec: str) -> frozenset[int]:
    """The transitions of ``net`` (indices) that the observation ``spec`` sees.

    ``spec`` is one of the strings of the module documentation (``activate:k`` ...); a
    name the net lacks is refused, listing the names it has.

    >>> from petriflow.compile import compile_graph, fsm_to_afg
    >>> from petriflow.graph import Graph
    >>> fsm = Graph("spec").fsm("ctl", states=["idle", "run"], initial="idle")
    >>> _ = fsm.transition("idle", "run")
    >>> net = compile_graph(fsm_to_afg(fsm), colours=True)
    >>> sorted(net.transitions[t].name for t in observe(net, "activate:run"))
    ['run.s_idle_to_run/fire[idle.e_idle_to_run->run.s_idle_to_run][E+;inactive]']
    """
    kind, sep, target = spec.partition(":")
    if not sep or kind not in _KINDS or not target:
        raise CheckError(f"observation {spec!r} is not KIND:TARGET; kinds are: "
                         f"{', '.join(_KINDS)}")
    ts = range(len(net.transitions))
    names = {p.name: i for i, p in enumerate(net.places)}
    if kind in ("fsm", "enter"):
        machine, dot, item = target.partition(".")
        if not dot:
            what = "TRANSITION" if kind == "fsm" else "STATE"
            raise CheckError(f"observation {spec!r}: write {kind}:FSM.{what}")
        if kind == "fsm":
            head = f"{machine}/delta["
            found = frozenset(t for t in ts if _logical(net, t) == f"{head}{item}]")
            if not found:
                known = [_logical(net, t)[len(head):-1] for t in ts
                         if _logical(net, t).startswith(head)]
                raise _known("FSM transition", target, known, net)
            return found
        head = f"{machine}/state["
        place = names.get(f"{head}{item}]")
        if place is None:
            known = [p.name[len(head):-1] for p in net.places if p.name.startswith(head)]
            raise _known("FSM state", target, known, net)
        return frozenset(t for t in ts if any(p == place for p, _ in net.post[t]))
    if kind == "activate":
        on, off = names.get(f"{target}/active"), names.get(f"{target}/inactive")
        if on is None or off is None:
            known = [p.element or "" for p in net.places if p.role == "active"]
            raise _known("active node", target, known, net)
        return frozenset(t for t in ts if any(p == off for p, _ in net.pre[t])
                         and any(p == on for p, _ in net.post[t]))
    if kind in ("activity", "message"):
        if f"{target}/enabled" not in names:
            known = sorted({p.element or "" for p in net.places if p.role == "buf"})
            raise _known("connection", target, known, net)
        if kind == "activity":
            places = {p for p in range(len(net.places))
                      if _place_logical(net, p) == f"{target}/in" and _plus(net, p)}
            return frozenset(t for t in ts if any(p in places for p, _ in net.post[t]))
        return frozenset(t for t in ts if _logical(net, t) == f"{target}/i"
                         and net.transitions[t].colour != "⊥")
    found = frozenset(t for t in ts if net.transitions[t].name == target
                      or _logical(net, t) == target)
    if not found:
        raise _known("transition", target, [t.name for t in net.transitions], net)
    return found


def _codes(net: Net, seen: Mapping[str, frozenset[int]]) -> tuple[np.ndarray, tuple[str, ...]]:
    """Per transition its label index (0: internal), and the label table."""
    per: list[list[str]] = [[] for _ in net.transitions]
    for label, ts in seen.items():
        for t in ts:
            per[t].append(label)
    table: dict[str, int] = {TAU: 0}
    codes = np.zeros(len(net.transitions), dtype=np.int64)
    for t, labels in enumerate(per):
        if labels:
            codes[t] = table.setdefault(JOIN.join(sorted(labels)), len(table))
    return codes, tuple(table)


def _lts(graph: ReachabilityGraph, codes: np.ndarray, labels: tuple[str, ...]) -> LTS:
    return LTS(len(graph), graph.initial, graph.sources, codes[graph.transitions], graph.targets,
               labels, complete=graph.complete, reason=graph.space.reason)


# -- traces in both models' terms --------------------------------------------------------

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


def _fsm_walk(fsm: FSM, trace: Sequence[str]) -> list[str]:
    """The FSM's run along ``trace``, one line per step, up to the first it cannot take."""
    state, lines = fsm.initial, [f"starts in {fsm.initial}"]
    for label in trace:
        t = next((x for x in fsm.transitions if x.name == label and x.src == state), None)
        if t is None:
            lines.append(f"cannot take {label} in state {state}")
            break
        lines.append(f"takes {label}: {t.src} -> {t.dst}")
        state = t.dst
    return lines


# -- the checks --------------------------------------------------------------------------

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
    #: what the reduction did (module documentation of :func:`check_equivalent`)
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


def _graph_lines(side: _Side, trace: Sequence[str]) -> tuple[Trace, list[str], list[str] | None]:
    """The graph's firings along ``trace`` (as far as it can follow), told in graph terms,
    and the labels it offers where it stops (``None`` when it follows all of it)."""
    path, shown, final = _realize(side.space, side.codes, side.labels, trace)
    found = _trace(side, path, final)
    offers = None if shown == len(trace) else _offers(side, final)
    return found, explain_trace(found), offers


def check_fsm_equivalence(fsm: FSM, graph: Graph, mapping: FsmMapping | None = None, *,
                          equivalence: Equivalence = "branching",
                          max_states: int | None = None,
                          timeout: float | None = None, reduce: bool = True) -> Result:
    """Whether ``graph`` behaves as ``fsm`` (SEMANTICS.md section 9).

    Parameters
    ----------
    fsm
        The machine.
    graph
        An AFG implementing it (say, :func:`~petriflow.compile.fsm_to_afg`'s), or the SDF+
        or HFG graph ``fsm`` belongs to (then label ``δ`` is the FSM's firing of ``δ``, and
        only the equivalence is checked).
    mapping
        For an AFG: which node stands for which state and which connection for which
        transition.  ``None``: the names :func:`~petriflow.compile.fsm_to_afg` gives (its
        literal construction when the graph has no node for the initial state).
    equivalence
        ``"branching"`` (bisimulation), ``"weak"`` or ``"trace"``.
    max_states, timeout
        Budgets of the exploration; when one runs out the answer is inconclusive.
    reduce
        Explore the graph's net reduced so that it stays branching bisimilar to the full
        one: first the partial-order reduction (:func:`~petriflow.check.reduced_graph`) on
        a budget of 5,000 markings (the fetch-cube machine of figure 4.10: about 1,200
        instead of some 10^10), then, where that does not finish, the tau-confluence
        reduction of :mod:`petriflow.check._confluence` (the fetch-and-delivery mission:
        1,530 markings).  ``details["reduction"]`` says, per graph, its places and
        transitions, how many transitions were taken eagerly, the markings each method
        explored and which decided.  The firing sequences shown are real ones of the
        original net (replayed on it), but not always the shortest.  ``timeout`` bounds
        the whole check.

    Returns
    -------
    Result
        ``property="fsm-equivalence"``.  When violated, ``details`` has ``"trace"`` (the
        labels), ``"side"`` (``"fsm"`` or ``"graph"``: which one can do ``"label"`` after
        the rest), ``"fsm_trace"`` and ``"graph_trace"`` (the same run told in each
        model's terms), ``"explanation"``; a broken activity invariant gives
        ``"invariant"`` instead of ``"side"``.  ``trace`` is the graph's firing sequence.

    Examples
    --------
    >>> from petriflow.compile import fsm_to_afg
    >>> from petriflow.graph import Graph
    >>> fsm = Graph("spec").fsm("ctl", states=["idle", "run"], initial="idle")
    >>> _ = fsm.transition("idle", "run"), fsm.transition("run", "idle")
    >>> check_fsm_equivalence(fsm, fsm_to_afg(fsm)).holds
    True
    """
    _equivalence(equivalence)  # refuse a bad name before compiling anything
    if not isinstance(fsm, FSM):
        raise CheckError(f"check_fsm_equivalence needs an FSM; got {type(fsm).__name__}")
    if not isinstance(graph, Graph):
        raise CheckError(f"check_fsm_equivalence needs a Graph; got {type(graph).__name__}")
    clash = next((t.name for t in fsm.transitions if t.name == TAU or JOIN in t.name), None)
    if clash is not None:
        raise CheckError(f"FSM {fsm.name!r}: transition {clash!r} cannot be a label (the "
                         f"internal label is {TAU!r}, and {JOIN!r} joins simultaneous "
                         f"labels); rename it with transition(..., name=...)")
    started = time.perf_counter()
    deadline = None if timeout is None else time.monotonic() + timeout
    own = graph.fsms.get(fsm.name) is fsm
    if own:
        if mapping is not None:
            raise CheckError(f"FSM {fsm.name!r} belongs to graph {graph.name!r}: its "
                             f"transitions are observed directly, so give no mapping")
        specs = {t.name: [f"fsm:{fsm.name}.{t.name}"] for t in fsm.transitions}
    else:
        if not graph.at_least("afg"):
            raise CheckError(f"graph {graph.name!r} is level {graph.level!r} and FSM "
                             f"{fsm.name!r} is not one of its FSMs; compare an FSM with an AFG "
                             f"or with the graph it belongs to")
        if mapping is None:
            literal = fsm_afg_mapping(fsm).states[fsm.initial] not in graph.nodes
            mapping = fsm_afg_mapping(fsm, literal=literal)
        _check_mapping(fsm, graph, mapping)
        specs = {t: [f"activity:{c}"] for t, c in mapping.transitions.items()}
    side = _explore(graph, specs, max_states, deadline, reduce, activity=not own)
    answer = _decide(equivalence, fsm_lts(fsm), side.lts)
    stats = _stats(answer, started, side)
    details: dict[str, object] = {"equivalence": equivalence}
    if reduce:
        details["reduction"] = {"graph": side.reduction}
    if answer.inconclusive:
        return Result("fsm-equivalence", Verdict.INCONCLUSIVE, stats,
                      reason=f"graph {graph.name!r}: {answer.reason}", details=details)
    if answer.violated:
        labels = tuple(str(x) for x in answer.details["trace"])  # type: ignore[attr-defined]
        who = "fsm" if answer.details["side"] == "left" else "graph"
        found, lines, offers = _graph_lines(side, labels)
        label = str(answer.details["label"])
        details.update(trace=labels, side=who, label=label, fsm_trace=_fsm_walk(fsm, labels),
                       graph_trace=lines, graph_transitions=list(found.names),
                       graph_offers=offers or [],
                       explanation=_explain(labels, who, label, fsm.name, graph.name, offers,
                                            str(answer.details["explanation"])))
        return Result("fsm-equivalence", Verdict.VIOLATED, stats, trace=found, details=details)
    if own:
        return Result("fsm-equivalence", Verdict.HOLDS, stats, details=details)
    if mapping is None:
        raise AssertionError("an AFG comparison without its mapping")
    broken = _activity_invariant(fsm, side, mapping)
    stats = _stats(answer, started, side)
    if broken is None:
        return Result("fsm-equivalence", Verdict.HOLDS, stats, details=details)
    path, final, state, message = broken
    found = _trace(side, path, final)
    labels = tuple(side.labels[int(side.codes[t])] for t in path if side.codes[t])
    details.update(trace=labels, invariant=message, fsm_trace=_fsm_walk(fsm, labels),
                   graph_trace=explain_trace(found), graph_transitions=list(found.names),
                   explanation=f"after {'·'.join(labels) or 'the start'} the FSM is in "
                               f"{state}, but {message}")
    return Result("fsm-equivalence", Verdict.VIOLATED, stats, trace=found, details=details)


def _explain(labels: Sequence[str], who: str, label: str, a: str, b: str,
             offers: Sequence[str] | None, game: str) -> str:
    names = {"fsm": f"FSM {a!r}", "graph": f"graph {b!r}"}
    other = names["graph" if who == "fsm" else "fsm"]
    before = labels[:-1] if label != TAU else labels
    if label == TAU:
        return (f"after {'·'.join(before) or 'the start'}, {names[who]} can take an internal "
                f"step that changes what it can do next, and {other} cannot match it")
    instead = ""
    if who == "fsm" and offers is not None:
        instead = (f" (it can do {' or '.join(offers)} instead)" if offers
                   else " (it can do nothing visible)")
    elif who == "fsm":
        # the graph has the trace, but not from every state its internal choices reach
        game = game[game.find("(the game:"):] if "(the game:" in game else ""
        told = game.replace("the left side", names["fsm"]).replace("the right side",
                                                                     names["graph"])
        instead = f" in every state its internal steps may reach {told}".rstrip()
    return (f"after {'·'.join(before) or 'the start'}, {names[who]} can do {label} and "
            f"{other} cannot{instead}")


def _check_mapping(fsm: FSM, graph: Graph, mapping: FsmMapping) -> None:
    if not isinstance(mapping, FsmMapping):
        raise CheckError(f"mapping must be an FsmMapping; got {type(mapping).__name__}")
    inits = {"*" + p.name for p in graph.ports.values() if p.init}
    for kind, given, expected in (("state", mapping.states, fsm.states),
                                  ("transition", mapping.transitions,
                                   [t.name for t in fsm.transitions])):
        missing = [x for x in expected if x not in given]
        extra = [x for x in given if x not in expected]
        if missing or extra:
            what = (f"lacks {kind} {missing[0]!r}" if missing
                    else f"names {kind} {extra[0]!r}, which FSM {fsm.name!r} does not have")
            raise CheckError(f"the mapping of FSM {fsm.name!r} onto graph {graph.name!r} {what}; "
                             f"its {kind}s are: {', '.join(expected)}")
    for state, node in mapping.states.items():
        if node not in graph.nodes and node not in inits:
            raise CheckError(f"the mapping puts state {state!r} on {node!r}, which is neither "
                             f"a node nor an init port of graph {graph.name!r}; its nodes are: "
                             f"{', '.join(graph.nodes)}; its init ports: "
                             f"{', '.join(sorted(inits)) or 'none'}")
    ids = {c.id for c in graph.connections}
    for t, conn in mapping.transitions.items():
        if conn not in ids:
            raise CheckError(f"the mapping puts transition {t!r} on connection {conn!r}, which "
                             f"graph {graph.name!r} does not have; its connections are: "
                             f"{', '.join(sorted(ids))}")


def _activity_invariant(fsm: FSM, side: _Side, mapping: FsmMapping,
                        ) -> tuple[list[int], int, str, str] | None:
    """The first (breadth-first) reachable (marking, state) that breaks the invariant:
    ``(firing sequence, final state, FSM state, what is wrong)``, or ``None``.

    The product of the reachability graph and the FSM is explored level by level with
    arrays: a pair is ``graph state * len(states) + FSM state``."""
    net, space, graph = side.net, side.space, side.graph
    inits = {"*" + p.name for p in graph.ports.values() if p.init}
    holders = _holders(graph, net)
    into: dict[str, set[str]] = {}
    for c in graph.connections:
        if c.active and c.src.owner in inits:
            into.setdefault(c.src.owner, set()).add(_target(c.id))
    states = list(fsm.states)
    k = len(states)
    # fits[h, s]: holder h alone is right while the FSM is in state s
    fits = np.zeros((len(holders) + 1, k), dtype=np.bool_)
    for h, (_, kind, element) in enumerate(holders):
        for s, state in enumerate(states):
            node = mapping.states[state]
            fits[h, s] = ((element == node and kind in ("node", "port"))
                          or (kind == "connection" and _target(element) == node)
                          or (kind == "port" and into.get(element) == {node}))
    columns = np.array([h[0] for h in holders], dtype=np.int64)
    held = space.markings[:, columns] > 0
    count = held.sum(axis=1)
    single = np.where(count == 1, held.argmax(axis=1), len(holders))
    ok_at = fits[single]  # (graph states, FSM states)
    by_label = {label: i for i, label in enumerate(side.labels)}
    src_of = np.full(len(side.labels), -1, dtype=np.int64)
    dst_of = np.full(len(side.labels), -1, dtype=np.int64)
    for delta in fsm.transitions:
        code = by_label.get(delta.name)
        if code is not None:
            src_of[code], dst_of[code] = states.index(delta.src), states.index(delta.dst)
    edge_code = side.codes[space.transitions]
    starts = np.searchsorted(space.sources, np.arange(len(space) + 1))
    frontier = np.array([space.initial * k + states.index(fsm.initial)], dtype=np.int64)
    parent: dict[int, tuple[int, int]] = {}
    seen = np.zeros(len(space) * k, dtype=np.bool_)
    seen[frontier] = True
    while len(frontier):
        g, f = frontier // k, frontier % k
        bad = np.flatnonzero(~ok_at[g, f])
        if len(bad):
            pair = int(frontier[bad[0]])
            path: list[int] = []
            while pair in parent:
                pair, t = parent[pair]
                path.append(t)
            at, current = int(g[bad[0]]), states[int(f[bad[0]])]
            return path[::-1], at, current, _wrong(holders, held[at], mapping.states[current])
        lo, hi = starts[g], starts[g + 1]
        counts = hi - lo
        edges = np.repeat(lo - np.cumsum(counts) + counts, counts) + np.arange(counts.sum())
        from_pair = np.repeat(frontier, counts)
        from_fsm = np.repeat(f, counts)
        code = edge_code[edges]
        after = np.where(code == 0, from_fsm,
                         np.where(src_of[code] == from_fsm, dst_of[code], -1))
        keep = after >= 0  # a step the FSM cannot make: the equivalence has ruled it out
        pairs = space.targets[edges[keep]] * k + after[keep]
        fresh, first = np.unique(pairs, return_index=True)
        new = ~seen[fresh]
        fresh, first = fresh[new], first[new]
        seen[fresh] = True
        via_pair = from_pair[keep][first]
        via_t = space.transitions[edges[keep]][first]
        parent.update(zip(fresh.tolist(), zip(via_pair.tolist(), via_t.tolist(), strict=True),
                          strict=True))
        frontier = fresh
    return None


def _holders(graph: Graph, net: Net) -> list[tuple[int, str, str]]:
    """The places that hold activity, as ``(place, kind, element)``: active places of
    nodes, unfired init ports, and the ``+1`` colour of connections in transit."""
    inits = {"*" + p.name for p in graph.ports.values() if p.init}
    holders: list[tuple[int, str, str]] = []
    for i, p in enumerate(net.places):
        role = (p.logical or p.name).rpartition("/")[2]
        if p.role == "active" and p.element is not None:
            holders.append((i, "node", p.element))
        elif p.role == "enabled" and p.element in inits:
            holders.append((i, "port", p.element))
        elif role in ("in", "buf", "out") and _plus(net, i) and p.element is not None:
            holders.append((i, "connection", p.element))
    return holders


def _wrong(holders: list[tuple[int, str, str]], held: np.ndarray, node: str) -> str:
    have = [holders[j] for j in np.flatnonzero(held)]
    if len(have) != 1:
        shown = ", ".join(_holder(h) for h in have) or "nothing"
        return f"{len(have)} elements hold activity ({shown}); exactly one should"
    return f"{_holder(have[0])} holds the activity, not {node} or a connection into it"


def _target(connection: str) -> str:
    return connection_ends(connection)[1][0]


def _holder(h: tuple[int, str, str]) -> str:
    _, kind, element = h
    return {"node": f"node {element} (active)", "port": f"init port {element} (not fired)",
            "connection": f"connection {element} (+1 in transit)"}[kind]


# -- model against model -----------------------------------------------------------------

def _specs(mapping: Observation) -> tuple[dict[str, list[str]], dict[str, list[str]]]:
    if not isinstance(mapping, Mapping) or not mapping:
        raise CheckError("the mapping must give at least one label: {label: (observations in "
                         "a, observations in b)}")
    a: dict[str, list[str]] = {}
    b: dict[str, list[str]] = {}
    for label, pair in mapping.items():
        if not isinstance(label, str) or not label or label == TAU or JOIN in label:
            raise CheckError(f"label {label!r} must be a non-empty string, not {TAU!r}, "
                             f"without {JOIN!r}")
        if not isinstance(pair, tuple | list) or len(pair) != 2:
            raise CheckError(f"label {label!r}: give (observations in a, observations in b); "
                             f"got {pair!r}")
        for out, given, side in ((a, pair[0], "a"), (b, pair[1], "b")):
            group = [given] if isinstance(given, str) else list(given)
            if not group or not all(isinstance(x, str) for x in group):
                raise CheckError(f"label {label!r}: the observations in {side} must be one "
                                 f"string or a list of strings; got {given!r}")
            out[label] = group
    return a, b


def check_equivalent(graph_a: Graph, graph_b: Graph, mapping: Observation, *,
                     equivalence: Equivalence = "branching", max_states: int | None = None,
                     timeout: float | None = None, reduce: bool = True) -> Result:
    """Whether two graphs behave alike, each seen through its observations of ``mapping``.

    Parameters
    ----------
    graph_a, graph_b
        The models (say an SDF+ graph with its FSM, and an AFG of the same robot).
    mapping
        ``{label: (observations in a, observations in b)}``; an observation is one string
        of the module documentation or a list of them (any of them is the label).
        Everything not observed is internal.
    equivalence, max_states, timeout, reduce
        As for :func:`check_fsm_equivalence`.

    Returns
    -------
    Result
        ``property="equivalence"``; when violated ``details`` has ``"trace"``, ``"side"``
        (``"a"`` or ``"b"``), ``"label"``, ``"a_trace"``, ``"b_trace"`` (each model's
        firings told in graph terms, as far as it can follow the trace) and
        ``"explanation"``; ``trace`` is the firing sequence of the side that can do it all.
        With ``reduce``, ``details["reduction"]`` says per model (``"a"``, ``"b"``) what
        the reduction did (see :func:`check_fsm_equivalence`).

    Examples
    --------
    >>> from petriflow.compile import fsm_to_afg
    >>> from petriflow.graph import Graph
    >>> fsm = Graph("spec").fsm("ctl", states=["idle", "run"], initial="idle")
    >>> _ = fsm.transition("idle", "run"), fsm.transition("run", "idle")
    >>> one, two = fsm_to_afg(fsm), fsm_to_afg(fsm, name="again")
    >>> check_equivalent(one, two, {"run": ("activate:run", "activate:run")}).holds
    True
    """
    _equivalence(equivalence)  # refuse a bad name before compiling anything
    specs_a, specs_b = _specs(mapping)
    started = time.perf_counter()
    deadline = None if timeout is None else time.monotonic() + timeout
    a = _explore(graph_a, specs_a, max_states, deadline, reduce)
    details: dict[str, object] = {"equivalence": equivalence}
    if not a.space.complete:
        # the answer is inconclusive whatever b does: b is not explored
        if reduce:
            details["reduction"] = {"a": a.reduction}
        return Result("equivalence", Verdict.INCONCLUSIVE,
                      _stats(Result("equivalence", Verdict.INCONCLUSIVE), started, a),
                      reason=f"the left LTS is incomplete ({a.space.space.reason}); graph "
                             f"{graph_b.name!r} was not explored", details=details)
    b = _explore(graph_b, specs_b, max_states, deadline, reduce)
    answer = _decide(equivalence, a.lts, b.lts)
    stats = _stats(answer, started, a, b)
    if reduce:
        details["reduction"] = {"a": a.reduction, "b": b.reduction}
    if answer.inconclusive:
        return Result("equivalence", Verdict.INCONCLUSIVE, stats, reason=answer.reason,
                      details=details)
    if answer.holds:
        return Result("equivalence", Verdict.HOLDS, stats, details=details)
    labels = tuple(str(x) for x in answer.details["trace"])  # type: ignore[attr-defined]
    who = "a" if answer.details["side"] == "left" else "b"
    label = str(answer.details["label"])
    trace_a, lines_a, offers_a = _graph_lines(a, labels)
    trace_b, lines_b, offers_b = _graph_lines(b, labels)
    names = {"a": f"graph {graph_a.name!r}", "b": f"graph {graph_b.name!r}"}
    before = labels if label == TAU else labels[:-1]
    other = names["b" if who == "a" else "a"]
    doing = ("an internal step that changes what it can do next" if label == TAU
             else label)
    game = ""
    if (offers_b if who == "a" else offers_a) is None:
        # the other side has the trace too, but not from every state it may reach
        told = str(answer.details["explanation"])
        told = told[told.find("(the game:"):] if "(the game:" in told else ""
        game = (" in every state its internal steps may reach "
                + told.replace("the left side", names["a"]).replace("the right side",
                                                                   names["b"])).rstrip()
    details.update(trace=labels, side=who, label=label, a_trace=lines_a, b_trace=lines_b,
                   a_transitions=list(trace_a.names), b_transitions=list(trace_b.names),
                   explanation=f"after {'·'.join(before) or 'the start'}, {names[who]} can do "
                               f"{doing} and {other} cannot{game}")
    return Result("equivalence", Verdict.VIOLATED, stats,
                  trace=trace_a if who == "a" else trace_b, details=details)


def _short(value: object) -> str:
    """``repr(value)`` of a value read from a file, cut to one readable piece."""
    shown = repr(value)
    return shown if len(shown) <= 80 else f"{shown[:70]}... ({len(shown)} characters)"


def load_mapping(path: str | Path) -> tuple[dict[str, tuple[list[str], list[str]]],
                                            Equivalence | None]:
    """Read a mapping file of ``petriflow equiv``: ``(mapping, equivalence or None)``.

    The file is JSON (``.json``) or TOML (``.toml``) with a table ``labels``: per label, ``a``
    and ``b``, each an observation string or a list of them; an optional top-level
    ``equivalence`` (``"branching"``, ``"weak"``, ``"trace"``).  In TOML::

        equivalence = "trace"
        [labels.fetched]
        a = "fsm:ctl.fetch->deliver"
        b = ["activate:deliver"]
    """
    path = Path(path)
    if path.suffix.lower() not in (".json", ".toml"):
        raise CheckError(f"mapping file {str(path)!r}: unknown suffix {path.suffix!r}; "
                         f"give a .json or .toml file")
    try:
        raw = path.read_bytes()
    except OSError as error:
        raise CheckError(f"cannot read mapping file {str(path)!r}: {error.strerror}") from error
    try:
        text = raw.decode("utf-8-sig")  # a byte-order mark, as some editors write, is fine
    except UnicodeDecodeError as error:
        raise CheckError(f"mapping file {str(path)!r} is not UTF-8 text: byte "
                         f"{raw[error.start]:#04x} at offset {error.start} cannot be decoded; "
                         f"save the file as UTF-8") from None
    try:
        data = json.loads(text) if path.suffix.lower() == ".json" else tomllib.loads(text)
    except (ValueError, RecursionError) as error:
        # ValueError: the decoders' own errors, and ints beyond Python's 4300 digits
        reason = str(error).partition("\n")[0]
        if isinstance(error, RecursionError):
            reason = "it nests too deeply"
        elif "integer string conversion" in reason:
            reason = "it holds a number of more than 4300 digits"
        raise CheckError(f"mapping file {str(path)!r} is not valid "
                         f"{path.suffix[1:].upper()}: {reason}") from None
    if not isinstance(data, dict) or not isinstance(data.get("labels"), dict):
        raise CheckError(f"mapping file {str(path)!r} needs a table 'labels': "
                         f"{{label: {{a: observation, b: observation}}}}")
    unknown = sorted(set(data) - {"labels", "equivalence"})
    if unknown:
        raise CheckError(f"mapping file {str(path)!r}: unknown key {unknown[0]!r}; keys are: "
                         f"labels, equivalence")
    equivalence = data.get("equivalence")
    if equivalence is not None and equivalence not in EQUIVALENCES:
        raise CheckError(f"mapping file {str(path)!r}: equivalence {_short(equivalence)} is "
                         f"unknown; choose one of: {', '.join(EQUIVALENCES)}")
    mapping: dict[str, tuple[list[str], list[str]]] = {}
    for label, entry in data["labels"].items():
        if not isinstance(entry, dict) or set(entry) != {"a", "b"}:
            raise CheckError(f"mapping file {str(path)!r}: label {label!r} needs exactly the "
                             f"keys a and b; got {_short(entry)}")
        pair = []
        for side in ("a", "b"):
            given = entry[side]
            group = [given] if isinstance(given, str) else given
            if not isinstance(group, list) or not group or not all(
                    isinstance(x, str) for x in group):
                raise CheckError(f"mapping file {str(path)!r}: label {label!r}, {side}: give "
                                 f"an observation string or a list of them; got "
                                 f"{_short(given)}")
            pair.append(group)
        mapping[label] = (pair[0], pair[1])
    return mapping, equivalence
