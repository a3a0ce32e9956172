"""Structural analysis: invariants, siphons and traps, the state equation."""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np
import pytest
import z3
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from petriflow.check import Verdict
from petriflow.check.structural import (
    check_unreachable,
    find_siphon_without_marked_trap,
    has_siphon_trap_property,
    is_unreachable_by_state_equation,
    place_invariants,
    prove_deadlock_free,
    prove_live,
    prove_safe,
    transition_invariants,
)
from petriflow.errors import CheckError, NetError
from petriflow.nets import Marking, Net, enabled
from petriflow.nets.pnml import read_pnml
from tests.oracle import breadth_first, fireable

if TYPE_CHECKING:
    from tests.conftest import MccModel

MUTEX = Net.from_arcs(
    pre={"enter1": ["idle1", "free"], "leave1": ["crit1"],
         "enter2": ["idle2", "free"], "leave2": ["crit2"]},
    post={"enter1": ["crit1"], "leave1": ["idle1", "free"],
          "enter2": ["crit2"], "leave2": ["idle2", "free"]},
    initial={"idle1": 1, "idle2": 1, "free": 1},
    name="mutex",
)


def vector(net: Net, weights: dict[str, int]) -> tuple[int, ...]:
    return tuple(weights.get(p.name, 0) for p in net.places)


@st.composite
def nets(draw: st.DrawFn, *, ordinary: bool = False, machine: bool = False) -> Net:
    """Random small nets; ``machine``: one consumed and one produced place per transition
    (plus a read arc), which often has the siphon-trap property."""
    n_p = draw(st.integers(1, 5))
    n_t = draw(st.integers(1, 5))
    places = [f"p{i}" for i in range(n_p)]
    size = (1, 1) if machine else (0, 3)
    subsets = st.lists(st.sampled_from(places), min_size=size[0], max_size=size[1], unique=True)
    weights = st.just(1) if ordinary else st.integers(1, 2)
    tables: dict[str, dict[str, dict[str, int]]] = {"pre": {}, "post": {}, "read": {}}
    for kind, table in tables.items():
        for t in range(n_t):
            chosen = draw(subsets) if kind != "read" else draw(subsets)[:1]
            table[f"t{t}"] = {p: draw(weights) for p in chosen}
    initial = {p: draw(st.integers(0, 1)) for p in places}
    return Net.from_arcs(**tables, initial=initial, places=places)


# -- invariants ------------------------------------------------------------------------


def test_invariants_of_the_mutex() -> None:
    assert set(place_invariants(MUTEX)) == {
        vector(MUTEX, {"idle1": 1, "crit1": 1}),
        vector(MUTEX, {"idle2": 1, "crit2": 1}),
        vector(MUTEX, {"free": 1, "crit1": 1, "crit2": 1}),
    }
    names = [t.name for t in MUTEX.transitions]
    assert set(transition_invariants(MUTEX)) == {
        tuple(int(n in pair) for n in names)
        for pair in ({"enter1", "leave1"}, {"enter2", "leave2"})
    }


def test_farkas_keeps_only_minimal_supports() -> None:
    # p and q are each conserved with r; p + q + 2r is conserved too but not minimal.
    net = Net.from_arcs(pre={"a": ["p"], "b": ["q"]}, post={"a": ["r"], "b": ["s"]})
    assert set(place_invariants(net)) == {vector(net, {"p": 1, "r": 1}),
                                          vector(net, {"q": 1, "s": 1})}
    assert place_invariants(Net.from_arcs(pre={"t": ["p"]})) == ()


def test_a_growing_table_is_refused() -> None:
    with pytest.raises(CheckError, match="max_rows=1"):
        place_invariants(MUTEX, max_rows=1)


def _check_invariants(net: Net) -> None:
    c = net.incidence
    ys = place_invariants(net)
    for y in ys:
        assert min(y) >= 0 and max(y) > 0
        assert not np.any(np.asarray(y) @ c)
    supports = [frozenset(i for i, v in enumerate(y) if v) for y in ys]
    assert not any(a < b for a in supports for b in supports)
    # Completeness: a place lies on some semi-positive invariant iff one of the basis.
    covered = set().union(*supports) if supports else set()
    for p in range(len(net.places)):
        y = [z3.Int(f"y{i}") for i in range(len(net.places))]
        solver = z3.Solver()
        solver.add(*(v >= 0 for v in y), y[p] >= 1)
        for t in range(len(net.transitions)):
            solver.add(z3.Sum(*(int(c[i, t]) * y[i] for i in range(len(y)))) == 0)
        assert (solver.check() == z3.sat) == (p in covered)
    for x in transition_invariants(net):
        assert min(x) >= 0 and max(x) > 0
        assert not np.any(c @ np.asarray(x))


