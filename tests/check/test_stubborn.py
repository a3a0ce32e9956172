"""Stubborn-set reduction: same deadlock answers as a full search, on far fewer states."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from itertools import islice
from typing import Any

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from petriflow.check import Verdict
from petriflow.check._stubborn import _Bits, _Counts, find_deadlock_por
from petriflow.errors import CheckError
from petriflow.nets import Marking, Net, fire_sequence
from petriflow.nets.pnml import read_pnml
from tests.oracle import breadth_first, dead, fireable, iter_breadth_first

CAP = 400


@st.composite
def nets(draw: st.DrawFn) -> Net:
    n_p = draw(st.integers(1, 6))
    n_t = draw(st.integers(1, 6))
    places = [f"p{i}" for i in range(n_p)]
    subsets = st.lists(st.sampled_from(places), max_size=3, unique=True)
    weighted = draw(st.booleans())
    weights = st.integers(1, 2) if weighted else st.just(1)
    pre, post, read = {}, {}, {}
    for t in range(n_t):
        pre[f"t{t}"] = {p: draw(weights) for p in draw(subsets)}
        post[f"t{t}"] = {p: draw(weights) for p in draw(subsets)}
        read[f"t{t}"] = {p: draw(weights) for p in draw(subsets)}
    initial = {p: draw(st.integers(0, 2 if weighted else 1)) for p in places}
    return Net.from_arcs(pre=pre, post=post, read=read, initial=initial, places=places)


def dead_markings_por(net: Net, *, proviso: bool = False) -> tuple[set[Marking], object]:
    """Every dead marking of the reduced graph, gathered through ``terminal``."""
    found: set[Marking] = set()

    def terminal(m: Marking) -> bool:
        found.add(m)
        return True

    result = find_deadlock_por(net, terminal=terminal, proviso=proviso)
    assert result.verdict is Verdict.HOLDS
    return found, result


@settings(max_examples=120, deadline=None)
@given(nets(), st.booleans())
def test_reduction_keeps_every_dead_marking_and_shrinks(net: Net, proviso: bool) -> None:
    space = breadth_first(net, CAP)
    assume(space is not None)
    assert space is not None
    found, result = dead_markings_por(net, proviso=proviso)
    assert found == set(dead(net, space))
    assert result.stats.states <= len(space)


@settings(max_examples=120, deadline=None)
@given(nets())
def test_deadlock_verdict_and_trace_agree_with_full_search(net: Net) -> None:
    space = breadth_first(net, CAP)
    assume(space is not None)
    assert space is not None
    stuck = dead(net, space)
    result = find_deadlock_por(net)
    assert result.property == "deadlock"
    assert result.stats.method == "explicit+por"
    if not stuck:
        assert result.verdict is Verdict.HOLDS and result.trace is None
        return
    assert result.verdict is Verdict.VIOLATED and result.trace is not None
    final = fire_sequence(net, result.trace.transitions)
    assert final == result.trace.final
    assert final in stuck


@settings(max_examples=120, deadline=None)
@given(nets())
def test_proviso_keeps_every_fireable_transition(net: Net) -> None:
    space = breadth_first(net, CAP)
    assume(space is not None)
    assert space is not None
    result = find_deadlock_por(net, terminal=lambda m: True, proviso=True)
    assert set(result.details["enabled"]) == fireable(net, space)  # type: ignore[arg-type]


def components(n: int, *, cyclic: bool) -> Net:
    """``n`` independent two-state components ``a_i -> b_i`` (and back when cyclic)."""
    pre = {f"go{i}": [f"a{i}"] for i in range(n)}
    post = {f"go{i}": [f"b{i}"] for i in range(n)}
    if cyclic:
        pre |= {f"back{i}": [f"b{i}"] for i in range(n)}
        post |= {f"back{i}": [f"a{i}"] for i in range(n)}
    return Net.from_arcs(pre=pre, post=post, initial={f"a{i}": 1 for i in range(n)})


@pytest.mark.parametrize("n", [4, 10, 16])
def test_independent_components_take_linearly_many_states(n: int) -> None:
    result = find_deadlock_por(components(n, cyclic=False))
    assert result.verdict is Verdict.VIOLATED
    assert result.trace is not None and len(result.trace) == n
    assert result.stats.states == n + 1  # full: 2 ** n


@pytest.mark.parametrize("n", [4, 8])
def test_cyclic_components_stay_small_with_and_without_proviso(n: int) -> None:
    net = components(n, cyclic=True)
    plain = find_deadlock_por(net)
    assert plain.verdict is Verdict.HOLDS
    assert plain.stats.states <= n + 2  # full: 2 ** n
    with_proviso = find_deadlock_por(net, proviso=True)
    assert with_proviso.verdict is Verdict.HOLDS
    assert with_proviso.stats.states <= 2**n
    assert with_proviso.details["fully_expanded"] >= 1
    assert len(with_proviso.details["enabled"]) == 2 * n  # type: ignore[arg-type]


def test_a_reader_and_a_consumer_of_one_place_are_dependent() -> None:
    # t reads p, u consumes p: firing u first disables t, and leads to the dead marking
    # {q, s}; treating them as independent would only find {r, s}.
    net = Net.from_arcs(pre={"t": ["q"], "u": ["p"]}, read={"t": ["p"]},
                        post={"t": ["r"], "u": ["s"]}, initial={"p": 1, "q": 1})
    found, _ = dead_markings_por(net)
    assert found == {net.marking(["r", "s"]), net.marking(["q", "s"])}
    result = find_deadlock_por(net, terminal=lambda m: m[net.place_id("r")] == 1)
    assert result.verdict is Verdict.VIOLATED and result.trace is not None
    assert result.trace.names == ("u",)


def test_two_readers_are_independent() -> None:
    net = Net.from_arcs(pre={"t": ["a"], "u": ["b"]}, read={"t": ["p"], "u": ["p"]},
                        post={"t": ["c"], "u": ["d"]}, initial={"p": 1, "a": 1, "b": 1})
    result = find_deadlock_por(net)
    assert result.verdict is Verdict.VIOLATED
    assert result.stats.states == 3  # full: 4


def test_unsafe_and_weighted_nets_use_token_counts() -> None:
    unsafe = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, initial={"p": 2})
    result = find_deadlock_por(unsafe)
    assert result.trace is not None and result.trace.final == unsafe.marking({"q": 2})
    # Ordinary and safe at first; b puts a second token on q.
    grows = Net.from_arcs(pre={"a": ["p"], "b": ["r"]}, post={"a": ["q", "r"], "b": ["q"]},
                          initial={"p": 1})
    result = find_deadlock_por(grows)
    assert result.trace is not None and result.trace.final == grows.marking({"q": 2})
    weighted = Net.from_arcs(pre={"t": {"p": 2}}, post={"t": ["q"]}, initial={"p": 3})
    result = find_deadlock_por(weighted)
    assert result.trace is not None and result.trace.final == weighted.marking({"p": 1, "q": 1})


def test_budgets_give_inconclusive_answers_with_the_reason() -> None:
    # a token moved back and forth, ten million at a time: a chain of states no stubborn
    # set shortens (an unbounded counter now stops at once: it covers its first marking)
    counter = Net.from_arcs(pre={"t": ["p"], "u": ["q"]}, post={"t": ["q"], "u": ["p"]},
                            initial={"p": 10**7})
    result = find_deadlock_por(counter, max_states=50)
    assert result.verdict is Verdict.INCONCLUSIVE
    assert result.stats.states == 50
    assert result.reason is not None and "max_states=50 reached" in result.reason
    result = find_deadlock_por(counter, max_memory=2000)
    assert result.verdict is Verdict.INCONCLUSIVE
    assert result.reason is not None and "max_memory=2000 bytes reached" in result.reason
    result = find_deadlock_por(counter, timeout=0.01)
    assert result.verdict is Verdict.INCONCLUSIVE
    assert result.reason is not None and "timeout=0.01 s reached" in result.reason
    pump = Net.from_arcs(pre={"t": ["p"]}, post={"t": {"p": 1, "q": 1}}, initial={"p": 1, "q": 2})
    result = find_deadlock_por(pump)
    assert result.verdict is Verdict.INCONCLUSIVE and result.stats.states == 1
    assert result.reason is not None and result.reason.startswith("unbounded: a marking strictly")


@pytest.mark.parametrize("bad", [{"max_states": 0}, {"timeout": -1}, {"max_memory": 1.5},
                                 {"max_states": True}, {"terminal": 3}])
def test_bad_arguments_are_refused(bad: dict[str, object]) -> None:
    with pytest.raises(CheckError, match=next(iter(bad))):
        find_deadlock_por(components(2, cyclic=False), **bad)  # type: ignore[arg-type]


# -- the engine's stubborn sets against a plain computation of the same rules ----------


def plain_dependent(net: Net, t: int) -> frozenset[int]:
    """(D1): the consumers of ``pre(t) ∪ read(t)`` and the readers of ``pre(t)``."""
    deps: set[int] = set()
    for p, _ in net.pre[t]:
        deps |= set(net.consumers[p]) | set(net.readers[p])
    for p, _ in net.read[t]:
        deps |= set(net.consumers[p])
    return frozenset(deps - {t})


def plain_closure(net: Net, m: Marking, on: frozenset[int], seed: int,
                  limit: float) -> frozenset[int] | None:
    """The closure rules of the module docstring over sets: layer by layer, the scapegoat
    the first insufficient place (by index) whose producers add the fewest enabled, then
    the fewest in all; ``None`` once ``limit`` enabled members are in."""
    need = net.need_matrix
    members, layer = {seed}, {seed}
    while layer:
        add: set[int] = set()
        for t in layer:
            if t in on:
                add |= plain_dependent(net, t)
                continue
            short = [p for p in range(len(net.places)) if m[p] < need[t][p]]
            add |= min((set(net.producers[p]) - members for p in short),
                       key=lambda a: (len(a & on), len(a)))
        add -= members
        if len((members | add) & on) >= limit:
            return None
        members |= add
        layer = add
    return frozenset(members & on)


def plain_stubborn(net: Net, m: Marking, on: frozenset[int], tries: int | None,
                   ) -> frozenset[int]:
    seeds = sorted(on) if tries is None else sorted(
        on, key=lambda t: (len(plain_dependent(net, t)), t))[:tries]
    best = on
    for seed in seeds:
        if len(best) == 1:
            break
        found = plain_closure(net, m, on, seed, len(best))
        if found is not None:
            best = found
    return best


def _members(mask: int) -> frozenset[int]:
    return frozenset(t for t in range(mask.bit_length()) if mask >> t & 1)


def _engines(net: Net) -> list[tuple[Any, Callable[[Marking], Any]]]:
    """Both engines where the bitset one applies (on the 1-safe markings), else counts."""
    out: list[tuple[Any, Callable[[Marking], Any]]] = [(_Counts(net), tuple)]
    if net.is_ordinary and net.initial.is_safe():
        out.append((_Bits(net), lambda m: sum(1 << p for p, n in enumerate(m) if n)))
    return out


def assert_engine_agrees(net: Net, markings: Iterable[Marking]) -> None:
    engines = _engines(net)
    for m in markings:
        on = frozenset(t for t in range(len(net.transitions))
                       if all(m[p] >= w for p, w in enumerate(net.need_matrix[t])))
        if not on:
            continue
        for engine, encode in engines:
            if isinstance(engine, _Bits) and not m.is_safe():
                continue
            state, mask = encode(m), sum(1 << t for t in on)
            assert engine.enabled(state) == mask
            for tries in (None, 1, 3):
                assert _members(engine.stubborn(state, mask, tries)) == plain_stubborn(
                    net, m, on, tries), (net, m, tries)
            sets = [_members(s) for s in engine.stubborn_sets(state, mask)]
            assert set(sets) == {plain_closure(net, m, on, s, math.inf) for s in on}
            assert [len(s) for s in sets] == sorted(len(s) for s in sets)
            for seed in on:
                alone = plain_closure(net, m, on, seed, 2)
                found = engine.closure(state, mask, seed, 2)
                assert (None if found is None else _members(found)) == alone


def reachable(net: Net, cap: int) -> list[Marking]:
    """Up to ``cap`` reachable markings, breadth first (a prefix: the nets may be unbounded)."""
    return [m for m, _ in islice(iter_breadth_first(net), cap)]


@settings(max_examples=150, deadline=None)
@given(nets())
def test_engine_tables_equal_the_plain_computation(net: Net) -> None:
    n_p, n_t = len(net.places), len(net.transitions)
    need, incidence = net.need_matrix, net.incidence
    for engine, _ in _engines(net):
        assert [_members(d) for d in engine.dependent] == [plain_dependent(net, t)
                                                           for t in range(n_t)]
        assert [_members(m) for m in engine.producers] == [set(ts) for ts in net.producers]
        assert [_members(m) for m in engine.touching] == [
            set(net.consumers[p]) | set(net.readers[p]) for p in range(n_p)]
        assert sorted(range(n_t), key=engine.rank.__getitem__) == sorted(
            range(n_t), key=lambda t: (len(plain_dependent(net, t)), t))
        if isinstance(engine, _Counts):
            assert engine.need == tuple(tuple((p, int(need[t][p])) for p in range(n_p)
                                              if need[t][p]) for t in range(n_t))
            assert engine.delta == tuple(tuple((p, int(incidence[p][t])) for p in range(n_p)
                                               if incidence[p][t]) for t in range(n_t))


@settings(max_examples=150, deadline=None)
@given(nets())
def test_engine_stubborn_sets_equal_the_plain_computation(net: Net) -> None:
    assert_engine_agrees(net, reachable(net, 60))


@pytest.mark.parametrize("name", ["Raft-PT-02", "Angiogenesis-PT-01", "ShieldRVt-PT-001A"])
def test_engine_stubborn_sets_equal_the_plain_computation_on_contest_nets(
        name: str, mcc_models: dict[str, Any]) -> None:
    net = read_pnml(mcc_models[name].path)
    assert_engine_agrees(net, reachable(net, 150))
