"""Tests of petriflow/compile/_fsm_afg.py: the FSM -> AFG construction of section 7.2.1."""

from __future__ import annotations

import pytest

from petriflow.compile import FsmMapping, compile_graph, fsm_afg_mapping, fsm_to_afg
from petriflow.errors import CompileError
from petriflow.graph import FSM, Graph


def machine() -> FSM:
    fsm = Graph("spec").fsm("ctl", states=["s0", "go on", "2nd"], initial="s0")
    fsm.transition("s0", "go on")
    fsm.transition("s0", "2nd")
    fsm.transition("go on", "go on", name="again")
    fsm.transition("2nd", "s0", name="back")
    return fsm


def test_own_translation_has_a_node_for_s0_fed_by_init() -> None:
    g = fsm_to_afg(machine())
    assert g.level == "afg" and g.name == "ctl_afg"
    assert list(g.nodes) == ["s0", "go_on", "x2nd"]
    assert [c.id for c in g.connections] == [
        "*init->s0.s_init", "s0.e_s0_to_go_on->go_on.s_s0_to_go_on",
        "s0.e_s0_to_2nd->x2nd.s_s0_to_2nd", "go_on.e_again->go_on.s_again",
        "x2nd.e_back->s0.s_back"]
    assert all(c.active for c in g.connections)
    assert g.ports["init"].init


def test_state_nodes_carry_the_state_contract_and_one_exclusive_group() -> None:
    g = fsm_to_afg(machine())
    spec = g.nodes["s0"].spec
    assert spec.activity == "state" and spec.has_process and not spec.inputs
    assert [e.name for e in spec.events] == ["e_s0_to_go_on", "e_s0_to_2nd"]
    assert {e.group for e in spec.events} == {"choice"}
    assert all(e.triggered_by == ("process",) for e in spec.events)
    assert sorted(s.name for s in spec.slots) == ["s_back", "s_init"]


def test_the_compiled_state_node_fires_events_only_while_active() -> None:
    net = compile_graph(fsm_to_afg(machine()), colours=True)
    fires = [t.name for t in net.transitions if t.role == "fire" and t.element is not None
             and t.element.startswith("s0.e_")]
    assert len(fires) == 2
    assert fires and all(name.endswith("[active]") for name in fires)


def test_literal_translation_lets_init_stand_for_s0() -> None:
    fsm = Graph("spec").fsm("m", states=["s0", "a", "b"], initial="s0")
    fsm.transition("s0", "a")
    fsm.transition("s0", "b")
    g = fsm_to_afg(fsm, literal=True, name="lit")
    assert g.name == "lit" and list(g.nodes) == ["a", "b"]
    assert [c.id for c in g.connections] == ["*init->a.s_s0_to_a", "*init->b.s_s0_to_b"]


def test_mapping_names_what_the_graph_has() -> None:
    fsm = machine()
    g = fsm_to_afg(fsm)
    mapping = fsm_afg_mapping(fsm)
    assert set(mapping.states.values()) == set(g.nodes)
    assert set(mapping.transitions.values()) == {c.id for c in g.connections} - {
        "*init->s0.s_init"}
    assert mapping == FsmMapping(dict(mapping.states), dict(mapping.transitions))
    assert hash(mapping) == hash(fsm_afg_mapping(fsm))
    assert eval(repr(mapping)) == mapping


def test_refusals_name_what_is_wrong() -> None:
    with pytest.raises(CompileError, match="transition 'back' re-enters the initial state"):
        fsm_to_afg(machine(), literal=True)
    with pytest.raises(CompileError, match="needs an FSM"):
        fsm_to_afg("ctl")  # type: ignore[arg-type]
    with pytest.raises(CompileError, match="must map names to names"):
        FsmMapping({"a": 1}, {})  # type: ignore[dict-item]
