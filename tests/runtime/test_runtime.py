"""The runtime: token game, node API, contracts, policies, schedulers, activity, taps."""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np
import pytest

from petriflow.check import reachability_graph
from petriflow.errors import ContractError, GraphError, NodeError, RunError
from petriflow.graph import Event, Graph, Input, Node, Output, Param, node, slot
from petriflow.nets import fire, is_enabled
from petriflow.runtime import Runtime, SimClock, replay
from tests.common_nodes import Collect, Counter


class Halve(Node):
    """Passes even numbers, ``⊥`` for odd ones; triggers ``big`` on multiples of 3."""

    x = Input(int)
    out = Output(int, emits="maybe")
    big = Event(int, triggered_by="process")

    def process(self, x: int) -> int | None:
        if x % 3 == 0:
            self.trigger("big", x)
        return x // 2 if x % 2 == 0 else None



class Listener(Node):
    echo = Event(int, triggered_by="hear")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.heard: list[int] = []

    @slot
    def hear(self, value: int) -> None:
        self.heard.append(value)
        self.trigger("echo", value)


class Ear(Node):
    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.heard: list[int] = []

    @slot
    def hear(self, value: int) -> None:
        self.heard.append(value)


def full_graph() -> Graph:
    """Sources, a synchronous chain, a sub-graph, slots, events, active connections."""
    inner = Graph("inner", level="afg")
    a, b = inner.add_input("a", int), inner.add_output("b", int)
    h = inner.add(Halve, "h")
    inner.connect(a, h.x)
    inner.connect(h.out, b)
    g = Graph("full", level="afg")
    src = g.add(Counter, "src", active=True)
    sub = g.add(inner, "sub")
    col = g.add(Collect, "col")
    lis = g.add(Listener, "lis")
    ear = g.add(Ear, "ear")
    g.connect(src.out, sub.a, active=True)
    g.connect(sub.b, col.x)
    g.connect(src.out, lis.hear, active=True)
    g.connect(lis.echo, ear.hear, active=True)
    return g


def activity_chain() -> Graph:
    g = Graph("relay", level="afg")
    s = g.add(Counter, "s", active=True)

    @node
    def step(x: int) -> int:
        return x

    a = g.add(step, "a")
    b = g.add(Collect, "b")
    g.connect(s.out, a.x, active=True)
    g.connect(a.out, b.x, active=True)
    return g


@pytest.mark.parametrize("scheduler", ["sequential", "threaded"])
def test_the_full_graph_runs_replays_and_calls_node_code_where_the_net_says(
        scheduler: str) -> None:
    with Runtime(full_graph(), scheduler=scheduler, seed=5) as rt:  # type: ignore[arg-type]
        report = rt.run(steps=3000)
        assert report.steps == 3000 and report.reason == "steps"
        assert rt.incidents == ()
        n = rt.node("src").n
        seen = rt.node("col").seen
        # odd numbers become ⊥, and a node that gets ⊥ on a non-optional input skips
        assert seen == list(range(1, len(seen) + 1))
        assert len(seen) >= n // 2 - 1 and n > 20
        heard = rt.node("lis").heard
        assert heard == list(range(1, len(heard) + 1))
        assert rt.node("ear").heard == heard[:len(rt.node("ear").heard)]
        assert len(rt.node("ear").heard) >= len(heard) - 1
        assert replay(rt.net, rt.record) == rt.marking
        profile = rt.profile()
        assert profile["sub:h"].count >= 2 * len(seen) and profile["lis"].count == len(heard)


def test_the_sequential_scheduler_is_reproducible_and_the_seed_matters() -> None:
    runs = []
    for seed in (1, 1, 2):
        rt = Runtime(full_graph(), seed=seed)
        rt.run(steps=500)
        runs.append(rt.record.firings)
    assert runs[0] == runs[1]
    assert runs[0] != runs[2]


def test_only_enabled_transitions_fire_and_every_visited_marking_is_reachable() -> None:
    g = full_graph()
    rt = Runtime(g, seed=3)
    space = reachability_graph(rt.net, max_states=200_000)
    assert space.complete
    reachable = {tuple(int(x) for x in row) for row in np.asarray(space.markings)}
    marking = rt.net.initial
    rt.run(steps=400)
    for name in rt.record.firings:
        assert is_enabled(rt.net, marking, name)
        marking = fire(rt.net, marking, name)
        assert tuple(marking) in reachable
    assert marking == rt.marking


