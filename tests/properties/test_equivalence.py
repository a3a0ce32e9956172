"""Property tests of the equivalences against naive definitions on small random LTSs.

The oracles here follow the textbook definitions literally (greatest fixpoints over all
pairs of states, traces by simulating sets of states), independent of the partition
refinement and subset construction they check.
"""

from __future__ import annotations

from collections.abc import Callable

from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.check import (
    LTS,
    TAU,
    Diamond,
    Formula,
    Negation,
    Result,
    branching_bisimilar,
    tau_reduce,
    trace_equivalent,
    weakly_bisimilar,
)

LABELS = (TAU, TAU, "a", "b")
SETTINGS = settings(max_examples=100, deadline=None)


@st.composite
def ltss(draw: st.DrawFn, max_states: int = 5, max_transitions: int = 9) -> LTS:
    n = draw(st.integers(1, max_states))
    state = st.integers(0, n - 1)
    transitions = draw(
        st.lists(st.tuples(state, st.sampled_from(LABELS), state), max_size=max_transitions)
    )
    return LTS.from_transitions(transitions, n_states=n, initial=draw(state))


# -- naive semantics ---------------------------------------------------------------------

Out = dict[int, list[tuple[str, int]]]


def successors(lts: LTS, offset: int = 0, out: Out | None = None) -> Out:
    out = {} if out is None else out
    for s in range(lts.n_states):
        out.setdefault(s + offset, [])
    for s, label, d in lts.transitions():
        out[s + offset].append((label, d + offset))
    return out


def closure(out: Out, states: set[int]) -> set[int]:
    seen = set(states)
    stack = list(states)
    while stack:
        s = stack.pop()
        for label, t in out[s]:
            if label == TAU and t not in seen:
                seen.add(t)
                stack.append(t)
    return seen


def weak(out: Out, states: set[int], label: str) -> set[int]:
    """``tau*`` for ``tau``, ``tau* label tau*`` otherwise."""
    before = closure(out, states)
    if label == TAU:
        return before
    return closure(out, {t for s in before for a, t in out[s] if a == label})


def union(left: LTS, right: LTS) -> tuple[Out, int, int]:
    out = successors(right, left.n_states, successors(left))
    return out, left.initial, left.n_states + right.initial


def greatest_fixpoint(
    out: Out, transfer: Callable[[Out, int, int, set[tuple[int, int]]], bool]
) -> list[set[tuple[int, int]]]:
    """The approximants R_0 (all pairs), R_1, ... down to the greatest fixpoint."""
    relation = {(s, t) for s in out for t in out}
    levels = [set(relation)]
    while True:
        kept = {(s, t) for s, t in relation if transfer(out, s, t, relation)
                and transfer(out, t, s, {(y, x) for x, y in relation})}
        if kept == relation:
            return levels
        relation = kept
        levels.append(set(relation))


def branching_transfer(out: Out, s: int, t: int, rel: set[tuple[int, int]]) -> bool:
    for label, s2 in out[s]:
        if label == TAU and (s2, t) in rel:
            continue
        if not any(
            (s, hat) in rel and any(b == label and (s2, t2) in rel for b, t2 in out[hat])
            for hat in closure(out, {t})
        ):
            return False
    return True


def saturated_transfer(out: Out, s: int, t: int, rel: set[tuple[int, int]]) -> bool:
    labels = {TAU} | {a for x in out for a, _ in out[x]}
    return all(
        any((s2, t2) in rel for t2 in weak(out, {t}, label))
        for label in labels
        for s2 in weak(out, {s}, label)
    )


def can_do(lts: LTS, trace: tuple[str, ...]) -> bool:
    out = successors(lts)
    states = closure(out, {lts.initial})
    for label in trace:
        states = weak(out, states, label)
    return bool(states)


def traces(lts: LTS, length: int) -> set[tuple[str, ...]]:
    """All visible traces up to ``length``."""
    out = successors(lts)
    found: set[tuple[str, ...]] = set()
    layer = {(): closure(out, {lts.initial})}
    for _ in range(length + 1):
        found.update(layer)
        nxt: dict[tuple[str, ...], set[int]] = {}
        for trace, states in layer.items():
            for label in {a for s in states for a, _ in out[s] if a != TAU}:
                nxt[(*trace, label)] = weak(out, states, label)
        layer = nxt
    return found


def satisfies(out: Out, state: int, formula: Formula) -> bool:
    """Weak Hennessy-Milner semantics: ``<a>`` is ``tau* a tau*``, ``<tau>`` is ``tau*``."""
    if isinstance(formula, Negation):
        return not satisfies(out, state, formula.operand)
    if not isinstance(formula, Diamond):
        raise AssertionError(f"not a formula: {formula!r}")
    return any(
        all(satisfies(out, t, c) for c in formula.conjuncts)
        for t in weak(out, {state}, formula.label)
    )


def naive_branching(left: LTS, right: LTS) -> bool:
    out, s, t = union(left, right)
    return (s, t) in greatest_fixpoint(out, branching_transfer)[-1]


