"""Tests of the portfolio under one budget (petriflow/check/_portfolio.py)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.check import Run, check_deadlock, check_safe, find_deadlock_por
from petriflow.check._bounds import UNBOUNDED
from petriflow.check._stubborn_bfs import reduced_search
from petriflow.nets import Net, enabled, fire_sequence
from tests.oracle import breadth_first
from tests.properties.strategies import nets, safe_nets
from tests.properties.test_explore import LIMIT

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

from deepdeadlock import deep_deadlock
from philosophers import philosophers


def test_a_small_timeout_is_not_spent_by_one_method() -> None:
    # Once, the stubborn-set search spent the whole budget here and left the full search
    # 1e-6 s; now a depth-first search finds the deadlock within the same budget.
    result = check_deadlock(philosophers(12), structural=True, timeout=2.0, progress=False)
    assert result.violated and result.trace is not None
    assert not enabled(result.trace.net, fire_sequence(result.trace.net,
                                                       result.trace.transitions))


def test_the_runs_say_which_method_decided_and_how_long_each_ran() -> None:
    # 3**12 markings: more than the full search's first milliseconds reach.
    result = check_deadlock(philosophers(12), progress=False)
    assert result.violated and result.shortest is True
    assert all(isinstance(r, Run) and r.seconds >= 0 for r in result.runs)
    outcomes = [(r.method, r.outcome) for r in result.runs]
    assert ("dfs+por", "violated") in outcomes and outcomes[-1] == ("explicit", "shortened")
    assert result.trace is not None and len(result.trace) == 12  # shortest: one fork each


def test_a_trace_not_confirmed_shortest_says_so() -> None:
    result = check_deadlock(philosophers(8), max_states=500, progress=False)
    assert result.violated and result.shortest is False
    assert result.details["shortest"] is False
    assert result.runs[-1].outcome == "stopped"


def test_a_deep_deadlock_is_found_by_the_depth_first_search() -> None:
    net = deep_deadlock(0)
    # Found along stubborn sets (the reduced probe, or the depth-first search beside the
    # main search), where the full search cannot reach it in 200,000 states.
    result = check_deadlock(net, max_states=200_000, progress=False)
    assert result.violated and result.stats.method in ("dfs+por", "explicit+por")
    assert result.trace is not None and len(result.trace) > 500
    assert not enabled(net, fire_sequence(net, result.trace.transitions))
    assert result.shortest is False  # the full search cannot confirm it in 200,000 states


def test_a_space_the_depth_first_probe_sees_whole_is_not_reduced_first() -> None:
    # 30 toggles beside a 100-step chain that ends: over REDUCE_ABOVE places and
    # transitions, 101 * 2**30 markings in full, 32 along stubborn sets, none dead.
    n = 30
    pre = {f"go{i}": [f"a{i}"] for i in range(n)} | {f"back{i}": [f"b{i}"] for i in range(n)}
    post = {f"go{i}": [f"b{i}"] for i in range(n)} | {f"back{i}": [f"a{i}"] for i in range(n)}
    pre |= {f"s{j}": [f"t{j}"] for j in range(100)}
    post |= {f"s{j}": [f"t{j + 1}"] for j in range(100)}
    net = Net.from_arcs(pre=pre, post=post,
                        initial={"t0": 1} | {f"a{i}": 1 for i in range(n)})
    result = check_deadlock(net, terminal=(), progress=False)
    assert result.holds
    assert [(r.method, r.outcome, r.states) for r in result.runs] == [("dfs+por", "holds", 32)]
    assert "reduction" not in result.details
    # Asked for, the reduction is computed all the same.
    assert "reduction" in check_deadlock(net, terminal=(), reduce=True,
                                         progress=False).details


def test_without_the_depth_first_search_the_full_search_decides() -> None:
    result = check_deadlock(philosophers(5), por=False, dfs=False, progress=False)
    assert result.violated and [r.method for r in result.runs] == ["explicit"]


def test_safety_from_the_portfolio() -> None:
    unsafe = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q", "r"]}, initial={"p": 1, "q": 1})
    result = check_safe(unsafe, structural=True)
    assert result.violated and result.details["place"] == "q" and result.shortest is True
    # An unsafe initial marking: the probe's witness is the empty trace, shortest at once.
    doubled = check_safe(Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, initial={"p": 2}),
                         structural=True)
    assert doubled.violated and doubled.trace is not None and not doubled.trace.transitions
    assert doubled.shortest is True and doubled.details == {"k": 1, "place": "p",
                                                            "shortest": True}
    assert [(r.method, r.outcome) for r in doubled.runs] == [("dfs", "violated")]
    # A space the depth-first probe sees whole is settled by it; a larger one by the proof.
    assert check_safe(philosophers(6), structural=True).stats.method == "dfs"
    large = check_safe(philosophers(20), structural=True)
    assert large.holds and large.stats.method == "structural:invariant"
    assert large.runs[0].method == "dfs"


@settings(max_examples=100, deadline=None)
@given(st.one_of(nets(), safe_nets()), st.booleans())
def test_portfolio_verdicts_equal_the_full_search(net: Net, por: bool) -> None:
    truth = breadth_first(net, LIMIT)
    result = check_deadlock(net, por=por, max_states=4 * LIMIT, progress=False)
    safe = check_safe(net, max_states=4 * LIMIT, progress=False)
    for r in (result, safe):
        if r.trace is not None:
            assert fire_sequence(net, r.trace.transitions) == r.trace.final
    if truth is None:
        return
    dead = [m for m in truth if not enabled(net, m)]
    assert result.violated is bool(dead) and result.holds is not bool(dead)
    if dead and result.shortest:
        assert result.trace is not None
        assert len(result.trace) == min(len(truth[m]) for m in dead)
    assert safe.violated is any(not m.is_safe() for m in truth)


# -- unbounded nets: a search without a covering test must not run for ever ------------------

GROW = Net.from_arcs(pre={"t": ["p"]}, post={"t": {"p": 2}}, initial={"p": 1}, name="grow")
PUMP = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["p", "q"]}, initial={"p": 1}, name="pump")


@pytest.mark.parametrize("net", [GROW, PUMP], ids=["weighted", "ordinary"])
def test_an_unbounded_net_without_a_budget_ends_inconclusive(net: Net) -> None:
    # There is no deadlock, and no search can end without seeing that the net is unbounded:
    # the reduced ones, which had no covering test, ran for ever.
    result = check_deadlock(net, structural=False)
    assert result.inconclusive and result.reason is not None and UNBOUNDED in result.reason
    for reduced in (find_deadlock_por(net), reduced_search(net)):
        assert reduced.inconclusive and reduced.reason is not None
        assert reduced.reason.startswith(UNBOUNDED)


class _Ran:
    """What the portfolio reads of a search beside the main one, to share the time."""

    def __init__(self, seconds: float, markings: float) -> None:
        self.seconds, self.states, self.done = seconds, int(markings), False
        self.markings = markings

    def found_estimate(self) -> float:
        return self.markings


def test_a_search_that_finds_markings_faster_gets_more_of_the_time() -> None:
    from petriflow.check._budget import Budget
    from petriflow.check._portfolio import (
        _DFS_SHARE,
        _SYMBOLIC_MOST,
        _SYMBOLIC_SHARE,
        _Clock,
        _Portfolio,
    )

    def portfolio(symbolic: _Ran, dfs: _Ran) -> _Portfolio:
        p = _Portfolio(philosophers(3), "safe", Budget.of(None, None, None), _Clock(None),
                       dfs, None, None, symbolic)  # type: ignore[arg-type]
        p.start_main()  # their time so far came before the main search
        p.dfs_seconds = dfs.seconds
        return p

    # the main search stores 10**5 markings a second (1 s of its own in 2 s of wall)
    fast = portfolio(_Ran(1.0, 1e12), _Ran(0.0, 0))
    fast.others_before_main = 0.0
    assert fast.symbolic_share(100_000, 2.0) == _SYMBOLIC_MOST
    assert fast.share(100_000, 2.0) == _DFS_SHARE
    slow = portfolio(_Ran(1.0, 1e3), _Ran(0.0, 0))
    slow.others_before_main = 0.0
    assert slow.symbolic_share(100_000, 2.0) == _SYMBOLIC_SHARE
    alike = portfolio(_Ran(1.0, 2e5), _Ran(0.0, 0))  # twice as fast: not enough
    alike.others_before_main = 0.0
    assert alike.symbolic_share(100_000, 2.0) == _SYMBOLIC_SHARE
    ahead = portfolio(_Ran(1.0, 2e6), _Ran(0.0, 0))
    ahead.others_before_main = 0.0
    assert ahead.symbolic_share(100_000, 2.0) == _SYMBOLIC_MOST
    # a slice run before the main search started is not taken off the main search's
    # time (it was, and made its rate look endless: the symbolic share stayed least)
    early = portfolio(_Ran(1.0, 2e6), _Ran(0.0, 0))
    assert early.symbolic_share(100_000, 0.5) > _SYMBOLIC_SHARE


def test_a_proof_z3_cannot_finish_does_not_starve_one_it_would(monkeypatch) -> None:
    # Person following: the siphon-trap query ran out its whole 10 s, then the state
    # equation answered in 0.05 s.  Now the proofs take rounds of growing z3 timeouts.
    import time

    import petriflow.check._portfolio as portfolio
    from petriflow.check._result import Stats, Verdict

    monkeypatch.setattr(portfolio, "_FIRST_ROUND", 0.01)
    asked: list[tuple[str, float]] = []

    def never(net: Net, timeout: float | None) -> None:
        asked.append(("never", timeout or 0.0))
        time.sleep(timeout or 0.0)  # as z3 keeps to its timeout, and finds nothing

    def quick(net: Net, timeout: float | None) -> portfolio.Result | None:
        asked.append(("quick", timeout or 0.0))
        return portfolio.Result("deadlock", Verdict.HOLDS, Stats(method="structural:quick"))

    proofs = portfolio._Structural([("never", never), ("quick", quick)])
    runs: list[Run] = []
    answer = proofs.escalate(philosophers(3), 10.0, runs)
    assert answer is not None and answer.holds
    assert asked == [("never", 0.01), ("quick", 0.01)]
    assert [(r.method, r.outcome) for r in runs] == [("structural:never", "stopped"),
                                                      ("structural:quick", "holds")]
    # Both running out, the timeouts double up to the limit; one left alone gets the
    # limit at once; a definite "no" (sooner than the timeout) is not asked again.
    asked.clear()
    both = portfolio._Structural([("never", never), ("again", never)])
    assert both.escalate(philosophers(3), 0.04, []) is None
    assert [t for _, t in asked] == [0.01, 0.01, 0.02, 0.02, 0.04, 0.04]

    def no(net: Net, timeout: float | None) -> None:
        asked.append(("no", timeout or 0.0))

    asked.clear()
    alone = portfolio._Structural([("no", no), ("never", never)])
    assert alone.escalate(philosophers(3), 0.04, []) is None
    assert asked == [("no", 0.01), ("never", 0.04)]
    assert [name for name, _ in alone.todo] == ["never"]


def _chain_beside_toggles(toggles: int, steps: int) -> Net:
    """``toggles`` places flipping back and forth beside a chain of ``steps`` that ends
    dead: the toggles multiply the full space, stubborn sets follow the chain alone."""
    pre = {f"go{i}": [f"a{i}"] for i in range(toggles)}
    pre |= {f"back{i}": [f"b{i}"] for i in range(toggles)}
    post = {f"go{i}": [f"b{i}"] for i in range(toggles)}
    post |= {f"back{i}": [f"a{i}"] for i in range(toggles)}
    pre |= {f"s{j}": [f"t{j}"] for j in range(steps)}
    post |= {f"s{j}": [f"t{j + 1}"] for j in range(steps)}
    # the chain's end stops the toggles: its place is read by each (a self-loop)
    pre |= {f"go{i}": [f"a{i}", "run"] for i in range(toggles)}
    post |= {f"go{i}": [f"b{i}", "run"] for i in range(toggles)}
    pre[f"s{steps - 1}"] = [f"t{steps - 1}", "run"]
    return Net.from_arcs(pre=pre, post=post,
                         initial={"t0": 1, "run": 1} | {f"a{i}": 1 for i in range(toggles)})


def test_the_depth_first_probe_goes_on_only_where_stubborn_sets_are_thin() -> None:
    from petriflow.check._dfs import DepthFirst
    from petriflow.check._portfolio import _DFS_PROBE_STATES, _THIN_SETS, _Clock, _dfs_probe

    # Philosophers: each set keeps most of the transitions enabled; the probe stops at its
    # markings (the full probe settles such a space sooner), whatever the clock.
    wide = DepthFirst(philosophers(40), "deadlock", terminal=lambda m: True, reduced=True)
    _dfs_probe(wide, _Clock(None))
    assert wide.followed_sum > _THIN_SETS * wide.enabled_sum
    assert wide.states == _DFS_PROBE_STATES + 1 or wide.states < _DFS_PROBE_STATES + 8
    # Twenty toggles beside a 600-step chain: the sets follow one transition of many.
    net = _chain_beside_toggles(20, 600)
    thin = DepthFirst(net, "deadlock", reduced=True)
    _dfs_probe(thin, _Clock(None))
    assert thin.followed_sum <= _THIN_SETS * thin.enabled_sum
    assert thin.states > 2 * _DFS_PROBE_STATES


def test_the_depth_first_search_catches_up_before_each_proof(monkeypatch) -> None:
    # Its probe cut short, a deep deadlock is found by the depth-first search's share of
    # the time before the structural proofs, not after them all and the symbolic search.
    import petriflow.check._portfolio as portfolio

    monkeypatch.setattr(portfolio, "_DFS_PROBE", 1e-6)
    # 1,500 steps: deeper than the reduced probe's 1,024 markings reach.
    net = _chain_beside_toggles(12, 1500)
    # (max_states keeps the shortening short: 2**12 * 1,500 markings.)
    result = check_deadlock(net, structural=True, reduce=False, timeout=30, max_states=50_000,
                            progress=False)
    assert result.violated and ("dfs+por", "violated") in [(r.method, r.outcome)
                                                           for r in result.runs]
    methods = [r.method for r in result.runs]
    assert "symbolic" not in methods and not any(m.startswith("structural:")
                                                 for m in methods)
    found_after = result.details["found_after"]
    assert isinstance(found_after, float) and found_after > 0


def test_a_violation_says_when_it_was_found() -> None:
    # Found depth-first at once, shortened breadth-first through 3**12 markings after.
    import time

    started = time.monotonic()
    result = check_deadlock(philosophers(12), progress=False)
    took = time.monotonic() - started
    found_after = result.details["found_after"]
    assert result.violated and result.shortest is True
    assert isinstance(found_after, float) and 0 < found_after < took
    assert result.runs[-1].outcome == "shortened" and found_after < took - result.runs[-1].seconds
    # Found by the full probe, shortest at once: when the check ended.
    small = check_deadlock(philosophers(4), dfs=False, progress=False)
    assert small.violated and small.details["found_after"] > 0  # type: ignore[operator]
    assert "found_after" not in check_deadlock(philosophers(4), terminal=lambda m: True,
                                               progress=False).details


def test_the_probe_on_the_original_net_is_among_the_runs_of_a_reduced_check(
        monkeypatch) -> None:
    # The probe did not decide, so the net was reduced; the probe's run used to be lost.
    import petriflow.check._portfolio as portfolio
    from petriflow.check._portfolio import _DFS_PROBE_STATES

    monkeypatch.setattr(portfolio, "_DFS_PROBE", 1e-6)
    result = check_deadlock(deep_deadlock(0), max_states=200_000, progress=False)
    assert "reduction" in result.details
    first, second = result.runs[:2]
    assert (first.method, first.outcome, second.method) == ("dfs+por", "stopped", "reduce")
    assert _DFS_PROBE_STATES <= first.states < 2 * _DFS_PROBE_STATES and first.seconds > 0


def test_a_dead_initial_marking_is_a_shortest_trace_at_once() -> None:
    # The probe's empty trace was "shortened" by a breadth-first search all the same.
    net = Net.from_arcs(pre={"t": ["p"]}, initial={"q": 1})
    result = check_deadlock(net, progress=False)
    assert result.violated and result.trace is not None and not result.trace.transitions
    assert result.shortest is True and result.details["shortest"] is True
    assert [(r.method, r.outcome) for r in result.runs] == [("dfs+por", "violated")]


def test_a_small_nets_proof_comes_before_the_depth_first_search_catches_up() -> None:
    # 100,001 markings in a line: a slow full probe (a marking a level) once gave the
    # depth-first search 0.27 s to catch up on, before a proof z3 finds in milliseconds
    from petriflow.check._portfolio import _DFS_PROBE_STATES

    n = 100_000
    net = Net.from_arcs(pre={"make": ["free"], "use": ["made"]},
                        post={"make": ["made"], "use": ["free"]},
                        initial={"free": n}, name="pool")
    result = check_deadlock(net, structural=True, progress=False)
    assert result.holds and result.stats.method.startswith("structural:")
    dfs = [r for r in result.runs if r.method == "dfs+por"]
    assert len(dfs) == 1 and dfs[0].states <= _DFS_PROBE_STATES + 1
