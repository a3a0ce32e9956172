"""The generic nodes: each runs in a small graph and its compiled net is deadlock-free."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.check import Verdict, check_deadlock
from petriflow.compile import compile_graph
from petriflow.errors import GraphError, NodeError
from petriflow.graph import Graph, Input, Node, Output, slot
from petriflow.nodes.generic import (
    ActivityGate,
    ActivitySwitch,
    Buffer,
    Converge,
    Delay,
    Emitter,
    Evaluate,
    Filter,
    Join,
    MapLookup,
    Optimizer,
    StaticValue,
    StringCompare,
    Switch,
    Throttle,
)
from petriflow.runtime import Runtime, SimClock
from tests.common_nodes import Collect, Counter


class Sink(Collect):
    """Records every message, ``⊥`` included (it is essential: it must see ``⊥``)."""

    essential = True


class Ear(Node):
    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.heard: list[Any] = []
        self.times: list[float] = []

    @slot
    def hear(self, value: Any) -> None:
        self.heard.append(value)
        self.times.append(self.clock.now())


def proved(g: Graph) -> None:
    assert check_deadlock(compile_graph(g, colours=True)).verdict is Verdict.HOLDS


def run(g: Graph, steps: int = 400, **kw: Any) -> Runtime:
    rt = Runtime(g, seed=3, **kw)
    rt.run(steps=steps)
    return rt


def obj(rt: Runtime, k: str) -> Any:
    return rt._live[k].obj


def test_static_value_publishes_its_value_and_refuses_none() -> None:
    g = Graph("g")
    s, k = g.add(StaticValue, "s", value="start"), g.add(Sink, "k")
    g.connect(s.out, k.x)
    proved(g)
    rt = run(g)
    assert set(obj(rt, "k").seen) == {"start"} and len(obj(rt, "k").seen) > 10
    with pytest.raises(GraphError, match="'value' is None"):
        StaticValue(value=None)


def _buffer_graph(latch: bool) -> Graph:
    g = Graph("buffer", level="hfg")
    c, b, k = g.add(Counter, "c"), g.add(Buffer, "b", latch=latch), g.add(Sink, "k")
    g.connect(c.out, b.set)
    g.connect(b.out, k.x)
    return g


@pytest.mark.parametrize("latch", [True, False])
def test_buffer_turns_a_slot_into_synchronous_flow(latch: bool) -> None:
    g = _buffer_graph(latch)
    proved(g)
    seen = obj(run(g, 2000), "k").seen
    values = [v for v in seen if v is not None]
    assert values == sorted(values) and values
    if latch:
        assert len(values) > len(set(values)) or None not in seen[seen.index(values[0]):]
    else:
        assert len(values) == len(set(values))


def test_emitter_triggers_only_when_its_condition_holds() -> None:
    g = Graph("emit")
    c = g.add(Counter, "c")
    e = g.add(Emitter, "e", condition=lambda v: v % 3 == 0)
    ear = g.add(Ear, "ear")
    g.connect(c.out, e.value)
    g.connect(e.emitted, ear.hear)
    proved(g)
    heard = obj(run(g, 600), "ear").heard
    assert heard and all(v % 3 == 0 for v in heard) and heard == sorted(heard)


def test_switch_routes_each_message_to_one_branch() -> None:
    g = Graph("switch")
    c, cond = g.add(Counter, "c"), g.add(Counter, "cond")
    parity = g.add(Filter, "parity", predicate=lambda v: True)
    even = g.add(_IsEven, "even")
    sw = g.add(Switch, "sw")
    t, f = g.add(Sink, "t"), g.add(Sink, "f")
    g.connect(c.out, sw.value)
    g.connect(cond.out, parity.value)
    g.connect(parity.out, even.x)
    g.connect(even.out, sw.condition)
    g.connect(sw.if_true, t.x)
    g.connect(sw.if_false, f.x)
    proved(g)
    rt = run(g, 1500)
    ts, fs = obj(rt, "t").seen, obj(rt, "f").seen
    assert len(ts) == len(fs) > 3
    assert all((a is None) != (b is None) for a, b in zip(ts, fs, strict=True))


class _IsEven(Node):
    x = Input(int)
    out = Output(bool)

    def process(self, x: int) -> bool:
        return x % 2 == 0


def test_filter_and_throttle_drop_messages_as_bottom() -> None:
    g = Graph("filters")
    c = g.add(Counter, "c")
    f = g.add(Filter, "f", predicate=lambda v: v > 2)
    th = g.add(Throttle, "th", n=3)
    k = g.add(Sink, "k")
    g.connect(c.out, f.value)
    g.connect(f.out, th.value)
    g.connect(th.out, k.x)
    proved(g)
    seen = obj(run(g, 1500), "k").seen
    assert seen[:2] == [None, None]
    assert [v for v in seen if v is not None] == list(range(3, len(seen) + 1, 3))
    with pytest.raises(GraphError, match="'n' must be an int"):
        Throttle(n=0)
    with pytest.raises(GraphError, match="'predicate' must be a function"):
        Filter()


@given(st.integers(1, 6), st.lists(st.integers(), max_size=30))
@settings(max_examples=30, deadline=None)
def test_throttle_keeps_exactly_every_nth(n: int, xs: list[int]) -> None:
    t = Throttle(n=n)
    out = [t.process(x) for x in xs]
    assert [o for o in out if o is not None] == xs[::n]


class _Start(Node):
    """An active source that hands activity on with its first message."""

    out = Output(int)

    def process(self) -> int:
        return 1


def test_activity_gate_forwards_only_while_active() -> None:
    g = Graph("gate", level="afg")
    s = g.add(_Start, "s", active=True)
    gate = g.add(ActivityGate, "gate")
    k = g.add(Sink, "k")
    g.connect(s.out, gate.value, active=True)
    g.connect(gate.out, k.x, active=True)
    proved(g)
    rt = run(g, 800)
    seen = obj(rt, "k").seen
    assert seen.count(1) == 1 and len(seen) > 5 and rt.active_nodes() == {"k"}


def test_activity_switch_hands_activity_to_one_branch() -> None:
    g = Graph("aswitch", level="afg")
    s = g.add(_Start, "s", active=True)
    yes = g.add(StaticValue, "yes", value=False)
    sw = g.add(ActivitySwitch, "sw")
    t, f = g.add(Sink, "t"), g.add(Sink, "f")
    g.connect(s.out, sw.value, active=True)
    g.connect(yes.out, sw.condition)
    g.connect(sw.if_true, t.x, active=True)
    g.connect(sw.if_false, f.x, active=True)
    proved(g)
    rt = run(g, 800)
    assert rt.active_nodes() == {"f"}
    assert obj(rt, "f").seen.count(1) == 1 and set(obj(rt, "t").seen) == {None}


def test_string_compare_triggers_on_equal_strings() -> None:
    g = Graph("streq")
    a = g.add(StaticValue, "a", value="start")
    b = g.add(_Words, "b")
    eq = g.add(StringCompare, "eq")
    k, ear = g.add(Sink, "k"), g.add(Ear, "ear")
    g.connect(a.out, eq.a)
    g.connect(b.out, eq.b)
    g.connect(eq.equal, k.x)
    g.connect(eq.matched, ear.hear)
    proved(g)
    rt = run(g, 800)
    seen = obj(rt, "k").seen
    assert seen[:3] == [False, False, True]
    assert len(obj(rt, "ear").heard) == seen.count(True) > 0


class _Words(Node):
    out = Output(str)

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.n = 0

    def process(self) -> str:
        self.n += 1
        return ["wait", "go", "start"][(self.n - 1) % 3]


def test_map_lookup_signals_a_missing_key() -> None:
    g = Graph("lookup")
    key = g.add(Counter, "key")
    m = g.add(StaticValue, "m", value={2: "two", 4: "four"})
    look = g.add(MapLookup, "look")
    k, ear = g.add(Sink, "k"), g.add(Ear, "ear")
    g.connect(key.out, look.key)
    g.connect(m.out, look.map)
    g.connect(look.value, k.x)
    g.connect(look.missing, ear.hear)
    proved(g)
    rt = run(g, 800)
    assert obj(rt, "k").seen[:5] == [None, "two", None, "four", None]
    assert obj(rt, "ear").heard[:3] == [1, 3, 5]


def test_delay_fires_after_its_time_on_the_runtime_clock() -> None:
    g = Graph("delay", level="hfg")
    c = g.add(Counter, "c")
    th = g.add(Throttle, "th", n=1000)
    d = g.add(Delay, "d", seconds=0.5)
    ear = g.add(Ear, "ear")
    g.connect(c.out, th.value)
    g.connect(th.out, d.start)
    g.connect(d.elapsed, ear.hear)
    proved(g)
    clock = SimClock()
    rt = Runtime(g, seed=0, clock=clock, rates={"c": 20.0})
    rt.run(duration=2.0)
    ear = obj(rt, "ear")
    assert ear.heard == [1]
    assert 0.5 <= ear.times[0] < 0.5 + 0.05 + 1e-9
    with pytest.raises(GraphError, match="'seconds' must be a number"):
        Delay(seconds=-1)


def test_join_and_converge() -> None:
    g = Graph("merge", level="hfg")
    a, b = g.add(Counter, "a"), g.add(Counter, "b")
    j = g.add(Join, "j")
    k = g.add(Sink, "k")
    conv, ear = g.add(Converge, "conv"), g.add(Ear, "ear")
    g.connect(a.out, j.a)
    g.connect(b.out, j.b)
    g.connect(j.out, k.x)
    g.connect(a.out, conv.inp)
    g.connect(b.out, conv.inp)
    g.connect(conv.out, ear.hear)
    proved(g)
    rt = run(g, 1200)
    seen = obj(rt, "k").seen
    assert seen[:3] == [(1, 1), (2, 2), (3, 3)]
    heard = obj(rt, "ear").heard
    assert sorted(heard)[:4] == [1, 1, 2, 2]


def test_optimizer_loop_minimises_the_fitness_of_a_graph() -> None:
    g = Graph("optimise", level="hfg")
    opt = g.add(Optimizer, "opt", bounds=[(-2.0, 2.0), (-2.0, 2.0)], maxiter=15,
                popsize=6, seed=1)
    ev = g.add(Evaluate, "ev", function=lambda x: float((x[0] - 1) ** 2 + (x[1] + 0.5) ** 2))
    ear = g.add(Ear, "ear")
    g.connect(opt.candidate, ev.value)
    g.connect(ev.fitness, opt.fitness)
    g.connect(opt.finished, ear.hear)
    proved(g)
    rt = Runtime(g, seed=0)
    report = rt.run(steps=200_000)
    (result,) = obj(rt, "ear").heard
    assert report.reason == "steps" and result.fun < 0.05
    assert np.allclose(result.x, [1.0, -0.5], atol=0.2)
    with pytest.raises(GraphError, match="'bounds' must be"):
        Optimizer(bounds=[(1.0, 0.0)])
    with pytest.raises(GraphError, match="'function' must be"):
        Evaluate()


def test_an_optimizer_without_its_fitness_loop_fails_with_a_node_error() -> None:
    g = Graph("open")
    opt = g.add(Optimizer, "opt", bounds=[(0.0, 1.0)], maxiter=1, popsize=2)
    k = g.add(Sink, "k")
    g.connect(opt.candidate, k.x)
    with pytest.raises(NodeError, match="no fitness came back"):
        Runtime(g).run(steps=100)