def test_activity_moves_down_active_connections_as_the_net_says() -> None:
    rt = Runtime(activity_chain(), seed=0)
    assert rt.active_nodes() == {"s"}
    seen = []
    while rt.run(steps=1).steps:
        active = rt.active_nodes()
        marked = {p.element for p, n in zip(rt.net.places, rt.marking, strict=True)
                  if n and p.role == "active"}
        assert active == marked
        assert len(active) <= 1
        if not seen or seen[-1] != active:
            seen.append(active)
        if rt.steps > 200:
            break
    # s hands activity to a, a hands it to b, and b (no active outgoing) keeps it
    assert seen[:4] == [frozenset({"s"}), frozenset(), frozenset({"a"}), frozenset()]
    assert seen[-1] == {"b"}


def test_reset_activity_makes_every_node_inactive_and_the_record_still_replays() -> None:
    rt = Runtime(activity_chain(), seed=0)
    rt.run(steps=120)
    assert rt.active_nodes() == {"b"}
    rt.reset_activity()
    assert rt.active_nodes() == frozenset()
    rt.run(steps=100)
    record = rt.record
    assert [s.reason for s in record.segments] == ["start", "reset-activity"]
    assert replay(rt.net, record) == rt.marking
    assert rt.active_nodes() == frozenset()  # no new activity: the source is inactive now


class Liar(Node):
    x = Input(int)
    out = Output(int)  # declared always

    def process(self, x: int) -> int | None:
        return None if x == 3 else x


class Chatty(Node):
    x = Input(int)
    s = Event(int, triggered_by="poke")

    def process(self, x: int) -> None:
        self.trigger("s", x)

    @slot
    def poke(self, value: int) -> None: ...


class Crash(Node):
    x = Input(int)
    out = Output(int, emits="maybe")

    def process(self, x: int) -> int:
        if x == 4:
            raise ZeroDivisionError("boom")
        return x


def _pipeline(middle: type[Node], level: str = "sdf+") -> Graph:
    g = Graph("pipe", level=level)  # type: ignore[arg-type]
    src, mid = g.add(Counter, "src"), g.add(middle, "mid")
    g.connect(src.out, mid.x)
    if middle.spec.port("out") is not None:
        g.connect(mid.out, g.add(Collect, "col").x)
    if middle.spec.port("s") is not None:
        g.connect(mid.s, g.add(Ear, "ear").hear)
    return g


def test_an_output_declared_always_without_a_message_is_a_contract_error() -> None:
    rt = Runtime(_pipeline(Liar), seed=0)
    with pytest.raises(ContractError, match=r"'mid'.*output 'out'.*emits='always'") as info:
        rt.run(steps=10_000)
    assert info.value.node == "mid" and info.value.port == "out"
    assert rt.node("col").seen == [1, 2]
    assert [i.kind for i in rt.incidents] == ["contract"]
    assert "contract in node 'mid'" in rt.record.incidents[0]
    assert replay(rt.net, rt.record) == rt.marking
    with pytest.raises(RunError, match="stopped after an error"):
        rt.run(steps=1)


def test_an_event_from_a_handler_its_contract_does_not_allow_is_refused() -> None:
    rt = Runtime(_pipeline(Chatty), seed=0)
    with pytest.raises(ContractError, match=r"process triggered event 's'.*only poke") as info:
        rt.run(steps=100)
    assert (info.value.node, info.value.port) == ("mid", "s")
    assert rt.node("ear").heard == []


class Shouter(Node):
    x = Input(int)
    s = Event(int, triggered_by="process")

    def process(self, x: int) -> None:
        self.trigger("s", "loud" if x == 2 else np.int64(x))  # numpy integers are ints


def test_an_event_value_of_the_wrong_type_is_refused_before_anyone_receives_it() -> None:
    rt = Runtime(_pipeline(Shouter), seed=0)
    with pytest.raises(ContractError, match=r"node 'mid' sent 'loud' \(str\) on event 's', "
                                            r"which is declared int") as info:
        rt.run(steps=1_000)
    assert (info.value.node, info.value.port) == ("mid", "s")
    assert rt.node("ear").heard == [1]
    assert replay(rt.net, rt.record) == rt.marking


def test_node_exceptions_name_the_node_and_keep_the_cause() -> None:
    rt = Runtime(_pipeline(Crash), seed=0)
    with pytest.raises(NodeError, match="node 'mid' raised in process: ZeroDivisionError") as e:
        rt.run(steps=10_000)
    assert e.value.node == "mid" and isinstance(e.value.__cause__, ZeroDivisionError)
    assert rt.profile()["mid"].errors == 1


