"""Finite-state machines beside an SDF+ or HFG graph (SEMANTICS.md section 9).

An FSM talks to its graph only through events and slots: a transition may wait for an
event of the graph, and a state may emit events into slots of the graph on entry.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from petriflow.errors import GraphError
from petriflow.graph._ref import PortRef

if TYPE_CHECKING:
    from petriflow.graph._graph import Graph

__all__ = ["FSM", "FsmTransition"]


@dataclass(frozen=True, slots=True, repr=False)
class FsmTransition:
    """``src -> dst``, waiting for the graph event ``on`` (``None``: spontaneous)."""

    name: str
    src: str
    dst: str
    on: PortRef | None = None

    def __repr__(self) -> str:
        on = f", on={self.on!r}" if self.on is not None else ""
        return f"transition({self.src!r}, {self.dst!r}{on}, name={self.name!r})"


def _err(message: str, node: str, port: str | None, rule: str) -> GraphError:
    return GraphError(f"{message} [rule: {rule}]", node=node, port=port, rule=rule)


class FSM:
    """A finite-state machine ``(Σ, S, s0, Δ, F)``; made by :meth:`Graph.fsm`.

    >>> from petriflow.graph import Event, Graph, Node
    >>> class Detector(Node):
    ...     found = Event(triggered_by="process")
    ...     def process(self): ...
    >>> g = Graph("mission")
    >>> det = g.add(Detector, "det")
    >>> fsm = g.fsm("ctl", states=["search", "done"], initial="search", final=["done"])
    >>> fsm.transition("search", "done", on=det.found)
    transition('search', 'done', on=det.found, name='search->done')
    >>> fsm.transition("search", "lost")
    Traceback (most recent call last):
    ...
    petriflow.errors.GraphError: FSM 'ctl' has no state 'lost'; its states are: search, done \
[rule: fsm-state]
    """

    def __init__(self, graph: Graph, name: str, states: tuple[str, ...], initial: str,
                 final: tuple[str, ...]) -> None:
        if not states or len(set(states)) != len(states):
            raise _err(f"FSM {name!r} needs distinct states, got {list(states)!r}", name, None,
                       "fsm-state")
        self.graph = graph
        self.name = name
        self.states = states
        for s in (initial, *final):
            self._state(s)
        self.initial = initial
        self.final = final
        self.transitions: list[FsmTransition] = []
        self.entry: dict[str, list[PortRef]] = {s: [] for s in states}

    def __repr__(self) -> str:
        return (f"fsm({self.name!r}, states={list(self.states)!r}, initial={self.initial!r}, "
                f"final={list(self.final)!r})")

    def _state(self, state: str) -> str:
        if state not in self.states:
            raise _err(f"FSM {self.name!r} has no state {state!r}; its states are: "
                       f"{', '.join(self.states)}", self.name, None, "fsm-state")
        return state

    def _graph_ref(self, ref: object, kind: str, rule: str) -> PortRef:
        if not isinstance(ref, PortRef) or ref.graph is not self.graph:
            raise _err(f"FSM {self.name!r}: {ref!r} is not a port of graph "
                       f"{self.graph.name!r}", self.name, None, rule)
        if ref.kind != kind:
            raise _err(f"FSM {self.name!r}: {ref.label!r} is an {ref.kind}; the FSM needs "
                       f"an {kind} there", ref.owner, ref.port, rule)
        return ref

    def transition(self, src: str, dst: str, *, on: PortRef | None = None,
                   name: str | None = None) -> FsmTransition:
        """Add ``src -> dst``, taken when the graph event ``on`` arrives (or spontaneously)."""
        self._state(src)
        self._state(dst)
        if src in self.final:
            raise _err(f"FSM {self.name!r}: state {src!r} is final; no transition leaves it",
                       self.name, None, "fsm-final")
        event = None if on is None else self._graph_ref(on, "event", "fsm-trigger")
        base = name or f"{src}->{dst}"
        taken = {t.name for t in self.transitions}
        label = base
        if name is None:
            n = 2
            while label in taken:
                label, n = f"{base}#{n}", n + 1
        elif label in taken:
            raise _err(f"FSM {self.name!r} already has a transition {label!r}", self.name,
                       None, "duplicate-id")
        delta = FsmTransition(label, src, dst, event)
        self.transitions.append(delta)
        return delta

    def on_entry(self, state: str, slot: PortRef) -> None:
        """Emit an event into the graph slot ``slot`` whenever ``state`` is entered."""
        self._state(state)
        ref = self._graph_ref(slot, "slot", "fsm-emit")
        if any(r == ref for r in self.entry[state]):
            raise _err(f"FSM {self.name!r}: state {state!r} already emits into {ref.label!r}",
                       ref.owner, ref.port, "duplicate-connection")
        self.entry[state].append(ref)

    def triggers(self) -> tuple[PortRef, ...]:
        """The graph events the FSM waits for, each once, in order of first use."""
        seen: dict[str, PortRef] = {}
        for t in self.transitions:
            if t.on is not None:
                seen.setdefault(t.on.label, t.on)
        return tuple(seen.values())

    def emits(self) -> tuple[PortRef, ...]:
        """The graph slots the FSM emits into, each once."""
        seen: dict[str, PortRef] = {}
        for refs in self.entry.values():
            for r in refs:
                seen.setdefault(r.label, r)
        return tuple(seen.values())
