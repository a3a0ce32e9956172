"""Random FSMs translate to equivalent AFGs; a random single mutation of the AFG is either
equivalent by construction or caught by :func:`petriflow.equiv.check_fsm_equivalence`."""

from __future__ import annotations

from dataclasses import dataclass

from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.compile import FsmMapping, fsm_afg_mapping, fsm_to_afg
from petriflow.equiv import check_fsm_equivalence
from petriflow.graph import FSM, Graph

# Every state node cycles through its processing concurrently with the others, so the
# compiled net grows about twentyfold per state: three states keep an example near a second.
MAX_STATES = 3


@st.composite
def fsms(draw: st.DrawFn) -> FSM:
    n = draw(st.integers(1, MAX_STATES))
    states = [f"q{i}" for i in range(n)]
    fsm = Graph("spec").fsm("m", states=states, initial="q0")
    for _ in range(draw(st.integers(0, 3))):
        fsm.transition(draw(st.sampled_from(states)), draw(st.sampled_from(states)))
    return fsm


def reachable(fsm: FSM) -> set[str]:
    seen, todo = {fsm.initial}, [fsm.initial]
    while todo:
        s = todo.pop()
        for t in fsm.transitions:
            if t.src == s and t.dst not in seen:
                seen.add(t.dst)
                todo.append(t.dst)
    return seen


@dataclass(frozen=True)
class Mutation:
    kind: str  # "passive": not active; "rewire": to another slot; "fork": one more target
    connection: int  # index in the translated graph's connections
    slot: tuple[str, str]  # (node, slot) for rewire and fork


@settings(max_examples=8, deadline=None)
@given(fsms())
def test_random_fsms_translate_to_equivalent_afgs(fsm: FSM) -> None:
    result = check_fsm_equivalence(fsm, fsm_to_afg(fsm))
    assert result.holds, result.details


@st.composite
def mutated(draw: st.DrawFn) -> tuple[FSM, Mutation]:
    fsm = draw(fsms())
    graph = fsm_to_afg(fsm)
    slots = [(k, s.name) for k, inst in graph.nodes.items() for s in inst.spec.slots]
    index = draw(st.integers(0, len(graph.connections) - 1))
    conn = graph.connections[index]
    here = (conn.dst.owner, conn.dst.port)
    kind = draw(st.sampled_from(["passive", "rewire", "fork"]))
    others = [s for s in slots if s != here]
    if kind != "passive" and not others:
        kind = "passive"
    slot = here if kind == "passive" else draw(st.sampled_from(others))
    return fsm, Mutation(kind, index, slot)


def apply(fsm: FSM, mutation: Mutation) -> tuple[Graph, FsmMapping]:
    base = fsm_to_afg(fsm)
    g = Graph(base.name, level="afg")
    g.add_init("init")
    for k, inst in base.nodes.items():
        g.add(inst.type, k)  # type: ignore[arg-type]
    mapping = fsm_afg_mapping(fsm)
    transitions = dict(mapping.transitions)
    for i, c in enumerate(base.connections):
        dst, active = c.dst.label, True
        if i == mutation.connection and mutation.kind == "passive":
            active = False
        if i == mutation.connection and mutation.kind == "rewire":
            dst = ".".join(mutation.slot)
        made = g.connect(c.src.label, dst, active=active)
        transitions = {t: made.id if conn == c.id else conn for t, conn in transitions.items()}
        if i == mutation.connection and mutation.kind == "fork":
            g.connect(c.src.label, ".".join(mutation.slot), active=True)
    return g, FsmMapping(mapping.states, transitions)


@settings(max_examples=12, deadline=None)
@given(mutated())
def test_a_single_mutation_is_equivalent_by_construction_or_caught(
        case: tuple[FSM, Mutation]) -> None:
    fsm, mutation = case
    graph, mapping = apply(fsm, mutation)
    conn = fsm_to_afg(fsm).connections[mutation.connection]
    source = next((t.src for t in fsm.transitions
                   if fsm_afg_mapping(fsm).transitions[t.name] == conn.id), fsm.initial)
    # a mutation where activity never goes, or that moves a transition to another slot of
    # the same node, changes nothing; every other one must be caught
    harmless = source not in reachable(fsm) or (
        mutation.kind == "rewire" and mutation.slot[0] == conn.dst.owner)
    result = check_fsm_equivalence(fsm, graph, mapping)
    assert result.holds == harmless, (mutation, result.details)
    if not harmless:
        assert result.trace is not None and result.details["explanation"]