@settings(max_examples=60, deadline=None)
@given(nets())
def test_invariants_of_random_nets_are_invariant_minimal_and_complete(net: Net) -> None:
    _check_invariants(net)


def test_invariants_of_the_mcc_models(mcc_models: dict[str, MccModel]) -> None:
    for model in mcc_models.values():
        if model.places > 16:  # the z3 completeness check per place takes a while
            net = read_pnml(model.path)
            for y in place_invariants(net):
                assert not np.any(np.asarray(y) @ net.incidence)
            continue
        _check_invariants(read_pnml(model.path))


# -- siphons and traps -----------------------------------------------------------------


def flow(net: Net) -> tuple[list[set[int]], list[set[int]]]:
    inputs, outputs = [], []
    for t in range(len(net.transitions)):
        pre = dict(net.pre[t])
        loops = {p for p, w in net.read[t] if w > pre.get(p, 0)}
        inputs.append(set(pre) | loops)
        outputs.append({p for p, _ in net.post[t]} | loops)
    return inputs, outputs


def is_siphon(net: Net, places: set[int]) -> bool:
    inputs, outputs = flow(net)
    return all(inputs[t] & places for t in range(len(inputs)) if outputs[t] & places)


def largest_trap(net: Net, places: set[int]) -> set[int]:
    inputs, outputs = flow(net)
    trap = set(places)
    changed = True
    while changed:
        changed = False
        for p in list(trap):
            if any(p in inputs[t] and not outputs[t] & trap for t in range(len(inputs))):
                trap.discard(p)
                changed = True
    return trap


def brute_force_property(net: Net) -> bool:
    n = len(net.places)
    for size in range(1, n + 1):
        for chosen in itertools.combinations(range(n), size):
            d = set(chosen)
            if is_siphon(net, d) and not any(net.initial[p] for p in largest_trap(net, d)):
                return False
    return True


def test_the_mutex_has_the_siphon_trap_property() -> None:
    assert has_siphon_trap_property(MUTEX)
    result = prove_deadlock_free(MUTEX)
    assert result is not None and result.verdict is Verdict.HOLDS
    assert result.stats.method == "structural:siphon-trap" and result.reason


def test_an_emptying_siphon_is_found() -> None:
    # Two processes take two forks in opposite orders: the classic deadlock.
    net = Net.from_arcs(
        pre={"a1": ["f1", "i1"], "a2": ["f2", "h1"], "b1": ["f2", "i2"], "b2": ["f1", "h2"]},
        post={"a1": ["h1"], "a2": ["i1", "f1", "f2"], "b1": ["h2"], "b2": ["i2", "f1", "f2"]},
        initial={"f1": 1, "f2": 1, "i1": 1, "i2": 1},
    )
    siphon = find_siphon_without_marked_trap(net)
    assert siphon is not None
    ids = {net.place_id(p) for p in siphon}
    assert is_siphon(net, ids)
    assert not any(net.initial[p] for p in largest_trap(net, ids))
    assert prove_deadlock_free(net) is None


def test_a_read_arc_counts_as_a_loop() -> None:
    # t reads p and moves q to r: {p} is a siphon and a trap, marked, so it stays marked.
    net = Net.from_arcs(pre={"t": ["q"], "u": ["r"]}, post={"t": ["r"], "u": ["q"]},
                        read={"t": ["p"]}, initial={"p": 1, "q": 1})
    assert has_siphon_trap_property(net)
    # Consumed and read with the same weight: no loop, p empties and t dies.
    net = Net.from_arcs(pre={"t": ["p", "q"], "u": ["r"]}, post={"t": ["r"], "u": ["q"]},
                        read={"t": ["p"]}, initial={"p": 1, "q": 1})
    siphon = find_siphon_without_marked_trap(net)
    assert siphon is not None and "p" in siphon


@settings(max_examples=70, deadline=None)
@given(nets())
def test_the_z3_query_agrees_with_enumerating_siphons(net: Net) -> None:
    assert has_siphon_trap_property(net) == brute_force_property(net)


@settings(max_examples=70, deadline=None)
@given(st.one_of(nets(ordinary=True), nets(ordinary=True, machine=True)))
def test_a_structural_deadlock_proof_is_sound(net: Net) -> None:
    if prove_deadlock_free(net) is None:
        return
    markings = breadth_first(net, 400)
    if markings is None:
        return
    assert all(enabled(net, m) for m in markings)


def test_the_random_machines_do_get_proofs() -> None:
    # Guards the soundness tests against never reaching their assertions.
    proved = proved_live = 0

    @settings(max_examples=60, deadline=None, database=None, derandomize=True)
    @given(nets(ordinary=True, machine=True))
    def count(net: Net) -> None:
        nonlocal proved, proved_live
        proved += prove_deadlock_free(net) is not None
        proved_live += prove_live(net) is not None

    count()
    assert proved >= 2 and proved_live >= 2


