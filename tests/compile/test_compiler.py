"""Every row and interpretation of SEMANTICS.md, pinned on small compiled nets."""

from __future__ import annotations

import pytest

from petriflow.compile import compile_graph
from petriflow.errors import CompileError, GraphError
from petriflow.graph import Event, Graph, Input, Node, Output, Slot, node, slot
from petriflow.nets import Net
from tests.common_nodes import sink, src
from tests.compile.compile_helpers import arcs, can_fire, explore, marked, run


class Two(Node):
    a = Input(int)
    b = Input(int)
    opt = Input(int, optional=True)
    x = Output(int)
    y = Output(int)
    unused = Output(int)
    e = Event(triggered_by="process")
    s = Slot(int)

    def process(self, a, b, opt): ...


class Ev(Node):
    e = Event(triggered_by="process")

    def process(self): ...


class Handler(Node):
    s = Slot()
    t = Slot()
    e = Event()
    only_t = Event(triggered_by="t")


def _two() -> tuple[Graph, Net]:
    g = Graph("two")
    s1, s2, k = g.add(src, "s1"), g.add(src, "s2"), g.add(Two, "k")
    d1, d2, h = g.add(sink, "d1"), g.add(sink, "d2"), g.add(Handler, "h")
    ev = g.add(Ev, "ev")
    g.connect(s1.out, k.a)
    g.connect(s2.out, k.b)
    g.connect(k.x, d1.x)
    g.connect(k.y, d2.x)
    g.connect(k.e, h.s)
    g.connect(ev.e, k.s)
    return g, compile_graph(g)


A, B = "s1.out->k.a", "s2.out->k.b"
X, Y, E = "k.x->d1.x", "k.y->d2.x", "k.e->h.s"


def test_node_names_roles_and_elements() -> None:
    _, net = _two()
    k_places = {p.name: (p.role, p.element) for p in net.places if p.element == "k"}
    assert k_places == {f"k/{r}": (r, "k") for r in ("enabled", "lock", "busy", "sent",
                                                      "notify")}
    k_trans = {t.name: (t.role, t.element) for t in net.transitions if t.element == "k"}
    assert k_trans == {f"k/{r}": (r, "k") for r in ("ti", "to", "no", "ni")}
    assert {p.name for p in net.places if p.element == "k.e"} == {"k.e/enabled", "k.e/sent"}
    assert {t.name for t in net.transitions if t.element == "k.s"} == {
        "k.s/fire[ev.e->k.s]", "k.s/done[ev.e->k.s]"}
    conn = {p.name: p.role for p in net.places if p.element == A}
    assert conn == {f"{A}/{r}": r for r in ("in", "enabled", "buf", "out", "nin", "nback",
                                             "nout")}
    assert {t.name for t in net.transitions if t.element == A} == {
        f"{A}/{r}" for r in ("i", "o", "no", "ni")}
    assert all(p.element and p.role for p in net.places)
    assert all(t.element and t.role for t in net.transitions)


def test_node_table_rows() -> None:
    _, net = _two()
    assert arcs(net, "k/ti") == ({f"{A}/out", f"{B}/out", "k/enabled", "k/lock"},
                                 {"k/busy"}, {"k.e/enabled"})
    assert arcs(net, "k/to") == ({"k/busy"}, {f"{X}/in", f"{Y}/in", "k/lock", "k/sent"},
                                 set())
    assert arcs(net, "k/no") == ({"k/sent", f"{X}/nout", f"{Y}/nout"},
                                 {"k/enabled", "k/notify"}, set())
    assert arcs(net, "k/ni") == ({"k/notify"}, {f"{A}/nin", f"{B}/nin"}, set())


def test_initial_marking() -> None:
    _, net = _two()
    m0 = marked(net, net.initial)
    assert {"k/enabled", "k/lock", "k.e/enabled", f"{A}/enabled", f"{E}/enabled"} <= m0
    assert all(p.role in ("enabled", "lock") for p in net.places if p.name in m0)


def test_unconnected_optional_input_and_output_do_not_exist() -> None:
    _, net = _two()
    assert not any("k.opt" in p.name or "k.unused" in p.name for p in net.places)


def test_a_source_has_no_notify_and_no_ni() -> None:
    _, net = _two()
    assert "s1/notify" not in net.place_index and "s1/ni" not in net.transition_index
    assert arcs(net, "s1/no") == ({"s1/sent", f"{A}/nout"}, {"s1/enabled"}, set())


def test_a_sink_notifies_at_once() -> None:
    _, net = _two()
    assert arcs(net, "d1/no") == ({"d1/sent"}, {"d1/enabled", "d1/notify"}, set())
    assert arcs(net, "d1/ni") == ({"d1/notify"}, {f"{X}/nin"}, set())


def test_a_type_without_process_has_no_ti_to_no_ni() -> None:
    _, net = _two()
    assert not {f"h/{r}" for r in ("ti", "to", "no", "ni")} & set(net.transition_index)
    assert "h/enabled" not in net.place_index and "h/lock" in net.place_index


