"""The threaded scheduler hands a handler to a thread only when that pays."""

from __future__ import annotations

import threading
import time
from typing import Any

from petriflow.graph import Graph, Input, Node, Output
from petriflow.runtime import Runtime, replay
from tests.common_nodes import Counter


class Where(Node):
    """Notes the thread each run ran on; sleeps ``pause`` seconds (a driver waiting)."""

    x = Input(int)
    out = Output(int)
    pause = 0.0

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.threads: list[str] = []

    def process(self, x: int) -> int:
        self.threads.append(threading.current_thread().name)
        if self.pause:
            time.sleep(self.pause)
        return x


class Slow(Where):
    pause = 0.002


class Declared(Where):
    releases_gil = True


def graph(middle: type[Node]) -> Graph:
    g = Graph("threads")
    src, mid, end = g.add(Counter, "src"), g.add(middle, "mid"), g.add(Where, "end")
    g.connect(src.out, mid.x)
    g.connect(mid.out, end.x)
    return g


def test_a_short_handler_runs_on_the_token_game_thread_after_its_first_runs() -> None:
    with Runtime(graph(Where), scheduler="threaded") as rt:
        rt.run(steps=3000)
        threads = rt.node("mid").threads
        assert len(threads) > 10
        assert set(threads[:3]) == {"petriflow-mid"}  # measured on its thread
        # a run the machine delays past the limit sends the node back to be measured anew
        main = threading.current_thread().name
        assert threads[3] == main and threads.count(main) > len(threads) * 3 // 4
        assert replay(rt.net, rt.record) == rt.marking


def test_a_long_or_declared_handler_stays_on_its_thread() -> None:
    for middle in (Slow, Declared):
        with Runtime(graph(middle), scheduler="threaded") as rt:
            rt.run(steps=800)
            threads = rt.node("mid").threads
            assert len(threads) > 3 and set(threads) == {"petriflow-mid"}, middle
            assert threading.current_thread().name in rt.node("end").threads


def test_nodes_of_a_group_share_their_thread_however_short() -> None:
    with Runtime(graph(Where), scheduler="threaded", groups={"g": ["mid", "end"]}) as rt:
        rt.run(steps=800)
        assert set(rt.node("mid").threads) == set(rt.node("end").threads) == {"petriflow-g"}
