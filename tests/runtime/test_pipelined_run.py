"""The runtime executes pipelined nets as compiled (SEMANTICS.md section 11): messages keep
their order, generations stay aligned at joins, stages overlap, and records replay."""

from __future__ import annotations

import itertools
import threading
import time

import pytest

from petriflow.errors import RunError
from petriflow.graph import Graph, node
from petriflow.runtime import Runtime, replay


def _diamond(log: list[tuple[int, int]], pause: float) -> Graph:
    counter = itertools.count()

    @node
    def count() -> int:
        return next(counter)

    @node
    def slow(x: int) -> int:
        time.sleep(pause)
        return x

    @node
    def pair(x: int, y: int) -> None:
        log.append((x, y))

    g = Graph("diamond", pipelined=True)
    s, a, b, j = g.add(count, "s"), g.add(slow, "a"), g.add(slow, "b"), g.add(pair, "j")
    g.connect(s.out, a.x)
    g.connect(a.out, b.x)
    g.connect(b.out, j.x)
    g.connect(s.out, j.y)
    return g


@pytest.mark.parametrize("scheduler", ["sequential", "threaded"])
def test_messages_keep_their_order_and_meet_their_own_generation_at_a_join(
        scheduler: str) -> None:
    log: list[tuple[int, int]] = []
    rt = Runtime(_diamond(log, 0.001 if scheduler == "threaded" else 0.0),
                 scheduler=scheduler, seed=3)  # type: ignore[arg-type]
    try:
        rt.run(steps=3_000)
    finally:
        rt.close()
    assert len(log) > 20
    assert log == [(i, i) for i in range(len(log))]
    assert replay(rt.net, rt.record) == rt.marking


def test_threaded_stages_overlap_on_a_pipelined_chain_and_not_on_a_plain_one() -> None:
    def chain(pipelined: bool, running: list[int], peak: list[int]) -> Graph:
        lock = threading.Lock()

        def work() -> None:
            with lock:
                running[0] += 1
                peak[0] = max(peak[0], running[0])
            time.sleep(0.005)
            with lock:
                running[0] -= 1

        @node
        def grab() -> int:
            work()
            return 1

        @node
        def step(x: int) -> int:
            work()
            return x

        @node
        def put(x: int) -> None:
            work()

        g = Graph("chain", pipelined=pipelined)
        a, b, c = g.add(grab, "a"), g.add(step, "b"), g.add(put, "c")
        g.connect(a.out, b.x)
        g.connect(b.out, c.x)
        return g

    peaks = {}
    for pipelined in (False, True):
        running, peak = [0], [0]
        rt = Runtime(chain(pipelined, running, peak), scheduler="threaded", record=False)
        try:
            rt.run(duration=0.3)
        finally:
            rt.close()
        peaks[pipelined] = peak[0]
    assert peaks == {False: 1, True: 3}


@node
def count() -> int:
    return 1


@node
def step(x: int) -> int:
    return x


@node
def drop(x: int) -> None:
    return None


def _plain_or_piped(pipelined: bool) -> Graph:
    # the same node types in both graphs: a change keeps the nodes and their handlers
    g = Graph("switch", pipelined=pipelined)
    s, k, d = g.add(count, "s"), g.add(step, "k"), g.add(drop, "d")
    g.connect(s.out, k.x)
    g.connect(k.out, d.x)
    return g


@pytest.mark.parametrize("to_pipelined", [True, False])
def test_pipelining_changes_only_while_the_target_is_between_iterations(
        to_pipelined: bool) -> None:
    # a target between ti and ni has notified (pipelined) or will notify (plain) its input:
    # the other net would lose that notification or send it twice
    refused = accepted = 0
    for n in range(1, 40):
        rt = Runtime(_plain_or_piped(not to_pipelined), seed=n)
        rt.run(steps=n)
        marked = set(rt.net.describe_marking(rt.marking))
        mid = [k for k in ("k", "d") if marked & {f"{k}/busy[B]", f"{k}/sent", f"{k}/notify"}]
        before = rt.marking
        try:
            rt.change(_plain_or_piped(to_pipelined))
        except RunError as error:
            refused += 1
            assert error.node in mid and "pipelined" in str(error)
            assert rt.marking == before
            continue
        accepted += 1
        assert not mid
        rt.run(steps=400)
        assert all(x <= 1 for x in rt.marking)
        assert rt.profile()["d"].count > 10
        assert replay(rt.nets, rt.record) == rt.marking
    assert refused and accepted
