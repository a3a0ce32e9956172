"""Pipelined connections (SEMANTICS.md section 11), stepped place by place like the figures.

A pipelined connection into an input is notified by the target's ``ti``: the source may
process its next message while the target still processes this one, and the connection
holds exactly one message in between.
"""

from __future__ import annotations

import pytest

from petriflow.check import (
    check_deadlock,
    check_live,
    check_reversible,
    check_safe,
    explain_marking,
    explain_trace,
    find_dead_transitions,
    find_deadlock_por,
    prove_deadlock_free,
    prove_live,
    prove_safe,
)
from petriflow.check._result import Trace
from petriflow.compile import compile_graph, describe
from petriflow.errors import GraphError
from petriflow.graph import Event, Graph, Input, Node, Output, Slot, node
from petriflow.nets import Net
from tests.common_nodes import sink, src
from tests.compile.compile_helpers import arcs, can_fire, explore, marked, run, steps


@node
def stage(x: int) -> int: ...


@node
def join(x: int, y: int) -> None: ...


class Split(Node):
    x = Input(int)
    a = Output(int, emits="maybe")
    b = Output(int)

    def process(self, x): ...


class Ev(Node):
    e = Event(int, triggered_by="process", always=True)

    def process(self): ...


class Lamp(Node):
    s = Slot()


def _deliver(conn: str) -> tuple[str, str]:
    return f"{conn}/i", f"{conn}/o"


def _notify(conn: str) -> tuple[str, str]:
    return f"{conn}/no", f"{conn}/ni"


IN, OUT = "s.out->k.x", "k.out->d.x"


def _chain(pipelined: bool) -> Graph:
    g = Graph("chain", pipelined=pipelined)
    s, k, d = g.add(src, "s"), g.add(stage, "k"), g.add(sink, "d")
    g.connect(s.out, k.x)
    g.connect(k.out, d.x)
    return g


def _busy(net: Net, m: object) -> set[str]:
    return {p for p in marked(net, m) if p.endswith("/busy")}  # type: ignore[arg-type]


def test_ti_notifies_a_pipelined_input_and_the_node_needs_no_notify_of_its_own() -> None:
    net = compile_graph(_chain(True))
    assert arcs(net, "k/ti") == ({f"{IN}/out", "k/enabled", "k/lock"},
                                 {"k/busy", f"{IN}/nin"}, set())
    assert arcs(net, "k/to") == ({"k/busy"}, {f"{OUT}/in", "k/lock", "k/sent"}, set())
    # every input is pipelined: like a source, k is enabled again by no alone
    assert arcs(net, "k/no") == ({"k/sent", f"{OUT}/nout"}, {"k/enabled"}, set())
    assert arcs(net, "d/no") == ({"d/sent"}, {"d/enabled"}, set())
    names = {p.name for p in net.places} | {t.name for t in net.transitions}
    assert not names & {"k/notify", "k/ni", "d/notify", "d/ni"}
    # the connection's own part is unchanged (section 3)
    assert arcs(net, f"{IN}/ni") == ({f"{IN}/nback"}, {f"{IN}/enabled", f"{IN}/nout"}, set())


def test_a_chain_processes_one_message_per_stage_and_holds_one_per_connection() -> None:
    net = compile_graph(_chain(True))
    # message 1 reaches k; k taking it notifies s at once
    m = run(net, "s/ti", "s/to", *_deliver(IN), "k/ti")
    assert {f"{IN}/nin", "k/busy"} <= marked(net, m)
    m = run(net, *_notify(IN), "s/no", start=m)
    assert "s/ti" in can_fire(net, m)  # s goes on while k still processes message 1
    # message 2 waits in the connection; s cannot make message 3 until k took message 2
    m = run(net, "s/ti", "s/to", *_deliver(IN), start=m)
    assert {f"{IN}/out", "s/sent", "k/busy"} <= marked(net, m)
    assert "s/no" not in can_fire(net, m) and "k/ti" not in can_fire(net, m)
    # k hands message 1 on; d taking it re-enables k, which takes message 2 while d works
    m = run(net, "k/to", *_deliver(OUT), "d/ti", *_notify(OUT), "k/no", "k/ti", start=m)
    assert _busy(net, m) == {"k/busy", "d/busy"}
    assert {f"{IN}/nin"} <= marked(net, m)
    # all three stages at once is reachable pipelined, never without
    reach, dead = explore(net)
    assert not dead and all(x.is_safe() for x in reach)
    assert max(len(_busy(net, x)) for x in reach) == 3
    plain = compile_graph(_chain(False))
    reach, dead = explore(plain)
    assert not dead and max(len(_busy(plain, x)) for x in reach) == 1


