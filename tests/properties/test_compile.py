"""Properties of the compiler over random graphs of every level."""

from __future__ import annotations

import random
from typing import Any

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from petriflow.check import check_deadlock
from petriflow.compile import compile_graph
from petriflow.errors import GraphError
from petriflow.graph import Event, Graph, Input, Node, Output, PortRef, Slot
from petriflow.nets import Marking, Net, enabled, fire

# Random wiring often joins a maybe event with an output of the same node, which validation
# reports (SEMANTICS.md section 5); tests/graph/test_validation.py pins that warning, here
# it is no failure.
pytestmark = pytest.mark.filterwarnings("ignore::petriflow.errors.GraphWarning")

class Src(Node):
    out = Output(int, emits="maybe")

    def process(self): ...


class Pass(Node):
    x = Input(int)
    out = Output(int)

    def process(self, x): ...


class Join(Node):
    x = Input(int)
    y = Input(int, optional=True)
    out = Output(int, emits="maybe")
    e = Event(triggered_by="process")

    def process(self, x, y): ...


class Sink(Node):
    x = Input(object)

    def process(self, x): ...


class Async(Node):
    s = Slot()
    e = Event(triggered_by="s", deactivates=True)


class Text(Node):
    out = Output(str)

    def process(self): ...


TYPES = [Src, Pass, Join, Sink, Async, Text]


def _sub(level: str) -> Graph:
    inner = Graph("inner", level=level)  # type: ignore[arg-type]
    x, y, se, ev = (inner.add_input("x", int), inner.add_output("y", int),
                    inner.add_slot("s"), inner.add_event("ev"))
    n, a = inner.add(Pass, "n"), inner.add(Async, "a")
    inner.connect(x, n.x)
    inner.connect(n.out, y)
    inner.connect(se, a.s)
    inner.connect(a.e, ev)
    return inner


def _ports(g: Graph) -> tuple[list[PortRef], list[PortRef]]:
    srcs, dsts = [], []
    for nid, inst in g.nodes.items():
        for p in inst.spec.ports():
            ref = g.port(nid, p.name)
            (srcs if ref.kind in ("output", "event") else dsts).append(ref)
    for name in g.ports:
        ref = g.port("*" + name)
        (srcs if ref.kind in ("output", "event") else dsts).append(ref)
    return srcs, dsts


def connect_inputs(g: Graph, source: type[Node]) -> None:
    """Feed every non-optional input left unconnected from a ``source`` node of its own:
    a graph with such an input is refused (SEMANTICS.md section 5)."""
    for nid, inst in list(g.nodes.items()):
        for decl in inst.spec.inputs:
            ref = g.port(nid, decl.name)
            if not decl.optional and not g.incoming(ref):
                g.connect(g.add(source, f"feed_{nid}_{decl.name}").out, ref)


def _snapshot(g: Graph) -> tuple[Any, ...]:
    return (tuple(g.nodes), g.connections, tuple(g.ports))


@st.composite
def graphs(draw: st.DrawFn, colours: bool = False) -> tuple[Graph, int]:
    level = draw(st.sampled_from(["sdf+", "hfg", "afg"]))
    g = Graph("rnd", level=level)
    for i in range(draw(st.integers(1, 5))):
        active = level == "afg" and draw(st.booleans())
        g.add(draw(st.sampled_from(TYPES)), f"n{i}", active=active)
    if level != "sdf+" and draw(st.booleans()):
        g.add_slot("poke")
    if level != "sdf+" and draw(st.booleans()):
        g.add(_sub(level), "sub")
    if level == "afg" and draw(st.booleans()):
        g.add_init()
    refused = 0
    for _ in range(draw(st.integers(0, 10))):
        srcs, dsts = _ports(g)
        if not srcs or not dsts:
            break
        s, d = draw(st.sampled_from(srcs)), draw(st.sampled_from(dsts))
        before = _snapshot(g)
        try:
            g.connect(s, d, active=level == "afg" and draw(st.booleans()))
        except GraphError as error:
            refused += 1
            assert error.rule and _snapshot(g) == before
    connect_inputs(g, Src)
    return g, refused


def _elements(g: Graph, prefix: str = "") -> set[str]:
    known = {prefix + c.src.label + "->" + prefix + c.dst.label for c in g.connections}
    for nid, inst in g.nodes.items():
        known.add(prefix + nid)
        known |= {f"{prefix}{nid}.{p.name}" for p in inst.spec.ports()}
        if isinstance(inst.type, Graph):
            known |= _elements(inst.type, f"{prefix}{nid}:")
    if not prefix:
        known |= {"*" + name for name in g.ports}
    return known


def _walk(net: Net, seed: int, steps: int = 60) -> list[Marking]:
    rng, m, seen = random.Random(seed), net.initial, [net.initial]
    for _ in range(steps):
        ts = enabled(net, m)
        if not ts:
            break
        m = fire(net, m, rng.choice(ts))
        seen.append(m)
    return seen


