"""Tests of petriflow.check.equivalence on textbook cases with known answers."""

from __future__ import annotations

import pytest

from petriflow.check import (
    LTS,
    TAU,
    Diamond,
    Negation,
    Verdict,
    branching_bisimilar,
    lts_from_net,
    trace_equivalent,
    weakly_bisimilar,
)
from petriflow.nets import Net

ALL = (branching_bisimilar, weakly_bisimilar, trace_equivalent)


def lts(*transitions: tuple[int, str, int]) -> LTS:
    return LTS.from_transitions(transitions)


# a.(b + c) and a.b + a.c
A_BC = lts((0, "a", 1), (1, "b", 2), (1, "c", 3))
AB_AC = lts((0, "a", 1), (1, "b", 2), (0, "a", 3), (3, "c", 4))
# a.(tau.b + c) + a.b and a.(tau.b + c): weakly but not branching bisimilar
TAU_LAW_LEFT = lts((0, "a", 1), (1, TAU, 2), (1, "c", 3), (2, "b", 4), (0, "a", 5), (5, "b", 6))
TAU_LAW_RIGHT = lts((0, "a", 1), (1, TAU, 2), (1, "c", 3), (2, "b", 4))


def test_choice_after_a_is_trace_equivalent_but_not_bisimilar() -> None:
    assert trace_equivalent(A_BC, AB_AC).holds
    for check in (branching_bisimilar, weakly_bisimilar):
        result = check(A_BC, AB_AC)
        assert result.verdict is Verdict.VIOLATED
        assert result.details["rounds"] == 2
        # The right side moves a into a one-option state; the left then shows the other option.
        assert result.details["play"] == (("right", "a"), ("left", "c"))
        assert result.details["trace"] == ("a", "c")
        assert result.details["side"] == "left"
        assert result.details["label"] == "c"
        assert result.details["explanation"].startswith(
            "after a, the left side can do c and the right side cannot"
        )


def test_weak_witness_formula_holds_left_and_fails_right() -> None:
    result = weakly_bisimilar(A_BC, AB_AC)
    formula = result.details["formula"]
    # Right side: <a> into b-only; the left's a-successor can do c.
    assert formula == Negation(Diamond("a", (Negation(Diamond("c")),)))
    assert str(formula) == "!<a>!<c>true"


def test_tau_law_is_weak_but_not_branching() -> None:
    assert weakly_bisimilar(TAU_LAW_LEFT, TAU_LAW_RIGHT).holds
    assert trace_equivalent(TAU_LAW_LEFT, TAU_LAW_RIGHT).holds
    result = branching_bisimilar(TAU_LAW_LEFT, TAU_LAW_RIGHT)
    assert result.violated
    # The left moves a into the b-only state; the right's only a-successor can do b only
    # after an internal step that gives up c.
    assert result.details["play"] == (("left", "a"), ("left", "b"))
    assert result.details["trace"] == ("a", "b")
    assert result.details["side"] == "left"


def test_an_internal_step_that_drops_an_option_is_seen() -> None:
    tau_a_b = lts((0, TAU, 1), (1, "a", 2), (0, "b", 3))
    a_b = lts((0, "a", 1), (0, "b", 2))
    assert trace_equivalent(tau_a_b, a_b).holds
    branching = branching_bisimilar(tau_a_b, a_b)
    assert branching.details["play"] == (("left", TAU),)
    assert branching.details["trace"] == ()
    assert branching.details["label"] == TAU
    assert "internal step" in branching.details["explanation"]
    weak = weakly_bisimilar(tau_a_b, a_b)
    assert weak.violated
    assert weak.details["rounds"] == 2


def test_tau_loops_and_inert_taus_are_invisible() -> None:
    a = lts((0, "a", 1))
    looping = lts((0, TAU, 0), (0, TAU, 2), (2, TAU, 0), (0, "a", 1), (1, TAU, 1))
    for check in ALL:
        assert check(a, looping).holds, check.__name__


def test_tau_prefix_is_branching_bisimilar() -> None:
    assert branching_bisimilar(lts((0, TAU, 1), (1, "a", 2)), lts((0, "a", 1))).holds


def test_trace_equivalence_gives_a_shortest_trace_and_its_side() -> None:
    left = lts((0, "a", 1), (1, "b", 2), (2, "c", 3))
    right = lts((0, "a", 1), (1, "b", 2), (2, "c", 3), (0, "a", 4), (4, "b", 5), (5, "d", 6))
    result = trace_equivalent(left, right)
    assert result.violated
    assert result.details["trace"] == ("a", "b", "d")
    assert result.details["side"] == "right"
    assert result.details["explanation"] == "the right side can do a·b·d, the left side cannot"


def test_differently_numbered_label_tables_are_matched_by_name() -> None:
    left = lts((0, "x", 1), (0, "y", 2))
    right = lts((0, "y", 1), (0, "x", 2))
    for check in ALL:
        assert check(left, right).holds
    only_y = lts((0, "y", 1))
    for check in ALL:
        result = check(left, only_y)
        assert result.details["trace"] == ("x",)
        assert result.details["side"] == "left"


def test_results_name_the_property_and_count_both_sides() -> None:
    names = [check(A_BC, A_BC).property for check in ALL]
    assert names == ["branching-bisimulation", "weak-bisimulation", "trace-equivalence"]
    result = branching_bisimilar(A_BC, AB_AC)
    assert (result.stats.states, result.stats.edges) == (9, 7)
    assert result.trace is None


def test_incomplete_lts_gives_inconclusive() -> None:
    counter = Net.from_arcs(post={"tick": ["p"]})
    partial = lts_from_net(counter, {"tick": "t"}, max_states=3)
    for check in ALL:
        result = check(lts((0, "t", 0)), partial)
        assert result.verdict is Verdict.INCONCLUSIVE
        assert result.reason is not None and result.reason.startswith("the right LTS is incomplete")


@pytest.mark.parametrize("check", ALL)
def test_a_long_chain_against_a_cycle(check: object) -> None:
    chain = LTS.from_transitions([(i, "a", i + 1) for i in range(40)])
    cycle = lts((0, "a", 0))
    result = check(chain, cycle)  # type: ignore[operator]
    assert result.violated
    # The chain stops after 40 steps; the cycle does not.
    assert result.details["trace"] == ("a",) * 41
    assert result.details["side"] == "right"
    # A formula as deep as 41 rounds is left out (printing it would recurse too deeply).
    assert "formula" not in result.details
    repr(result)


def test_weak_formula_up_to_32_rounds() -> None:
    chain = LTS.from_transitions([(i, "a", i + 1) for i in range(31)])
    result = weakly_bisimilar(chain, lts((0, "a", 0)))
    assert result.details["rounds"] == 32
    formula = result.details["formula"]
    # After 31 steps the chain is stuck, the cycle never is.
    assert str(formula) == "<a>" * 31 + "!<a>true"
    assert repr(result)


def test_net_against_its_specification() -> None:
    net = Net.from_arcs(
        pre={"req": ["idle"], "work": ["busy"], "ack": ["done"]},
        post={"req": ["busy"], "work": ["done"], "ack": ["idle"]},
        initial={"idle": 1},
    )
    observed = lts_from_net(net, {"req": "req", "ack": "ack"})
    spec = lts((0, "req", 1), (1, "ack", 0))
    for check in ALL:
        assert check(observed, spec).holds
    wrong = lts((0, "req", 1), (1, "ack", 1))
    result = trace_equivalent(observed, wrong)
    # Labels are tried in name order, so of the two shortest traces this one comes first.
    assert result.details["trace"] == ("req", "ack", "ack")
    assert result.details["side"] == "right"