def test_connection_table_rows() -> None:
    _, net = _two()
    assert arcs(net, f"{A}/i") == ({f"{A}/in", f"{A}/enabled"}, {f"{A}/buf"}, set())
    assert arcs(net, f"{A}/o") == ({f"{A}/buf"}, {f"{A}/out"}, set())
    assert arcs(net, f"{A}/no") == ({f"{A}/nin"}, {f"{A}/nback"}, set())
    assert arcs(net, f"{A}/ni") == ({f"{A}/nback"}, {f"{A}/enabled", f"{A}/nout"}, set())


def test_slot_rows_share_the_lock() -> None:
    _, net = _two()
    c = "ev.e->k.s"
    assert arcs(net, f"k.s/fire[{c}]") == ({f"{c}/out", "k/lock"}, {f"k.s/busy[{c}]"},
                                           set())
    assert arcs(net, f"k.s/done[{c}]") == ({f"k.s/busy[{c}]"}, {"k/lock", f"{c}/nin"},
                                           set())


def test_event_rows_one_fire_per_handler() -> None:
    _, net = _two()
    assert arcs(net, "k.e/fire[process]") == ({"k.e/enabled"}, {f"{E}/in", "k.e/sent"},
                                              {"k/busy"})
    assert arcs(net, "k.e/notified") == ({"k.e/sent", f"{E}/nout"}, {"k.e/enabled"}, set())


def test_event_default_handlers_and_contract() -> None:
    g = Graph("h", level="hfg")
    e1, e2, h = g.add(Ev, "e1"), g.add(Ev, "e2"), g.add(Handler, "h")
    d, d2 = g.add(Handler, "d"), g.add(Handler, "d2")
    g.connect(e1.e, h.s)
    g.connect(e2.e, h.s)
    g.connect(e1.e, h.t)
    g.connect(h.e, d.s)
    g.connect(h.only_t, d2.s)
    net = compile_graph(g)
    fires = sorted(t.name for t in net.transitions if t.element == "h.e")
    assert fires == ["h.e/fire[s[e1.e->h.s]]", "h.e/fire[s[e2.e->h.s]]",
                     "h.e/fire[t[e1.e->h.t]]", "h.e/notified"]
    assert arcs(net, "h.e/fire[s[e2.e->h.s]]")[2] == {"h.s/busy[e2.e->h.s]"}
    assert sorted(t.name for t in net.transitions if t.element == "h.only_t") == [
        "h.only_t/fire[t[e1.e->h.t]]", "h.only_t/notified"]


def test_lock_excludes_process_and_slots() -> None:
    _, net = _two()
    m = run(net, "s1/ti", "s1/to", f"{A}/i", f"{A}/o", "s2/ti", "s2/to", f"{B}/i", f"{B}/o",
            "ev/ti", "ev.e/fire[process]", "ev/to", "ev.e->k.s/i", "ev.e->k.s/o", "k/ti")
    assert "k.s/fire[ev.e->k.s]" not in can_fire(net, m)
    m = run(net, "k/to", start=m)
    assert "k.s/fire[ev.e->k.s]" in can_fire(net, m)
    m = run(net, "k.s/fire[ev.e->k.s]", start=m)
    assert "k/ti" not in can_fire(net, m) and "k/busy" not in marked(net, m)


def test_process_waits_until_its_events_may_fire_again() -> None:
    _, net = _two()
    m = run(net, "s1/ti", "s1/to", f"{A}/i", f"{A}/o", "s2/ti", "s2/to", f"{B}/i", f"{B}/o",
            "k/ti", "k.e/fire[process]", "k/to")
    # the event was sent but not yet notified: the next k/ti must wait for k.e/enabled
    assert "k.e/enabled" not in marked(net, m)
    assert arcs(net, "k/ti")[2] == {"k.e/enabled"}


def test_compiled_nets_are_safe_and_deadlock_free() -> None:
    class Small(Node):
        a = Input(int)
        x = Output(int)
        e = Event(triggered_by="process")
        s = Slot()

        def process(self, a): ...

    g = Graph("small")
    s1, k, d1, h, ev = (g.add(src, "s1"), g.add(Small, "k"), g.add(sink, "d1"),
                        g.add(Handler, "h"), g.add(Ev, "ev"))
    g.connect(s1.out, k.a)
    g.connect(k.x, d1.x)
    g.connect(k.e, h.s)
    g.connect(ev.e, k.s)
    reach, dead = explore(compile_graph(g))
    assert not dead
    assert all(m.is_safe() for m in reach)


def test_the_node_processes_again_only_after_down_stream_finished() -> None:
    g = Graph("chain")

    @node
    def mid(x: int) -> int: ...

    s, m, d = g.add(src, "s"), g.add(mid, "m"), g.add(sink, "d")
    g.connect(s.out, m.x)
    g.connect(m.out, d.x)
    net = compile_graph(g)
    reach, _ = explore(net)
    for mk in reach:
        # while the sink holds its token unprocessed, the source is never enabled
        if "m.out->d.x/out" in marked(net, mk):
            assert "s/ti" not in can_fire(net, mk)


