"""Does a graph behave as its FSM?  The equivalence, then the activity invariant.

:func:`check_fsm_equivalence` compares an FSM with an AFG implementing it (label ``δ`` seen
when the activity token enters the connection of ``δ``) or with the SDF+/HFG graph the FSM
belongs to (label ``δ`` is the FSM's own firing).  Against an AFG, once the two are
equivalent, every reachable pair (marking, FSM state) of their product is checked to have
exactly one holder of activity, the right one (``_activity_invariant``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from petriflow.check import TAU, Result, Verdict, explain_trace
from petriflow.compile import FsmMapping, connection_ends, fsm_afg_mapping
from petriflow.equiv._explore import (
    Equivalence,
    _decide,
    _equivalence,
    _explore,
    _graph_lines,
    _Side,
    _stats,
    _trace,
)
from petriflow.equiv._observe import JOIN, _holders, fsm_lts
from petriflow.errors import CheckError
from petriflow.graph import FSM, Graph

__all__ = ["check_fsm_equivalence"]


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
