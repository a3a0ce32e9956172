"""petriflow.testing: strategies over the user's own node types and assert_proved."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from petriflow import Event, Graph, Input, Node, Output, node
from petriflow.compile import compile_graph
from petriflow.errors import GraphError
from petriflow.graph import conforms, load_graphs, slot
from petriflow.testing import assert_proved, graphs, messages
from tests.conftest import REPO_ROOT

FIG = REPO_ROOT / "examples" / "figure_3_17.py"
FEW = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@dataclass(frozen=True)
class Reading:
    value: float
    label: str


@node
def sensor() -> Reading: ...


class Filter(Node):
    x = Input(Reading)
    out = Output(Reading, emits="maybe")
    alarm = Event(triggered_by="process")

    def process(self, x): ...


class Logger(Node):
    x = Input(Reading, optional=True)

    @slot
    def note(self, value) -> None: ...

    def process(self, x): ...


MINE = [sensor, Filter, Logger]


def _figure() -> Graph:
    ((_, graph),) = load_graphs(FIG)
    return graph


def test_assert_proved_fails_on_figure_3_17_with_the_trace_in_graph_terms() -> None:
    with pytest.raises(AssertionError) as info:
        assert_proved(_figure(), "deadlock", "safe", prune=["relay"])
    text = str(info.value)
    assert text.startswith("graph 'figure_3_17': deadlock violated after 16 steps:")
    assert "    12. relay dropped the ⊥ (pruning): nothing goes down-stream" in text
    assert "  dead marking:" in text
    assert "node join holds its lock and waits for input on relay.out->join.x" in text
    assert "connection split.b->join.y delivered B; it waits at join.y" in text
    assert "safe" not in text  # 1-safety holds: only the violated property is told


def test_assert_proved_passes_where_the_proof_holds() -> None:
    results = assert_proved(_figure())  # as written, without forced pruning
    assert set(results) == {"deadlock", "safe"} and all(r.holds for r in results.values())


def test_an_exhausted_budget_fails_and_says_which_to_raise() -> None:
    with pytest.raises(AssertionError, match=r"reversible inconclusive .* give a larger "
                                             r"max_states or timeout"):
        assert_proved(_figure(), "reversible", max_states=3)


@pytest.mark.parametrize("call, message", [
    (lambda g: assert_proved(g, "fast"), "unknown property 'fast'"),
    (lambda g: assert_proved("graph.py"), "needs a Graph or a Net"),
    (lambda g: assert_proved(compile_graph(g), prune=["relay"]), "prune applies to graphs"),
    (lambda g: assert_proved(g, max_states=0), "max_states=0"),
])
def test_assert_proved_refuses_what_it_cannot_prove(call, message: str) -> None:
    with pytest.raises(GraphError, match=message):
        call(_figure())


@pytest.mark.parametrize("level", ["sdf+", "hfg", "afg"])
def test_random_graphs_of_each_level_use_the_users_types_and_compile(level: str) -> None:
    @FEW
    @given(graphs(MINE, level=level, max_nodes=4))
    def check(graph: Graph) -> None:
        assert graph.level == level
        assert {inst.type for inst in graph.nodes.values()} <= set(MINE)
        for nid, inst in graph.nodes.items():  # every required input is fed
            for decl in inst.spec.inputs:
                assert decl.optional or graph.incoming(graph.port(nid, decl.name))
        if level == "sdf+":  # no hybrid connection below HFG
            assert not any(c.is_hybrid for c in graph.connections)
        if level != "afg":
            assert not any(c.active for c in graph.connections)
        compile_graph(graph, colours=True)

    check()


def test_a_users_property_test_over_random_graphs() -> None:
    @settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(graphs(MINE, level="hfg", max_nodes=3, max_connections=4))
    def compiled_nets_are_safe(graph: Graph) -> None:
        assert_proved(graph, "safe")

    compiled_nets_are_safe()


def test_graphs_refuses_node_types_that_cannot_make_a_graph() -> None:
    with pytest.raises(GraphError, match="non-empty sequence of node types"):
        graphs([])
    with pytest.raises(GraphError, match="no node type without required inputs"):
        graphs([Filter])
    with pytest.raises(GraphError, match="the levels are sdf\\+, hfg, afg"):
        graphs(MINE, level="fsm")


@pytest.mark.parametrize("tp", [int, float, str, bool, list[int], tuple[int, str],
                                tuple[float, ...], dict[str, int], int | None, Reading,
                                np.ndarray, object])
def test_messages_conform_to_the_declared_type(tp: object) -> None:
    @settings(max_examples=25, deadline=None)
    @given(messages(tp))
    def check(value: object) -> None:
        assert conforms(value, tp)
        if tp is float:
            assert np.isfinite(value)
        if tp is Reading:
            assert isinstance(value, Reading) and isinstance(value.label, str)

    check()


def test_messages_of_a_graph_port_and_of_a_declaration() -> None:
    g = Graph("g")
    g.connect(g.add(sensor, "s").out, g.add(Filter, "f").x)

    @settings(max_examples=10, deadline=None)
    @given(messages(g.handle("f").x), messages(Input(list[float])), st.data())
    def check(reading: object, values: object, data: st.DataObject) -> None:
        assert isinstance(reading, Reading) and isinstance(values, list)
        assert all(np.isfinite(v) for v in values)
        unbounded = data.draw(messages(float, finite=False))
        assert isinstance(unbounded, float)

    check()
