"""The part runner's loop without dora: two parts on threads, joined by in-memory queues
that behave as dora's event stream (``next``, ``drain``, ``send_output``)."""

from __future__ import annotations

import threading
import time
from typing import ClassVar

from petriflow.compile import compile_graph
from petriflow.deploy import join_records, partition
from petriflow.deploy._part import run_part
from petriflow.graph import Graph, Input, Node, Output
from petriflow.runtime import load_record, replay
from tests.deploy.fake_dora import Bus


class Rated(Node):
    """A source at 100 Hz."""

    rate = 100.0
    out = Output(int)

    def __init__(self, **params):
        super().__init__(**params)
        self.n = -1

    def process(self):
        self.n += 1
        return self.n


class Take(Node):
    """A sink that keeps what it got."""

    x = Input(int)
    got: ClassVar[list[int]] = []

    def process(self, x):
        Take.got.append(x)


def test_a_rated_source_and_a_sink_end_together_and_their_records_replay(tmp_path):
    graph = Graph("rated")
    graph.connect(graph.add(Rated, "src").out, graph.add(Take, "sink").x)
    split = partition(graph, {"a": ["src"], "b": ["sink"]})
    bus = Bus(split)
    a, b = bus.node("a"), bus.node("b")
    Take.got = []
    outcomes = {}

    def run(part, node, **limits):
        outcomes[part] = run_part(graph, split, part, node=node,
                                  record=tmp_path / f"{part}.json", **limits)

    began = time.monotonic()
    other = threading.Thread(target=run, args=("b", b), kwargs={"steps": 120})
    other.start()
    run("a", a)
    other.join(timeout=30)
    took = time.monotonic() - began
    assert outcomes["b"].reason == "steps" and outcomes["b"].firings == 120
    assert outcomes["a"].reason == "part 'b' ended (steps)"
    assert Take.got == list(range(len(Take.got))) and len(Take.got) >= 10
    # the source kept its rate across the parts: n messages take at least (n - 1) / 100 s
    assert took >= (len(Take.got) - 1) / 100.0
    net = compile_graph(graph, colours=True)
    joined = join_records(net, {p: load_record(tmp_path / f"{p}.json") for p in "ab"})
    replay(net, joined)
    assert len(joined.firings) == outcomes["a"].firings + outcomes["b"].firings


class _Breaks:
    """A dora node whose event stream fails (as a bug in the part runner would) after
    ``after`` reads, and that then closes its outputs as a dead process's do."""

    def __init__(self, node, bus, part, after):
        self.node, self.bus, self.part, self.after = node, bus, part, after

    def send_output(self, *args, **kwargs):
        return self.node.send_output(*args, **kwargs)

    def next(self, timeout=None):
        self.after -= 1
        if self.after < 0:
            raise RuntimeError("the event stream broke")
        return self.node.next(timeout=timeout)

    def drain(self):
        self.after -= 1
        if self.after < 0:
            raise RuntimeError("the event stream broke")
        return self.node.drain()


def test_a_part_that_fails_outside_petriflow_is_a_failure_for_the_others(tmp_path):
    import pytest

    from petriflow.errors import PartError

    graph = Graph("rated")
    graph.connect(graph.add(Rated, "src").out, graph.add(Take, "sink").x)
    split = partition(graph, {"a": ["src"], "b": ["sink"]})
    bus = Bus(split)
    broken = _Breaks(bus.node("a"), bus, "a", after=20)
    failures = {}

    def run_b():
        try:
            run_part(graph, split, "b", node=bus.node("b"), answer_timeout=5.0)
        except PartError as error:
            failures["b"] = error

    other = threading.Thread(target=run_b)
    other.start()
    with pytest.raises(RuntimeError, match="the event stream broke"):
        run_part(graph, split, "a", node=broken, answer_timeout=5.0)
    other.join(timeout=30)
    # b does not end as if a had finished: it names a and what a failed with
    assert not other.is_alive()
    error = failures["b"]
    assert error.part == "a" and error.connection == "src.out->sink.x"
    assert "RuntimeError: the event stream broke" in str(error)


def test_a_part_whose_outputs_close_before_it_ever_spoke_failed(monkeypatch):
    import pytest

    from petriflow.deploy import _part
    from petriflow.errors import PartError

    monkeypatch.setattr(_part, "CLOSE_GRACE", 0.1)
    graph = Graph("rated")
    graph.connect(graph.add(Rated, "src").out, graph.add(Take, "sink").x)
    split = partition(graph, {"a": ["src"], "b": ["sink"]})
    bus = Bus(split)
    # part a's process ended before its run began (its graph file failed to load, say):
    # dora closes its outputs, and no NODE_FAILED comes within the grace
    bus.queues["b"].put({"type": "INPUT_CLOSED", "id": "ctl_a"})
    with pytest.raises(PartError, match="part 'a' closed its outputs before it ever spoke") \
            as info:
        run_part(graph, split, "b", node=bus.node("b"), answer_timeout=5.0)
    assert info.value.part == "a"


def test_a_part_alone_on_a_simulated_clock_runs_its_duration_of_that_clock():
    from petriflow.runtime import SimClock

    graph = Graph("alone")
    graph.connect(graph.add(Rated, "src").out, graph.add(Take, "sink").x)
    split = partition(graph, {"all": ["src", "sink"]})
    Take.got = []
    clock = SimClock()
    began = time.monotonic()
    outcome = run_part(graph, split, "all", node=Bus(split).node("all"), duration=2.0,
                       clock=clock)
    # 2 s of the simulated clock at 100 Hz, in much less than 2 s of the wall clock
    assert outcome.reason == "duration" and time.monotonic() - began < 1.5
    assert clock.now() >= 2.0 and 195 <= len(Take.got) <= 201
    assert Take.got == list(range(len(Take.got)))
