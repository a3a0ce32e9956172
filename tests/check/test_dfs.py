"""Tests of the depth-first search for violations (petriflow/check/_dfs.py)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.check._dfs import DepthFirst
from petriflow.errors import CheckError
from petriflow.nets import Marking, Net, enabled, fire_sequence
from tests.properties.strategies import nets, safe_nets

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

from deepdeadlock import deep_deadlock
from philosophers import philosophers

from tests.oracle import breadth_first
from tests.properties.test_explore import LIMIT


def replays(net: Net, search: DepthFirst) -> Marking:
    assert search.trace is not None
    final = fire_sequence(net, search.trace.transitions)
    assert final == search.trace.final
    return final


@pytest.mark.parametrize("reduced", [False, True])
def test_a_deadlock_of_the_philosophers_is_found_and_fires(reduced: bool) -> None:
    net = philosophers(8)
    search = DepthFirst(net, "deadlock", reduced=reduced)
    assert search.run()
    final = replays(net, search)
    assert not enabled(net, final)
    assert search.method == ("dfs+por" if reduced else "dfs")


def test_a_deadlock_521_steps_deep_takes_a_few_hundred_markings() -> None:
    net = deep_deadlock(0)
    search = DepthFirst(net, "deadlock", reduced=True)
    assert search.run()
    final = replays(net, search)
    assert not enabled(net, final) and len(search.trace or ()) > 500
    assert search.states < 1000  # the space has over 10**10 markings


def test_terminal_dead_markings_are_passed_over() -> None:
    net = Net.from_arcs(pre={"a": ["p"], "b": ["p"]}, post={"a": ["done"], "b": ["stuck"]},
                        initial={"p": 1})
    done = net.place_id("done")
    search = DepthFirst(net, "deadlock", terminal=lambda m: m[done] == 1)
    search.run()
    assert search.trace is not None and search.trace.names == ("b",)


def test_an_unsafe_step_is_a_witness_and_fires() -> None:
    net = Net.from_arcs(pre={"t": ["p"], "u": ["q"]}, post={"t": ["q", "r"], "u": ["r"]},
                        initial={"p": 1})
    search = DepthFirst(net, "bound", k=1)
    search.run()
    final = replays(net, search)
    assert max(final) == 2


def test_budgets_stop_the_search_with_a_reason() -> None:
    grow = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["p", "q"]}, initial={"p": 1})
    search = DepthFirst(grow, "deadlock", max_states=100)
    assert search.run() and search.reason == "max_states=100 reached"
    assert search.trace is None and not search.complete


def test_a_complete_search_proves_the_property() -> None:
    cycle = Net.from_arcs(pre={"go": ["a"], "back": ["b"]}, post={"go": ["b"], "back": ["a"]},
                          initial={"a": 1})
    search = DepthFirst(cycle, "deadlock", reduced=True)
    assert search.run() and search.complete and search.trace is None
    assert search.states == 2


def test_bad_goals_are_refused() -> None:
    net = philosophers(2)
    with pytest.raises(CheckError, match="goal 'nothing' is unknown"):
        DepthFirst(net, "nothing")
    with pytest.raises(CheckError, match="preserve dead markings only"):
        DepthFirst(net, "bound", reduced=True)
    with pytest.raises(CheckError, match="needs a predicate"):
        DepthFirst(net, "predicate")


@settings(max_examples=120, deadline=None)
@given(st.one_of(nets(), safe_nets()), st.booleans())
def test_dfs_deadlock_verdicts_equal_the_breadth_first_ones(net: Net, reduced: bool) -> None:
    truth = breadth_first(net, LIMIT)
    search = DepthFirst(net, "deadlock", reduced=reduced, max_states=4 * LIMIT)
    search.run()
    if search.trace is not None:
        assert not enabled(net, replays(net, search))
    if truth is None:
        return
    dead = any(not enabled(net, m) for m in truth)
    assert (search.trace is not None) is dead
    assert search.complete is not dead


@settings(max_examples=100, deadline=None)
@given(st.one_of(nets(), safe_nets()), st.integers(0, 2))
def test_dfs_bound_and_predicate_verdicts_equal_the_breadth_first_ones(net: Net, k: int
                                                                        ) -> None:
    truth = breadth_first(net, LIMIT)
    over = DepthFirst(net, "bound", k=k, max_states=4 * LIMIT)
    over.run()
    small = DepthFirst(net, "predicate", predicate=lambda m: sum(m) <= 3, max_states=4 * LIMIT)
    small.run()
    if over.trace is not None:
        assert max(replays(net, over)) > k
    if small.trace is not None:
        assert sum(replays(net, small)) > 3
    if truth is None:
        return
    assert (over.trace is not None) is any(max(m, default=0) > k for m in truth)
    assert (small.trace is not None) is any(sum(m) > 3 for m in truth)
