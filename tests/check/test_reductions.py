"""Structural reductions: each rule on a net made for it, and soundness on random nets.

The properties compare every verdict (deadlock freedom, 1-safety) of the reduced net with
that of the original, on the full reachability graphs built here by brute force, and on
the checkers with and without ``reduce``; every trace found on a reduced net must fire on
the original net once lifted, and end where the property says.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from petriflow.check import (
    Trace,
    at_most_one,
    check_deadlock,
    check_invariant,
    check_safe,
    exactly_one,
    find_dead_transitions,
    never_both,
)
from petriflow.check.reductions import DEADLOCK, SAFE, reduce_net
from petriflow.compile import compile_graph
from petriflow.errors import CheckError
from petriflow.nets import Net, enabled, fire_sequence
from tests.oracle import breadth_first, dead
from tests.properties.strategies import nets, safe_nets
from tests.properties.test_compile import graphs

pytestmark = pytest.mark.filterwarnings("ignore::petriflow.errors.GraphWarning")
CAP = 600


# -- the rules, one by one -------------------------------------------------------------


def test_a_sequence_is_fused_and_its_trace_lifted() -> None:
    net = Net.from_arcs(pre={"a": ["p"], "b": ["q"]}, post={"a": ["q"], "b": ["r"]},
                        initial={"p": 1})
    r = reduce_net(net, DEADLOCK)
    assert [t.name for t in r.net.transitions] == ["a;b"]
    assert r.rules == {"post-agglomeration": 1}
    lifted = r.lift(Trace(r.net, (0,), r.net.marking({"r": 1})))
    assert lifted.names == ("a", "b") and lifted.final == net.marking({"r": 1})


def test_duplicate_transitions_are_removed() -> None:
    net = Net.from_arcs(pre={"a": ["p"], "b": ["p"]}, post={"a": ["q"], "b": ["q"]},
                        read={"a": ["s"], "b": ["s"]}, initial={"p": 1, "s": 1})
    r = reduce_net(net, SAFE, rules=[])
    assert r.net == net  # no rule: nothing changes
    from petriflow.check.reductions import duplicate_transitions

    r = reduce_net(net, SAFE, rules=[duplicate_transitions])
    assert [t.name for t in r.net.transitions] == ["a"]


def test_dead_parts_go_and_their_places_stay_empty() -> None:
    net = Net.from_arcs(pre={"a": ["p"], "b": ["never"]}, post={"a": ["q"], "b": ["r"]},
                        initial={"p": 1})
    r = reduce_net(net, SAFE)
    assert "b" not in r.net.transition_index and "never" not in r.net.place_index
    assert r.rules["dead transitions"] == 1 and r.rules["never-marked places"] == 2


def test_a_constant_place_with_two_tokens_is_kept_for_safety() -> None:
    net = Net.from_arcs(pre={"a": ["p"]}, post={"a": ["q"]}, read={"a": ["c"]},
                        initial={"p": 1, "c": 2})
    assert "c" in reduce_net(net, SAFE).net.place_index
    assert "c" not in reduce_net(net, DEADLOCK).net.place_index
    assert check_safe(net, reduce=True).violated


def test_an_unsafe_place_is_not_agglomerated_away() -> None:
    # t puts two tokens on p in a row before u takes them: p must stay for 1-safety
    net = Net.from_arcs(pre={"t": ["s"], "u": ["p"]}, post={"t": ["p", "s"], "u": ["done"]},
                        initial={"s": 1})
    assert "p" in reduce_net(net, SAFE).net.place_index
    r = check_safe(net, reduce=True)
    assert r.violated and r.details["place"] == "p"
    assert fire_sequence(net, r.trace.transitions) == r.trace.final


def test_pre_agglomeration_completes_a_lifted_deadlock() -> None:
    # h is put off until f needs it; f also needs g's token, which never comes
    net = Net.from_arcs(pre={"h": ["a"], "f": ["p", "b"]}, post={"h": ["p"], "f": ["c"]},
                        initial={"a": 1}, places=["b"])
    r = check_deadlock(net, reduce=True)
    assert r.violated and r.trace.names == ("h",)
    assert not enabled(net, r.trace.final)


def test_pre_agglomeration_keeps_safety() -> None:
    # h is put off until f fires; then a2, which g fills without end, still shows its
    # second token (h's input), and the trace lifted for it is not completed by h
    net = Net.from_arcs(pre={"g": ["s"], "h": ["a1", "a2"], "f": ["p", "b"]},
                        post={"g": ["s", "a2"], "h": ["p"], "f": ["c"]},
                        initial={"s": 1, "a1": 1, "b": 1})
    red = reduce_net(net, SAFE)
    assert red.rules.get("pre-agglomeration") == 1 and "p" not in red.net.place_index
    r = check_safe(net, reduce=True)
    assert r.violated and r.details["place"] == "a2"
    assert r.trace is not None and "h" not in r.trace.names
    assert fire_sequence(net, r.trace.transitions) == r.trace.final
    calm = Net.from_arcs(pre={"h": ["a"], "f": ["p", "b"]}, post={"h": ["p"], "f": ["c"]},
                         initial={"a": 1, "b": 1})
    assert reduce_net(calm, SAFE).rules.get("pre-agglomeration") == 1
    assert check_safe(calm, reduce=True).holds


def test_terminal_places_are_kept() -> None:
    net = Net.from_arcs(pre={"go": ["s"], "end": ["m"]}, post={"go": ["m"], "end": ["fin"]},
                        initial={"s": 1})
    assert check_deadlock(net, terminal=["fin"], reduce=True).holds
    assert check_deadlock(net, terminal=["m"], reduce=True).violated
    r = check_deadlock(net, terminal=lambda m: m[net.place_id("fin")] > 0, reduce=True)
    assert r.holds


def test_the_result_says_what_was_removed() -> None:
    net = Net.from_arcs(pre={"go": ["idle"], "work": ["busy"], "back": ["done"]},
                        post={"go": ["busy"], "work": ["done"], "back": ["idle"]},
                        initial={"idle": 1})
    r = check_deadlock(net, reduce=True)
    assert r.holds and r.details["reduction"]["places"] == [3, 0]  # type: ignore[index]
    assert r.runs[0].method == "reduce"
    plain = check_deadlock(net, reduce=False)
    assert plain.holds and "reduction" not in plain.details


def test_a_constant_place_needs_the_larger_of_its_consumed_and_read_weights() -> None:
    # t gives back the two tokens it takes, and reads one: with one token it never fires
    net = Net.from_arcs(pre={"t": {"p": 2}}, post={"t": {"p": 2}}, read={"t": {"p": 1}},
                        initial={"p": 1})
    assert check_deadlock(net, reduce=True).violated
    assert reduce_net(net, DEADLOCK).net.transitions == ()


def test_an_unknown_goal_is_refused() -> None:
    with pytest.raises(CheckError, match="not a property class"):
        reduce_net(Net.from_arcs(pre={"t": ["p"]}), "liveness")


# -- soundness on random nets ----------------------------------------------------------


def _lifted_ends_dead(net: Net, r: object) -> None:
    from petriflow.check import Result

    assert isinstance(r, Result)
    if r.violated and r.trace is not None:
        assert r.trace.net is net
        assert fire_sequence(net, r.trace.transitions) == r.trace.final
        assert not enabled(net, r.trace.final)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(nets(max_places=6, max_transitions=6), safe_nets()))
def test_reduction_keeps_deadlocks_and_safety_of_random_nets(net: Net) -> None:
    space = breadth_first(net, CAP)
    assume(space is not None)
    assert space is not None
    for goal in (DEADLOCK, SAFE):
        red = reduce_net(net, goal)
        small = breadth_first(red.net, CAP)
        assert small is not None  # the reduced net never has more markings
        assert len(small) <= len(space)
        for m, steps in small.items():
            # every reduced marking and trace stands for an original one
            lifted = red.lift(Trace(red.net, steps, m))
            assert fire_sequence(net, lifted.transitions) == lifted.final
        if goal == DEADLOCK:
            assert bool(dead(net, space)) == bool(dead(red.net, small))
            for m in dead(red.net, small):
                lifted = red.lift(Trace(red.net, small[m], m))
                assert not enabled(net, lifted.final)
        else:
            assert all(m.is_safe() for m in space) == all(m.is_safe() for m in small)
            # stronger: every kept place reaches the same most tokens in both nets
            for i, p in enumerate(red.kept):
                assert max(m[p] for m in space) == max(m[i] for m in small), p


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(nets(max_places=6, max_transitions=6), safe_nets()))
def test_checkers_answer_alike_with_and_without_reduction(net: Net) -> None:
    for check in (check_deadlock, check_safe):
        plain = check(net, max_states=5_000, reduce=False)
        reduced = check(net, max_states=5_000, reduce=True)
        if not plain.inconclusive and not reduced.inconclusive:
            assert plain.verdict == reduced.verdict, check.__name__
        if reduced.violated and reduced.trace is not None:
            assert reduced.trace.net is net
            assert fire_sequence(net, reduced.trace.transitions) == reduced.trace.final
            if reduced.shortest:
                assert plain.trace is None or len(reduced.trace) <= len(plain.trace)
        if check is check_deadlock:
            _lifted_ends_dead(net, reduced)
        elif reduced.violated and reduced.trace is not None:
            assert not reduced.trace.final.is_safe()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(graphs(colours=True))
def test_compiled_graphs_answer_alike_with_and_without_reduction(drawn: object) -> None:
    g, _ = drawn  # type: ignore[misc]
    net = compile_graph(g, colours=True)
    for check in (check_deadlock, check_safe):
        plain = check(net, max_states=20_000, reduce=False)
        reduced = check(net, max_states=20_000, reduce=True)
        if not plain.inconclusive and not reduced.inconclusive:
            assert plain.verdict == reduced.verdict, (check.__name__, g.level)
        if check is check_deadlock:
            _lifted_ends_dead(net, reduced)
        elif reduced.violated and reduced.trace is not None:
            assert fire_sequence(net, reduced.trace.transitions) == reduced.trace.final
            assert not reduced.trace.final.is_safe()


# -- place invariants on the net reduced for coverability -----------------------------


def test_an_invariant_is_checked_on_the_net_reduced_for_coverability() -> None:
    # two workers share a lock; each passes its token through a long private sequence
    steps = 6
    pre: dict[str, list[str]] = {}
    post: dict[str, list[str]] = {}
    for w in ("x", "y"):
        pre[f"{w}_take"] = [f"{w}_idle", "lock"]
        post[f"{w}_take"] = [f"{w}_0"]
        for i in range(steps):
            pre[f"{w}_step{i}"] = [f"{w}_{i}"]
            post[f"{w}_step{i}"] = [f"{w}_{i + 1}"]
        pre[f"{w}_give"] = [f"{w}_{steps}"]
        post[f"{w}_give"] = [f"{w}_idle", "lock"]
    net = Net.from_arcs(pre=pre, post=post, initial={"x_idle": 1, "y_idle": 1, "lock": 1})
    exclusive = never_both("x_3", "y_3")
    r = check_invariant(net, exclusive, reduce=True)
    assert r.holds and r.details["reduction"]["places"][1] < len(net.places)  # type: ignore[index]
    assert check_invariant(net, exclusive, reduce=False).holds
    # without the lock both reach their third step together: found on the reduced net,
    # lifted, and shortened on the original
    free = Net.from_arcs(pre={k: [p for p in v if p != "lock"] for k, v in pre.items()},
                         post={k: [p for p in v if p != "lock"] for k, v in post.items()},
                         initial={"x_idle": 1, "y_idle": 1})
    r = check_invariant(free, exclusive, reduce=True)
    plain = check_invariant(free, exclusive, reduce=False)
    assert r.violated and plain.violated and "reduction" in r.details
    assert r.trace is not None and plain.trace is not None
    assert fire_sequence(free, r.trace.transitions) == r.trace.final
    assert not exclusive.holds_in(free, r.trace.final)
    assert r.shortest and len(r.trace) == len(plain.trace)
    # exactly_one is violated where a token is on its way: never searched reduced
    one = check_invariant(net, exactly_one(["x_idle", "x_3"]), reduce=True)
    assert one.violated and "reduction" not in one.details


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(nets(max_places=6, max_transitions=6), safe_nets()), st.data())
def test_upward_invariants_answer_alike_with_and_without_reduction(net: Net,
                                                                   data: st.DataObject) -> None:
    names = [p.name for p in net.places]
    assume(len(names) >= 2)
    chosen = data.draw(st.lists(st.sampled_from(names), min_size=2, max_size=3, unique=True))
    for invariant in (at_most_one(chosen), never_both(chosen[0], chosen[1])):
        plain = check_invariant(net, invariant, max_states=CAP, reduce=False)
        reduced = check_invariant(net, invariant, max_states=CAP, reduce=True)
        if plain.inconclusive or reduced.inconclusive:
            continue
        assert plain.verdict == reduced.verdict, invariant
        if reduced.violated:
            assert reduced.trace is not None and reduced.trace.net is net
            assert fire_sequence(net, reduced.trace.transitions) == reduced.trace.final
            assert not invariant.holds_in(net, reduced.trace.final)


# -- dead transitions on the net reduced for firing -------------------------------------


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(nets(max_places=6, max_transitions=6), safe_nets()))
def test_dead_transitions_are_the_same_with_and_without_reduction(net: Net) -> None:
    plain = find_dead_transitions(net, max_states=CAP, reduce=False)
    reduced = find_dead_transitions(net, max_states=CAP, reduce=True)
    if not plain.inconclusive and not reduced.inconclusive:
        assert plain.verdict == reduced.verdict
        assert sorted(plain.details["dead"]) == sorted(reduced.details["dead"])  # type: ignore[call-overload]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(graphs(colours=True))
def test_compiled_graphs_have_the_same_dead_transitions_reduced(drawn: object) -> None:
    g, _ = drawn  # type: ignore[misc]
    net = compile_graph(g, colours=True)
    plain = find_dead_transitions(net, max_states=20_000, reduce=False)
    reduced = find_dead_transitions(net, max_states=20_000, reduce=True)
    if not plain.inconclusive and not reduced.inconclusive:
        assert sorted(plain.details["dead"]) == sorted(reduced.details["dead"]), g.level  # type: ignore[call-overload]


def test_a_fused_producer_fires_where_its_consumer_does_and_a_delayed_one_is_not_fused() -> None:
    # h can fire, f never (b stays empty): pre-agglomeration would fuse h;f and call h
    # dead; post-agglomeration of q fuses g;k, both alive
    net = Net.from_arcs(pre={"h": ["a"], "f": ["p", "b"], "g": ["c"], "k": ["q"]},
                        post={"h": ["p"], "f": ["d"], "g": ["q"], "k": ["e"]},
                        initial={"a": 1, "c": 1}, places=["b"])
    r = find_dead_transitions(net, reduce=True)
    assert r.violated and r.details["dead"] == ["f"]
    assert r.details["reduction"]["transitions"][1] < 4  # type: ignore[index]
