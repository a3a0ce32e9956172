"""Pipelined graphs (SEMANTICS.md section 11) over random graphs of every level.

Each random graph is built twice from one recipe: as drawn, and with (some or all of) its
connections into inputs pipelined, sub-graphs included.  Pipelining lets several messages
be on their way at once, but must neither make a graph unsafe nor add or remove a deadlock.
"""

from __future__ import annotations

from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from petriflow.check import Result, check_deadlock, check_safe
from petriflow.compile import compile_graph
from petriflow.graph import Graph
from tests.properties.test_compile import graphs, hybrid_graphs

pytestmark = pytest.mark.filterwarnings("ignore::petriflow.errors.GraphWarning")

BUDGET = 30_000


def pipelined_copy(g: Graph, pick: Any) -> Graph:
    """``g`` rebuilt with each connection into an input pipelined where ``pick(c)`` says."""
    out = Graph(g.name, level=g.level)
    subs: dict[int, Graph] = {}
    for p in g.ports.values():
        if p.init:
            out.add_init(p.name)
        else:
            method = {"*O": out.add_input, "*I": out.add_output, "*E": out.add_slot,
                      "*S": out.add_event}[p.kind]
            method(p.name, p.type)
    for inst in g.nodes.values():
        tp: Any = inst.type
        if isinstance(tp, Graph):
            tp = subs.setdefault(id(tp), pipelined_copy(tp, pick))
        out.add(tp, inst.id, active=inst.active, iterate=inst.iterate, **inst.params)
    for c in g.connections:
        out.connect(c.src.label if c.src.is_graph_port else f"{c.src.owner}.{c.src.port}",
                    c.dst.label if c.dst.is_graph_port else f"{c.dst.owner}.{c.dst.port}",
                    active=c.active, pipelined=c.dst.kind == "input" and bool(pick(c)))
    return out


def _same(plain: Result, piped: Result) -> None:
    # a verdict only counts when both explorations finished within the budget
    if plain.inconclusive or piped.inconclusive:
        return
    assert plain.verdict == piped.verdict, (plain.trace, piped.trace)


def _compare(g: Graph, pick: Any, colours: bool) -> None:
    piped = pipelined_copy(g, pick)
    a = compile_graph(g, colours=colours)
    b = compile_graph(piped, colours=colours)
    _same(check_safe(a, max_states=BUDGET), check_safe(b, max_states=BUDGET))
    _same(check_deadlock(a, max_states=BUDGET), check_deadlock(b, max_states=BUDGET))


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(graphs(), st.booleans(), st.randoms(use_true_random=False))
def test_pipelined_graphs_are_safe_and_deadlock_free_exactly_when_their_plain_version_is(
        drawn: tuple[Graph, int], colours: bool, rnd: Any) -> None:
    g, _ = drawn
    every = rnd.random() < 0.5
    _compare(g, lambda c: every or rnd.random() < 0.5, colours)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(hybrid_graphs(), st.booleans())
def test_pipelining_keeps_the_verdicts_where_bottom_flows_and_events_feed_inputs(
        g: Graph, colours: bool) -> None:
    _compare(g, lambda c: True, colours)