def test_only_the_pipelined_inputs_of_a_node_are_notified_by_ti() -> None:
    g = Graph("mixed")
    a, b, j = g.add(src, "a"), g.add(src, "b"), g.add(join, "j")
    g.connect(a.out, j.x, pipelined=True)
    g.connect(b.out, j.y)
    net = compile_graph(g)
    x, y = "a.out->j.x", "b.out->j.y"
    assert f"{x}/nin" in arcs(net, "j/ti")[1] and f"{y}/nin" not in arcs(net, "j/ti")[1]
    assert arcs(net, "j/ni") == ({"j/notify"}, {f"{y}/nin"}, set())
    reach, dead = explore(net)
    assert not dead and all(m.is_safe() for m in reach)


def test_a_source_is_notified_only_when_every_connection_was_taken() -> None:
    # a diamond s -> a -> j, s -> j: generations stay aligned at the join
    g = Graph("diamond", pipelined=True)
    s, a, j = g.add(src, "s"), g.add(stage, "a"), g.add(join, "j")
    g.connect(s.out, a.x)
    g.connect(a.out, j.x)
    g.connect(s.out, j.y)
    net = compile_graph(g)
    sa, aj, sj = "s.out->a.x", "a.out->j.x", "s.out->j.y"
    assert arcs(net, "s/no")[0] == {"s/sent", f"{sa}/nout", f"{sj}/nout"}
    m = run(net, "s/ti", "s/to", *_deliver(sa), *_deliver(sj), "a/ti", *_notify(sa))
    assert "s/no" not in can_fire(net, m)  # j has not taken its copy of message 1
    m = run(net, "a/to", *_deliver(aj), "j/ti", *_notify(sj), *_notify(aj), "s/no", "a/no",
            start=m)
    assert "s/ti" in can_fire(net, m) and "j/busy" in marked(net, m)
    reach, dead = explore(net)
    assert not dead and all(x.is_safe() for x in reach)


def test_graph_default_explicit_override_and_reprs() -> None:
    g = Graph("g", pipelined=True)
    s, k, d = g.add(src, "s"), g.add(stage, "k"), g.add(sink, "d")
    c1 = g.connect(s.out, k.x)
    c2 = g.connect(k.out, d.x, pipelined=False)
    assert (c1.pipelined, c2.pipelined) == (True, False)
    assert repr(c1) == "connect(s.out, k.x, pipelined=True)" and repr(c2) == "connect(k.out, d.x)"
    assert repr(g) == "Graph('g', level='sdf+', pipelined=True)"
    net = compile_graph(g)
    assert "k/ni" not in {t.name for t in net.transitions}
    assert f"{OUT}/nin" in arcs(net, "d/ni")[1] and f"{OUT}/nin" not in arcs(net, "d/ti")[1]
    assert not Graph("plain").pipelined


def test_a_connection_into_a_slot_is_never_pipelined() -> None:
    g = Graph("slots", level="hfg", pipelined=True)
    s, lamp, e = g.add(src, "s"), g.add(Lamp, "lamp"), g.add(Ev, "e")
    before = g.connections
    with pytest.raises(GraphError, match=r"s\.out -> lamp\.s.*slot.*pipelined") as info:
        g.connect(s.out, lamp.s, pipelined=True)
    assert info.value.rule == "pipelined-slot" and info.value.port == "s"
    assert g.connections == before
    # the graph-wide default leaves slots as they are: a slot notifies when it is done
    assert not g.connect(s.out, lamp.s).pipelined
    assert not g.connect(e.e, lamp.s).pipelined
    with pytest.raises(GraphError, match="must be True, False or None") as bad:
        g.connect(e.e, lamp.s, pipelined="yes")  # type: ignore[arg-type]
    assert bad.value.rule == "pipelined"
    with pytest.raises(GraphError, match="must be True or False"):
        Graph("g", pipelined=1)  # type: ignore[arg-type]