def test_hybrid_connections_use_the_same_connection_net() -> None:
    g = Graph("h", level="hfg")
    e, k, h = g.add(Ev, "e"), g.add(Two, "k"), g.add(Handler, "h")
    s = g.add(src, "s")
    g.connect(e.e, k.a)
    g.connect(s.out, k.b)
    g.connect(k.x, h.s)
    net = compile_graph(g)
    assert arcs(net, "k/ti")[0] >= {"e.e->k.a/out"}
    assert arcs(net, "h.s/done[k.x->h.s]") == ({"h.s/busy[k.x->h.s]"},
                                                {"h/lock", "k.x->h.s/nin"}, set())
    reach, dead = explore(net)
    assert not dead and all(m.is_safe() for m in reach)


def test_level_parameter_refuses_features_above_it() -> None:
    g = Graph("h", level="hfg")
    e, k = g.add(Ev, "e"), g.add(Two, "k")
    g.connect(e.e, k.a)
    g.connect(g.add(src, "s").out, k.b)
    with pytest.raises(CompileError, match="hybrid"):
        compile_graph(g, level="sdf+")
    assert compile_graph(g, level="afg").name == "h"
    with pytest.raises(CompileError, match="levels are"):
        compile_graph(g, level="xyz")  # type: ignore[arg-type]
    a = Graph("a", level="afg")
    a.add(src, "s", active=True)
    with pytest.raises(CompileError, match="active"):
        compile_graph(a, level="hfg")


def test_compile_rechecks_the_whole_graph() -> None:
    inner = Graph("inner", level="hfg")
    inner.add_input("x", int)
    g = Graph("g", level="hfg")
    g.add(inner, "v")
    inner.add_output("y", int)
    with pytest.raises(GraphError, match="subgraph-changed"):
        compile_graph(g)


def test_the_net_is_named_after_the_graph_and_is_deterministic() -> None:
    g, net = _two()
    assert net.name == "two" and compile_graph(g) == net


# -- the colour level (section 6) ---------------------------------------------------------


class Maybe(Node):
    out = Output(int, emits="maybe")

    def process(self): ...


class Never(Node):
    out = Output(int, emits="never")

    def process(self): ...


class Mid(Node):
    x = Input(int)
    opt = Input(int, optional=True)
    out = Output(int)
    e = Event(triggered_by="process")

    def process(self, x, opt): ...


class Essential(Mid):
    essential = True


def _bottom_chain(mid: type[Node] = Mid, **kw: object) -> Net:
    g = Graph("bot")
    m, k, d, h = g.add(Maybe, "m"), g.add(mid, "k"), g.add(sink, "d"), g.add(Handler, "h")
    g.connect(m.out, k.x)
    g.connect(k.out, d.x)
    g.connect(k.e, h.s)
    return compile_graph(g, colours=True, **kw)  # type: ignore[arg-type]


def test_colour_variants_carry_logical_and_colour() -> None:
    net = _bottom_chain(pruning=False)
    c = "m.out->k.x"
    variants = {p.name: (p.logical, p.colour, p.role) for p in net.places
                if p.logical == f"{c}/buf"}
    assert variants == {f"{c}/buf[B]": (f"{c}/buf", "B", "buf"),
                        f"{c}/buf[⊥]": (f"{c}/buf", "⊥", "buf")}
    ti = {t.name: (t.logical, t.colour) for t in net.transitions if t.logical == "k/ti"}
    assert ti == {"k/ti[B]": ("k/ti", "B"), "k/ti[⊥]": ("k/ti", "⊥")}
    assert net.place("k/enabled").logical is None


def test_bottom_skips_processing_and_forwards_bottom() -> None:
    net = _bottom_chain(pruning=False)
    assert arcs(net, "k/ti[⊥]")[1] == {"k/busy[⊥]"}
    assert arcs(net, "k/ti[B]")[1] == {"k/busy[B]"}
    assert arcs(net, "k/to[⊥]") == ({"k/busy[⊥]"}, {"k.out->d.x/in[⊥]", "k/lock", "k/sent"},
                                    set())
    # no event is triggered while skipping: every fire reads the running busy place only
    assert [arcs(net, t.name)[2] for t in net.transitions if t.logical == "k.e/fire[process]"
            or t.name == "k.e/fire[process]"] == [{"k/busy[B]"}]


def test_bottom_on_an_optional_input_does_not_skip() -> None:
    g = Graph("opt")
    s, m, k, d = g.add(src, "s"), g.add(Maybe, "m"), g.add(Mid, "k"), g.add(sink, "d")
    g.connect(s.out, k.x)
    g.connect(m.out, k.opt)
    g.connect(k.out, d.x)
    net = compile_graph(g, colours=True)
    assert arcs(net, "k/ti[B,⊥]")[1] == {"k/busy[B]"}
    assert "k/busy[⊥]" not in net.place_index


def test_an_essential_node_processes_bottom() -> None:
    net = _bottom_chain(Essential)
    assert arcs(net, "k/ti[⊥]")[1] == {"k/busy[B]"}


def test_output_contracts_give_the_variants() -> None:
    g = Graph("contracts")
    m, n, s = g.add(Maybe, "m"), g.add(Never, "n"), g.add(src, "s")
    for i, p in enumerate((m.out, n.out, s.out)):
        g.connect(p, g.add(sink, f"d{i}").x)
    net = compile_graph(g, colours=True)
    assert sorted(t.colour or "" for t in net.transitions if t.logical == "m/to") == [
        "B:B", "B:⊥"]
    assert [t.colour for t in net.transitions if t.logical == "n/to"] == ["B:⊥"]
    assert [t.colour for t in net.transitions if t.logical == "s/to"] == ["B:B"]
    assert {p.colour for p in net.places if p.logical == "n.out->d1.x/in"} == {"⊥"}


