"""petriflow.graph.render (named apart from tests/nets/test_render.py)."""

from __future__ import annotations

import shutil

import graphviz
import pytest

from petriflow.errors import GraphError, GraphWarning
from petriflow.graph import Event, Graph, Input, Node, Output, Param, Slot
from petriflow.graph.render import render
from tests.common_nodes import src
from tests.conftest import NO_DOT


class Two(Node):
    a = Input(int)
    b = Input(int)
    out = Output(int)
    s = Slot()
    e = Event(triggered_by="process")

    def process(self, a, b): ...


def _drawn(graph: Graph) -> graphviz.Digraph:
    # k.e -> j.b next to k.out -> j.a is the contract-only deadlock of section 5: drawing
    # validates the graph, which warns about it
    with pytest.warns(GraphWarning, match=r"connection k\.e->j\.b"):
        return render(graph, ports=False)


def _graph() -> Graph:
    g = Graph("fig", level="afg")
    s, k, j = g.add(src, "s", active=True), g.add(Two, "k"), g.add(Two, "j")
    g.connect(s.out, k.a, active=True)
    g.connect(s.out, k.b)
    g.connect(k.out, j.a)
    g.connect(k.e, j.s)
    g.connect(k.e, j.b)
    sub = Graph("inner", level="afg")
    sub.add_slot("go")
    g.add(sub, "v")
    g.connect(j.e, g.handle("v").go)
    g.add_init()
    return g


def test_nodes_are_boxes_without_ports() -> None:
    source = _drawn(_graph()).source
    assert 's [label="s\\nsrc" fillcolor=lightyellow shape=box style="rounded,filled"]' in source
    assert 'k [label="k\\nTwo" shape=box style=rounded]' in source
    assert "peripheries=2" in source  # the sub-graph node
    assert '"*init" [label="*init (init)"' in source
    assert ".a" not in source and ".out" not in source


def test_arcs_by_kind_active_doubled_and_merged() -> None:
    source = _drawn(_graph()).source
    assert 's -> k [color="black:invis:black"]' in source  # active
    assert "s -> k [color=black]" in source  # the inactive one is an arc of its own
    assert "k -> j [color=black]" in source
    assert "k -> j [color=gray60 constraint=false]" in source  # event -> slot
    assert "k -> j [color=black style=dashed]" in source  # event -> input: hybrid
    assert "j -> v [color=gray60 constraint=false]" in source


def test_several_connections_between_two_nodes_are_one_arc() -> None:
    g = Graph("two")
    s, k = g.add(Two, "s"), g.add(Two, "k")
    g.connect(g.add(src, "x").out, s.a)
    g.connect(g.add(src, "y").out, s.b)
    g.connect(s.out, k.a)
    g.connect(s.e, k.s)
    g.connect(g.add(src, "z").out, k.b)
    assert render(g, ports=False).source.count("s -> k") == 2


def test_an_invalid_graph_is_refused_not_drawn() -> None:
    g = Graph("open")
    g.connect(g.add(src, "x").out, g.add(Two, "k").a)
    with pytest.raises(GraphError, match=r"input k\.b is not optional") as info:
        render(g)
    assert (info.value.node, info.value.port, info.value.rule) == ("k", "b",
                                                                  "unconnected-input")


def test_fsm_states_and_transitions() -> None:
    class Det(Node):
        found = Event(triggered_by="process")

        def process(self): ...

    g = Graph("m")
    d, t = g.add(Det, "det"), g.add(Two, "t")
    g.connect(g.add(src, "x").out, t.a)
    g.connect(g.add(src, "y").out, t.b)
    fsm = g.fsm("ctl", ["a", "b"], "a", final=["b"])
    fsm.transition("a", "b", on=d.found)
    fsm.on_entry("b", t.s)
    source = render(g, ports=False).source
    assert "subgraph cluster_ctl" in source
    assert '"ctl/b" [label=b fontsize=9 shape=doublecircle]' in source
    assert '"ctl/a" -> "ctl/b" [label="det.found"' in source
    assert '"ctl/start" -> "ctl/a"' in source
    assert '"ctl/b" -> t' in source


@pytest.mark.skipif(shutil.which("dot") is None, reason=NO_DOT)
def test_dot_accepts_the_source() -> None:
    assert _drawn(_graph()).pipe(format="svg").startswith(b"<?xml")


class Rated(Node):
    rate = 10.0
    out = Output(int, emits="maybe")
    gain = Param(0.5, float)

    def process(self): ...


def _ported() -> Graph:
    g = Graph("ported", level="hfg")
    r, k = g.add(Rated, "r", gain=2.0), g.add(Two, "k")
    g.connect(r.out, k.a)
    g.connect(r.out, k.b)
    g.connect(k.e, k.s)
    return g


def test_ports_are_listed_with_types_and_each_connection_ends_at_its_port() -> None:
    source = render(_ported()).source
    # two connections between the same nodes stay two arcs, told apart by their ports
    assert "r:o_out:e -> k:i_a:w" in source and "r:o_out:e -> k:i_b:w" in source
    assert "k:e_e:e -> k:s_s:w" in source
    assert "port='i_a'" in source and "port='o_out'" in source
    assert "r:o_out:e -> k:i_a:w [color=black tooltip=\"r.out->k.a\"]" in source
    assert "10 Hz" in source and "gain: float = 2.0" in source
    assert "out ⊥?" in source.replace("<font color='gray35' point-size='8'>: int</font>", "")
    # a parameter's in_/out_ ports are not listed while nothing is connected to them
    assert "in_gain" not in source and "out_gain" not in source


def test_the_legend_names_the_kinds_of_arcs_the_drawing_has() -> None:
    hfg = render(_ported()).source
    assert "cluster_legend" in hfg
    for text in ("data: output → input", "event → slot", "◇ slot", "◆ event",
                 "⊥? may send ⊥"):
        assert text in hfg
    # no hybrid, no active connection, no FSM in this graph: none explained
    for text in ("hybrid", "active connection", "FSM", "initially active"):
        assert text not in hfg
    full = _drawn(_graph()).source
    for text in ("active connection", "event → input (hybrid)", "initially active",
                 "double border: sub-graph"):
        assert text in full
    assert "cluster_legend" not in render(_ported(), legend=False).source


def test_highlighted_nodes_and_connections_are_red() -> None:
    source = render(_ported(), highlight=["k", "r.out->k.b"]).source
    assert "k [label=<" in source and "color=\"#c0392b\" margin=0.04 penwidth=2.5" in source
    assert 'r:o_out:e -> k:i_b:w [color="#c0392b" penwidth=2' in source
    assert 'r:o_out:e -> k:i_a:w [color=black' in source


@pytest.mark.skipif(shutil.which("dot") is None, reason=NO_DOT)
def test_the_svg_shows_port_names_and_the_legend() -> None:
    svg = render(_ported()).pipe(format="svg").decode()
    for text in (">a<", ">b<", ">out<", ">legend<", "event → slot", ">r<", ">k<"):
        assert text in svg, text
