"""compile.describe: every kind of compiled transition read back in graph terms."""

from __future__ import annotations

import pytest

from petriflow.compile import Term, compile_graph, connection_ends, describe
from petriflow.errors import CompileError
from petriflow.graph import Event, Graph, Input, Node, Output, slot
from petriflow.nets import NetBuilder
from tests.common_nodes import src


class Talk(Node):
    x = Input(int)
    out = Output(int)
    said = Event(triggered_by=("process", "hear"), group="g")

    def process(self, x): ...

    @slot
    def hear(self, value): ...


def _graph() -> Graph:
    inner = Graph("inner", level="hfg")
    inner.connect(inner.add_input("i", int), inner.add(Talk, "t").x)
    g = Graph("g", level="hfg")
    s, k, v = g.add(src, "s"), g.add(Talk, "k"), g.add(inner, "v")
    g.connect(s.out, k.x)
    g.connect(k.out, v.i)
    g.connect(k.said, k.hear)
    g.connect(g.add(src, "r").out, g.add_output("o", int))
    return g


def test_every_transition_has_terms() -> None:
    for colours in (False, True):
        net = compile_graph(_graph(), colours=colours)
        for t, tr in enumerate(net.transitions):
            term = describe(net, t)
            assert term == describe(net, tr) == describe(net, tr.name)
            assert term.name == tr.name and term.role == tr.role
            assert term.colour == tr.colour
            assert (term.kind == "connection") == ("->" in (tr.element or ""))


def test_node_slot_event_group_and_connection_terms() -> None:
    net = compile_graph(_graph(), colours=True)
    loop, into = "k.said->k.hear", "s.out->k.x"
    assert describe(net, "k/ti[B]") == Term("k/ti[B]", "node", "ti", node="k",
                                            handler="process", colour="B")
    assert describe(net, f"k.hear/fire[{loop}][E]") == Term(
        f"k.hear/fire[{loop}][E]", "port", "fire", node="k", port="hear",
        handler=f"hear[{loop}]", connection=loop, colour="E")
    done = describe(net, f"k.hear/done[{loop}]")
    assert (done.node, done.port, done.handler, done.connection) == (
        "k", "hear", f"hear[{loop}]", loop)
    fired = describe(net, f"k.said/fire[hear[{loop}]]")
    assert (fired.kind, fired.node, fired.port, fired.handler, fired.connection) == (
        "port", "k", "said", f"hear[{loop}]", loop)
    assert describe(net, "k.said/fire[process]").handler == "process"
    none = describe(net, "k.g/none[process]")
    assert (none.kind, none.node, none.port, none.handler) == ("group", "k", "g", "process")
    assert describe(net, f"{into}/i[B]") == Term(f"{into}/i[B]", "connection", "i",
                                                 connection=into, colour="B")
    inner = describe(net, "v:t/to[B]")
    assert (inner.node, inner.handler) == ("v:t", "process")
    assert describe(net, "v/ti[B]").node == "v"
    assert describe(net, "*o/ti[B]").node == "*o"


def test_fsm_terms_carry_their_argument() -> None:
    class Det(Node):
        found = Event(triggered_by="process")

        def process(self): ...

    g = Graph("m")
    det = g.add(Det, "det")
    fsm = g.fsm("ctl", states=["a", "b"], initial="a")
    fsm.transition("a", "b", on=det.found)
    net = compile_graph(g)
    delta = next(t for t in net.transitions if t.role == "delta")
    term = describe(net, delta)
    assert (term.kind, term.node, term.arg) == ("node", "ctl", delta.name.split("[", 1)[1][:-1])
    ignore = describe(net, next(t for t in net.transitions if t.role == "ignore"))
    assert ignore.node == "ctl" and ignore.arg is not None and ":" in ignore.arg


def test_places_and_transitions_carry_their_argument_as_data() -> None:
    net = compile_graph(_graph(), colours=True)
    items = (*net.places, *net.transitions)
    # the bracketed argument of every compiled name, and nothing else
    for item in items:
        logical = item.logical or item.name
        if "[" in logical:
            assert item.arg is not None and logical.endswith(f"[{item.arg}]"), item
        else:
            assert item.arg is None, item
    slot_fire = net.transitions[net.transition_id("k.hear/fire[k.said->k.hear][E]")]
    assert slot_fire.arg == "k.said->k.hear" and slot_fire.colour == "E"
    # describe reads the data, not the name: a transition whose bracket says otherwise
    b = NetBuilder("hand")
    b.transition("u.s/fire[whatever]", role="fire", element="u.s", arg="a.x->u.s")
    assert describe(b.build(), 0).connection == "a.x->u.s"


def test_connection_ends() -> None:
    assert connection_ends("a.x->b.y") == (("a", "x"), ("b", "y"))
    assert connection_ends("*in->v:k.x") == (("*in", "in"), ("v:k", "x"))
    assert connection_ends("v:n.out->v:*y") == (("v:n", "out"), ("v", "y"))
    with pytest.raises(CompileError, match="is no connection id"):
        connection_ends("a.x")


def test_nets_not_made_by_the_compiler_are_refused() -> None:
    b = NetBuilder("plain")
    b.place("p", tokens=1)
    b.transition("t")
    b.transition("u/fire", role="ti", element="u")
    b.arc("p", "t")
    net = b.build()
    with pytest.raises(CompileError, match="has no element and role"):
        describe(net, "t")
    with pytest.raises(CompileError, match="is not named 'u/ti'"):
        describe(net, "u/fire")