def test_events_carry_e_never_bottom() -> None:
    net = _bottom_chain()
    assert {p.colour for p in net.places if p.element == "k.e->h.s" and p.colour} == {"E"}


def test_pruning_drops_bottom_and_notifies_at_once() -> None:
    net = _bottom_chain()
    assert arcs(net, "k/to[⊥:pruned]") == (
        {"k/busy[⊥]"}, {"k/lock", "k/sent", "k.out->d.x/nout"}, set())
    assert "k/to[⊥]" not in net.transition_index
    assert "k/to[⊥]" in _bottom_chain(pruning=False).transition_index
    assert "k/to[⊥:pruned]" in _bottom_chain(pruning={"k": True}).transition_index
    with pytest.raises(GraphError, match=r"which graph .bot. does not have"):
        _bottom_chain(pruning={"zz": True})


def test_pruned_and_unpruned_nets_are_deadlock_free() -> None:
    for net in (_bottom_chain(), _bottom_chain(pruning=False)):
        reach, dead = explore(net)
        assert not dead and all(m.is_safe() for m in reach)


# -- activity (chapter 7) ---------------------------------------------------------------


class Pass(Node):
    x = Input(int)
    out = Output(int)

    def process(self, x): ...


class Stop(Node):
    x = Input(int)
    out = Output(int, deactivates=True)

    def process(self, x): ...


def _afg(mid: type[Node] = Pass, *, active_src: bool = True) -> Net:
    g = Graph("act", level="afg")
    s, k, d = g.add(src, "s", active=active_src), g.add(mid, "k"), g.add(sink, "d")
    g.connect(s.out, k.x, active=True)
    g.connect(k.out, d.x, active=True)
    return compile_graph(g, colours=True)


def test_every_node_has_active_and_inactive() -> None:
    net = _afg()
    m0 = marked(net, net.initial)
    assert {"s/active", "k/inactive", "d/inactive"} <= m0
    assert not {"s/inactive", "k/active", "d/active"} & m0
    assert net.place("k/active").role == "active" and net.place("k/inactive").element == "k"


def test_rule1_and_rule2_an_active_node_emits_plus_one_and_turns_inactive() -> None:
    net = _afg()
    assert arcs(net, "s/to[B:B;active]") == (
        {"s/busy[B]", "s/active"},
        {"s.out->k.x/in[B+]", "s/lock", "s/sent", "s/inactive"}, set())
    assert arcs(net, "s/to[B:B;inactive]")[1] >= {"s.out->k.x/in[B]", "s/inactive"}


def test_rule3_reception_activates_or_deactivates() -> None:
    net = _afg()
    assert arcs(net, "k/ti[B+;inactive]")[1] >= {"k/active"}
    assert arcs(net, "k/ti[B;inactive]")[1] >= {"k/inactive"}
    stop = _afg(Stop)
    assert arcs(stop, "k/to[B:B;active]")[1] >= {"k.out->d.x/in[B-]", "k/active"}
    assert arcs(stop, "d/ti[B-;active]")[1] >= {"d/inactive"}


def test_bottom_carries_no_activity() -> None:
    g = Graph("bot", level="afg")
    m, d = g.add(Maybe, "m", active=True), g.add(sink, "d")
    g.connect(m.out, d.x, active=True)
    net = compile_graph(g, colours=True)
    assert arcs(net, "m/to[B:⊥;active]")[1] >= {"m.out->d.x/in[⊥]", "m/active"}
    assert {p.colour for p in net.places if p.logical == "m.out->d.x/in"} == {"B", "B+", "⊥"}


def test_activity_moves_along_the_chain_and_one_node_is_active() -> None:
    net = _afg()
    reach, dead = explore(net)
    assert not dead
    seen_active = set()
    for m in reach:
        on = {p.split("/")[0] for p in marked(net, m) if p.endswith("/active")}
        assert len(on) <= 1
        seen_active |= on
    assert seen_active == {"s", "k", "d"}


def test_inactive_connections_carry_modifier_zero() -> None:
    g = Graph("flat", level="afg")
    s, d = g.add(src, "s", active=True), g.add(sink, "d")
    g.connect(s.out, d.x)
    net = compile_graph(g, colours=True)
    assert {p.colour for p in net.places if p.logical == "s.out->d.x/in"} == {"B"}
    assert "s/to[B:B;active]" not in net.transition_index  # activity is irrelevant here


def test_rule5_an_init_port_fires_once_with_plus_one() -> None:
    g = Graph("init", level="afg")
    go, h = g.add_init("go"), g.add(Handler, "h")
    g.connect(go, h.s, active=True)
    net = compile_graph(g, colours=True)
    assert arcs(net, "*go/fire") == ({"*go/enabled"}, {"*go/sent", "*go->h.s/in[E+]"}, set())
    assert arcs(net, "*go/notified") == ({"*go/sent", "*go->h.s/nout"}, set(), set())
    assert arcs(net, "h.s/fire[*go->h.s][E+;inactive]")[1] == {"h.s/busy[*go->h.s]",
                                                                "h/active"}


