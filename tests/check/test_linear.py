"""Proofs over the state equation: no dead solution, invariants that bound each place."""

from __future__ import annotations

from fractions import Fraction
from typing import TYPE_CHECKING

from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.check import (
    Verdict,
    find_bounding_invariants,
    find_unsafe_candidates,
    place_invariants,
    prove_deadlock_free_by_state_equation,
    prove_safe,
)
from petriflow.check.structural import has_siphon_trap_property
from petriflow.nets import Net, enabled
from petriflow.nets.pnml import read_pnml
from tests.check.test_structural import MUTEX, nets
from tests.oracle import breadth_first

if TYPE_CHECKING:
    from tests.conftest import MccModel


def test_a_cycle_is_proved_and_a_dead_end_is_not() -> None:
    proof = prove_deadlock_free_by_state_equation(MUTEX)
    assert proof is not None and proof.verdict is Verdict.HOLDS
    assert proof.stats.method == "structural:state-equation" and proof.reason
    stuck = Net.from_arcs(pre={"a": ["p"], "b": ["q"]}, post={"a": ["q"]}, initial={"p": 1})
    assert prove_deadlock_free_by_state_equation(stuck) is None
    assert prove_deadlock_free_by_state_equation(Net.from_arcs(places=["p"])) is None


def test_weights_and_read_arcs_decide_what_is_dead() -> None:
    # t needs two tokens on p and only ever has one: dead in m0, and the proof says so.
    weighted = Net.from_arcs(pre={"t": {"p": 2}}, post={"t": {"p": 2}}, initial={"p": 1})
    assert prove_deadlock_free_by_state_equation(weighted) is None
    # t reads r, which nothing marks: dead although its consumed place is marked.
    reads = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["p"]}, read={"t": ["r"]},
                          initial={"p": 1})
    assert prove_deadlock_free_by_state_equation(reads) is None
    assert prove_deadlock_free_by_state_equation(reads.with_initial({"p": 1, "r": 1}))


def test_a_spent_time_budget_gives_no_proof() -> None:
    assert prove_deadlock_free_by_state_equation(MUTEX, timeout=0.0) is None
    assert find_bounding_invariants(MUTEX, timeout=0.0) is None


@settings(max_examples=70, deadline=None)
@given(st.one_of(nets(), nets(machine=True)))
def test_a_state_equation_proof_is_sound(net: Net) -> None:
    if prove_deadlock_free_by_state_equation(net) is None:
        return
    markings = breadth_first(net, 400)
    if markings is None:
        return
    assert all(enabled(net, m) for m in markings)


def test_the_random_nets_do_get_state_equation_proofs() -> None:
    # Guards the soundness test against never reaching its assertion.
    proved = 0

    @settings(max_examples=60, deadline=None, database=None, derandomize=True)
    @given(nets(machine=True))
    def count(net: Net) -> None:
        nonlocal proved
        proved += prove_deadlock_free_by_state_equation(net) is not None

    count()
    assert proved >= 2


def test_mcc_models_the_siphon_trap_test_cannot_prove(mcc_models: dict[str, MccModel]) -> None:
    for name in ("Raft-PT-02", "ShieldRVt-PT-001A"):
        net = read_pnml(mcc_models[name].path)
        assert not mcc_models[name].deadlock and not has_siphon_trap_property(net)
        assert prove_deadlock_free_by_state_equation(net) is not None, name
    for model in mcc_models.values():
        if model.deadlock:
            assert prove_deadlock_free_by_state_equation(read_pnml(model.path)) is None


# -- invariants that bound every place --------------------------------------------------


def test_the_mutex_places_are_bounded_by_invariants() -> None:
    found = find_bounding_invariants(MUTEX)
    assert found is not None
    incidence = MUTEX.incidence
    for y in found:
        assert all(w >= 0 for w in y) and not (incidence.T @ y).any()
    two = MUTEX.with_initial({"idle1": 1, "idle2": 1, "free": 2})
    assert find_bounding_invariants(two) is None
    sink = Net.from_arcs(pre={"t": ["p"]}, post={"t": []}, initial={"p": 1})
    assert find_bounding_invariants(sink) is None  # p is safe, but on no invariant


def _basis_bounds_by_one(net: Net) -> bool:
    """The criterion computed from the whole minimal-support basis (Farkas)."""
    basis = place_invariants(net)
    for p in range(len(net.places)):
        bounds = [sum(a * b for a, b in zip(y, net.initial, strict=True)) // y[p]
                  for y in basis if y[p]]
        if not bounds or min(bounds) > 1:
            return False
    return True


@settings(max_examples=80, deadline=None)
@given(st.one_of(nets(), nets(machine=True)))
def test_the_queries_decide_what_the_basis_decides(net: Net) -> None:
    found = find_bounding_invariants(net)
    assert (found is not None) == _basis_bounds_by_one(net)
    if found is None:
        return
    for p in range(len(net.places)):
        assert any(sum(a * b for a, b in zip(y, net.initial, strict=True)) < 2 * y[p]
                   for y in found)
    for y in found:
        assert min(y) >= 0 and not (net.incidence.T @ y).any()
    markings = breadth_first(net, 400)
    assert markings is not None and all(m.is_safe() for m in markings)


def test_the_state_equation_bounds_what_no_invariant_does() -> None:
    # an init event: fires once, its token consumed for good, so on no invariant
    once = Net.from_arcs(pre={"fire": ["ready"], "take": ["sent"], "go": ["idle"],
                              "back": ["busy"]},
                         post={"fire": ["sent"], "go": ["busy"], "back": ["idle"]},
                         initial={"ready": 1, "idle": 1})
    assert find_bounding_invariants(once) is None
    assert find_unsafe_candidates(once) == ()
    assert prove_safe(once) is not None
    # a transition that doubles a token: p2 may get two, and stays a candidate
    double = Net.from_arcs(pre={"split": ["p"]}, post={"split": {"q": 2}}, initial={"p": 1})
    assert find_unsafe_candidates(double) == (double.place_id("q"),)
    assert prove_safe(double) is None
    assert find_unsafe_candidates(MUTEX, timeout=0.0) is None


@settings(max_examples=70, deadline=None)
@given(st.one_of(nets(), nets(machine=True)))
def test_a_net_without_candidates_is_safe(net: Net) -> None:
    if find_unsafe_candidates(net) != ():
        return
    markings = breadth_first(net, 400)
    if markings is None:
        return
    assert all(max(m, default=0) <= 1 for m in markings)


def test_weights_are_read_exactly_from_the_model() -> None:
    import z3

    from petriflow.check._linear import weights_of

    a, b, _ = z3.Reals("a b c")
    solver = z3.Solver()
    solver.add(3 * a == 1, b == 2)  # c is left free: model completion would give it 0
    assert solver.check() == z3.sat
    assert weights_of(solver.model(), ["a", "b", "c"]) == [Fraction(1, 3), Fraction(2), 0]
