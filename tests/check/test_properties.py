"""Tests of the properties (petriflow/check/properties.py) on tiny nets with known answers."""

from __future__ import annotations

import pytest

from petriflow.check import (
    Verdict,
    at_most_one,
    check_bounded,
    check_deadlock,
    check_home_marking,
    check_invariant,
    check_live,
    check_reversible,
    check_safe,
    exactly_one,
    find_dead_transitions,
    never_both,
    reachability_graph,
)
from petriflow.errors import CheckError, NetError
from petriflow.nets import Marking, Net, NetBuilder, fire_sequence
from tests.check.test_explore import toggles


def replays(net: Net, trace: object) -> None:
    """The trace fires from the initial marking and ends where it says."""
    assert trace is not None
    assert fire_sequence(net, trace.transitions) == trace.final  # type: ignore[attr-defined]


def two_roads() -> Net:
    """A long road (4 steps) and a short one (2 steps) to two different dead ends."""
    return Net.from_arcs(
        pre={"l1": ["s"], "l2": ["a"], "l3": ["b"], "l4": ["c"], "s1": ["s"], "s2": ["x"]},
        post={"l1": ["a"], "l2": ["b"], "l3": ["c"], "l4": ["long_end"], "s1": ["x"],
              "s2": ["short_end"]},
        initial={"s": 1},
    )


def cycle() -> Net:
    return Net.from_arcs(pre={"go": ["a"], "back": ["b"]}, post={"go": ["b"], "back": ["a"]},
                         initial={"a": 1})


# -- deadlock ----------------------------------------------------------------------------


@pytest.mark.parametrize("por", [True, False])
def test_deadlock_trace_is_shortest(por: bool) -> None:
    net = two_roads()
    r = check_deadlock(net, por=por)
    assert r.verdict is Verdict.VIOLATED and r.property == "deadlock"
    assert r.trace is not None and r.trace.names == ("s1", "s2")
    replays(net, r.trace)
    assert r.stats.states >= 3 and r.stats.method == "explicit"


@pytest.mark.parametrize("por", [True, False])
def test_terminal_markings_are_not_deadlocks(por: bool) -> None:
    net = two_roads()
    r = check_deadlock(net, terminal=["short_end"], por=por)
    assert r.verdict is Verdict.VIOLATED and r.trace is not None
    assert r.trace.names == ("l1", "l2", "l3", "l4")
    assert check_deadlock(net, terminal=["short_end", "long_end"], por=por).holds
    assert check_deadlock(net, terminal="short_end", por=por).violated
    ends = net.place_id("short_end"), net.place_id("long_end")
    assert check_deadlock(net, terminal=lambda m: any(m[i] for i in ends), por=por).holds


@pytest.mark.parametrize("por", [True, False])
def test_deadlock_free_cycle_holds(por: bool) -> None:
    r = check_deadlock(cycle(), por=por)
    assert r.verdict is Verdict.HOLDS and r.trace is None


def test_initial_deadlock_has_an_empty_trace() -> None:
    r = check_deadlock(Net.from_arcs(pre={"t": ["p"]}), por=False)
    assert r.violated and r.trace is not None and len(r.trace) == 0


def test_deadlock_budget_is_inconclusive() -> None:
    r = check_deadlock(toggles(10), por=False, max_states=50)
    assert r.verdict is Verdict.INCONCLUSIVE
    assert r.reason is not None and "max_states=50" in r.reason and r.stats.states == 50


def test_por_deadlock_kept_when_the_full_search_runs_out() -> None:
    # Six independent three-step chains: 4**6 markings in full, a short path when reduced.
    pre = {f"t{i}_{j}": [f"c{i}_{j}"] for i in range(6) for j in range(3)}
    post = {f"t{i}_{j}": [f"c{i}_{j + 1}"] for i in range(6) for j in range(3)}
    net = Net.from_arcs(pre=pre, post=post, initial={f"c{i}_0": 1 for i in range(6)})
    r = check_deadlock(net, max_states=100)
    assert r.violated and r.details["shortest"] is False and r.trace is not None
    replays(net, r.trace)
    assert r.shortest is False
    # The breadth-first search alone runs out; beside it, the depth-first one goes deep.
    assert check_deadlock(net, max_states=100, por=False, dfs=False).inconclusive
    deep = check_deadlock(net, max_states=100, por=False)
    assert deep.violated and deep.shortest is False and deep.trace is not None
    replays(net, deep.trace)
    assert [(r.method, r.outcome) for r in deep.runs] == [
        ("dfs", "violated"), ("explicit", "stopped")]