FAST = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@FAST
@given(graphs(), st.booleans())
def test_every_element_is_named_and_every_node_and_connection_appears(
        case: tuple[Graph, int], colours: bool) -> None:
    g, _ = case
    net = compile_graph(g, colours=colours)
    known = _elements(g)
    for x in (*net.places, *net.transitions):
        assert x.role and x.element in known, x
        assert (x.logical is None) == (x.colour is None)
    logical = {t.logical or t.name for t in net.transitions}
    for nid, inst in g.nodes.items():
        if inst.spec.has_process:
            assert f"{nid}/ti" in logical and f"{nid}/no" in logical
    for c in g.connections:
        assert {f"{c.id}/i", f"{c.id}/o", f"{c.id}/no", f"{c.id}/ni"} <= logical


@FAST
@given(graphs(), st.integers(0, 2**16))
def test_colour_variants_are_never_marked_together_and_nets_stay_safe(
        case: tuple[Graph, int], seed: int) -> None:
    g, _ = case
    net = compile_graph(g, colours=True)
    groups: dict[str, list[int]] = {}
    for i, p in enumerate(net.places):
        if p.logical is not None:
            groups.setdefault(p.logical, []).append(i)
    for m in _walk(net, seed):
        assert m.is_safe()
        for idx in groups.values():
            assert sum(m[i] for i in idx) <= 1
    flow = compile_graph(g)
    for m in _walk(flow, seed):
        assert m.is_safe()


@FAST
@given(graphs(), st.data())
def test_a_rule_breaking_request_is_refused_and_never_compiled(
        case: tuple[Graph, int], data: st.DataObject) -> None:
    g, _ = case
    before = _snapshot(g)
    srcs, dsts = _ports(g)
    mistakes = [lambda: g.add(Src, "n0"), lambda: g.add(Src, "bad id")]
    taken = [c.dst for c in g.connections if c.dst.kind == "input"]
    if taken and srcs:
        mistakes.append(lambda: g.connect(srcs[0], taken[0]))
    texts = [r for r in srcs if r.type is str]
    ints = [r for r in dsts if r.type is int]
    if texts and ints:
        mistakes.append(lambda: g.connect(texts[0], ints[0]))
    if g.level != "afg" and srcs and dsts:
        mistakes.append(lambda: g.connect(srcs[0], dsts[0], active=True))
    mistake = data.draw(st.sampled_from(mistakes))
    try:
        mistake()
    except GraphError:
        pass
    else:
        raise AssertionError("a rule-breaking request was accepted")
    assert _snapshot(g) == before
    compile_graph(g)


class Tell(Node):
    """Passes on a message or ``⊥`` and always tells a message on an event: the event
    reaches an input as a second stream (an HFG hybrid connection)."""

    x = Input(int)
    out = Output(int, emits="maybe")
    e = Event(int, triggered_by="process", always=True)

    def process(self, x): ...


class Cam(Node):
    out = Output(int)

    def process(self): ...


class Both(Node):
    x = Input(int)
    y = Input(int)
    out = Output(int)

    def process(self, x, y): ...


@st.composite
def hybrid_graphs(draw: st.DrawFn) -> Graph:
    """Small HFGs where ``⊥`` flows and events feed inputs: where pruning can go wrong.

    Nodes are added in order and each input is fed from an output or event of an earlier
    node, so streams split and join again often (figure 3.17 and its variants).
    """
    g = Graph("rnd", level="hfg")
    sources: list[PortRef] = []
    for i in range(draw(st.integers(3, 6))):
        kinds = [Cam, Src, Tell, Pass, Both, Both, Sink]
        kind = draw(st.sampled_from(kinds[:2] if i == 0 else kinds[2:]))
        handle = g.add(kind, f"n{i}")
        for decl in kind.spec.inputs:
            g.connect(draw(st.sampled_from(sources)), handle[decl.name])
        sources += [handle[p.name] for p in (*kind.spec.outputs, *kind.spec.events)]
    return g


def _figure_3_17_hybrid() -> Graph:
    g = Graph("fig", level="hfg")
    cam, tell, relay, join = (g.add(Cam, "n0"), g.add(Tell, "n1"), g.add(Pass, "n2"),
                              g.add(Both, "n3"))
    g.connect(cam.out, tell.x)
    g.connect(tell.out, relay.x)
    g.connect(relay.out, join.x)
    g.connect(tell.e, join.y)
    return g


# about one in a hundred drawn graphs deadlocked under the old analysis; the example pins
# the smallest one (figure 3.17 with the second stream an event)
@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(hybrid_graphs())
@example(_figure_3_17_hybrid())
def test_default_pruning_never_deadlocks_a_graph_that_is_deadlock_free_without(
        g: Graph) -> None:
    plain = check_deadlock(compile_graph(g, colours=True, pruning=False), max_states=20_000)
    pruned = check_deadlock(compile_graph(g, colours=True), max_states=20_000)
    if plain.holds:
        assert not pruned.violated, pruned.trace
