"""An FSM as an activity flow graph: the construction of section 7.2.1 (SEMANTICS.md section 9).

The dissertation's construction: a graph event ``*E1`` that emits the first activity token
and stands for the initial state ``s0``, a node ``vk`` per other state, and per transition
``δt = (si, sj)`` an active connection from an event ``iEt`` of ``vi`` (or from ``*E1`` when
``si = s0``) to a slot ``jSt`` of ``vj``.  A state node is a source whose processing may
trigger one of its outgoing events per run (the events are one exclusive group) and does so
only while active (``activity="state"``).

That construction is right when ``s0`` is a pseudo-state (one outgoing transition, never
re-entered): otherwise ``*E1`` activates every successor of ``s0`` at once.  petriflow's own
translation (the default) therefore also makes a node for ``s0`` and lets ``init`` activate
it; ``literal=True`` gives the dissertation's.

Names (stable; :func:`fsm_afg_mapping` gives them without building the graph): the graph
``<fsm>_afg`` has the init port ``*init``; the node of state ``s`` is ``s`` made an
identifier (``go to wall`` -> ``go_to_wall``); transition ``t`` is the event ``e_<t>`` of
its source's node and the slot ``s_<t>`` of its target's node (``a->b`` -> ``e_a_to_b``);
the slot of ``s0``'s node fed by ``*init`` is ``s_init``.  Clashes get a ``_2``, ``_3``
suffix, in the order of the FSM's states and transitions.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from petriflow.errors import CompileError
from petriflow.graph import FSM, Event, Graph, Node, Slot

__all__ = ["FsmMapping", "fsm_afg_mapping", "fsm_to_afg"]

INIT = "init"
_GROUP = "choice"


@dataclass(frozen=True, slots=True, init=False, eq=False, repr=False)
class FsmMapping:
    """Where an FSM lives in an activity flow graph.

    ``states`` maps each FSM state to the id of the node that is active while the FSM is in
    it, or to an init port ``"*name"`` (the state the graph is in before that port fires,
    as ``s0`` in the dissertation's construction); ``transitions`` maps each FSM transition
    to the id of the active connection its activity token crosses.

    >>> FsmMapping({"idle": "*init", "run": "run"}, {"idle->run": "*init->run.s_go"})
    FsmMapping(states={'idle': '*init', 'run': 'run'}, transitions={'idle->run': '*init->run.s_go'})
    """

    states: Mapping[str, str]
    transitions: Mapping[str, str]

    def __init__(self, states: Mapping[str, str], transitions: Mapping[str, str]) -> None:
        for what, given in (("states", states), ("transitions", transitions)):
            if not isinstance(given, Mapping) or not all(
                    isinstance(k, str) and isinstance(v, str) for k, v in given.items()):
                raise CompileError(f"FsmMapping {what} must map names to names (str -> str); "
                                   f"got {given!r}")
        object.__setattr__(self, "states", MappingProxyType(dict(states)))
        object.__setattr__(self, "transitions", MappingProxyType(dict(transitions)))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, FsmMapping):
            return NotImplemented
        return (dict(self.states), dict(self.transitions)) == (dict(other.states),
                                                              dict(other.transitions))

    def __hash__(self) -> int:
        return hash((tuple(self.states.items()), tuple(self.transitions.items())))

    def __repr__(self) -> str:
        return f"FsmMapping(states={dict(self.states)!r}, transitions={dict(self.transitions)!r})"


def _ident(name: str) -> str:
    word = re.sub(r"\W+", "_", name.replace("->", "_to_")).strip("_") or "x"
    return word if not word[0].isdigit() else f"x{word}"


def _unique(names: Iterable[str], taken: Iterable[str] = ()) -> list[str]:
    used, out = set(taken), []
    for name in names:
        base, label, n = _ident(name), _ident(name), 2
        while label in used:
            label, n = f"{base}_{n}", n + 1
        used.add(label)
        out.append(label)
    return out


@dataclass(frozen=True, slots=True)
class _Plan:
    """The names of one translation: node per state, and per transition its two ports."""

    nodes: dict[str, str]  # state -> node id (s0 absent when literal)
    events: dict[str, str]  # transition -> event port on its source's node
    slots: dict[str, str]  # transition -> slot port on its target's node
    init_slot: str | None  # the slot of s0's node fed by *init (own translation)


def _plan(fsm: FSM, literal: bool) -> _Plan:
    if not isinstance(fsm, FSM):
        raise CompileError(f"fsm_to_afg needs an FSM (made by Graph.fsm); got "
                           f"{type(fsm).__name__}")
    if literal:
        into = next((t for t in fsm.transitions if t.dst == fsm.initial), None)
        if into is not None:
            raise CompileError(f"FSM {fsm.name!r}: transition {into.name!r} re-enters the "
                               f"initial state {fsm.initial!r}, which the literal construction "
                               f"of section 7.2.1 has no node for; use literal=False",
                               node=fsm.name)
    states = [s for s in fsm.states if not (literal and s == fsm.initial)]
    nodes = dict(zip(states, _unique(states), strict=True))
    events: dict[str, str] = {}
    slots: dict[str, str] = {}
    ports: dict[str, set[str]] = {s: set() for s in states}
    init_slot = None
    if not literal:
        init_slot = _unique(["s_" + INIT])[0]
        ports[fsm.initial].add(init_slot)
    for t in fsm.transitions:
        if t.src in nodes:
            events[t.name] = _unique(["e_" + _ident(t.name)], ports[t.src] | {_GROUP})[0]
            ports[t.src].add(events[t.name])
        slots[t.name] = _unique(["s_" + _ident(t.name)], ports[t.dst] | {_GROUP})[0]
        ports[t.dst].add(slots[t.name])
    return _Plan(nodes, events, slots, init_slot)


def _connection(plan: _Plan, fsm: FSM, name: str) -> str:
    t = next(x for x in fsm.transitions if x.name == name)
    src = f"{plan.nodes[t.src]}.{plan.events[name]}" if t.src in plan.nodes else "*" + INIT
    return f"{src}->{plan.nodes[t.dst]}.{plan.slots[name]}"


def fsm_afg_mapping(fsm: FSM, *, literal: bool = False) -> FsmMapping:
    """The :class:`FsmMapping` of :func:`fsm_to_afg`'s graph, without building it.

    >>> from petriflow.graph import Graph
    >>> fsm = Graph("spec").fsm("ctl", states=["idle", "run"], initial="idle")
    >>> _ = fsm.transition("idle", "run")
    >>> fsm_afg_mapping(fsm, literal=True)
    FsmMapping(states={'idle': '*init', 'run': 'run'}, transitions={'idle->run': \
'*init->run.s_idle_to_run'})
    """
    plan = _plan(fsm, literal)
    states = {s: plan.nodes.get(s, "*" + INIT) for s in fsm.states}
    return FsmMapping(states, {t.name: _connection(plan, fsm, t.name) for t in fsm.transitions})


def _state_type(node_id: str, events: list[str], slots: list[str]) -> type[Node]:
    def process(self: Node) -> None:
        """Stay in the state, or trigger the event of one outgoing transition."""

    ns: dict[str, Any] = {"__doc__": f"The state node {node_id!r} of an FSM translated to an "
                                     f"AFG.", "__module__": __name__, "activity": "state",
                          "process": process}
    # one exclusive group: a run triggers at most one transition (a deterministic choice)
    ns.update({e: Event(triggered_by="process", group=_GROUP) for e in events})
    ns.update({s: Slot() for s in slots})
    return type(f"State_{node_id}", (Node,), ns)


def fsm_to_afg(fsm: FSM, *, literal: bool = False, name: str | None = None) -> Graph:
    """The activity flow graph of ``fsm`` (section 7.2.1; names in the module documentation).

    Parameters
    ----------
    fsm
        The machine; only its states, initial state and transitions matter (an AFG
        replaces the events a transition waits for by the state node's own choice).
    literal
        ``False``: petriflow's translation, a node for ``s0`` too, activated by ``*init``.
        ``True``: the dissertation's, where ``*init`` is ``s0`` and feeds ``s0``'s
        successors directly (refused when a transition re-enters ``s0``).
    name
        The graph's name (default ``<fsm name>_afg``).

    Examples
    --------
    >>> from petriflow.graph import Graph
    >>> fsm = Graph("spec").fsm("ctl", states=["idle", "run"], initial="idle")
    >>> _ = fsm.transition("idle", "run"), fsm.transition("run", "idle")
    >>> afg = fsm_to_afg(fsm)
    >>> afg.connections
    (connect(*init, idle.s_init, active=True), connect(idle.e_idle_to_run, \
run.s_idle_to_run, active=True), connect(run.e_run_to_idle, idle.s_run_to_idle, active=True))
    """
    plan = _plan(fsm, literal)
    graph = Graph(name or f"{fsm.name}_afg", level="afg")
    init = graph.add_init(INIT)
    for state, node_id in plan.nodes.items():
        events = [plan.events[t.name] for t in fsm.transitions if t.src == state]
        slots = ([plan.init_slot] if state == fsm.initial and plan.init_slot else [])
        slots += [plan.slots[t.name] for t in fsm.transitions if t.dst == state]
        graph.add(_state_type(node_id, events, slots), node_id)
    if plan.init_slot is not None:
        graph.connect(init, graph.port(plan.nodes[fsm.initial], plan.init_slot), active=True)
    for t in fsm.transitions:
        src = init if t.src not in plan.nodes else graph.port(plan.nodes[t.src],
                                                               plan.events[t.name])
        graph.connect(src, graph.port(plan.nodes[t.dst], plan.slots[t.name]), active=True)
    return graph