def early_dead_end() -> Net:
    """A dead end one step from the start, beside a three-state cycle that goes on."""
    return Net.from_arcs(pre={"die": ["s"], "go": ["s"], "c1": ["q1"], "c2": ["q2"],
                              "c3": ["q3"]},
                         post={"die": ["d"], "go": ["q1"], "c1": ["q2"], "c2": ["q3"],
                               "c3": ["q1"]},
                         initial={"s": 1})


def test_a_stopped_search_counts_the_edges_it_explored() -> None:
    net = early_dead_end()
    graph = reachability_graph(net)
    assert graph.complete and len(graph.sources) == 5
    r = check_deadlock(net, por=False)
    assert r.violated and r.trace is not None and r.trace.names == ("die",)
    # Stopped on level 1: the firings out of levels 0 and 1, not those of the whole graph.
    explored = int((graph.depth[graph.sources] <= 1).sum())
    assert r.stats.stopped and r.stats.edges == explored == 3 < len(graph.sources)
    assert r.stats.states == int((graph.depth <= 1).sum())
    whole = check_deadlock(toggles(3), por=False)
    assert whole.holds and not whole.stats.stopped
    assert whole.stats.edges == len(reachability_graph(toggles(3)).sources)


def test_deadlock_of_an_unbounded_net_is_inconclusive() -> None:
    grow = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["p", "q"]}, initial={"p": 1})
    r = check_deadlock(grow, por=False)
    assert r.inconclusive and r.reason is not None and "unbounded" in r.reason


def test_deadlock_bad_terminal_is_refused() -> None:
    with pytest.raises(CheckError, match="terminal"):
        check_deadlock(cycle(), terminal=[3], por=False)  # type: ignore[list-item]
    with pytest.raises(NetError, match="no place 'nowhere'"):
        check_deadlock(cycle(), terminal=["nowhere"], por=False)


# -- safety and boundedness --------------------------------------------------------------


def test_unsafe_trace_is_shortest_and_replays() -> None:
    net = Net.from_arcs(pre={"a": ["p"], "b": ["q"], "c": ["p"]},
                        post={"a": ["q"], "b": ["r"], "c": ["r2"]},
                        initial={"p": 1, "q": 1})
    r = check_safe(net)
    assert r.verdict is Verdict.VIOLATED and r.trace is not None
    assert r.trace.names == ("a",) and r.details["place"] == "q"
    assert r.trace.final == net.marking({"q": 2})
    replays(net, r.trace)


def test_safe_holds_on_a_safe_net_and_unsafe_initial_marking_is_violated() -> None:
    assert check_safe(toggles(3)).holds
    r = check_safe(Net.from_arcs(pre={"t": ["p"]}, initial={"p": 2}))
    assert r.violated and r.trace is not None and len(r.trace) == 0


def test_safety_on_weighted_nets() -> None:
    net = Net.from_arcs(pre={"t": {"p": 2}}, post={"t": ["q"]}, initial={"p": 2})
    r = check_safe(net)
    assert r.violated and r.trace is not None and len(r.trace) == 0
    assert check_bounded(net, 2).holds


@pytest.mark.parametrize("k", [1, 2, 3])
def test_bounded_k_on_a_token_pile(k: int) -> None:
    # Three tokens move one by one from p to q: q holds up to 3.
    net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, initial={"p": 3})
    r = check_bounded(net, k)
    if k == 3:
        assert r.holds and r.details["k"] == 3
    else:
        assert r.violated and r.trace is not None and len(r.trace) == 0  # p holds 3 already
    assert check_bounded(net.with_initial({"q": 1, "p": 1}), 1).violated


def test_bounded_trace_is_shortest_on_a_growing_net() -> None:
    grow = Net.from_arcs(pre={"t": ["p"], "slow": ["p"]}, post={"t": {"p": 2}, "slow": ["p"]},
                         initial={"p": 1})
    for k in (1, 2, 5):
        r = check_bounded(grow, k)
        assert r.violated and r.trace is not None
        assert r.details.get("unbounded") is (True if k > 1 else None)
        assert r.trace.names == ("t",) * k
        replays(grow, r.trace)


def test_unbounded_witness_survives_a_tight_budget() -> None:
    grow = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["p", "q"]}, initial={"p": 1})
    r = check_bounded(grow, 3)
    assert r.violated and r.trace is not None and r.trace.names == ("t",) * 4
    replays(grow, r.trace)