def test_the_criterion_does_not_apply_to_weighted_or_empty_nets() -> None:
    weighted = Net.from_arcs(pre={"t": {"p": 2}}, post={"t": {"p": 2}}, initial={"p": 1})
    assert has_siphon_trap_property(weighted)  # p is a marked trap, yet t is dead
    assert prove_deadlock_free(weighted) is None
    assert prove_deadlock_free(Net.from_arcs(places=["p"], initial={"p": 1})) is None


def test_the_mcc_models(mcc_models: dict[str, MccModel]) -> None:
    for model in mcc_models.values():
        net = read_pnml(model.path)
        proof = prove_deadlock_free(net)
        if model.deadlock:
            assert proof is None, model.name
        siphon = find_siphon_without_marked_trap(net)
        assert (siphon is None) == (proof is not None), model.name
        if siphon is not None:
            ids = {net.place_id(p) for p in siphon}
            assert is_siphon(net, ids)
            assert not any(net.initial[p] for p in largest_trap(net, ids))
    erk = read_pnml(mcc_models["ERK-PT-000001"].path)
    assert prove_deadlock_free(erk) is not None


def live_in(net: Net, markings: Iterable[Marking]) -> bool:
    """Whether every transition can fire again from every marking of ``markings``."""
    everything = {t.name for t in net.transitions}
    for start in markings:
        after = breadth_first(net, start=start)
        assert after is not None  # no cap (and few: all of them are among ``markings``)
        if fireable(net, after) != everything:
            return False
    return True


def test_liveness_of_free_choice_nets() -> None:
    result = prove_live(MUTEX.with_initial({"idle1": 1, "free": 1}))
    assert result is None  # not free choice: enter1 and enter2 share free, not idle1
    ring = Net.from_arcs(pre={"a": ["p"], "b": ["q"], "c": ["q"]},
                         post={"a": ["q"], "b": ["p"], "c": ["p"]}, initial={"p": 1})
    result = prove_live(ring)
    assert result is not None and result.verdict is Verdict.HOLDS
    assert result.stats.method == "structural:siphon-trap"
    assert prove_live(ring.with_initial({})) is None  # no token: everything is dead


@settings(max_examples=70, deadline=None)
@given(st.one_of(nets(ordinary=True), nets(ordinary=True, machine=True)))
def test_a_structural_liveness_proof_is_sound(net: Net) -> None:
    if prove_live(net) is None:
        return
    markings = breadth_first(net, 60)
    if markings is None:
        return
    assert live_in(net, markings)


# -- safety from invariants ------------------------------------------------------------


def test_safety_from_invariants() -> None:
    result = prove_safe(MUTEX)
    assert result is not None and result.stats.method == "structural:invariant"
    two = MUTEX.with_initial({"idle1": 1, "idle2": 1, "free": 2})
    assert prove_safe(two) is None
    uncovered = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["p", "q"]}, initial={"p": 1})
    assert prove_safe(uncovered) is None


@settings(max_examples=50, deadline=None)
@given(st.one_of(nets(), nets(machine=True)))
def test_a_safety_proof_is_sound(net: Net) -> None:
    if prove_safe(net) is None:
        return
    markings = breadth_first(net, 400)
    assert markings is not None  # a safe net has at most 2 ** 5 markings
    assert all(m.is_safe() for m in markings)


# -- the state equation ----------------------------------------------------------------


def test_the_state_equation() -> None:
    both = {"crit1": 1, "crit2": 1, "idle1": 0}
    assert is_unreachable_by_state_equation(MUTEX, both)
    result = check_unreachable(MUTEX, both)
    assert result.verdict is Verdict.HOLDS and result.stats.method == "structural:state-equation"
    assert not is_unreachable_by_state_equation(MUTEX, MUTEX.initial)
    result = check_unreachable(MUTEX, {"crit1": 1, "idle2": 1})
    assert result.verdict is Verdict.INCONCLUSIVE  # reachable: never claimed either way
    # Solvable but unreachable: t needs a token on p that nothing provides.
    stuck = Net.from_arcs(pre={"t": ["p"], "u": ["q"]}, post={"t": ["q"], "u": ["p", "r"]})
    assert not is_unreachable_by_state_equation(stuck, {"r": 1})


def test_bad_markings_are_refused() -> None:
    with pytest.raises(CheckError, match="5 token counts"):
        is_unreachable_by_state_equation(MUTEX.with_initial({}), (1, 0))
    with pytest.raises(NetError, match="no place 'nowhere'"):
        check_unreachable(MUTEX, {"nowhere": 1})


@settings(max_examples=50, deadline=None)
@given(nets())
def test_reachable_markings_are_never_proved_unreachable(net: Net) -> None:
    markings = breadth_first(net, 60)
    assume(markings is not None)
    assert markings is not None
    for m in markings:
        assert not is_unreachable_by_state_equation(net, m)
