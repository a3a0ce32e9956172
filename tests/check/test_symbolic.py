"""The symbolic search: its counts, verdicts and witnesses against brute force.

Random nets (1-safe or not, with read arcs and weights) are explored by a plain
breadth-first search here; the symbolic search must find exactly as many markings, the
same answer to 1-safety and to deadlock freedom, and witnesses that fire on the net and
end where they say.  The portfolio tests check that ``check_safe`` and ``check_deadlock``
let it decide where markings multiply, and that ``symbolic=False`` keeps it out.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings

from benchmarks.forkjoin import forkjoin
from petriflow.check import (
    check_deadlock,
    check_live,
    check_reversible,
    check_safe,
    explore,
    find_dead_transitions,
)
from petriflow.check.symbolic import SymbolicSearch, available, symbolic_explore
from petriflow.nets import Marking, Net, enabled, fire, fire_sequence
from tests.check.test_reductions import CAP
from tests.oracle import breadth_first, dead, iter_breadth_first
from tests.properties.strategies import nets, safe_nets

pytestmark = pytest.mark.skipif(not available(), reason="needs dd with CUDD (pip install dd)")


def brute(net: Net) -> tuple[set[Marking], bool, bool] | None:
    """The markings reached by 1-safe firings, whether a firing breaks 1-safety, and
    whether a dead marking is among them; ``None`` past ``CAP`` markings."""
    if not net.initial.is_safe():
        return {net.initial}, True, False
    space = breadth_first(net, CAP, follow=Marking.is_safe)
    if space is None:
        return None
    unsafe = any(not fire(net, m, t).is_safe() for m in space for t in enabled(net, m))
    return set(space), unsafe, bool(dead(net, space))


def _agrees(net: Net) -> None:
    expected = brute(net)
    if expected is None:
        return
    markings, unsafe, dead = expected
    space = symbolic_explore(net)
    assert space.safe is (not unsafe)
    if unsafe:
        trace = space.unsafe
        assert trace is not None and not space.complete
        assert fire_sequence(net, trace.transitions) == trace.final
        assert not trace.final.is_safe()
        return
    assert space.complete and space.states == len(markings)
    assert (space.deadlock is not None) is dead
    if space.deadlock is not None:
        assert space.deadlock.final in markings and not enabled(net, space.deadlock.final)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(safe_nets())
def test_safe_nets_agree_with_brute_force(net: Net) -> None:
    _agrees(net)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(nets())
def test_any_net_agrees_with_brute_force(net: Net) -> None:
    _agrees(net)


def test_the_count_is_exact_where_floats_are_not() -> None:
    # 60 independent switches: 2**60 markings, beyond a double's 53 bits of integer
    pre = {f"on{i}": [f"off{i}"] for i in range(60)} | {f"off{i}": [f"up{i}"]
                                                       for i in range(60)}
    post = {f"on{i}": [f"up{i}"] for i in range(60)} | {f"off{i}": [f"down{i}"]
                                                        for i in range(60)}
    pre = {f"flip_{k}": v for k, v in pre.items()}
    post = {f"flip_{k}": [p.replace("down", "off") for p in v] for k, v in post.items()}
    net = Net.from_arcs(pre=pre, post=post, initial={f"off{i}": 1 for i in range(60)})
    space = symbolic_explore(net)
    assert space.complete and space.states == 2**60  # each switch: off or on
    assert space.deadlock is None


def test_fork_join_counts_match_the_explicit_search() -> None:
    net = forkjoin(5)
    assert symbolic_explore(net).states == explore(net, progress=False).states


def test_a_weighted_arc_is_an_unsafe_firing() -> None:
    net = Net.from_arcs(pre={"t": ["p"]}, post={"t": {"q": 2}}, initial={"p": 1})
    space = symbolic_explore(net)
    assert space.safe is False and space.unsafe is not None
    assert space.unsafe.names == ("t",) and space.unsafe.final == net.marking({"q": 2})


def test_an_unsafe_initial_marking_needs_no_firing() -> None:
    net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, initial={"p": 2})
    space = symbolic_explore(net)
    assert space.safe is False and space.unsafe is not None and space.unsafe.names == ()


def test_a_timeout_stops_the_search_without_an_answer() -> None:
    space = symbolic_explore(forkjoin(12), timeout=0.0)
    assert not space.complete and space.safe is None
    assert space.reason == "timeout=0.0 s"


def test_a_search_resumes_where_it_paused() -> None:
    net = forkjoin(6)
    search = SymbolicSearch(net)
    rounds = 0
    while not search.run(0.0):  # a deadline in the past: one image a call
        rounds += 1
    assert rounds > 10
    space = search.space()
    assert space.complete and space.states == symbolic_explore(net).states


def test_allowed_dead_markings_are_not_deadlocks() -> None:
    net = Net.from_arcs(pre={"a": ["p"], "b": ["p"]}, post={"a": ["done"], "b": ["stuck"]},
                        initial={"p": 1})
    done = net.place_id("done")

    def terminal(rows):  # type: ignore[no-untyped-def]
        return rows[:, done] > 0

    search = SymbolicSearch(net, allowed=terminal)
    search.run(None)
    space = search.space()
    assert space.deadlock is not None and space.deadlock.names == ("b",)
    only_done = Net.from_arcs(pre={"a": ["p"]}, post={"a": ["done"]}, initial={"p": 1})
    search = SymbolicSearch(only_done, allowed=lambda rows: rows[:, 1] > 0)
    search.run(None)
    assert search.space().deadlock is None and search.space().complete


# -- in the portfolio ----------------------------------------------------------------


def test_the_symbolic_search_decides_a_wide_fork_join() -> None:
    # unreduced: 11.5 million markings, a minute of explicit search, a second symbolically
    r = check_safe(forkjoin(8), reduce=False, timeout=120)
    assert r.holds and r.stats.method == "symbolic" and r.stats.states == 11_529_623
    assert any(run.method == "symbolic" and run.outcome == "holds" for run in r.runs)
    without = check_safe(forkjoin(8), reduce=False, timeout=2, symbolic=False)
    assert all(run.method != "symbolic" for run in without.runs)


def _switches_and_a_stop(n: int) -> Net:
    """``n`` switches flipping back and forth (2**n markings) and a ``stop`` that takes
    every switch once all are on: the one dead marking, ``n + 1`` firings deep."""
    pre = {f"on{i}": [f"off{i}"] for i in range(n)} | {f"off{i}": [f"up{i}"]
                                                      for i in range(n)}
    post = {f"on{i}": [f"up{i}"] for i in range(n)} | {f"off{i}": [f"off{i}"]
                                                      for i in range(n)}
    pre = {f"flip_{k}": v for k, v in pre.items()}
    post = {f"flip_{k}": v for k, v in post.items()}
    pre["stop"] = [f"up{i}" for i in range(n)]
    post["stop"] = []
    return Net.from_arcs(pre=pre, post=post, initial={f"off{i}": 1 for i in range(n)})


def test_a_deadlock_among_astronomically_many_markings() -> None:
    net = _switches_and_a_stop(40)
    space = symbolic_explore(net, stop_at_deadlock=True)
    assert space.deadlock is not None and not space.complete
    assert not enabled(net, space.deadlock.final)
    assert fire_sequence(net, space.deadlock.transitions) == space.deadlock.final
    assert space.deadlock.names[-1] == "stop"
    whole = symbolic_explore(net)
    assert whole.complete and whole.states == 2**40 + 1
    r = check_deadlock(net, timeout=60, dfs=False, por=False)
    assert r.violated and r.stats.method == "symbolic" and r.trace is not None
    assert not enabled(net, r.trace.final)
    assert fire_sequence(net, r.trace.transitions) == r.trace.final


def test_a_search_for_safety_alone_looks_for_no_deadlock() -> None:
    net = _switches_and_a_stop(10)
    search = SymbolicSearch(net, deadlocks=False)
    assert search.run(None)
    space = search.space()
    assert space.complete and space.states == 2**10 + 1 and space.deadlock is None
    assert symbolic_explore(net).deadlock is not None


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(safe_nets())
def test_dead_transitions_found_symbolically_are_those_found_explicitly(net: Net) -> None:
    explicit = find_dead_transitions(net, max_states=CAP, reduce=False, symbolic=False)
    symbolic = find_dead_transitions(net, max_states=CAP, reduce=False, symbolic=True)
    if explicit.inconclusive or symbolic.inconclusive:
        return
    assert explicit.verdict == symbolic.verdict
    assert sorted(explicit.details["dead"]) == sorted(symbolic.details["dead"])  # type: ignore[call-overload]
    if symbolic.stats.method == "symbolic":
        assert [r.method for r in symbolic.runs] == ["explicit", "symbolic"]


def test_dead_transitions_of_astronomically_many_markings() -> None:
    net = _switches_and_a_stop(40)
    r = find_dead_transitions(net, reduce=False, timeout=60)
    assert r.holds and r.stats.method == "symbolic" and r.stats.states == 2**40 + 1


def _returns(net: Net, start: Marking) -> bool:
    """Whether the initial marking of ``net`` is reachable from ``start`` (brute force)."""
    return any(m == net.initial for m, _ in iter_breadth_first(net, start=start))


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(safe_nets())
def test_reversibility_decided_symbolically_is_the_explicit_answer(net: Net) -> None:
    from petriflow.check._budget import Budget
    from petriflow.check._portfolio import reduced_reversible

    explicit = check_reversible(net, max_states=CAP, symbolic=False)
    symbolic = reduced_reversible(net, Budget.of(max_states=CAP), None)
    if explicit.inconclusive or symbolic is None:
        return
    assert symbolic.verdict == explicit.verdict
    if symbolic.violated:
        trace = symbolic.trace
        assert trace is not None and trace.net is net
        assert fire_sequence(net, trace.transitions) == trace.final
        assert not _returns(net, trace.final)


def test_a_wide_fork_join_is_reversible_and_live_by_the_symbolic_search() -> None:
    net = forkjoin(10)  # 564,950,519 markings
    r = check_reversible(net, timeout=60)
    assert r.holds and r.stats.method == "symbolic" and "reduction" in r.details
    live = check_live(net, timeout=60)
    assert live.holds and "reached again" in str(live.reason)