def test_bounded_refuses_bad_k_and_is_inconclusive_on_budget() -> None:
    with pytest.raises(CheckError, match="k=-1"):
        check_bounded(cycle(), -1)
    r = check_bounded(toggles(8), 1, max_states=10)
    assert r.inconclusive and r.stats.states == 10
    assert check_bounded(Net.from_arcs(initial={"p": 0}), 0).holds
    assert check_bounded(cycle(), 0).violated


# -- dead transitions ------------------------------------------------------------------


def test_dead_transitions_are_named() -> None:
    net = Net.from_arcs(pre={"a": ["p"], "b": ["q"], "c": ["r"]}, post={"a": ["r"]},
                        initial={"p": 1})
    r = find_dead_transitions(net)
    assert r.verdict is Verdict.VIOLATED and r.details["dead"] == ["b"] and r.trace is None


def test_no_dead_transitions_stops_once_all_fired() -> None:
    r = find_dead_transitions(toggles(10))
    assert r.holds and r.details["dead"] == []
    assert r.stats.states < 2**10


def test_dead_transitions_inconclusive_names_the_unseen() -> None:
    net = Net.from_arcs(pre={"a": ["p"], "b": ["r"], "c": ["q"]}, post={"a": ["q"], "c": ["p"]},
                        initial={"p": 1})
    r = find_dead_transitions(net, max_states=1)
    assert r.inconclusive and r.details["not_seen"] == ["b", "c"]
    assert find_dead_transitions(net).details["dead"] == ["b"]


# -- home markings and reversibility ---------------------------------------------------


def test_reversible_cycle_and_irreversible_chain() -> None:
    assert check_reversible(cycle()).holds
    chain = Net.from_arcs(pre={"a": ["p"], "b": ["q"], "back": ["q"]},
                          post={"a": ["q"], "b": ["r"], "back": ["p"]}, initial={"p": 1})
    r = check_reversible(chain)
    assert r.violated and r.trace is not None and r.trace.names == ("a", "b")
    replays(chain, r.trace)


def test_home_marking() -> None:
    net = Net.from_arcs(pre={"a": ["p"], "b": ["p"], "c": ["q"]},
                        post={"a": ["q"], "b": ["r"], "c": ["r"]}, initial={"p": 1})
    home = net.marking({"r": 1})
    assert check_home_marking(net, home).holds
    r = check_home_marking(net, net.marking({"q": 1}))
    assert r.violated and r.trace is not None and r.trace.names == ("b",)
    unreachable = check_home_marking(net, net.marking({"p": 1, "q": 1}))
    assert unreachable.violated and unreachable.details["reachable"] is False
    assert check_home_marking(net, Marking((0, 0, 2))).details["reachable"] is False


def test_home_marking_on_a_count_net() -> None:
    net = Net.from_arcs(pre={"split": {"p": 2}, "join": ["q", "r"]},
                        post={"split": ["q", "r"], "join": {"p": 2}}, initial={"p": 4})
    assert check_reversible(net).holds
    assert check_home_marking(net, net.marking({"q": 2, "r": 2})).holds


def test_reversibility_needs_the_whole_space() -> None:
    r = check_reversible(toggles(6), max_states=10)
    assert r.inconclusive and r.reason is not None and "max_states" in r.reason


# -- invariants ------------------------------------------------------------------------


def test_place_invariants() -> None:
    net = toggles(2)
    assert check_invariant(net, exactly_one(["a0", "b0"])).holds
    assert check_invariant(net, at_most_one(["b0", "b1"])).violated
    r = check_invariant(net, never_both("b0", "b1"))
    assert r.violated and r.property == "never_both('b0', 'b1')"
    assert r.trace is not None and len(r.trace) == 2
    replays(net, r.trace)
    assert r.trace.final[net.place_id("b0")] == r.trace.final[net.place_id("b1")] == 1


def test_callable_invariant_and_name() -> None:
    net = toggles(3)
    r = check_invariant(net, lambda m: sum(m) == 3, name="three tokens")
    assert r.holds and r.property == "three tokens"
    r = check_invariant(net, lambda m: m[0] == 1)
    assert r.violated and r.property == "invariant" and r.trace is not None
    assert r.trace.names == ("on0",)


def test_invariant_on_counts() -> None:
    net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, initial={"p": 2})
    assert check_invariant(net, exactly_one(["p", "q"])).violated
    r = check_invariant(net, never_both("p", "q"))
    assert r.violated and r.trace is not None and r.trace.names == ("t",)


