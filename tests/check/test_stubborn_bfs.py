"""Tests of the vectorised stubborn-set search (petriflow/check/_stubborn_bfs.py)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.check import Verdict, check_deadlock, find_deadlock_por
from petriflow.check._stubborn_bfs import _Tables, reduced_search
from petriflow.nets import Net, enabled, fire_sequence
from tests.oracle import breadth_first
from tests.properties.strategies import nets, safe_nets
from tests.properties.test_explore import LIMIT

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import forkjoin as FJ
from philosophers import philosophers


@pytest.mark.parametrize("n", [5, 8])
def test_the_philosophers_reduce_as_in_the_sequential_search(n: int) -> None:
    batch, sequential = reduced_search(philosophers(n)), find_deadlock_por(philosophers(n))
    assert batch.verdict is sequential.verdict is Verdict.VIOLATED
    assert batch.stats.states == sequential.stats.states  # 223 and 4095, of 3**n
    assert batch.trace is not None
    assert fire_sequence(batch.trace.net, batch.trace.transitions) == batch.trace.final
    assert not enabled(batch.trace.net, batch.trace.final)


@pytest.mark.parametrize("width", [4, 8])
def test_forkjoin_follows_one_interleaving(width: int) -> None:
    result = reduced_search(FJ.forkjoin(width))
    assert result.holds and result.stats.method == "explicit+por"
    assert result.stats.states == find_deadlock_por(FJ.forkjoin(width)).stats.states


def test_budgets_give_inconclusive_with_the_reason() -> None:
    # ten million tokens moved one at a time: a chain no stubborn set shortens
    counter = Net.from_arcs(pre={"t": ["p"], "u": ["q"]}, post={"t": ["q"], "u": ["p"]},
                            initial={"p": 10**7})
    result = reduced_search(counter, max_states=50)
    assert result.inconclusive and result.reason is not None
    assert result.reason.startswith("max_states=50 reached after 50 states")
    result = reduced_search(counter, timeout=0.01)
    assert result.inconclusive and result.reason is not None and "timeout=0.01 s" in result.reason
    # an unbounded net stops at once: its second marking covers its first
    grow = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["p", "q"]}, initial={"p": 1})
    result = reduced_search(grow)
    assert result.inconclusive and result.reason is not None
    assert result.reason.startswith("unbounded: a marking strictly covers an ancestor")


def test_an_unsafe_step_restarts_on_token_counts() -> None:
    grows = Net.from_arcs(pre={"a": ["p"], "b": ["r"]}, post={"a": ["q", "r"], "b": ["q"]},
                          initial={"p": 1})
    result = reduced_search(grows)
    assert result.trace is not None and result.trace.final == grows.marking({"q": 2})


@settings(max_examples=150, deadline=None)
@given(st.one_of(nets(), safe_nets()))
def test_verdicts_equal_the_full_search(net: Net) -> None:
    truth = breadth_first(net, LIMIT)
    result = reduced_search(net, max_states=4 * LIMIT)
    if result.trace is not None:
        assert fire_sequence(net, result.trace.transitions) == result.trace.final
        assert not enabled(net, result.trace.final)
    full = check_deadlock(net, por=False, dfs=False, max_states=4 * LIMIT)
    if truth is None:
        assert not (result.holds and full.violated) and not (result.violated and full.holds)
        return
    dead = any(not enabled(net, m) for m in truth)
    assert result.violated is dead and result.holds is not dead
    assert full.violated is dead


@settings(max_examples=100, deadline=None)
@given(nets())
def test_scapegoat_tables_list_each_needed_place_fewest_producers_first(net: Net) -> None:
    tables = _Tables(net)
    need = net.need_matrix
    for t in range(len(net.transitions)):
        places = sorted((p for p in range(len(net.places)) if need[t][p]),
                        key=lambda p: (len(net.producers[p]), p))
        width = len(places)
        assert tables.scape_place[t, :width].tolist() == places
        assert (tables.scape_place[t, width:] == -1).all()
        assert tables.scape_need[t, :width].tolist() == [int(need[t][p]) for p in places]