def test_an_init_port_inside_a_subgraph_fires_once_too() -> None:
    inner = Graph("inner", level="afg")
    go, h = inner.add_init("go"), inner.add(Handler, "h")
    inner.connect(go, h.s, active=True)
    g = Graph("outer", level="afg")
    g.add(inner, "v")
    net = compile_graph(g, colours=True)
    assert arcs(net, "v:*go/fire") == ({"v:*go/enabled"},
                                       {"v:*go/sent", "v:*go->v:h.s/in[E+]"}, set())
    assert arcs(net, "v:*go/notified")[1] == set()
    assert net.transition("v:*go/fire").element == "v:*go"


def test_a_gate_forwards_only_while_active_and_a_state_node_triggers_only_while_active(
) -> None:
    class Gate(Pass):
        activity = "gate"

    class State(Node):
        activity = "state"
        s = Slot()
        e = Event(triggered_by="s")

    net = _afg(Gate)
    assert [t.colour for t in net.transitions if t.logical == "k/to"
            and t.colour and t.colour.endswith(";inactive")] == ["B:⊥;inactive"]
    g = Graph("st", level="afg")
    go, a, b = g.add_init("go"), g.add(State, "a"), g.add(Handler, "b")
    g.connect(go, a.s, active=True)
    g.connect(a.e, b.s, active=True)
    net = compile_graph(g, colours=True)
    assert [t.colour for t in net.transitions if t.logical and
            t.logical.startswith("a.e/fire")] == ["active"]


# -- sub-graphs and relays (section 8) --------------------------------------------------


class Relay(Node):
    s = Slot()
    ev = Event(triggered_by="s")


def _inner(data: bool = True, events: bool = True) -> Graph:
    inner = Graph("inner", level="hfg")
    if data:
        x, y = inner.add_input("x", int), inner.add_output("y", int)
        n = inner.add(Pass, "n")
        inner.connect(x, n.x)
        inner.connect(n.out, y)
    if events:
        se, sv = inner.add_slot("s"), inner.add_event("ev")
        r = inner.add(Relay, "r")
        inner.connect(se, r.s)
        inner.connect(r.ev, sv)
    return inner


def _outer(iterate: bool = False, data: bool = True, events: bool = True) -> Graph:
    class Lists(Node):
        out = Output(list[int])

        def process(self): ...

    @node
    def take(x: list[int]) -> None: ...

    g = Graph("outer", level="hfg")
    v = g.add(_inner(data, events), "v", iterate=iterate)
    if data:
        s, d = g.add(Lists if iterate else src, "s"), g.add(take if iterate else sink, "d")
        g.connect(s.out, v.x)
        g.connect(v.y, d.x)
    if events:
        e, h = g.add(Ev, "e"), g.add(Handler, "h")
        g.connect(e.e, v.s)
        g.connect(v.ev, h.s)
    return g


IN, OUT = "s.out->v.x", "v.y->d.x"
DI, DO = "v:*x->v:n.x", "v:n.out->v:*y"


def test_inner_nodes_and_connections_are_prefixed() -> None:
    net = compile_graph(_outer())
    assert "v:n/ti" in net.transition_index and net.transition("v:n/ti").element == "v:n"
    assert net.place(f"{DI}/in").element == DI
    assert "v/lock" not in net.place_index  # a sub-graph has no lock of its own


def test_relay_rows() -> None:
    net = compile_graph(_outer())
    assert arcs(net, "v/ti") == ({f"{IN}/out", "v/enabled"}, {f"{DI}/in", "v/running"}, set())
    assert arcs(net, "v/to") == ({"v/running", f"{DO}/out"}, {f"{OUT}/in", "v/sent"}, set())
    assert arcs(net, "v/no") == ({"v/sent", f"{OUT}/nout"}, {f"{DO}/nin", "v/notify"}, set())
    assert arcs(net, "v/ni") == ({"v/notify", f"{DI}/nout"}, {"v/enabled", f"{IN}/nin"},
                                 set())


def test_slot_and_event_relays_notify_after_the_inner_side() -> None:
    net = compile_graph(_outer())
    c, d = "e.e->v.s", "v:*s->v:r.s"
    assert arcs(net, f"v.s/fire[{c}]") == ({f"{c}/out", "v.s/enabled"},
                                           {f"v.s/busy[{c}]", f"{d}/in"}, set())
    assert arcs(net, f"v.s/done[{c}]") == ({f"v.s/busy[{c}]", f"{d}/nout"},
                                           {f"{c}/nin", "v.s/enabled"}, set())
    c2, d2 = "v.ev->h.s", "v:r.ev->v:*ev"
    assert arcs(net, f"v.ev/fire[{d2}]") == ({f"{d2}/out", "v.ev/enabled"},
                                             {f"v.ev/busy[{d2}]", f"{c2}/in"}, set())
    assert arcs(net, f"v.ev/done[{d2}]") == ({f"v.ev/busy[{d2}]", f"{c2}/nout"},
                                             {f"{d2}/nin", "v.ev/enabled"}, set())


