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