def test_an_event_into_an_input_is_notified_when_the_input_takes_it() -> None:
    # figure 5.3, pipelined: the event's node may run again while the stage works
    g = Graph("fig53", level="hfg", pipelined=True)
    e, r, d = g.add(Ev, "e"), g.add(stage, "r"), g.add(sink, "d")
    g.connect(e.e, r.x)
    g.connect(r.out, d.x)
    net = compile_graph(g)
    c = "e.e->r.x"
    m = run(net, "e/ti", "e.e/fire[process]", "e/to", "e/no")
    assert "e/ti" not in can_fire(net, m)
    m = run(net, *_deliver(c), "r/ti", *_notify(c), "e.e/notified", start=m)
    assert "e/ti" in can_fire(net, m) and "r/busy" in marked(net, m)
    assert check_deadlock(net).holds and check_safe(net).holds


def _subgraph(inner_pipelined: bool) -> Graph:
    inner = Graph("inner", level="hfg", pipelined=inner_pipelined)
    x, y = inner.add_input("x", int), inner.add_output("y", int)
    n = inner.add(stage, "n")
    inner.connect(x, n.x)
    inner.connect(n.out, y)
    g = Graph("fig55", level="hfg", pipelined=True)
    s, v, d = g.add(src, "s"), g.add(inner, "v"), g.add(sink, "d")
    g.connect(s.out, v.x)
    g.connect(v.y, d.x)
    return g


def test_a_subgraph_is_one_stage_notified_as_it_takes_its_input() -> None:
    net = compile_graph(_subgraph(True))
    cin, dx, dy = "s.out->v.x", "v:*x->v:n.x", "v:n.out->v:*y"
    assert arcs(net, "v/ti") == ({f"{cin}/out", "v/enabled"},
                                 {"v/running", f"{dx}/in", f"{cin}/nin"}, set())
    assert arcs(net, "v/ni") == ({"v/notify", f"{dx}/nout"}, {"v/enabled"}, set())
    # the relay takes the inner answer as a pipelined sink would
    assert f"{dy}/nin" in arcs(net, "v/to")[1] and f"{dy}/nin" not in arcs(net, "v/no")[1]
    m = run(net, "s/ti", "s/to", *_deliver(cin), "v/ti", *_notify(cin), "s/no",
            *_deliver(dx), "v:n/ti")
    assert {"s/enabled", "v/running", "v:n/busy"} <= marked(net, m)
    # the relay admits its next message only after the inner graph answered this one
    m = run(net, "s/ti", "s/to", *_deliver(cin), *_notify(dx), start=m)
    assert "v/ti" not in can_fire(net, m)
    for inner in (True, False):
        pnet = compile_graph(_subgraph(inner))
        assert check_deadlock(pnet).holds and check_safe(pnet).holds
        assert prove_deadlock_free(pnet).holds and prove_safe(pnet).holds


def test_bottom_is_taken_and_notified_like_a_message_and_pruning_keeps_its_rule() -> None:
    g = Graph("fig317", pipelined=True)
    root, s, r, j = g.add(src, "root"), g.add(Split, "s"), g.add(stage, "r"), g.add(join, "j")
    g.connect(root.out, s.x)
    g.connect(s.a, r.x)
    g.connect(r.out, j.x)
    g.connect(s.b, j.y)
    net = compile_graph(g, colours=True)
    variants = [t.name for t in net.transitions if t.logical == "r/ti"]
    assert sorted(variants) == ["r/ti[B]", "r/ti[⊥]"]
    assert all("s.a->r.x/nin" in arcs(net, t)[1] for t in variants)
    reach, dead = explore(net)
    assert not dead and all(x.is_safe() for x in reach)
    # figure 3.17 still deadlocks when pruning is forced on the node with siblings
    forced = compile_graph(g, colours=True, pruning={"r": True})
    result = check_deadlock(forced)
    assert result.violated and any("r/to[⊥:pruned]" in line
                                   for line in explain_trace(result.trace))
    assert result.trace is not None
    told = explain_marking(forced, result.trace.final)
    assert "node j holds its lock and waits for input on r.out->j.x" in told


