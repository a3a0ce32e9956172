"""Node deadlines: a handler running past its node's deadline is reported while it runs."""

from __future__ import annotations

import threading
import time
from typing import Any

import pytest

from petriflow.errors import RunError
from petriflow.graph import Graph, Input, Node, Output
from petriflow.runtime import Incident, Runtime
from tests.common_nodes import Collect, Counter

#: the runtime under test, for node code that looks at its incidents while it runs
WATCHED: list[Runtime] = []


class Lingers(Node):
    """Its second run takes 0.4 s and notes the incidents reported meanwhile."""

    x = Input(int)
    out = Output(int)

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.during: tuple[Incident, ...] = ()

    def process(self, x: int) -> int:
        if x == 2:
            time.sleep(0.4)
            self.during = WATCHED[0].incidents
        return x


class Stuck(Node):
    """Never returns from its first run until ``release`` is set."""

    x = Input(int)
    release = threading.Event()

    def process(self, x: int) -> None:
        self.release.wait(10)


def chain(middle: type[Node]) -> Graph:
    g = Graph("late")
    src, mid = g.add(Counter, "src"), g.add(middle, "mid")
    g.connect(src.out, mid.x)
    if middle.spec.port("out") is not None:
        g.connect(mid.out, g.add(Collect, "col").x)
    return g


def test_an_overrun_is_an_incident_while_the_handler_still_runs() -> None:
    rt = Runtime(chain(Lingers), deadlines={"mid": 0.05})
    WATCHED[:] = [rt]
    rt.run(steps=200)
    during = rt.node("mid").during
    assert [(i.node, i.kind, i.action) for i in during] == [("mid", "overrun", "reported")]
    assert "past its deadline of 0.05 s" in during[0].message
    assert rt.incidents == during  # once, and the run went on
    assert len(rt.node("col").seen) > 2


def test_the_threaded_scheduler_stops_at_its_duration_and_names_the_stuck_node() -> None:
    Stuck.release.clear()
    rt = Runtime(chain(Stuck), scheduler="threaded", deadlines={"mid": 0.05})
    try:
        began = time.perf_counter()
        report = rt.run(duration=0.3)
        assert time.perf_counter() - began < 1.0
        assert report.reason == "duration" and report.running == ("mid",)
        assert [(i.node, i.kind) for i in rt.incidents] == [("mid", "overrun")]
    finally:
        Stuck.release.set()
        rt.close()


def test_a_rated_node_gets_a_deadline_of_periods_and_a_bad_deadline_is_refused() -> None:
    rt = Runtime(chain(Lingers), rates={"src": 50.0})
    assert rt._live["src"].deadline == 1.0 and rt._live["mid"].deadline is None
    assert Runtime(chain(Lingers), rates={"src": 2.0})._live["src"].deadline == 5.0
    with pytest.raises(RunError, match="deadline -1 is not a positive number"):
        Runtime(chain(Lingers), deadlines={"mid": -1})
    with pytest.raises(RunError, match="has no node 'nope'"):
        Runtime(chain(Lingers), deadlines={"nope": 1.0})


def test_runs_share_one_watchdog_which_still_reports_an_overrun_in_a_later_run(
        monkeypatch: pytest.MonkeyPatch) -> None:
    from petriflow.runtime import _handlers

    monkeypatch.setattr(_handlers, "WATCHDOG_IDLE", 0.2)
    rt = Runtime(chain(Lingers), deadlines={"mid": 0.05})
    WATCHED[:] = [rt]
    rt.run(steps=3)  # no overrun yet: the first message has not reached the slow run
    watchdog = rt._watchdog
    assert watchdog is not None and watchdog.is_alive() and not rt.incidents
    rt.run(steps=1)
    assert rt._watchdog is watchdog  # a run soon after the last one: the same thread
    rt.run(steps=200)
    assert [(i.node, i.kind) for i in rt.node("mid").during] == [("mid", "overrun")]
    # between runs it reports nothing, and once idle for WATCHDOG_IDLE its thread ends;
    # the next run starts another
    watchdog.join(2.0)
    assert not watchdog.is_alive()
    rt.run(steps=5)
    assert rt._watchdog is not watchdog and rt._watchdog.is_alive()
    rt.close()
    assert rt._watchdog is None and not watchdog.is_alive()


class Passes(Node):
    """Passes its message on."""

    x = Input(int)
    out = Output(int)

    def process(self, x: int) -> int:
        return x


def test_a_run_that_may_not_wait_returns_where_it_would_sleep_to_a_timer() -> None:
    rt = Runtime(chain(Passes), rates={"src": 20.0})
    first = rt.run(steps=200, wait=False)
    # the first tick went through at once; the next one is 50 ms away: no sleeping
    assert first.reason == "waiting" and first.wall < 0.04
    due = rt.next_timer
    assert due is not None and due > rt.clock.now()
    assert rt.node("col").seen == [1]
    time.sleep(max(0.0, due - rt.clock.now()))
    again = rt.run(steps=200, wait=False)  # due now: the tick fires, then it waits again
    assert again.reason == "waiting" and rt.node("col").seen == [1, 2]
    # waiting is the default: with a duration it sleeps through the ticks
    assert rt.run(duration=0.12).reason == "duration" and len(rt.node("col").seen) >= 3
    assert Runtime(chain(Passes)).next_timer is None
    # a deployed part's slice returns there as well
    part = Runtime(chain(Passes), rates={"src": 20.0})
    fired, reason = part._slice(200, None, False)
    assert reason == "waiting" and part.steps == fired > 0 and part.node("col").seen == [1]
