from __future__ import annotations

from itertools import pairwise

import pytest

from petriflow.check import check_deadlock
from petriflow.compile import PruningInfo, analyse_pruning, compile_graph
from petriflow.graph import Event, Graph, Input, Node, Output, node
from tests.common_nodes import sink, src


@node
def f(x: int) -> int: ...


@node
def join(x: int, y: int) -> None: ...


class Judge(Node):
    essential = True
    x = Input(int)

    def process(self, x): ...


class Split(Node):
    x = Input(int)
    a = Output(int)
    b = Output(int)

    def process(self, x): ...


def test_a_chain_may_prune_everywhere() -> None:
    g = Graph("chain")
    s, a, d = g.add(src, "s"), g.add(f, "a"), g.add(sink, "d")
    g.connect(s.out, a.x)
    g.connect(a.out, d.x)
    info = analyse_pruning(g)
    assert info == {k: PruningInfo(False, False, False) for k in ("s", "a", "d")}
    assert all(i.may_prune for i in info.values())


def test_siblings_figure_3_17() -> None:
    g = Graph("fig")
    s, a, j = g.add(Split, "s"), g.add(f, "a"), g.add(join, "j")
    g.connect(g.add(src, "root").out, s.x)
    g.connect(s.a, a.x)
    g.connect(a.out, j.x)
    g.connect(s.b, j.y)
    info = analyse_pruning(g)
    assert info["a"] == PruningInfo(False, False, True) and not info["a"].may_prune
    # both branches of the join come from below s: dropping at s starves both at once
    assert info["s"].may_prune and info["root"].may_prune


def test_required_and_essential() -> None:
    g = Graph("ess")
    s, a, e = g.add(src, "s"), g.add(f, "a"), g.add(Judge, "e")
    g.connect(s.out, a.x)
    g.connect(a.out, e.x)
    info = analyse_pruning(g)
    assert info["a"] == PruningInfo(False, True, False)
    assert info["e"] == PruningInfo(True, False, False)
    assert not info["a"].may_prune and not info["e"].may_prune


def test_events_and_slots_are_no_stream() -> None:
    class Ev(Node):
        x = Input(int)
        e = Event(triggered_by="process")

        def process(self, x): ...

    g = Graph("h", level="hfg")
    s, k, e = g.add(src, "s"), g.add(Ev, "k"), g.add(Judge, "e")
    g.connect(s.out, k.x)
    g.connect(k.e, e.x)
    info = analyse_pruning(g)
    assert not info["s"].required and not info["k"].required


def test_subgraph_nodes_are_analysed_with_prefixed_ids() -> None:
    inner = Graph("inner", level="hfg")
    x = inner.add_input("x", int)
    k = inner.add(sink, "k")
    inner.connect(x, k.x)
    g = Graph("g", level="hfg")
    v = g.add(inner, "v")
    g.connect(g.add(src, "s").out, v.x)
    assert set(analyse_pruning(g)) == {"s", "v:k"}


class MaybeSplit(Node):
    """Figure 3.17's split with the second stream an event: ``a`` may carry ``⊥``, ``e``
    always carries a message."""

    x = Input(int)
    a = Output(int, emits="maybe")
    e = Event(int, triggered_by="process", always=True)

    def process(self, x): ...


def _hybrid_figure_3_17() -> Graph:
    g = Graph("fig_hybrid", level="hfg")
    s, r, j = g.add(MaybeSplit, "split"), g.add(f, "relay"), g.add(join, "join")
    g.connect(g.add(src, "camera").out, s.x)
    g.connect(s.a, r.x)
    g.connect(r.out, j.x)
    g.connect(s.e, j.y)
    return g


def test_an_event_into_an_input_is_a_stream_the_join_waits_for() -> None:
    g = _hybrid_figure_3_17()
    info = analyse_pruning(g)
    assert info["relay"] == PruningInfo(False, False, True) and not info["relay"].may_prune
    # the event comes from split itself: below split nothing joins another stream
    assert info["split"].may_prune


@pytest.mark.parametrize("colours, pruning", [(True, True), (True, False), (False, True)])
def test_the_hybrid_figure_3_17_is_deadlock_free_as_compiled(colours: bool,
                                                            pruning: bool) -> None:
    net = compile_graph(_hybrid_figure_3_17(), colours=colours, pruning=pruning)
    assert check_deadlock(net).holds


def test_forcing_pruning_on_the_hybrid_relay_deadlocks_as_figure_3_17_says() -> None:
    net = compile_graph(_hybrid_figure_3_17(), colours=True, pruning={"relay": True})
    result = check_deadlock(net)
    assert result.violated and "relay/to[⊥:pruned]" in result.trace.names


class Essential(Node):
    essential = True
    x = Input(int)
    out = Output(int, emits="maybe")

    def process(self, x): ...


def test_every_essential_node_down_stream_counts_not_only_the_first() -> None:
    # s -> a -> e1 -> b -> e2 and a fan-out s -> c -> e3: each of a, b, c reaches one
    g = Graph("two_essentials")
    s, a, b, c = g.add(Split, "s"), g.add(f, "a"), g.add(f, "b"), g.add(f, "c")
    e1, e2, e3 = g.add(Essential, "e1"), g.add(Judge, "e2"), g.add(Judge, "e3")
    g.connect(g.add(src, "root").out, s.x)
    g.connect(s.a, a.x)
    g.connect(a.out, e1.x)
    g.connect(e1.out, b.x)
    g.connect(b.out, e2.x)
    g.connect(s.b, c.x)
    g.connect(c.out, e3.x)
    info = analyse_pruning(g)
    assert {k for k, i in info.items() if i.required} == {"root", "s", "a", "e1", "b", "c"}
    assert {k for k, i in info.items() if i.essential} == {"e1", "e2", "e3"}
    assert [k for k, i in info.items() if i.may_prune] == []


def test_an_essential_node_behind_another_one_keeps_the_whole_chain_required() -> None:
    g = Graph("behind")
    nodes = [g.add(src, "root"), g.add(f, "a"), g.add(Essential, "e1"),
             g.add(Essential, "e2"), g.add(f, "b"), g.add(Judge, "e3")]
    for up, down in pairwise(nodes):
        g.connect(up.out, down.x)
    info = analyse_pruning(g)
    assert [k for k, i in info.items() if i.required] == ["root", "a", "e1", "e2", "b"]
    assert not info["e3"].required and not info["e3"].may_prune
