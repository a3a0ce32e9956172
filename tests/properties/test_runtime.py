"""Random graphs run under both schedulers, and every record replays against the net."""

from __future__ import annotations

import contextlib
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from petriflow.errors import GraphError
from petriflow.graph import Event, Graph, Input, Node, Output, slot
from petriflow.runtime import Runtime, SimClock, replay
from tests.properties.test_compile import _ports, connect_inputs
from tests.properties.test_compile import graphs as compile_graphs

# Random wiring often joins a maybe event with an output of the same node, which validation
# reports (SEMANTICS.md section 5); tests/graph/test_validation.py pins that warning, here
# it is no failure.
pytestmark = pytest.mark.filterwarnings("ignore::petriflow.errors.GraphWarning")

class Src(Node):
    out = Output(int, emits="maybe")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.n = 0

    def process(self) -> int | None:
        self.n += 1
        return self.n if self.n % 3 else None


class Pass(Node):
    x = Input(int)
    out = Output(int)

    def process(self, x: int | None) -> int:
        # an event wired into the input may carry no value (the init port's carries None)
        return (x or 0) + 1


class Join(Node):
    x = Input(int)
    y = Input(int, optional=True)
    out = Output(int, emits="maybe")
    e = Event(int, triggered_by="process")

    def process(self, x: int | None, y: int | None) -> int | None:
        if x is not None and x % 2:
            self.trigger("e", x)
        return None if x is None or y is None else x + y


class Sink(Node):
    x = Input(object)

    def process(self, x: object) -> None: ...


class Async(Node):
    e = Event(int, triggered_by="s", deactivates=True)

    @slot
    def s(self, value: int) -> None:
        # typed as its event: a text forwarded as an int event breaks the contract (the
        # runtime checks every message against its port type)
        self.trigger("e", value)


class Text(Node):
    out = Output(str)

    def process(self) -> str:
        return "t"


TYPES = [Src, Pass, Join, Sink, Async, Text]


@st.composite
def graphs(draw: st.DrawFn) -> Graph:
    """Random graphs of every level whose nodes keep their contracts."""
    level = draw(st.sampled_from(["sdf+", "hfg", "afg"]))
    g = Graph("rnd", level=level)
    for i in range(draw(st.integers(1, 5))):
        g.add(draw(st.sampled_from(TYPES)), f"n{i}", active=level == "afg" and draw(st.booleans()))
    if level == "afg" and draw(st.booleans()):
        g.add_init()
    for _ in range(draw(st.integers(0, 10))):
        srcs, dsts = _ports(g)
        if not srcs or not dsts:
            break
        with contextlib.suppress(GraphError):
            g.connect(draw(st.sampled_from(srcs)), draw(st.sampled_from(dsts)),
                      active=level == "afg" and draw(st.booleans()))
    connect_inputs(g, Src)
    return g


FAST = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@FAST
@given(graphs(), st.sampled_from(["sequential", "threaded"]), st.integers(0, 2**16))
def test_runs_of_random_graphs_replay_and_keep_their_contracts(
        g: Graph, scheduler: str, seed: int) -> None:
    with Runtime(g, scheduler=scheduler, seed=seed, clock=SimClock()) as rt:  # type: ignore[arg-type]
        report = rt.run(steps=300)
        assert rt.incidents == ()
        assert report.reason in ("steps", "dead")
        assert rt.marking.is_safe()
        assert replay(rt.net, rt.record) == rt.marking
        assert rt.active_nodes() == {p.element for p, n in zip(rt.net.places, rt.marking,
                                                               strict=True)
                                     if n and p.role == "active"}
        assert sum(p.count for p in rt.profile().values()) >= 0


@FAST
@given(graphs(), st.integers(0, 2**16))
def test_the_same_seed_gives_the_same_sequential_run(g: Graph, seed: int) -> None:
    firings = []
    for _ in range(2):
        rt = Runtime(g, seed=seed, clock=SimClock())
        rt.run(steps=200)
        firings.append(rt.record.firings)
    assert firings[0] == firings[1]


@FAST
@given(compile_graphs(), st.sampled_from(["sequential", "threaded"]), st.integers(0, 2**16))
def test_nodes_that_break_their_contracts_are_caught_and_the_record_still_replays(
        case: tuple[Graph, int], scheduler: str, seed: int) -> None:
    # the compiler's random graphs use node types whose code does nothing: outputs declared
    # always get no message, and slots have no handler; every such failure is recorded
    g, _ = case
    with Runtime(g, scheduler=scheduler, seed=seed, on_error="disable",  # type: ignore[arg-type]
                 clock=SimClock()) as rt:
        rt.run(steps=300)
        assert all(i.action == "disabled" for i in rt.incidents)
        assert len(rt.record.incidents) == len(rt.incidents)
        assert replay(rt.net, rt.record) == rt.marking
