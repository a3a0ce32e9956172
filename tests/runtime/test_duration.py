"""``run(duration=...)`` ends at its duration whatever the handlers do: the sequential
scheduler looks at the clock after every handler, the threaded one stops handing out work
and leaves a handler that does not return running, naming its node; a second Ctrl-C inside
the token game does not cut a firing in two.

The bounds are generous (a loaded machine must not break them): each test's handler takes a
second or more, and the run must return well before twice that.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Iterator
from typing import Any

import pytest

from petriflow.errors import RunError
from petriflow.graph import Graph, Input, Node, Output
from petriflow.runtime import Runtime, replay


class Slow(Node):
    """A source whose every run takes ``seconds`` (a driver waiting on hardware)."""

    out = Output(int)
    seconds = 1.0

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.runs = 0

    def process(self) -> int:
        self.runs += 1
        time.sleep(self.seconds)
        return self.runs


class Fast(Node):
    out = Output(int)

    def process(self) -> int:
        return 1


class Stuck(Node):
    """Passes its input on once ``release`` is set (at most ``limit`` seconds)."""

    x = Input(int)
    out = Output(int)
    release = threading.Event()
    limit = 30.0

    def process(self, x: int) -> int:
        type(self).release.wait(self.limit)
        return x


class Sink(Node):
    x = Input(int)

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.seen: list[int] = []

    def process(self, x: int) -> None:
        self.seen.append(x)


def _slow_graph(seconds: float) -> Graph:
    g = Graph("slow")
    src = g.add(type("Slow", (Slow,), {"seconds": seconds}), "src")
    g.connect(src.out, g.add(Sink, "sink").x)
    return g


def _stuck_graph() -> tuple[Graph, threading.Event]:
    release = threading.Event()
    g = Graph("stuck")
    mid = g.add(type("Stuck", (Stuck,), {"release": release}), "mid")
    g.connect(g.add(Fast, "src").out, mid.x)
    g.connect(mid.out, g.add(Sink, "sink").x)
    return g, release


def test_the_sequential_scheduler_ends_at_its_duration_after_the_handler_under_way() -> None:
    rt = Runtime(_slow_graph(1.0))
    began = time.perf_counter()
    report = rt.run(duration=0.2)
    took = time.perf_counter() - began
    assert report.reason == "duration" and report.running == ()
    assert rt.node("src").runs == 1  # one handler, not the 64 firings' worth it used to take
    assert took < 2.0
    assert replay(rt.net, rt.record) == rt.marking


def test_a_duration_of_zero_fires_nothing() -> None:
    rt = Runtime(_slow_graph(1.0))
    report = rt.run(duration=0.0)
    assert (report.steps, report.reason) == (0, "duration") and rt.node("src").runs == 0


@pytest.mark.parametrize("scheduler", ["sequential", "threaded"])
def test_fast_handlers_still_run_for_the_whole_duration(scheduler: str) -> None:
    g = Graph("fast")
    g.connect(g.add(Fast, "src").out, g.add(Sink, "sink").x)
    with Runtime(g, scheduler=scheduler, record=False) as rt:  # type: ignore[arg-type]
        report = rt.run(duration=0.3)
        assert report.reason == "duration" and report.duration >= 0.3
        assert report.wall < 5.0 and len(rt.node("sink").seen) > 10


def test_the_threaded_scheduler_ends_at_its_duration_and_names_the_stuck_node() -> None:
    g, release = _stuck_graph()
    with Runtime(g, scheduler="threaded") as rt:
        began = time.perf_counter()
        report = rt.run(duration=0.3)
        took = time.perf_counter() - began
        assert report.reason == "duration" and report.running == ("mid",)
        assert took < 5.0
        assert rt.snapshot().nodes["mid"].state == "running"
        assert replay(rt.net, rt.record) == rt.marking  # the record stops before mid's 'to'
        with pytest.raises(RunError, match="node 'mid' still running") as info:
            rt.change(g)
        assert info.value.node == "mid"
        # once the handler returns, the next run takes in its result and goes on
        release.set()
        report = rt.run(steps=500)
        assert report.running == () and rt.node("sink").seen[:1] == [1]
        assert replay(rt.net, rt.record) == rt.marking


def test_close_does_not_wait_for_a_handler_that_does_not_return() -> None:
    g, release = _stuck_graph()
    rt = Runtime(g, scheduler="threaded", record=False)
    assert rt.run(duration=0.2).running == ("mid",)
    began = time.perf_counter()
    rt.close()
    assert time.perf_counter() - began < 5.0
    release.set()


@pytest.fixture
def default_sigint() -> Iterator[None]:
    """Python's own SIGINT handler, as a program has it (a test runner may install its own)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@pytest.mark.usefixtures("default_sigint")
def test_a_second_ctrl_c_inside_the_token_game_waits_for_the_firing() -> None:
    g = Graph("taps")
    g.connect(g.add(Fast, "src").out, g.add(Sink, "sink").x)
    rt = Runtime(g)
    seen = []

    def twice(message: Any) -> None:  # runs inside a firing's bookkeeping, not node code
        seen.append(message)
        if len(seen) == 3:
            signal.raise_signal(signal.SIGINT)
            signal.raise_signal(signal.SIGINT)

    rt.tap("src.out->sink.x", callback=twice)
    with pytest.raises(KeyboardInterrupt):
        rt.run(steps=10_000)
    assert len(seen) == 3 and rt.incidents == ()
    assert replay(rt.net, rt.record) == rt.marking
    # the interrupt was taken in: the next run goes on and ends as asked
    assert rt.run(steps=100).reason == "steps" and len(seen) > 3
    assert replay(rt.net, rt.record) == rt.marking


@pytest.mark.usefixtures("default_sigint")
def test_one_ctrl_c_ends_a_threaded_run_past_a_stuck_handler() -> None:
    g, release = _stuck_graph()
    with Runtime(g, scheduler="threaded") as rt:
        timer = threading.Timer(0.3, signal.raise_signal, (signal.SIGINT,))
        began = time.perf_counter()
        with pytest.raises(KeyboardInterrupt):
            timer.start()
            rt.run(steps=10**9)
        timer.join()
        assert time.perf_counter() - began < 5.0  # not the 30 s the handler waits
        assert rt.incidents == () and replay(rt.net, rt.record) == rt.marking
        release.set()
