"""Pipelined graphs (SEMANTICS.md section 11) over random graphs of every level.

Each random graph is built twice from one recipe: as drawn, and with (some or all of) its
connections into inputs pipelined, sub-graphs included.  Pipelining lets several messages
be on their way at once, but must neither make a graph unsafe nor add or remove a deadlock.
"""

from __future__ import annotations

import contextlib
from typing import Any

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from petriflow.check import Result, check_deadlock, check_safe
from petriflow.compile import compile_graph
from petriflow.errors import GraphError
from petriflow.graph import Event, Graph, Input, Node, Output, Slot
from tests.properties.test_compile import (
    _figure_3_17_hybrid,
    _ports,
    connect_inputs,
    graphs,
    hybrid_graphs,
)

pytestmark = pytest.mark.filterwarnings("ignore::petriflow.errors.GraphWarning")

BUDGET = 10_000


class Cam(Node):
    out = Output(int)

    def process(self): ...


class Pass(Node):
    x = Input(int)
    out = Output(int)

    def process(self, x): ...


class Both(Node):
    x = Input(int)
    y = Input(int)
    out = Output(int)

    def process(self, x, y): ...


class Hub(Node):
    """Process and a slot share the lock; the slot owes an event each run."""

    x = Input(int)
    out = Output(int)
    s = Slot()
    e = Event(int, triggered_by="s", always=True)

    def process(self, x): ...


class Shout(Node):
    x = Input(int)
    out = Output(int)
    e = Event(int, triggered_by="process", always=True)

    def process(self, x): ...


class Echo(Node):
    s = Slot()
    e = Event(int, triggered_by="s", always=True)


class Sink(Node):
    x = Input(object)

    def process(self, x): ...


@st.composite
def lock_graphs(draw: st.DrawFn) -> Graph:
    """HFGs wired at random where locks, owed events and cycles through slots meet: where a
    message more in flight could take a lock another run waits for.  About one in eight
    deadlocks."""
    g = Graph("rnd", level="hfg")
    kinds = [Cam, Pass, Both, Hub, Shout, Echo, Sink]
    for i in range(draw(st.integers(2, 5))):
        g.add(draw(st.sampled_from(kinds)), f"n{i}")
    for _ in range(draw(st.integers(1, 9))):
        srcs, dsts = _ports(g)
        if not srcs or not dsts:
            break
        # a refused wiring leaves the graph as it was
        with contextlib.suppress(GraphError):
            g.connect(draw(st.sampled_from(srcs)), draw(st.sampled_from(dsts)))
    connect_inputs(g, Cam)
    return g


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


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(graphs(), st.booleans(), st.randoms(use_true_random=False))
def test_pipelined_graphs_are_safe_and_deadlock_free_exactly_when_their_plain_version_is(
        drawn: tuple[Graph, int], colours: bool, rnd: Any) -> None:
    g, _ = drawn
    every = rnd.random() < 0.5
    _compare(g, lambda c: every or rnd.random() < 0.5, colours)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(hybrid_graphs(), st.booleans())
def test_pipelining_keeps_the_verdicts_where_bottom_flows_and_events_feed_inputs(
        g: Graph, colours: bool) -> None:
    _compare(g, lambda c: True, colours)


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(lock_graphs(), st.booleans())
def test_pipelining_keeps_the_verdicts_where_locks_owed_events_and_slot_cycles_meet(
        g: Graph, colours: bool) -> None:
    _compare(g, lambda c: True, colours)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(hybrid_graphs())
@example(_figure_3_17_hybrid())
def test_default_pruning_never_deadlocks_a_pipelined_graph_that_is_deadlock_free_without(
        g: Graph) -> None:
    piped = pipelined_copy(g, lambda c: True)
    plain = check_deadlock(compile_graph(piped, colours=True, pruning=False),
                           max_states=BUDGET)
    pruned = check_deadlock(compile_graph(piped, colours=True), max_states=BUDGET)
    if plain.holds:
        assert not pruned.violated, pruned.trace