def test_relayed_nets_are_safe_and_deadlock_free() -> None:
    graphs = [_outer(events=False), _outer(iterate=True, events=False), _outer(data=False)]
    for g in graphs:
        reach, dead = explore(compile_graph(g))
        assert not dead and all(m.is_safe() for m in reach)


def test_an_iterating_subgraph_chooses_next_element_or_done() -> None:
    net = compile_graph(_outer(iterate=True))
    assert arcs(net, "v/ti") == ({f"{IN}/out", "v/enabled"}, {"v/running"}, set())
    assert arcs(net, "v/next") == ({"v/running"}, {"v/element", f"{DI}/in"}, set())
    assert arcs(net, "v/gather") == ({"v/element", f"{DO}/out"}, {"v/gathered", f"{DO}/nin"},
                                     set())
    assert arcs(net, "v/resume") == ({"v/gathered", f"{DI}/nout"}, {"v/running"}, set())
    assert arcs(net, "v/to") == ({"v/running"}, {f"{OUT}/in", "v/sent"}, set())
    m = run(net, "s/ti", "s/to", f"{IN}/i", f"{IN}/o", "v/ti")
    assert {"v/next", "v/to"} <= can_fire(net, m)


def test_an_iterating_subgraph_compiles_at_the_colour_level() -> None:
    class Filter(Node):
        x = Input(int)
        out = Output(int, emits="maybe")

        def process(self, x): ...

    inner = Graph("inner", level="hfg")
    x, y = inner.add_input("x", int), inner.add_output("y", int)
    n = inner.add(Filter, "n")
    inner.connect(x, n.x)
    inner.connect(n.out, y)

    class Lists(Node):
        out = Output(list[int], emits="maybe")

        def process(self): ...

    @node
    def take(x: list[int]) -> None: ...

    g = Graph("it", level="hfg")
    s, v, d = g.add(Lists, "s"), g.add(inner, "v", iterate=True), g.add(take, "d")
    g.connect(s.out, v.x)
    g.connect(v.y, d.x)
    net = compile_graph(g, colours=True)
    di, do = "v:*x->v:n.x", "v:n.out->v:*y"
    # a list or ⊥ comes in; each element is a message; the answers may be ⊥
    assert {t.colour for t in net.transitions if t.logical == "v/ti"} == {"B", "⊥"}
    assert arcs(net, "v/next") == ({"v/running"}, {"v/element", f"{di}/in[B]"}, set())
    assert arcs(net, "v/gather[⊥]") == ({"v/element", f"{do}/out[⊥]"},
                                        {"v/gathered", f"{do}/nin"}, set())
    assert "v/gather[B]" in net.transition_index
    # the gathered list is a message, however many elements were ⊥
    assert arcs(net, "v/to") == ({"v/running"}, {"v.y->d.x/in[B]", "v/sent"}, set())
    assert {p.colour for p in net.places if p.logical == f"{di}/in"} == {"B"}
    reach, dead = explore(net)
    assert not dead and all(m.is_safe() for m in reach)


def test_relays_hand_colours_on_unchanged() -> None:
    g = Graph("col", level="hfg")
    inner = Graph("inner", level="hfg")
    x, y = inner.add_input("x", int), inner.add_output("y", int)
    n = inner.add(Pass, "n")
    inner.connect(x, n.x)
    inner.connect(n.out, y)
    m, v, d = g.add(Maybe, "m"), g.add(inner, "v"), g.add(sink, "d")
    g.connect(m.out, v.x)
    g.connect(v.y, d.x)
    net = compile_graph(g, colours=True)
    c, di = "m.out->v.x", "v:*x->v:n.x"
    assert arcs(net, "v/ti[⊥]") == ({f"{c}/out[⊥]", "v/enabled"},
                                    {f"{di}/in[⊥]", "v/running"}, set())
    assert arcs(net, "v/ti[B]")[1] == {f"{di}/in[B]", "v/running"}
    assert {t.colour for t in net.transitions if t.logical == "v/to"} == {"B", "⊥"}
    reach, dead = explore(net)
    assert not dead and all(mk.is_safe() for mk in reach)


def test_a_relayed_slot_takes_bottom_and_notifies_at_once() -> None:
    g = Graph("slot", level="hfg")
    inner = Graph("inner", level="hfg")
    inner.connect(inner.add_slot("s"), inner.add(Handler, "h").s)
    m, v = g.add(Maybe, "m"), g.add(inner, "v")
    g.connect(m.out, v.s)
    net = compile_graph(g, colours=True)
    c = "m.out->v.s"
    assert arcs(net, f"v.s/fire[{c}][⊥]") == ({f"{c}/out[⊥]"}, {f"{c}/nin"}, set())
    assert arcs(net, f"v.s/fire[{c}][B]")[1] == {f"v.s/busy[{c}]", "v:*s->v:h.s/in[E]"}
    reach, dead = explore(compile_graph(_outer(data=False), colours=True))
    assert not dead and all(mk.is_safe() for mk in reach)