def test_invariant_errors() -> None:
    with pytest.raises(NetError, match="no place 'zz'"):
        check_invariant(cycle(), exactly_one(["zz"]))
    with pytest.raises(CheckError, match="predicate"):
        check_invariant(cycle(), "a == 1")  # type: ignore[arg-type]
    with pytest.raises(CheckError, match="at least 1"):
        exactly_one([])
    assert exactly_one(["a"]).holds_in(cycle(), cycle().initial)


def _fsm_to_final() -> Net:
    b = NetBuilder("fsm")
    b.place("m/state[a]", tokens=1, role="state", element="m")
    b.place("m/state[end]", role="final", element="m")
    b.transition("m/delta[go]", role="delta", element="m")
    b.arc("m/state[a]", "m/delta[go]")
    b.arc("m/delta[go]", "m/state[end]")
    return b.build()


def test_a_dead_marking_in_a_final_state_is_terminal_by_default() -> None:
    net = _fsm_to_final()
    for por in (True, False):
        assert check_deadlock(net, por=por).verdict is Verdict.HOLDS


def test_an_empty_terminal_set_allows_no_dead_marking() -> None:
    r = check_deadlock(_fsm_to_final(), terminal=())
    assert r.verdict is Verdict.VIOLATED and r.trace is not None
    assert r.trace.names == ("m/delta[go]",)


# -- liveness (L4): every transition can always fire again -----------------------------


def test_a_cycle_is_live_and_a_net_that_deadlocks_after_firing_everything_is_not() -> None:
    loop = Net.from_arcs(pre={"go": ["a"], "back": ["b"]}, post={"go": ["b"], "back": ["a"]},
                         initial={"a": 1})
    assert check_live(loop).holds
    line = Net.from_arcs(pre={"a": ["p"], "b": ["q"]}, post={"a": ["q"]}, initial={"p": 1})
    assert find_dead_transitions(line).holds  # each fires once: no dead transition
    result = check_live(line)
    assert result.violated and result.trace.names == ("a", "b")
    assert result.details["not_live"] == ["a", "b"]


def test_every_terminal_component_must_fire_every_transition() -> None:
    # from p the run chooses one of two cycles for ever: each misses the other's steps
    net = Net.from_arcs(pre={"l": ["p"], "l2": ["x"], "l3": ["y"], "r": ["p"], "r2": ["u"],
                             "r3": ["v"]},
                        post={"l": ["x"], "l2": ["y"], "l3": ["x"], "r": ["u"], "r2": ["v"],
                              "r3": ["u"]}, initial={"p": 1})
    result = check_live(net)
    assert result.violated and result.details["terminal_components"] == 2
    assert result.trace.names == ("l",) and result.details["not_live"] == ["l", "r", "r2", "r3"]
    # joined into one cycle, every transition can always fire again
    assert check_live(Net.from_arcs(pre={"go": ["a"], "on": ["b"], "back": ["c"]},
                                    post={"go": ["b"], "on": ["c"], "back": ["a"]},
                                    initial={"a": 1})).holds


def test_a_large_net_with_a_dead_transition_is_not_live_from_the_start() -> None:
    # 60 switches side by side (2**60 markings: no graph of them is built) and a
    # transition that needs a place nothing marks
    n = 60
    pre = {f"on{i}": [f"down{i}"] for i in range(n)} | {f"off{i}": [f"up{i}"]
                                                         for i in range(n)}
    post = {f"on{i}": [f"up{i}"] for i in range(n)} | {f"off{i}": [f"down{i}"]
                                                       for i in range(n)}
    net = Net.from_arcs(pre={**pre, "never": ["nothing"]}, post=post,
                        initial={f"down{i}": 1 for i in range(n)})
    assert len(net.places) + len(net.transitions) > 200
    result = check_live(net, timeout=60)
    assert result.violated and result.details["dead"] is True
    assert result.details["not_live"] == ["never"] and result.trace.names == ()


def test_liveness_is_inconclusive_when_a_budget_runs_out() -> None:
    counter = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["p", "q"]}, initial={"p": 1})
    result = check_live(counter, max_states=50)
    assert result.verdict is Verdict.INCONCLUSIVE and result.reason
    assert check_live(toggles(6), max_states=10).verdict is Verdict.INCONCLUSIVE
    assert check_live(toggles(6)).holds
    # the states fit, their edges do not: still an honest "cannot compute"
    peak = check_live(toggles(10)).stats.peak_bytes
    result = check_live(toggles(10), max_memory=peak + 1)
    assert result.verdict is Verdict.INCONCLUSIVE and "edges" in str(result.reason)
