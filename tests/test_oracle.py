"""The tests' reachability oracle (tests/oracle.py) on nets whose spaces are known by hand."""

from __future__ import annotations

from itertools import islice

from petriflow.nets import Marking, Net
from tests.oracle import breadth_first, dead, fireable, iter_breadth_first

# a token walks p0 -> p1 -> p2 -> p3 and stops: four markings, the last one dead
LINE = Net.from_arcs(pre={"a": ["p0"], "b": ["p1"], "c": ["p2"]},
                     post={"a": ["p1"], "b": ["p2"], "c": ["p3"]}, initial={"p0": 1})
# a source transition: one more token on p each time, without end
SOURCE = Net.from_arcs(post={"t": ["p"]}, places=["p"])


def test_every_marking_comes_with_a_shortest_trace_in_the_order_found() -> None:
    # a shortcut s from p0 to p2 makes p2 one step away, not two
    net = Net.from_arcs(pre={"a": ["p0"], "b": ["p1"], "s": ["p0"]},
                        post={"a": ["p1"], "b": ["p2"], "s": ["p2"]}, initial={"p0": 1})
    space = breadth_first(net)
    assert space is not None
    assert [net.describe_marking(m) for m in space] == [{"p0": 1}, {"p1": 1}, {"p2": 1}]
    assert list(space.values()) == [(), (0,), (2,)]


def test_a_cap_of_exactly_the_markings_is_complete_and_one_less_is_not() -> None:
    assert breadth_first(LINE, 4) is not None
    assert breadth_first(LINE, 3) is None
    assert breadth_first(SOURCE, 10) is None


def test_a_prefix_of_an_unbounded_space() -> None:
    assert [m for m, _ in islice(iter_breadth_first(SOURCE), 3)] == [(0,), (1,), (2,)]


def test_start_and_follow() -> None:
    space = breadth_first(LINE, start=LINE.marking({"p2": 1}))
    assert space is not None and list(space.values()) == [(), (2,)]
    safe = breadth_first(SOURCE, follow=Marking.is_safe)
    assert safe is not None and list(safe) == [(0,), (1,)]  # p holding 2 is never entered


def test_dead_and_fireable() -> None:
    space = breadth_first(LINE)
    assert space is not None
    assert dead(LINE, space) == [LINE.marking({"p3": 1})]
    assert fireable(LINE, space) == {"a", "b", "c"}
