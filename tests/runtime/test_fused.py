"""Fused steps: the bookkeeping fired with the transition it follows, one choice for both.

A fused run and a run that fires transition by transition (``fused=False``) make the same
choices under the seeded scheduler, so their records are identical; every record of every
example replays with ``nets.fire``, under both schedulers, fused or not.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from petriflow.compile import compile_graph
from petriflow.graph import Graph, load_graphs, node
from petriflow.nets import Net
from petriflow.runtime import Runtime, SimClock, replay
from petriflow.runtime._plan import FREE, fused_steps, make_plan
from tests.common_nodes import Collect, Counter
from tests.runtime.test_runtime import activity_chain, full_graph

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@node
def inc(x: int) -> int:
    return x + 1


def chain(n: int = 4) -> Graph:
    g = Graph("chain")
    prev = g.add(Counter, "src").out
    for i in range(n):
        h = g.add(inc, f"n{i}")
        g.connect(prev, h.x)
        prev = h.out
    g.connect(prev, g.add(Collect, "sink").x)
    return g


def _steps_of(net: Net, graph: Graph) -> dict[str, tuple[str, ...]]:
    plan = make_plan(graph, net)
    free = [k == FREE for k in plan.kinds]
    names = [t.name for t in net.transitions]
    return {names[s.seq[0]]: tuple(names[t] for t in s.seq)
            for s in fused_steps(net, free, free, plan.moves) if s is not None}


def test_a_chain_fuses_the_notification_and_the_connections_move() -> None:
    g = chain(1)
    steps = _steps_of(compile_graph(g, colours=True), g)
    # a node's no notifies its inputs (ni) and the connection passes the notification on;
    # a connection's i is followed by its o: no node code and no choice in between
    assert steps["n0/no"] == ("n0/no", "n0/ni", "src.out->n0.x/no", "src.out->n0.x/ni")
    assert steps["src.out->n0.x/i[B]"] == ("src.out->n0.x/i[B]", "src.out->n0.x/o[B]")
    # a transition with node code (ti, to) leads no step and is in none
    members = {t for seq in steps.values() for t in seq}
    assert not any(t.endswith(("/ti", "/ti[B]", "/to[B:B]", "/to[B]")) for t in members)


@pytest.mark.parametrize("make", [chain, full_graph, activity_chain])
def test_fused_and_one_by_one_make_the_same_record(make: object) -> None:
    records = []
    for fused in (True, False):
        rt = Runtime(make(), seed=11, fused=fused)  # type: ignore[operator]
        rt.run(steps=2000)
        assert replay(rt.net, rt.record) == rt.marking
        records.append((rt.record.segments, rt.marking, rt.steps))
    assert records[0] == records[1]


def test_a_fused_run_is_shorter_in_steps_than_in_firings() -> None:
    # the counts a run reports are firings of the net, fused or not
    rt = Runtime(chain(), seed=2)
    assert rt.run(steps=1000).steps == 1000 and len(rt.record.firings) == 1000


def test_a_step_limit_inside_a_fused_step_goes_on_where_it_stopped() -> None:
    whole = Runtime(chain(), seed=4)
    whole.run(steps=900)
    pieces = Runtime(chain(), seed=4)
    sizes = [1, 2, 3, 5, 7]
    while pieces.steps < 900:
        size = min(sizes[pieces.steps % 5], 900 - pieces.steps)
        assert pieces.run(steps=size).steps == size
    assert pieces.steps == 900
    assert pieces.record.segments == whole.record.segments
    assert pieces.marking == whole.marking


def test_a_tap_added_later_sees_every_message_of_a_fused_connection() -> None:
    g = chain(2)
    for fused in (True, False):
        rt = Runtime(g, seed=1, fused=fused)
        rt.run(steps=300)
        tap = rt.tap("n0.out->n1.x")
        rt.run(steps=600)
        messages = [m.message for m in tap.messages]
        assert messages and messages == list(range(messages[0], messages[0] + len(messages)))
        assert replay(rt.net, rt.record) == rt.marking


def _examples() -> list[tuple[Path, int]]:
    found = []
    for path in sorted(EXAMPLES.glob("*.py")):
        if path.name.startswith("_"):
            continue
        found += [(path, i) for i in range(len(load_graphs(path)))]
    return found


def _example_graph(path: Path, index: int) -> Graph:
    # a fresh import for every run: the examples' simulated worlds live in their modules
    return load_graphs(path)[index][1]


@pytest.mark.parametrize(("path", "index"), _examples(),
                         ids=lambda v: v.stem if isinstance(v, Path) else str(v))
def test_every_example_records_the_same_fused_or_not_and_every_record_replays(
        path: Path, index: int, capsys: pytest.CaptureFixture[str]) -> None:
    sequential = []
    for scheduler in ("sequential", "threaded"):
        for fused in (True, False):
            with Runtime(_example_graph(path, index), scheduler=scheduler,  # type: ignore[arg-type]
                         clock=SimClock(), seed=3, fused=fused, on_error="disable") as rt:
                rt.run(steps=800)
                assert replay(rt.nets[-1], rt.record) == rt.marking
                if scheduler == "sequential":
                    sequential.append(rt.record.segments)
    assert sequential[0] == sequential[1]


class Frame:
    """A message that says when it is no longer held (a weak reference to it dies)."""


@node
def frames() -> Frame:
    return Frame()


@node
def keep(x: Frame) -> Frame:
    return x


@node
def drop(x: Frame) -> None:
    return None


def _frame_chain(name: str, stage: type) -> Graph:
    """A source of frames, three ``stage`` nodes and a sink, in a chain."""
    g = Graph(name)
    prev = g.add(frames, "src").out
    for i in range(3):
        h = g.add(stage, f"n{i}")
        g.connect(prev, h.x)
        prev = h.out
    g.connect(prev, g.add(drop, "sink").x)
    return g


@pytest.mark.parametrize(("scheduler", "fused"), [("sequential", True), ("sequential", False),
                                                  ("threaded", True)])
def test_a_message_is_let_go_once_the_last_node_took_it(scheduler: str, fused: bool) -> None:
    import gc
    import weakref

    g = _frame_chain("frames", keep)
    sent: list[weakref.ref[Frame]] = []
    made = frames.function

    def tracked() -> Frame:
        frame = made()
        sent.append(weakref.ref(frame))
        return frame

    rt = Runtime(g, scheduler=scheduler, fused=fused, record=False)  # type: ignore[arg-type]
    rt._live["src"].obj.process = tracked  # type: ignore[union-attr]
    rt.run(steps=400)
    taken = rt.profile()["sink"].count
    rt.close()
    gc.collect()
    assert taken >= 3
    # every frame the sink took is gone: no place still holds a message whose token left
    # it (before, each connection kept its last message until the next overwrote it)
    assert all(ref() is None for ref in sent[:taken])


@pytest.mark.parametrize("fused", [True, False])
@pytest.mark.parametrize(("place", "held_by", "marked_by"), [
    # the end of the connection's fused step, and a place inside it
    ("src.out->n0.x/out[B]", "n0/ti[B]", "src.out->n0.x/o[B]"),
    ("src.out->n0.x/buf[B]", "src.out->n0.x/o[B]", "src.out->n0.x/i[B]"),
])
def test_a_second_token_is_reported_with_its_place_and_transition(
        fused: bool, place: str, held_by: str, marked_by: str) -> None:
    from petriflow.errors import RunError

    # a token put on a connection's place from outside, held there (the transition that
    # would take it is disarmed), makes the next message the second one on it: the fused
    # step and the firing one by one report the same place after the same transition
    rt = Runtime(chain(1), fused=fused, record=False)
    net = rt.net
    rt._disarm(net.transition_index[held_by])
    rt._set_tokens(net.place_index[place], 1)
    with pytest.raises(RunError, match=rf"place '{re.escape(place)}' holds 2 tokens after "
                                       rf"'{re.escape(marked_by)}'.*not 1-safe"):
        rt.run(steps=200)


@node
def renew(x: Frame) -> Frame:
    return Frame()


@pytest.mark.parametrize(("scheduler", "fused"), [("sequential", True), ("sequential", False),
                                                  ("threaded", True)])
@pytest.mark.parametrize("steps", [200, 201, 203, 207])
def test_a_node_holds_no_message_once_its_to_has_put_it_on_the_connection(
        scheduler: str, fused: bool, steps: int) -> None:
    import gc
    import weakref

    # each stage makes a new frame: only the frames on places, and those of a run not yet
    # ended (its input, its output until its to fires), may be held; each node kept its
    # last output as well, until its next run (a camera frame a node, for nothing), and a
    # worker thread the last run it did
    g = _frame_chain("renewed", renew)
    made: list[weakref.ref[Frame]] = []
    new = Frame.__init__

    def tracked(self: Frame) -> None:
        new(self)
        made.append(weakref.ref(self))

    Frame.__init__ = tracked  # type: ignore[method-assign]
    try:
        rt = Runtime(g, scheduler=scheduler, fused=fused, record=False)  # type: ignore[arg-type]
        rt.run(steps=steps)
    finally:
        Frame.__init__ = new  # type: ignore[method-assign]
    gc.collect()
    held = {id(v) for v in rt._vals if isinstance(v, Frame)}
    for live in rt._live.values():
        if live.armed >= 0 and isinstance(live.armed_value, dict):
            held |= {id(v) for v in live.armed_value.values()}
        if live.job is not None:
            held |= {id(v) for v in (*live.job.args, live.job.result)}
    alive = [ref() for ref in made if ref() is not None]
    assert len(made) > 20
    assert {id(frame) for frame in alive} <= held
    rt.close()
