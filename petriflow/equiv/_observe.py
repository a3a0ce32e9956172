"""What an observer sees: the LTS of an FSM, and the labelled firings of a graph's net.

:func:`fsm_lts` makes an FSM's LTS directly; :func:`observe` finds the transitions of a
compiled net that an observation string (:mod:`petriflow.equiv` lists them) sees, and
``_codes``/``_lts`` turn a reachability graph with those observations into an LTS (a firing
seen by several labels at once is one label, theirs joined by :data:`JOIN`).  ``_holders``
names the places that hold activity, which the activity invariant watches.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from petriflow.check import LTS, TAU, ReachabilityGraph
from petriflow.errors import CheckError
from petriflow.graph import FSM, Graph
from petriflow.nets import Net

__all__ = ["JOIN", "fsm_lts", "observe"]

JOIN = " & "
_KINDS = ("fsm", "enter", "activate", "activity", "message", "transition")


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

    ``spec`` is one of the strings that :mod:`petriflow.equiv` documents (``activate:k``
    ...); a name the net lacks is refused, listing the names it has.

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