@pytest.mark.parametrize("scheduler", ["sequential", "threaded"])
def test_the_disable_policy_freezes_the_node_and_the_rest_goes_on(scheduler: str) -> None:
    g = _pipeline(Crash)
    other = g.add(Counter, "other")
    g.connect(other.out, g.add(Collect, "col2").x)
    with Runtime(g, seed=0, on_error="disable", scheduler=scheduler) as rt:  # type: ignore[arg-type]
        # threaded, the first runs of a node go to its thread (to measure them) while the
        # other chain runs on: run until the crash, then on
        for _ in range(200):
            report = rt.run(steps=3000)
            assert report.reason == "steps"
            if rt.incidents:
                break
        assert rt.run(steps=3000).reason == "steps"
        assert rt.node("col").seen == [1, 2, 3]
        assert len(rt.node("col2").seen) > 50
        assert [(i.node, i.action) for i in rt.incidents] == [("mid", "disabled")]
        assert rt.snapshot().nodes["mid"].state == "disabled"
        assert replay(rt.net, rt.record) == rt.marking


def test_a_graph_that_cannot_go_on_ends_dead() -> None:
    g = Graph("once", level="afg")
    g.add_init()
    ear = g.add(Ear, "ear")
    g.connect("*init", ear.hear)
    rt = Runtime(g)
    report = rt.run(steps=100)
    assert report.reason == "dead" and report.steps < 100
    assert rt.node("ear").heard == [None]


class OddSplit(Node):
    """Figure 3.17's split, the second stream an event: ``⊥`` on ``a`` for odd frames."""

    x = Input(int)
    a = Output(int, emits="maybe")
    e = Event(int, triggered_by="process", always=True)

    def process(self, x: int) -> int | None:
        self.trigger("e", x)
        return None if x % 2 else x


class Joined(Node):
    x = Input(int)
    y = Input(int)

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.seen: list[tuple[int | None, int]] = []

    def process(self, x: int | None, y: int) -> None:
        self.seen.append((x, y))


@node
def forward(x: int) -> int:
    return x


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_runtime_never_drops_a_bottom_that_a_join_waits_for(seed: int) -> None:
    # pruning relay here used to reach the dead marking of figure 3.17 within 30 steps
    g = Graph("fig_hybrid", level="hfg")
    cam, split = g.add(Counter, "camera"), g.add(OddSplit, "split")
    relay, join = g.add(forward, "relay"), g.add(Joined, "join")
    g.connect(cam.out, split.x)
    g.connect(split.a, relay.x)
    g.connect(relay.out, join.x)
    g.connect(split.e, join.y)
    rt = Runtime(g, seed=seed)
    report = rt.run(steps=400)
    assert report.reason == "steps"
    seen = rt.node("join").seen
    # a ⊥ on x skips join's processing; the even frames arrive on both streams together
    assert len(seen) > 5 and all(x == y and x % 2 == 0 for x, y in seen)


class Scaled(Node):
    x = Input(int)
    out = Output(int)
    factor = Param(2)

    def process(self, x: int) -> int:
        return x * self.params["factor"]


def test_parameters_are_settable_while_running_and_flow_through_their_ports() -> None:
    g = Graph("params")
    src, sc, col = g.add(Counter, "src"), g.add(Scaled, "sc"), g.add(Collect, "col")
    g.connect(src.out, sc.x)
    g.connect(sc.out, col.x)
    pub = g.add(Collect, "pub")
    g.connect(sc.out_factor, pub.x)
    rt = Runtime(g, seed=0)
    rt.run(steps=60)
    assert rt.get_param("sc", "factor") == 2
    rt.set_param("sc", "factor", 10)
    rt.run(steps=200)
    seen = rt.node("col").seen
    assert seen[0] == 2 and seen[-1] == 10 * len(seen)
    assert set(rt.node("pub").seen) == {2, 10}
    with pytest.raises(GraphError, match="no parameter 'nope'; its parameters are: factor"):
        rt.set_param("sc", "nope", 1)

    g2 = Graph("feed")
    src2, sc2, knob = g2.add(Counter, "src"), g2.add(Scaled, "sc"), g2.add(Counter, "knob")
    g2.connect(src2.out, sc2.x)
    g2.connect(knob.out, sc2.in_factor)
    g2.connect(sc2.out, g2.add(Collect, "col").x)
    rt2 = Runtime(g2, seed=0)
    rt2.run(steps=300)
    # the factor follows the knob: the n-th iteration multiplies n by n
    assert rt2.node("col").seen[:4] == [1, 4, 9, 16]