def naive_weak_levels(left: LTS, right: LTS) -> list[bool]:
    out, s, t = union(left, right)
    return [(s, t) in level for level in greatest_fixpoint(out, saturated_transfer)]


# -- checking the evidence ---------------------------------------------------------------


def check_bisimulation_evidence(result: Result, left: LTS, right: LTS) -> None:
    details = result.details
    play = details["play"]
    assert isinstance(play, tuple) and play
    assert details["rounds"] == len(play)
    side, label = play[-1]
    assert (details["side"], details["label"]) == (side, label)
    trace = details["trace"]
    assert trace == tuple(a for _, a in play if a != TAU)
    prefix = trace[:-1] if label != TAU else trace
    # Every step but the last was answered, so both sides can follow the prefix.
    assert can_do(left, prefix) and can_do(right, prefix)
    assert can_do(left if side == "left" else right, trace)


def check_trace_evidence(result: Result, left: LTS, right: LTS) -> None:
    trace = result.details["trace"]
    assert isinstance(trace, tuple) and trace
    doer, other = (left, right) if result.details["side"] == "left" else (right, left)
    assert can_do(doer, trace)
    assert not can_do(other, trace)
    assert result.details["label"] == trace[-1]
    # Shortest: the two sides agree on every shorter trace.
    assert traces(left, len(trace) - 1) == traces(right, len(trace) - 1)


def check_any(result: Result, left: LTS, right: LTS) -> None:
    assert not result.inconclusive
    if result.holds:
        return
    if result.property == "trace-equivalence":
        check_trace_evidence(result, left, right)
    else:
        check_bisimulation_evidence(result, left, right)
    if result.property == "weak-bisimulation":
        out, s, t = union(left, right)
        formula = result.details["formula"]
        assert isinstance(formula, Diamond | Negation)
        assert satisfies(out, s, formula)
        assert not satisfies(out, t, formula)


# -- the properties ----------------------------------------------------------------------

CHECKS = (branching_bisimilar, weakly_bisimilar, trace_equivalent)


@SETTINGS
@given(ltss())
def test_every_lts_is_equivalent_to_itself_and_its_tau_reduction(lts: LTS) -> None:
    reduced = tau_reduce(lts)
    for check in CHECKS:
        assert check(lts, lts).holds
        assert check(lts, reduced).holds
        assert check(reduced, lts).holds
    # Reducing again changes nothing but perhaps the numbering of states.
    again = tau_reduce(reduced)
    assert (again.n_states, again.n_transitions) == (reduced.n_states, reduced.n_transitions)
    assert reduced.n_states <= lts.n_states


@SETTINGS
@given(ltss(), st.randoms(use_true_random=False))
def test_permuted_copy_is_equivalent(lts: LTS, random: object) -> None:
    order = list(range(lts.n_states))
    random.shuffle(order)  # type: ignore[attr-defined]
    copy = LTS.from_transitions(
        [(order[s], a, order[d]) for s, a, d in lts.transitions()],
        n_states=lts.n_states,
        initial=order[lts.initial],
    )
    for check in CHECKS:
        assert check(lts, copy).holds


@SETTINGS
@given(ltss(), ltss())
def test_finer_equivalences_imply_coarser_ones(left: LTS, right: LTS) -> None:
    branching, weak_, trace = (check(left, right) for check in CHECKS)
    if branching.holds:
        assert weak_.holds
    if weak_.holds:
        assert trace.holds
    for result in (branching, weak_, trace):
        check_any(result, left, right)


@SETTINGS
@given(ltss(), ltss())
def test_branching_agrees_with_the_naive_fixpoint(left: LTS, right: LTS) -> None:
    assert branching_bisimilar(left, right).holds == naive_branching(left, right)


@SETTINGS
@given(ltss(), ltss())
def test_weak_agrees_with_the_naive_fixpoint_and_rounds_are_fewest(left: LTS, right: LTS) -> None:
    levels = naive_weak_levels(left, right)
    result = weakly_bisimilar(left, right)
    assert result.holds == levels[-1]
    if result.violated:
        # The attacker wins in k rounds exactly when the k-th approximant separates them.
        assert result.details["rounds"] == levels.index(False)


@SETTINGS
@given(ltss(), st.data())
def test_relabelled_transition_is_equivalent_or_its_witness_distinguishes(
    lts: LTS, data: st.DataObject
) -> None:
    transitions = list(lts.transitions())
    if transitions:
        i = data.draw(st.integers(0, len(transitions) - 1))
        s, _, d = transitions[i]
        transitions[i] = (s, data.draw(st.sampled_from((TAU, "a", "b", "c"))), d)
    changed = LTS.from_transitions(transitions, n_states=lts.n_states, initial=lts.initial)
    for check in CHECKS:
        result = check(lts, changed)
        check_any(result, lts, changed)
        if result.property == "branching-bisimulation":
            assert result.holds == naive_branching(lts, changed)
        if result.property == "trace-equivalence" and result.holds:
            assert traces(lts, 6) == traces(changed, 6)
