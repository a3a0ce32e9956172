"""One case per rule of SEMANTICS.md section 5 (and the declaration rules of section 7).

Each case makes one mistake and expects the GraphError to name the rule, the node and the
port; a refused call must leave the graph exactly as it was.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from petriflow.errors import GraphError
from petriflow.graph import Event, Graph, Input, Node, Output, Param, Slot, node


class Pose:
    pass


class Stamped(Pose):
    pass


class Path:
    pass


class Source(Node):
    out = Output(Pose)
    done = Event(triggered_by="process")

    def process(self): ...


class Relay(Node):
    inp = Input(Pose)
    out = Output(Pose)
    kick = Slot()
    fired = Event()

    def process(self, inp): ...


class Planner(Node):
    goal = Input(Pose)
    path = Output(Path, emits="maybe")
    level = Param(0.5)

    def process(self, goal): ...


@node
def split(x: Pose) -> tuple[Pose, Pose]: ...


def _base(level: str = "hfg") -> tuple[Graph, dict[str, Any]]:
    g = Graph("g", level=level)  # type: ignore[arg-type]
    h = {"src": g.add(Source, "src"), "a": g.add(Relay, "a"), "b": g.add(Relay, "b"),
         "plan": g.add(Planner, "plan"), "split": g.add(split, "split")}
    g.connect(h["src"].out, h["a"].inp)
    return g, h


def _sub(level: str = "hfg") -> Graph:
    sub = Graph("sub", level=level)  # type: ignore[arg-type]
    sub.add_input("x", Pose)
    return sub


def _snapshot(g: Graph) -> tuple[object, ...]:
    return (tuple(g.nodes), g.connections, tuple(g.ports), tuple(g.fsms))


Case = tuple[str, Callable[[Graph, dict[str, Any]], object], str, str | None, str | None]

CASES: list[Case] = [
    ("bad-id", lambda g, h: g.add(Source, "a.b"), "bad-id", "a.b", None),
    ("duplicate-id", lambda g, h: g.add(Source, "src"), "duplicate-id", "src", None),
    ("duplicate-id-fsm", lambda g, h: g.fsm("a", ["s"], "s"), "duplicate-id", "a", None),
    ("unknown-node", lambda g, h: g.connect("nope.out", "a.inp"), "unknown-node", "nope",
     None),
    ("unknown-port", lambda g, h: g.connect(h["split"].out2, h["b"].inp), "unknown-port",
     "split", "out2"),
    ("unknown-param", lambda g, h: g.add(Planner, "p2", speed=1), "unknown-param", "p2",
     None),
    ("node-type", lambda g, h: g.add(int, "x"), "node-type", "x", None),  # type: ignore
    ("iterate-node", lambda g, h: g.add(Source, "x", iterate=True), "iterate", "x", None),
    ("iterate-no-input", lambda g, h: g.add(Graph("empty", "hfg"), "x", iterate=True),
     "iterate", "x", None),
    ("recursive-subgraph", lambda g, h: g.add(g, "self"), "recursive-subgraph", "self", None),
    ("subgraph-params", lambda g, h: g.add(_sub(), "s", level=1), "unknown-param", "s", None),
    ("subgraph-above-parent", lambda g, h: g.add(_sub("afg"), "s"), "level-subgraph", "s",
     None),
    ("port-ref", lambda g, h: g.connect(42, h["a"].inp), "port-ref", None, None),  # type: ignore
    ("foreign-port", lambda g, h: g.connect(_base()[1]["src"].out, h["b"].inp),
     "foreign-port", "src", "out"),
    ("direction-source", lambda g, h: g.connect(h["a"].inp, h["b"].inp), "direction", "a",
     "inp"),
    ("direction-target", lambda g, h: g.connect(h["a"].out, h["b"].out), "direction", "b",
     "out"),
    ("type-mismatch", lambda g, h: g.connect(h["plan"].path, h["b"].inp), "type-mismatch",
     "b", "inp"),
    ("duplicate-connection", lambda g, h: g.connect(h["src"].out, h["a"].inp),
     "duplicate-connection", "a", "inp"),
    ("input-fan-in", lambda g, h: g.connect(h["b"].out, h["a"].inp), "input-fan-in", "a",
     "inp"),
    ("sync-cycle-self", lambda g, h: g.connect(h["b"].out, h["b"].inp), "sync-cycle", "b",
     "inp"),
    ("sync-cycle-event-into-input", lambda g, h: (g.connect(h["a"].out, h["b"].inp),
                                                  g.connect(h["b"].fired, h["plan"].goal),
                                                  g.connect(h["plan"].out_level,
                                                            h["split"].x),
                                                  g.connect(h["split"].out0, h["plan"].in_level)),
     "sync-cycle", "plan", "in_level"),
    ("activity-connection", lambda g, h: g.connect(h["a"].out, h["b"].inp, active=True),
     "level-activity", "b", "inp"),
    ("activity-node", lambda g, h: g.add(Source, "x", active=True), "level-activity", "x",
     None),
    ("activity-init", lambda g, h: g.add_init("go"), "level-activity", None, "*go"),
    ("duplicate-graph-port", lambda g, h: (g.add_input("x"), g.add_output("x")),
     "duplicate-id", None, "*x"),
    ("unknown-graph-port", lambda g, h: g.connect("*zz", h["b"].inp), "unknown-port", None,
     "*zz"),
    ("fsm-state", lambda g, h: g.fsm("m", ["s"], "t"), "fsm-state", "m", None),
    ("fsm-final", lambda g, h: g.fsm("m", ["s", "f"], "s", ["f"]).transition("f", "s"),
     "fsm-final", "m", None),
    ("fsm-trigger", lambda g, h: g.fsm("m", ["s", "t"], "s").transition("s", "t",
                                                                     on=h["a"].out),
     "fsm-trigger", "a", "out"),
    ("fsm-emit", lambda g, h: g.fsm("m", ["s"], "s").on_entry("s", h["a"].inp), "fsm-emit",
     "a", "inp"),
]


@pytest.mark.parametrize(("case", "mistake", "rule", "node_id", "port"), CASES,
                         ids=[c[0] for c in CASES])
def test_each_rule_is_refused_and_leaves_the_graph_unchanged(
        case: str, mistake: Callable[[Graph, dict[str, Any]], object], rule: str,
        node_id: str | None, port: str | None) -> None:
    g, h = _base()
    before = _snapshot(g)
    if case == "sync-cycle-event-into-input":
        with pytest.raises(GraphError) as info:
            mistake(g, h)
        # the first three connections were valid and stay; only the last was refused
        assert len(g.connections) == len(before[1]) + 3
    else:
        with pytest.raises(GraphError) as info:
            mistake(g, h)
        if not case.startswith("fsm") and case != "duplicate-graph-port":
            assert _snapshot(g) == before
    err = info.value
    assert (err.rule, err.node, err.port) == (rule, node_id, port)
    assert f"[rule: {rule}]" in str(err)


SDF_CASES: list[Case] = [
    ("hybrid-event-to-input", lambda g, h: g.connect(h["src"].done, h["b"].inp),
     "level-kinds", "b", "inp"),
    ("hybrid-output-to-slot", lambda g, h: g.connect(h["a"].out, h["b"].kick), "level-kinds",
     "b", "kick"),
    ("graph-port", lambda g, h: g.add_input("x"), "level-graph-port", None, "*x"),
    ("subgraph", lambda g, h: g.add(Graph("empty"), "s"), "level-subgraph", "s", None),
]


@pytest.mark.parametrize(("case", "mistake", "rule", "node_id", "port"), SDF_CASES,
                         ids=[c[0] for c in SDF_CASES])
def test_sdf_plus_refuses_what_only_hybrid_graphs_allow(
        case: str, mistake: Callable[[Graph, dict[str, Any]], object], rule: str,
        node_id: str | None, port: str | None) -> None:
    g, h = _base("sdf+")
    before = _snapshot(g)
    with pytest.raises(GraphError) as info:
        mistake(g, h)
    assert (info.value.rule, info.value.node, info.value.port) == (rule, node_id, port)
    assert _snapshot(g) == before


def test_afg_refuses_an_fsm() -> None:
    g = Graph("g", level="afg")
    with pytest.raises(GraphError) as info:
        g.fsm("m", ["s"], "s")
    assert info.value.rule == "level-fsm"
    assert not g.fsms


def test_a_subgraph_node_has_no_activity_of_its_own() -> None:
    g = Graph("g", level="afg")
    with pytest.raises(GraphError) as info:
        g.add(Graph("inner", level="afg"), "v", active=True)
    assert (info.value.rule, info.value.node) == ("subgraph-activity", "v")
    assert not g.nodes


def test_unknown_port_message_lists_the_alternatives() -> None:
    _, h = _base()
    with pytest.raises(GraphError, match=r"^node 'split' has no port 'out2'; its inputs are: "
                       r"x; its outputs are: out0, out1"):
        h["split"].out2  # noqa: B018


def test_slots_take_many_connections_inputs_one() -> None:
    g, h = _base()
    g.connect(h["src"].done, h["b"].kick)
    g.connect(h["a"].fired, h["b"].kick)
    assert len(g.incoming(h["b"].kick)) == 2


def test_a_cycle_through_a_slot_is_allowed() -> None:
    g, h = _base()
    g.connect(h["a"].out, h["b"].inp)
    g.connect(h["b"].out, h["a"].kick)
    assert len(g.connections) == 3


def test_subtypes_flow_into_supertypes_only() -> None:
    class Emit(Node):
        out = Output(Stamped)

        def process(self): ...

    class Take(Node):
        inp = Input(Stamped)

        def process(self, inp): ...

    g, h = _base()
    e, t = g.add(Emit, "e"), g.add(Take, "t")
    g.connect(e.out, h["b"].inp)
    with pytest.raises(GraphError, match=r"sends Pose, 't\.inp' expects Stamped"):
        g.connect(h["b"].out, t.inp)


def test_a_sync_cycle_through_a_subgraph_is_found_at_connect() -> None:
    def sub(through: bool) -> Graph:
        inner = Graph("sub", level="hfg")
        x, y = inner.add_input("x", Pose), inner.add_output("y", Pose)
        r, src = inner.add(Relay, "r"), inner.add(Source, "src")
        inner.connect(x, r.inp)
        inner.connect(r.out if through else src.out, y)
        return inner

    g, _ = _base()
    c, s = g.add(Relay, "c"), g.add(sub(through=True), "s")
    g.connect(c.out, s.x)
    with pytest.raises(GraphError) as info:
        g.connect(s.y, c.inp)
    assert (info.value.rule, info.value.node, info.value.port) == ("sync-cycle", "c", "inp")
    assert "cycle s.y -> c.inp -> c.out -> s.x -> s.y;" in str(info.value)
    d, t = g.add(Relay, "d"), g.add(sub(through=False), "t")
    g.connect(d.out, t.x)
    g.connect(t.y, d.inp)  # no inner path from x to y: no cycle


def test_validate_catches_a_subgraph_changed_after_it_was_added() -> None:
    sub = _sub()
    g, _ = _base()
    g.add(sub, "s")
    sub.add_output("late")
    with pytest.raises(GraphError) as info:
        g.validate()
    assert info.value.rule == "subgraph-changed"


@pytest.mark.parametrize(("make", "rule"), [
    (lambda: type("T", (Node,), {"x": Input(int)}), "no-process"),
    (lambda: type("T", (Node,), {"e": Event(triggered_by="reset"),
                                 "process": lambda self: None}), "event-handler"),
    (lambda: type("T", (Node,), {"level": Param(1), "in_level": Input(int),
                                 "process": lambda self: None}), "duplicate-port"),
    (lambda: Output(int, emits="often"), "contract"),  # type: ignore[arg-type]
    (lambda: type("T", (Node,), {"activity": "sleepy"}), "contract"),
], ids=["no-process", "event-handler", "duplicate-port", "emits", "activity"])
def test_node_type_declarations_are_checked_when_the_class_is_made(
        make: Callable[[], object], rule: str) -> None:
    with pytest.raises(GraphError) as info:
        make()
    assert info.value.rule == rule


# -- a non-optional input with no connection (section 5) -------------------------------


@node
def frames() -> int: ...


@node
def pair(x: int, y: int) -> None: ...


@node
def maybe_pair(x: int, y: int = 0) -> None: ...


def _open_join() -> Graph:
    g = Graph("open")
    g.connect(g.add(frames, "cam").out, g.add(pair, "join").x)
    return g


def test_an_unconnected_input_is_refused_naming_node_port_rule_and_fix() -> None:
    from petriflow.compile import compile_graph

    with pytest.raises(GraphError) as info:
        compile_graph(_open_join())
    error = info.value
    assert (error.node, error.port, error.rule) == ("join", "y", "unconnected-input")
    assert "input join.y is not optional and has no connection" in str(error)
    assert "connect" in str(error) and "optional" in str(error)


def test_the_runtime_and_validate_refuse_it_too() -> None:
    from petriflow.runtime import Runtime

    g = _open_join()
    for call in (g.validate, lambda: Runtime(g)):
        with pytest.raises(GraphError, match=r"join\.y") as info:
            call()
        assert info.value.rule == "unconnected-input"


def test_an_optional_input_or_a_connected_one_needs_nothing_more() -> None:
    from petriflow.compile import compile_graph

    g = Graph("ok")
    g.connect(g.add(frames, "cam").out, g.add(maybe_pair, "join").x)
    compile_graph(g)
    g = _open_join()
    g.connect(g.add(frames, "cam2").out, g.handle("join").y)
    compile_graph(g)


def test_a_graph_port_feeding_an_inner_input_counts_as_its_connection() -> None:
    from petriflow.compile import compile_graph

    inner = Graph("inner", level="hfg")
    inner.connect(inner.add_input("x", int), inner.add(pair, "k").x)
    inner.connect(inner.add_input("y", int), inner.handle("k").y)
    g = Graph("g", level="hfg")
    v = g.add(inner, "v")
    g.connect(g.add(frames, "a").out, v.x)
    with pytest.raises(GraphError) as info:  # the sub-graph node's own input is unfed
        compile_graph(g)
    assert (info.value.node, info.value.port) == ("v", "y")
    g.connect(g.add(frames, "b").out, v.y)
    compile_graph(g)


def test_an_inner_input_left_open_is_refused_in_its_own_graph() -> None:
    from petriflow.compile import compile_graph

    inner = Graph("inner", level="hfg")
    inner.connect(inner.add_input("x", int), inner.add(pair, "k").x)
    g = Graph("g", level="hfg")
    g.connect(g.add(frames, "a").out, g.add(inner, "v").x)
    with pytest.raises(GraphError, match=r"graph 'inner': input k\.y") as info:
        compile_graph(g)
    assert (info.value.node, info.value.port) == ("k", "y")


def test_a_graph_output_with_nothing_inside_is_refused() -> None:
    from petriflow.compile import compile_graph

    g = Graph("g", level="hfg")
    g.add(frames, "a")
    g.add_output("result", int)
    with pytest.raises(GraphError, match=r"output port \*result has no connection") as info:
        compile_graph(g)
    assert (info.value.port, info.value.rule) == ("*result", "unconnected-input")


# -- parameter values against their declared types (section 5) -------------------------


class Threshold(Node):
    x = Input(float)
    out = Output(bool)
    threshold = Param(0.5, float)
    label = Param("edge")

    def process(self, x): ...


@node
def scaled(x: int, *, factor: int = 2) -> int: ...


@pytest.mark.parametrize(("make", "param"), [
    (lambda g: g.add(Threshold, "t", threshold="high"), "threshold"),
    (lambda g: g.add(scaled, "t", factor=2.5), "factor"),
], ids=["class", "function"])
def test_a_parameter_value_of_the_wrong_type_is_refused_where_it_is_given(
        make: Callable[[Graph], object], param: str) -> None:
    g = Graph("p")
    with pytest.raises(GraphError) as info:
        make(g)
    assert (info.value.node, info.value.port, info.value.rule) == ("t", param, "param-type")
    assert f"parameter {param!r} is declared" in str(info.value)
    assert dict(g.nodes) == {}


def test_conforming_and_untyped_parameter_values_are_taken() -> None:
    g = Graph("p")
    # an int is a float along the numeric tower; an untyped parameter takes anything
    g.add(Threshold, "t", threshold=1, label=3)
    assert dict(g.nodes["t"].params) == {"threshold": 1, "label": 3}


# -- wiring that can deadlock by its contracts alone (section 5, a warning) --------------


class Finder(Node):
    x = Input(int)
    a = Output(int)
    found = Event(int, triggered_by="process")
    sure = Event(int, triggered_by="process", always=True)

    def process(self, x): ...


def _maybe_event_join(event: str = "found") -> Graph:
    g = Graph("contract", level="hfg")
    f, j = g.add(Finder, "finder"), g.add(pair, "join")
    g.connect(g.add(frames, "cam").out, f.x)
    g.connect(f.a, j.x)
    g.connect(f[event], j.y)
    return g


def test_a_maybe_event_joined_with_its_own_node_is_warned_about_naming_the_connection() -> None:
    from petriflow.compile import compile_graph
    from petriflow.errors import GraphWarning, PetriflowWarning

    g = _maybe_event_join()
    with pytest.warns(GraphWarning, match=r"connection finder\.found->join\.y can deadlock "
                      r"by its contracts alone") as caught:
        compile_graph(g)
    warning = caught[0].message
    assert isinstance(warning, PetriflowWarning) and isinstance(warning, UserWarning)
    assert (warning.connection, warning.node, warning.port) == ("finder.found->join.y",  # type: ignore[attr-defined]
                                                                "join", "y")


def test_an_always_event_or_a_join_of_other_nodes_is_not_warned_about() -> None:
    import warnings

    from petriflow.compile import compile_graph

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        compile_graph(_maybe_event_join("sure"))
        g = Graph("other", level="hfg")
        f, j = g.add(Finder, "finder"), g.add(pair, "join")
        g.connect(g.add(frames, "cam").out, f.x)
        g.connect(g.add(frames, "cam2").out, j.x)
        g.connect(f.found, j.y)
        compile_graph(g)
        g = Graph("out", level="hfg")
        f = g.add(Finder, "finder")
        g.connect(g.add(frames, "cam").out, f.x)
        g.connect(f.found, g.add_output("found", int))
        compile_graph(g)