def test_activity_crosses_a_pipelined_connection_with_the_message() -> None:
    g = Graph("afg", level="afg", pipelined=True)
    s, k, d = g.add(src, "s", active=True), g.add(stage, "k"), g.add(sink, "d")
    g.connect(s.out, k.x, active=True)
    g.connect(k.out, d.x, active=True)
    net = compile_graph(g, colours=True)
    m = steps(net, "s/ti", "s/to", "s.out->k.x/i", "s.out->k.x/o", "k/ti")
    assert {"k/active", "s/inactive", "s.out->k.x/nin"} <= marked(net, m)
    reach, dead = explore(net)
    assert not dead and all(x.is_safe() for x in reach)
    # one activity token, on a node or on its way with a message, however many are in flight
    for x in reach:
        assert len([p for p in marked(net, x) if p.endswith(("/active", "+]"))]) <= 1


def test_the_trace_explainer_says_who_a_pipelined_ti_notifies() -> None:
    net = compile_graph(_chain(True))
    t = net.transition_id("k/ti")
    line = explain_trace(Trace(net, (t,), net.initial))[0]
    assert "notified s" in line and "pipelined" in line
    assert describe(net, "k/ti").handler == "process"


def test_a_drawn_graph_shows_pipelined_connections_with_a_double_arrowhead() -> None:
    from petriflow.graph.render import render

    g = Graph("mixed")
    a, b, j = g.add(src, "a"), g.add(src, "b"), g.add(join, "j")
    g.connect(a.out, j.x, pipelined=True)
    g.connect(b.out, j.y)
    source = render(g, ports=False).source
    assert "a -> j [arrowhead=normalnormal color=black]" in source
    assert "b -> j [color=black]" in source
    # drawn port to port, with the legend naming the double arrowhead
    source = render(g).source
    assert "a:o_out:e -> j:i_x:w [arrowhead=normalnormal" in source
    assert "pipelined: notified when taken" in source


@pytest.mark.parametrize("colours", [False, True])
def test_every_checker_method_decides_pipelined_nets(colours: bool) -> None:
    for g in (_chain(True), _subgraph(True)):
        net = compile_graph(g, colours=colours)
        assert check_deadlock(net, structural=True).holds and find_deadlock_por(net).holds
        assert prove_deadlock_free(net).holds and prove_safe(net).holds
        assert check_reversible(net).holds and check_live(net).holds
        assert prove_live(net).holds and find_dead_transitions(net).holds


class Lists(Node):
    out = Output(list[int], emits="maybe")

    def process(self): ...


@node
def take(x: list[int]) -> None: ...


@pytest.mark.parametrize("colours", [False, True])
def test_an_iterating_subgraph_pipelined_inside_and_out_gathers_as_before(
        colours: bool) -> None:
    inner = Graph("inner", level="hfg", pipelined=True)
    x, y = inner.add_input("x", int), inner.add_output("y", int)
    n = inner.add(stage, "n")
    inner.connect(x, n.x)
    inner.connect(n.out, y)
    g = Graph("it", level="hfg", pipelined=True)
    s, v, d = g.add(Lists, "s"), g.add(inner, "v", iterate=True), g.add(take, "d")
    g.connect(s.out, v.x)
    g.connect(v.y, d.x)
    net = compile_graph(g, colours=colours)
    cin, di, do = "s.out->v.x", "v:*x->v:n.x", "v:n.out->v:*y"
    ti = [t.name for t in net.transitions if (t.logical or t.name) == "v/ti"]
    assert ti and all(f"{cin}/nin" in arcs(net, t)[1] for t in ti)
    # gather already notifies the inner answer at once; resume waits for n to take it
    assert all(f"{do}/nin" in arcs(net, t.name)[1] for t in net.transitions
               if (t.logical or t.name) == "v/gather")
    assert f"{di}/nout" in arcs(net, "v/resume")[0]
    assert f"{di}/nin" in arcs(net, next(t.name for t in net.transitions
                                         if (t.logical or t.name) == "v:n/ti"))[1]
    assert check_deadlock(net).holds and check_safe(net).holds