class Camera(Node):
    image = Output(int)
    rate = 10.0

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.times: list[float] = []

    def process(self) -> int:
        self.times.append(self.clock.now())
        return len(self.times)


def test_rated_sources_run_at_their_rate_on_a_simulated_clock() -> None:
    g = Graph("cam")
    cam = g.add(Camera, "cam")
    fast = g.add(Counter, "fast")
    g.connect(cam.image, g.add(Collect, "col").x)
    g.connect(fast.out, g.add(Collect, "col2").x)
    clock = SimClock()
    rt = Runtime(g, clock=clock, rates={"fast": 100.0})
    report = rt.run(duration=2.0)
    assert report.reason == "duration" and clock.now() == pytest.approx(2.0)
    times = rt.node("cam").times
    assert times == pytest.approx([i / 10 for i in range(len(times))])
    assert len(times) in (20, 21)
    assert len(rt.node("col2").seen) in (199, 200, 201)
    assert replay(rt.net, rt.record) == rt.marking


def test_a_rated_source_on_the_real_clock_keeps_roughly_to_its_rate() -> None:
    g = Graph("cam")
    g.connect(g.add(Camera, "cam").image, g.add(Collect, "col").x)
    rt = Runtime(g, rates={"cam": 100.0})
    began = time.monotonic()
    rt.run(duration=0.2)
    assert time.monotonic() - began == pytest.approx(0.2, abs=0.15)
    assert 5 <= len(rt.node("cam").times) <= 22  # unrated, it would run thousands of times


def test_graph_ports_take_fed_values_and_hand_out_results() -> None:
    g = Graph("io", level="hfg")
    inp, out, ev = g.add_input("x", int), g.add_output("y", int), g.add_event("alarm", int)
    h = g.add(Halve, "h")
    g.connect(inp, h.x)
    g.connect(h.out, out)
    g.connect(h.big, ev)
    rt = Runtime(g, seed=0)
    assert rt.run(steps=50).reason == "dead"
    for v in (2, 3, 6):
        rt.feed("x", v)
    assert rt.run(steps=10_000).reason == "dead"
    assert rt.received("y") == [1, 3]  # 3 became ⊥: no message leaves the graph
    assert rt.received("alarm") == [3, 6]
    with pytest.raises(GraphError, match="no input port 'y'; its inputs are: x"):
        rt.feed("y", 1)
    # a long run takes what left the graph: the runtime then forgets it (received kept
    # every message of the run, without bound)
    assert rt.take("y") == [1, 3] and rt.take("y") == [] and rt.received("y") == []
    rt.feed("x", 8)
    rt.run(steps=10_000)
    assert rt.received("y") == [4] and rt.take("y") == [4] and rt.received("alarm") == [3, 6]
    for wrong in ("x", "nope"):  # an input, or no port at all: not a silent empty list
        with pytest.raises(GraphError, match=f"no output port '{wrong}'; its outputs are: "
                                             f"y, alarm"):
            rt.received(wrong)
        with pytest.raises(GraphError, match=f"no output port '{wrong}'"):
            rt.take(wrong)