def test_top_level_graph_ports_are_the_environment() -> None:
    g = _inner()
    net = compile_graph(g)
    assert arcs(net, "*x/to")[1] >= {"*x->n.x/in"}
    assert arcs(net, "*y/ti")[0] >= {"n.out->*y/out"}
    assert arcs(net, "*s/fire") == ({"*s/enabled"}, {"*s/sent", "*s->r.s/in"}, set())
    assert arcs(net, "*s/notified") == ({"*s/sent", "*s->r.s/nout"}, {"*s/enabled"}, set())
    assert "*ev.ev/fire[r.ev->*ev]" in net.transition_index
    reach, dead = explore(net)
    assert not dead and all(m.is_safe() for m in reach)


# -- FSMs (section 9) ---------------------------------------------------------------------


class Detector(Node):
    found = Event(triggered_by="process")
    lost = Event(triggered_by="process")

    def process(self): ...


def _mission() -> Graph:
    g = Graph("mission")
    det, motor = g.add(Detector, "det"), g.add(Handler, "motor")
    fsm = g.fsm("ctl", states=["search", "drive", "done"], initial="search", final=["done"])
    fsm.transition("search", "drive", on=det.found)
    fsm.transition("drive", "search", on=det.lost)
    fsm.transition("drive", "done", on=det.found, name="arrive")
    fsm.on_entry("drive", motor.s)
    return g


def test_fsm_states_are_places_and_transitions_consume_and_notify() -> None:
    net = compile_graph(_mission())
    states = {p.name: p.role for p in net.places if p.element == "ctl"}
    assert states == {"ctl/state[search]": "state", "ctl/state[drive]": "state",
                      "ctl/state[done]": "final"}
    assert marked(net, net.initial) >= {"ctl/state[search]", "ctl.motor_s/enabled"}
    f, e = "det.found->ctl.det_found", "ctl.motor_s->motor.s"
    assert arcs(net, "ctl/delta[search->drive]") == (
        {"ctl/state[search]", f"{f}/out", "ctl.motor_s/enabled"},
        {"ctl/state[drive]", f"{f}/nin", "ctl.motor_s/sent", f"{e}/in"}, set())
    assert arcs(net, "ctl.motor_s/notified") == ({"ctl.motor_s/sent", f"{e}/nout"},
                                                 {"ctl.motor_s/enabled"}, set())


def test_an_event_the_state_does_not_wait_for_is_consumed_and_notified() -> None:
    net = compile_graph(_mission())
    lost = "det.lost->ctl.det_lost"
    assert arcs(net, f"ctl/ignore[search:{lost}]") == ({f"{lost}/out"}, {f"{lost}/nin"},
                                                       {"ctl/state[search]"})
    assert f"ctl/ignore[drive:{lost}]" not in net.transition_index
    assert f"ctl/ignore[done:{lost}]" in net.transition_index
    reach, dead = explore(net)
    assert not dead and all(m.is_safe() for m in reach)


def test_initial_entry_events_fire_from_a_start_place() -> None:
    g = _mission()
    g.fsms["ctl"].on_entry("search", g.handle("motor").t)
    net = compile_graph(g)
    assert "ctl/state[search]" not in marked(net, net.initial)
    assert arcs(net, "ctl/enter[search]")[1] >= {"ctl/state[search]", "ctl.motor_t/sent"}


def test_fsm_nets_compile_at_the_colour_level() -> None:
    net = compile_graph(_mission(), colours=True)
    assert "ctl/delta[search->drive][E]" in net.transition_index


# -- contracts of section 7: always, exclusive groups, forwarding activity ----------------


class Always(Node):
    e = Event(triggered_by="process", always=True)

    def process(self): ...


class Chooser(Node):
    a = Event(triggered_by="process", group="g")
    b = Event(triggered_by="process", group="g")

    def process(self): ...


def _events(kind: type[Node], *ports: str, level: str = "sdf+") -> Graph:
    g = Graph("ev", level=level)  # type: ignore[arg-type]
    k = g.add(kind, "k")
    for p in ports:
        g.connect(k[p], g.add(Handler, f"h_{p}").s)
    return g


def test_an_always_event_fires_before_the_run_ends() -> None:
    net = compile_graph(_events(Always, "e"))
    c = "k.e->h_e.s"
    assert arcs(net, "k/ti") == ({"k/enabled", "k/lock"}, {"k/busy", "k.e/due[process]"},
                                 {"k.e/enabled"})
    assert arcs(net, "k.e/fire[process]") == ({"k.e/enabled", "k.e/due[process]"},
                                              {"k.e/sent", "k.e/paid[process]", f"{c}/in"},
                                              {"k/busy"})
    assert arcs(net, "k/to") == ({"k/busy", "k.e/paid[process]"}, {"k/lock", "k/sent"}, set())
    m = run(net, "k/ti")
    assert "k/to" not in can_fire(net, m)
    assert "k/to" in can_fire(net, run(net, "k.e/fire[process]", start=m))
    for colours in (False, True):
        reach, dead = explore(compile_graph(_events(Always, "e"), colours=colours))
        assert not dead and all(mk.is_safe() for mk in reach)


def test_a_maybe_event_owes_nothing() -> None:
    net = compile_graph(_events(Ev, "e"))
    assert arcs(net, "k/to")[0] == {"k/busy"}
    assert not [p for p in net.places if p.role in ("due", "paid")]


