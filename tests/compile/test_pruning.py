from __future__ import annotations

from petriflow.compile import PruningInfo, analyse_pruning
from petriflow.graph import Event, Graph, Input, Node, Output, node


@node
def src() -> int: ...


@node
def f(x: int) -> int: ...


@node
def sink(x: int) -> None: ...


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