def test_taps_show_what_crosses_a_connection_and_snapshots_speak_graph_terms() -> None:
    g = full_graph()
    rt = Runtime(g, seed=2)
    tap = rt.tap("sub.b->col.x")
    seen_by_callback: list[Any] = []
    rt.tap("src.out->lis.hear", callback=lambda m: seen_by_callback.append(m.message))
    rt.run(steps=800)
    got = [m.message for m in tap.messages]
    assert [m for m in got if m is not None] == rt.node("col").seen[:len(got) // 2]
    assert [m.colour for m in tap.messages][:2] == ["⊥", "B"]
    assert seen_by_callback == rt.node("lis").heard[:len(seen_by_callback)]
    snap = rt.snapshot()
    assert set(snap.nodes) == {"src", "sub:h", "col", "lis", "ear"}
    assert set(snap.connections) == set(rt._plan.connections)
    for conn, state in snap.connections.items():
        if state.stage in ("in", "buf", "out"):
            assert any(p.startswith(f"{conn}/{state.stage}") for p in snap.marking)
    assert snap.nodes["src"].active in (True, False)
    with pytest.raises(GraphError, match="no connection 'a->b'"):
        rt.tap("a->b")


class Slow(Node):
    x = Input(int)
    out = Output(int)

    def process(self, x: int) -> int:
        time.sleep(0.01)
        return x


def test_the_threaded_scheduler_runs_independent_nodes_at_once_but_never_one_node_twice(
        ) -> None:
    g = Graph("par")
    src = g.add(Counter, "src")
    for i in range(4):
        s = g.add(Slow, f"slow{i}")
        g.connect(src.out, s.x)
        g.connect(s.out, g.add(Collect, f"col{i}").x)
    overlap = {"now": 0, "max": 0}
    lock = threading.Lock()
    calls: dict[str, int] = {}
    inside: dict[str, int] = {}
    original = Slow.process

    def watched(self: Slow, x: int) -> int:
        with lock:
            inside[self.node_id] = inside.get(self.node_id, 0) + 1
            if inside[self.node_id] > 1:
                raise AssertionError(f"{self.node_id} runs twice at once")
            overlap["now"] += 1
            overlap["max"] = max(overlap["max"], overlap["now"])
            calls[self.node_id] = calls.get(self.node_id, 0) + 1
        try:
            return original(self, x)
        finally:
            with lock:
                overlap["now"] -= 1
                inside[self.node_id] -= 1

    Slow.process = watched  # type: ignore[method-assign]
    try:
        with Runtime(g, scheduler="threaded") as rt:
            rt.run(steps=400)
        # four sleeping nodes on four threads: at least two ran at the same time
        assert overlap["max"] >= 2
        assert len(set(calls.values())) <= 2  # each branch ran once per iteration
        with Runtime(g, scheduler="threaded", groups={"one": [f"slow{i}" for i in range(4)]}
                     ) as rt2:
            overlap["max"] = 0
            rt2.run(steps=200)
        assert overlap["max"] == 1
    finally:
        Slow.process = original  # type: ignore[method-assign]


def test_stop_from_another_thread_ends_a_run() -> None:
    g = Graph("cam")
    g.connect(g.add(Camera, "cam").image, g.add(Collect, "col").x)
    rt = Runtime(g, rates={"cam": 50.0})
    threading.Timer(0.1, rt.stop).start()
    assert rt.run(duration=5).reason == "stopped"


def test_bad_arguments_are_refused_with_a_reason() -> None:
    g = full_graph()
    with pytest.raises(RunError, match="scheduler 'fast' is unknown"):
        Runtime(g, scheduler="fast")  # type: ignore[arg-type]
    with pytest.raises(RunError, match="on_error='ignore' is no policy"):
        Runtime(g, on_error="ignore")  # type: ignore[arg-type]
    with pytest.raises(RunError, match="has no node 'nope'"):
        Runtime(g, rates={"nope": 1.0})
    with pytest.raises(RunError, match="only sources run at a rate"):
        Runtime(g, rates={"col": 1.0})
    with pytest.raises(RunError, match="rate -1"):
        Runtime(g, rates={"src": -1})
    with pytest.raises(RunError, match="steps=-1"):
        Runtime(g).run(steps=-1)


def _live_graph(extra: bool, middle: type[Node] = Halve) -> Graph:
    g = Graph("live", level="hfg")
    src, mid, col = g.add(Counter, "src"), g.add(middle, "mid"), g.add(Collect, "col")
    g.connect(src.out, mid.x)
    g.connect(mid.out, col.x)
    if extra:
        g.connect(mid.out, g.add(Collect, "col2").x)
    return g


@pytest.mark.parametrize("scheduler", ["sequential", "threaded"])
def test_nodes_and_connections_come_and_go_while_the_graph_runs(scheduler: str) -> None:
    rt = Runtime(_live_graph(False), seed=1, scheduler=scheduler)  # type: ignore[arg-type]
    changes = 0
    for i in range(40):
        rt.run(steps=9)
        try:
            rt.change(_live_graph(i % 2 == 0))
            changes += 1
        except RunError as error:
            assert "middle of an iteration" in str(error)
    rt.run(steps=200)
    record = rt.record
    assert len(record.segments) == changes + 1 == len(rt.nets)
    assert {s.reason for s in record.segments[1:]} == {"change"}
    assert replay(rt.nets, record) == rt.marking
    seen = rt.node("col").seen  # the same object all along: no message lost or repeated
    assert seen == list(range(1, len(seen) + 1))
    assert rt.node("src").n > 20
    rt.close()


def test_a_connection_added_while_its_siblings_hold_tokens_receives_bottom() -> None:
    rt = Runtime(_live_graph(False), seed=1)
    while True:
        rt.run(steps=1)
        marked = rt.net.describe_marking(rt.marking)
        if "mid/sent" in marked:
            break
    rt.change(_live_graph(True))
    marked = rt.net.describe_marking(rt.marking)
    assert marked.get("mid.out->col2.x/in[⊥]") == 1
    rt.run(steps=300)
    assert replay(rt.nets, rt.record) == rt.marking
    assert rt.node("col2").seen and rt.incidents == ()


def test_a_change_that_cannot_be_carried_over_is_refused_and_changes_nothing() -> None:
    g = Graph("live", level="hfg")
    src, col = g.add(Counter, "src"), g.add(Collect, "col")
    g.connect(src.out, col.x)
    rt = Runtime(g, seed=0)
    while "col/notify" not in rt.net.describe_marking(rt.marking) and \
            "col/busy[B]" not in rt.net.describe_marking(rt.marking):
        rt.run(steps=1)
    before = (rt.net, rt.marking, rt.record)
    g2 = Graph("live", level="hfg")
    src2, col2 = g2.add(Counter, "src"), g2.add(Scaled, "col")  # same id, other type
    other = g2.add(Counter, "other")
    g2.connect(src2.out, col2.x)
    g2.connect(other.out, col2.in_factor)
    with pytest.raises(RunError, match="goes into node 'col', which is in the middle"):
        rt.change(g2)
    assert (rt.net, rt.marking, rt.record) == before


class StateNode(Node):
    """A state of a translated FSM: hands activity on by ``go``, only while active."""

    activity = "state"
    go = Event(triggered_by="process")

    def process(self) -> None:
        if self.is_active():
            self.trigger("go")

    @slot
    def enter(self, value: object) -> None: ...


class Eager(StateNode):
    def process(self) -> None:
        self.trigger("go")


def _ring(kind: type[Node]) -> Graph:
    g = Graph("ring", level="afg")
    g.add_init()
    a, b = g.add(kind, "a"), g.add(kind, "b")
    g.connect("*init", a.enter, active=True)
    g.connect(a.go, b.enter, active=True)
    g.connect(b.go, a.enter, active=True)
    return g


def test_activity_of_a_state_machine_moves_as_the_checker_predicts() -> None:
    from petriflow.check import at_most_one, check_invariant

    rt = Runtime(_ring(StateNode), seed=4)
    actives = [p.name for p in rt.net.places if p.role == "active"]
    assert check_invariant(rt.net, at_most_one(actives)).verdict.name == "HOLDS"
    history = []
    for _ in range(600):
        if not rt.run(steps=1).steps:
            break
        active = rt.active_nodes()
        assert len(active) <= 1
        if active and (not history or history[-1] != active):
            history.append(active)
    assert history[:4] == [{"a"}, {"b"}, {"a"}, {"b"}]
    assert replay(rt.net, rt.record) == rt.marking


def test_a_state_node_triggering_while_inactive_breaks_its_contract() -> None:
    rt = Runtime(_ring(Eager), seed=0)
    with pytest.raises(ContractError, match="triggered event 'go' while inactive") as info:
        rt.run(steps=1000)
    assert info.value.port == "go"


class Detector(Node):
    found = Event(triggered_by="process")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.runs = 0

    def process(self) -> None:
        self.runs += 1
        if self.runs == 5:
            self.trigger("found")


def test_an_fsm_beside_the_graph_follows_the_events_it_waits_for() -> None:
    g = Graph("mission")
    det = g.add(Detector, "det")
    fsm = g.fsm("ctl", states=["search", "done"], initial="search", final=["done"])
    fsm.transition("search", "done", on=det.found)
    rt = Runtime(g, seed=0)
    rt.run(steps=400)
    marked = rt.net.describe_marking(rt.marking)
    assert marked.get("ctl/state[done]") == 1 and "ctl/state[search]" not in marked
    assert replay(rt.net, rt.record) == rt.marking


# -- contracts: always events, exclusive groups, forwarded activity ---------------------


class Beeper(Node):
    """Triggers ``beep`` (always) on every run; ``mode`` makes it break the contract."""

    beep = Event(int, triggered_by="process", always=True)

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.runs = 0
        self.mode = "keep"

    def process(self) -> None:
        self.runs += 1
        if self.runs < 4 or self.mode == "keep":
            self.trigger("beep", self.runs)
        elif self.mode == "twice":
            self.trigger("beep", 1)
            self.trigger("beep", 2)


def _beeper(mode: str) -> Runtime:
    g = Graph("beep")
    b, ear = g.add(Beeper, "b"), g.add(Ear, "ear")
    g.connect(b.beep, ear.hear)
    rt = Runtime(g, seed=2)
    rt.node("b").mode = mode
    return rt


def test_an_always_event_is_triggered_on_every_run() -> None:
    rt = _beeper("keep")
    rt.run(steps=300)
    assert rt.node("ear").heard == list(range(1, rt.node("ear").heard[-1] + 1))
    assert replay(rt.net, rt.record) == rt.marking


@pytest.mark.parametrize(("mode", "message"), [
    ("forget", "process returned without triggering event 'beep', which its contract "
               "declares always=True"),
    ("twice", "process triggered event 'beep' twice in one run"),
])
def test_a_node_that_breaks_an_always_event_is_stopped(mode: str, message: str) -> None:
    rt = _beeper(mode)
    with pytest.raises(ContractError, match=message) as info:
        rt.run(steps=1000)
    assert (info.value.node, info.value.port) == ("b", "beep")
    assert rt.node("ear").heard[:3] == [1, 2, 3]


class Chooser(Node):
    """Turns left, right or neither, one choice per run; ``greedy`` turns both ways."""

    left = Event(int, triggered_by="process", group="turn")
    right = Event(int, triggered_by="process", group="turn")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.runs = 0
        self.greedy = False

    def process(self) -> None:
        self.runs += 1
        if self.greedy and self.runs == 3:
            self.trigger("left", self.runs)
            self.trigger("right", self.runs)
        elif self.runs % 3 == 1:
            self.trigger("left", self.runs)
        elif self.runs % 3 == 2:
            self.trigger("right", self.runs)


def _chooser() -> Runtime:
    g = Graph("turns")
    c, left, right = g.add(Chooser, "c"), g.add(Ear, "l"), g.add(Ear, "r")
    g.connect(c.left, left.hear)
    g.connect(c.right, right.hear)
    return Runtime(g, seed=5)


def test_an_exclusive_group_lets_a_run_choose_one_member_or_none() -> None:
    rt = _chooser()
    rt.run(steps=400)
    runs = rt.node("c").runs
    assert runs > 6
    assert rt.node("l").heard[:3] == [1, 4, 7] and rt.node("r").heard[:3] == [2, 5, 8]
    fired = [n for n in rt.record.segments[0].firings if n.startswith("c.turn/none")]
    assert len(fired) >= 2  # the runs that turned neither way closed the group
    assert replay(rt.net, rt.record) == rt.marking


def test_triggering_two_members_of_a_group_breaks_the_contract() -> None:
    rt = _chooser()
    rt.node("c").greedy = True
    with pytest.raises(ContractError, match="triggered event 'right' after 'left' in the same "
                                            "run; its contract makes group 'turn'") as info:
        rt.run(steps=1000)
    assert (info.value.node, info.value.port) == ("c", "right")


class Forward(Node):
    forwards_activity = True
    x = Input(int)
    out = Output(int)

    def process(self, x: int) -> int:
        return x


class Pass(Node):
    x = Input(int)
    out = Output(int)

    def process(self, x: int) -> int:
        return x


def _chain(mid: type[Node], **active: bool) -> Runtime:
    g = Graph("fwd", level="afg")
    s = g.add(Counter, "s", active=active.get("s", False))
    k, d = g.add(mid, "k", active=active.get("k", False)), g.add(Collect, "d")
    g.connect(s.out, k.x, active=True)
    g.connect(k.out, d.x, active=True)
    return Runtime(g, seed=1)


def test_a_forwarding_node_passes_on_what_it_received() -> None:
    # an active forwarding node that receives 0 sends 0: d never becomes active
    rt = _chain(Forward, k=True)
    rt.run(steps=200)
    assert rt.active_nodes() == {"k"} and len(rt.node("d").seen) > 3
    assert replay(rt.net, rt.record) == rt.marking
    # an agnostic node in its place sends +1 and hands activity on
    rt = _chain(Pass, k=True)
    rt.run(steps=200)
    assert rt.active_nodes() == {"d"}
    # +1 from the source goes through the forwarding node to d
    rt = _chain(Forward, s=True)
    rt.run(steps=200)
    assert rt.active_nodes() == {"d"}
    assert replay(rt.net, rt.record) == rt.marking


def test_the_runtime_installs_the_typed_node_api() -> None:
    rt = _chooser()
    chooser = rt.node("c")
    assert isinstance(chooser, Chooser)
    assert chooser.node_id == "c" and chooser.clock is rt.clock
    assert chooser.is_active() is False
    assert "trigger" not in vars(chooser)  # the methods of Node, not attributes set on it


# -- iterating sub-graphs ---------------------------------------------------------------


class Lists(Node):
    out = Output(list[int])

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.lists: list[Any] = [[1, 2, 3], [], [4, 5]]

    def process(self) -> Any:
        return self.lists.pop(0) if self.lists else [7]


class Odd(Node):
    x = Input(int)
    out = Output(int, emits="maybe")

    def process(self, x: int) -> int | None:
        return 10 * x if x % 2 else None


class AnyLists(Lists):
    out = Output(Any)


def _iterating(typed: bool = True) -> Runtime:
    inner = Graph("inner", level="hfg")
    x, y = inner.add_input("x", int), inner.add_output("y", int)
    odd = inner.add(Odd, "odd")
    inner.connect(x, odd.x)
    inner.connect(odd.out, y)
    g = Graph("it", level="hfg")
    s = g.add(Lists if typed else AnyLists, "s")
    v, d = g.add(inner, "v", iterate=True), g.add(Collect, "d")
    g.connect(s.out, v.x)
    g.connect(v.y, d.x)
    return Runtime(g, seed=3)


def test_an_iterating_subgraph_runs_once_per_element_and_gathers_the_messages() -> None:
    rt = _iterating()
    rt.run(steps=300)
    assert rt.node("d").seen[:4] == [[10, 30], [], [50], [70]]
    assert rt.profile()["v:odd"].count >= 6
    assert replay(rt.net, rt.record) == rt.marking


def test_a_message_of_the_wrong_type_breaks_the_senders_contract() -> None:
    rt = _iterating()
    rt.node("s").lists = [7]
    with pytest.raises(ContractError, match=r"node 's' sent 7 \(int\) on output 'out', "
                                            r"which is declared list\[int\]") as info:
        rt.run(steps=300)
    assert (info.value.node, info.value.port) == ("s", "out")


def test_an_iterating_subgraph_needs_a_list() -> None:
    # an untyped source gets past the type check; the iterating sub-graph still refuses
    rt = _iterating(typed=False)
    rt.node("s").lists = [7]
    with pytest.raises(RunError, match="iterates over input 'x', which received 7; an "
                                       "iterating sub-graph takes lists") as info:
        rt.run(steps=300)
    assert isinstance(info.value, ContractError) and (info.value.node, info.value.port) == \
        ("v", "x")
    assert [(i.node, i.kind, i.action) for i in rt.incidents] == [("v", "contract", "stopped")]
    assert replay(rt.net, rt.record) == rt.marking


class Gate(Node):
    x = Input(float)
    out = Output(bool)
    threshold = Param(0.5, float)

    def process(self, x: float) -> bool:
        return x > self.params["threshold"]


@node
def level() -> float:
    return 0.7


def test_set_param_refuses_a_value_of_the_wrong_type_and_changes_nothing() -> None:
    g = Graph("gate")
    g.connect(g.add(level, "src").out, g.add(Gate, "gate").x)
    rt = Runtime(g)
    with pytest.raises(GraphError) as info:
        rt.set_param("gate", "threshold", "high")
    assert (info.value.node, info.value.port, info.value.rule) == ("gate", "threshold",
                                                                  "param-type")
    assert rt.get_param("gate", "threshold") == 0.5
    rt.set_param("gate", "threshold", 0.9)
    assert rt.run(steps=50).reason == "steps" and rt.get_param("gate", "threshold") == 0.9


def test_a_slice_fires_what_run_fires_and_stops_as_run_does() -> None:
    # the deployed parts' entry: run's core, without its report and its Ctrl-C handling
    by_run, by_slice = Runtime(_pipeline(Halve), seed=3), Runtime(_pipeline(Halve), seed=3)
    reasons = [by_run.run(steps=n).reason for n in (7, 0, 40)]
    assert [by_slice._slice(n, None, True) for n in (7, 0, 40)] == \
        [(7, reasons[0]), (0, reasons[1]), (40, reasons[2])]
    assert by_slice.record == by_run.record and by_slice.marking == by_run.marking
    assert by_slice.steps == by_run.steps == 47
    done = Runtime(_pipeline(Liar), seed=0)
    with pytest.raises(ContractError):
        done._slice(-1, None, True)
    with pytest.raises(RunError, match="stopped after an error"):
        done._slice(1, None, True)