def test_an_always_event_of_a_slot_handler_is_owed_per_connection() -> None:
    class Echo(Node):
        s = Slot()
        e = Event(triggered_by="s", always=True)

    g = Graph("echo")
    k = g.add(Echo, "k")
    c = g.connect(g.add(Ev, "src").e, k.s).id
    g.connect(k.e, g.add(Handler, "h").s)
    net = compile_graph(g)
    h = f"s[{c}]"
    assert arcs(net, f"k.s/fire[{c}]")[1] == {f"k.s/busy[{c}]", f"k.e/due[{h}]"}
    assert arcs(net, f"k.s/done[{c}]")[0] == {f"k.s/busy[{c}]", f"k.e/paid[{h}]"}
    assert {"k.e/due[" + h + "]"} <= arcs(net, f"k.e/fire[{h}]")[0]


def test_an_exclusive_group_lets_a_run_trigger_at_most_one_member() -> None:
    net = compile_graph(_events(Chooser, "a", "b"))
    assert arcs(net, "k/ti")[1] == {"k/busy", "k.g/open[process]"}
    assert arcs(net, "k.a/fire[process]")[0] >= {"k.g/open[process]"}
    assert arcs(net, "k.a/fire[process]")[1] >= {"k.g/closed[process]"}
    assert arcs(net, "k.g/none[process]") == ({"k.g/open[process]"},
                                              {"k.g/closed[process]"}, set())
    assert arcs(net, "k/to")[0] == {"k/busy", "k.g/closed[process]"}
    assert net.transition("k.g/none[process]").element == "k.g"
    # once a fired, b cannot, even after a was notified
    m = run(net, "k/ti", "k.a/fire[process]", "k.a->h_a.s/i", "k.a->h_a.s/o",
            "h_a.s/fire[k.a->h_a.s]", "h_a.s/done[k.a->h_a.s]", "k.a->h_a.s/no",
            "k.a->h_a.s/ni", "k.a/notified")
    assert not {"k.b/fire[process]", "k.g/none[process]"} & can_fire(net, m)
    assert "k/to" in can_fire(net, m)
    reach, dead = explore(net)
    assert not dead
    assert not any({"k.a/sent", "k.b/sent"} <= marked(net, mk) for mk in reach)


def test_a_state_node_with_a_group_is_an_fsm_state() -> None:
    class State(Node):
        activity = "state"
        a = Event(triggered_by="process", group="g")
        b = Event(triggered_by="process", group="g")

        def process(self): ...

        @slot
        def enter(self, value): ...

    g = Graph("fsm", level="afg")
    g.add_init()
    x, y = g.add(State, "x"), g.add(State, "y")
    g.connect("*init", x.enter, active=True)
    g.connect(x.a, y.enter, active=True)
    g.connect(x.b, x.enter, active=True)
    g.connect(y.a, x.enter, active=True)
    net = compile_graph(g, colours=True)
    assert "x.a/fire[process][inactive]" not in net.transition_index
    assert arcs(net, "x.a/fire[process][active]")[0] >= {"x.g/open[process]", "x/active"}
    reach, dead = explore(net)
    assert not dead and all(m.is_safe() for m in reach)
    for m in reach:
        on = {p for p in marked(net, m) if p.endswith("/active")}
        assert len(on) <= 1


class Fwd(Node):
    forwards_activity = True
    x = Input(int)
    out = Output(int)
    e = Event(triggered_by="process")

    def process(self, x): ...


def test_a_forwarding_node_passes_on_the_modifier_it_received() -> None:
    net = _afg(Fwd)
    assert arcs(net, "k/ti[B+;inactive]")[1] == {"k/busy[B+]", "k/active"}
    assert arcs(net, "k/to[B+:B;active]")[1] == {"k.out->d.x/in[B+]", "k/lock", "k/sent",
                                                 "k/inactive"}
    # an active node that received 0 sends 0, where an agnostic one sends +1
    assert arcs(net, "k/to[B:B;active]")[1] == {"k.out->d.x/in[B]", "k/lock", "k/sent",
                                                "k/active"}
    assert arcs(_afg(Pass), "k/to[B:B;active]")[1] >= {"k.out->d.x/in[B+]"}
    assert {p.colour for p in net.places if p.logical == "k.out->d.x/in"} == {"B", "B+", "B-"}
    reach, dead = explore(net)
    assert not dead and all(m.is_safe() for m in reach)


def test_a_forwarding_node_passes_minus_one_on_and_so_do_its_events() -> None:
    g = Graph("fwd", level="afg")
    s, k, d = g.add(Stop, "s", active=True), g.add(Fwd, "k"), g.add(sink, "d")
    g.connect(g.add(src, "top").out, s.x)
    g.connect(s.out, k.x, active=True)
    g.connect(k.out, d.x, active=True)
    g.connect(k.e, g.add(Handler, "h").s, active=True)
    net = compile_graph(g, colours=True)
    assert arcs(net, "k/ti[B-;inactive]")[1] == {"k/busy[B-]", "k/inactive"}
    assert arcs(net, "k/to[B-:B;inactive]")[1] >= {"k.out->d.x/in[B-]"}
    assert arcs(net, "k.e/fire[process][B-;inactive]") == (
        {"k.e/enabled", "k/inactive"}, {"k.e/sent", "k.e->h.s/in[E-]", "k/inactive"},
        {"k/busy[B-]"})
