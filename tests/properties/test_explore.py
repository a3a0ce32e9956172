"""Hypothesis: the explorer agrees with the tests' breadth-first oracle on random nets, and
every trace a property returns replays to the marking it reports."""

from __future__ import annotations

from unittest.mock import patch

from hypothesis import assume, given, settings
from hypothesis import strategies as st

from petriflow.check import (
    _explore,
    check_bounded,
    check_deadlock,
    check_invariant,
    check_safe,
    explore,
    find_dead_transitions,
    reachability_graph,
)
from petriflow.check._bounds import structural_bounds
from petriflow.check._budget import Budget
from petriflow.check._explore import Search
from petriflow.nets import Net, enabled, fire_sequence
from tests.oracle import breadth_first
from tests.properties.strategies import nets, safe_nets

LIMIT = 400


def _agree(net: Net) -> None:
    truth = breadth_first(net, LIMIT)
    space = explore(net, max_states=4 * LIMIT, progress=False)
    if truth is None:
        assert not space.complete or space.states > LIMIT
        return
    assert space.complete, space.reason
    assert space.states == len(truth)
    assert space.edges == sum(len(enabled(net, m)) for m in truth)
    assert space.deadlocks == sum(not enabled(net, m) for m in truth)
    assert space.max_tokens == max(max(m, default=0) for m in truth)
    assert space.safe is all(m.is_safe() for m in truth)
    assert space.levels == max(map(len, truth.values())) + 1
    graph = reachability_graph(net, progress=False)
    assert {graph.marking(i) for i in range(len(graph))} == set(truth)
    assert all(len(truth[graph.marking(i)]) == graph.depth[i] for i in range(len(graph)))


@settings(max_examples=150, deadline=None)
@given(nets())
def test_explorer_agrees_with_naive_search_on_pt_nets(net: Net) -> None:
    _agree(net)


@settings(max_examples=100, deadline=None)
@given(safe_nets())
def test_explorer_agrees_with_naive_search_on_safe_nets(net: Net) -> None:
    _agree(net)


@settings(max_examples=100, deadline=None)
@given(nets(max_weight=1, max_tokens=1))
def test_unsafe_ordinary_nets_fall_back_and_agree(net: Net) -> None:
    _agree(net)


@settings(max_examples=120, deadline=None)
@given(nets(max_tokens=6))
def test_packed_counts_agree_with_plain_counts(net: Net) -> None:
    bounds = structural_bounds(net)
    assume(bounds is not None)
    budget = Budget.of(max_states=4 * LIMIT)
    packed = Search(net, budget, bits=False, bounds=bounds, cover=True).run()
    plain = Search(net, budget, bits=False, cover=True).run()
    assert packed.rep.kind == "packed" and plain.rep.kind == "counts"
    assert plain.hit is None  # bounded: no marking covers an ancestor
    for a, b in ((packed.states, plain.states), (packed.edges, plain.edges),
                 (packed.deadlocks, plain.deadlocks), (packed.max_tokens, plain.max_tokens),
                 (len(packed.levels), len(plain.levels)), (packed.complete, plain.complete)):
        assert a == b
    last = len(packed.levels) - 1
    for index in (0, len(packed.levels[last]) - 1):
        steps = packed.trace(last, index)
        assert len(steps) == last
        assert fire_sequence(net, steps) == packed.marking(last, index)


@settings(max_examples=120, deadline=None)
@given(nets(max_tokens=4))
def test_guessed_fields_agree_with_plain_counts(net: Net) -> None:
    # One-bit first guesses: most nets overflow and widen several times.
    budget = Budget.of(max_states=4 * LIMIT)
    with patch.object(_explore, "_GUESS_BITS", 1):
        packed = _explore.search(net, budget, cover=True, counts=True)
    plain = Search(net, budget, bits=False, cover=True).run()
    if plain.complete or packed.complete:
        assert plain.complete and packed.complete
        assert (packed.states, packed.edges, packed.deadlocks, packed.max_tokens) == (
            plain.states, plain.edges, plain.deadlocks, plain.max_tokens)
    if packed.hit is not None and packed.hit.kind == "cover" and packed.hit.ancestor:
        # A covering pair is a real one: the bigger marking is reached from the smaller.
        level, index = packed.hit.level, packed.hit.index
        big, small = packed.marking(level, index), packed.marking(*packed.hit.ancestor)
        assert all(b >= a for a, b in zip(small, big, strict=True)) and big != small
        steps = packed.trace(level, index)
        assert fire_sequence(net, steps) == big
        assert fire_sequence(net, steps[: packed.hit.ancestor[0]]) == small


@settings(max_examples=80, deadline=None)
@given(st.one_of(nets(), safe_nets()), st.integers(0, 3))
def test_property_traces_replay_and_are_shortest(net: Net, k: int) -> None:
    truth = breadth_first(net, LIMIT)
    budget = {"max_states": 4 * LIMIT}
    results = [
        check_deadlock(net, por=False, **budget),
        check_safe(net, **budget),
        check_bounded(net, k, **budget),
        check_invariant(net, lambda m: sum(m) <= 3, **budget),
    ]
    for r in results:
        if r.trace is not None:
            assert fire_sequence(net, r.trace.transitions) == r.trace.final
    if truth is None:
        return
    dead = [m for m in truth if not enabled(net, m)]
    deadlock, safe, bounded, small = results
    assert deadlock.violated is bool(dead) and deadlock.holds is not bool(dead)
    if dead and deadlock.trace is not None:
        assert len(deadlock.trace) == min(len(truth[m]) for m in dead)
    unsafe = [m for m in truth if not m.is_safe()]
    assert safe.violated is bool(unsafe)
    if safe.trace is not None:
        assert len(safe.trace) == min(len(truth[m]) for m in unsafe)
    over = [m for m in truth if max(m, default=0) > k]
    assert bounded.violated is bool(over)
    if bounded.trace is not None:
        assert len(bounded.trace) == min(len(truth[m]) for m in over)
    big = [m for m in truth if sum(m) > 3]
    assert small.violated is bool(big)
    if small.trace is not None:
        assert len(small.trace) == min(len(truth[m]) for m in big)
    fired = {t.name for m in truth for t in enabled(net, m)}
    r = find_dead_transitions(net, **budget)
    assert r.holds is (len(fired) == len(net.transitions))
    if r.violated:
        assert set(r.details["dead"]) == {t.name for t in net.transitions} - fired
