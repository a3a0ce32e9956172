"""Tests of the breadth-first explorer (petriflow/check/_explore.py) on nets with known spaces."""

from __future__ import annotations

import importlib.util
import itertools
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.check import (
    _budget,
    _explore,
    _markings,
    check_bounded,
    check_deadlock,
    explore,
    reachability_graph,
)
from petriflow.check._budget import Budget, default_max_memory
from petriflow.check._markings import fast_path_applies
from petriflow.errors import CheckError
from petriflow.nets import Net, NetBuilder, enabled, fire, fire_sequence
from tests.oracle import breadth_first, dead


def toggles(n: int, prefix: str = "") -> Net:
    """``n`` independent two-state cycles: ``2**n`` states, ``n * 2**n`` edges."""
    pre = {}
    post = {}
    for i in range(n):
        pre[f"{prefix}on{i}"] = [f"{prefix}a{i}"]
        post[f"{prefix}on{i}"] = [f"{prefix}b{i}"]
        pre[f"{prefix}off{i}"] = [f"{prefix}b{i}"]
        post[f"{prefix}off{i}"] = [f"{prefix}a{i}"]
    return Net.from_arcs(pre=pre, post=post, initial={f"{prefix}a{i}": 1 for i in range(n)})


def ring(n: int, tokens: int) -> Net:
    """A ring of ``n`` cells, ``tokens`` of them full; a token moves on into a free cell.

    Each cell is a place and its complement (``2 n`` places), so the net is 1-safe.
    """
    b = NetBuilder(f"ring{n}")
    for i in range(n):
        b.place(f"p{i}", tokens=int(i < tokens))
        b.place(f"free{i}", tokens=int(i >= tokens))
    for i in range(n):
        j = (i + 1) % n
        b.transition(f"t{i}")
        b.arc(f"p{i}", f"t{i}")
        b.arc(f"free{j}", f"t{i}")
        b.arc(f"t{i}", f"p{j}")
        b.arc(f"t{i}", f"free{i}")
    return b.build()


def naive(net: Net, limit: int = 100_000) -> tuple[int, int, int, int]:
    """States, edges, deadlocks and max tokens by the tests' oracle."""
    space = breadth_first(net, limit)
    if space is None:
        raise AssertionError("naive search over its limit")
    edges = sum(len(enabled(net, m)) for m in space)
    return len(space), edges, len(dead(net, space)), max(max(m, default=0) for m in space)


def test_two_state_cycle() -> None:
    net = Net.from_arcs(pre={"go": ["a"], "back": ["b"]}, post={"go": ["b"], "back": ["a"]},
                        initial={"a": 1})
    space = explore(net)
    assert (space.states, space.edges, space.deadlocks, space.levels) == (2, 2, 0, 2)
    assert space.complete and space.safe and space.bounded and space.reason is None
    assert space.max_tokens == 1 and space.method == "bits"
    assert space.peak_bytes > 0 and space.seconds >= 0


def test_independent_toggles_counts() -> None:
    space = explore(toggles(8))
    assert (space.states, space.edges, space.deadlocks, space.levels) == (256, 8 * 256, 0, 9)


def test_net_without_transitions_or_places() -> None:
    lonely = Net.from_arcs(initial={"p": 1})
    space = explore(lonely)
    assert (space.states, space.edges, space.deadlocks, space.max_tokens) == (1, 0, 1, 1)
    empty = NetBuilder("empty").build()
    space = explore(empty)
    assert (space.states, space.edges, space.deadlocks, space.max_tokens) == (1, 0, 1, 0)


def test_weights_take_the_packed_count_path() -> None:
    # Bounded by the invariant p + q (no transition adds a token): counts in bit fields.
    net = Net.from_arcs(pre={"split": {"p": 2}, "join": ["q", "q"]}, post={"split": {"q": 2}},
                        initial={"p": 4})
    space = explore(net)
    assert space.method == "packed" and space.complete
    assert (space.states, space.edges, space.deadlocks, space.max_tokens) == naive(net)
    assert space.safe is False and space.bounded is True


def test_read_arcs_need_but_keep_tokens() -> None:
    net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, read={"t": ["r"]},
                        initial={"p": 1, "r": 1})
    space = explore(net)
    assert (space.states, space.edges, space.deadlocks) == (2, 1, 1)
    weighted = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, read={"t": {"r": 2}},
                             initial={"p": 1, "r": 1})
    assert explore(weighted).states == 1


def test_unsafe_ordinary_net_falls_back_to_counts() -> None:
    net = Net.from_arcs(pre={"t": ["p"], "u": ["q"]}, post={"t": ["q"], "u": ["r"]},
                        initial={"p": 1, "q": 1})
    assert fast_path_applies(net)
    space = explore(net)
    assert space.method == "packed" and space.safe is False and space.max_tokens == 2
    assert (space.states, space.edges, space.deadlocks, space.max_tokens) == naive(net)


def test_unbounded_net_is_detected_not_looped_on() -> None:
    grow = Net.from_arcs(pre={"t": ["p"], "u": ["q"]}, post={"t": ["p", "q"], "u": ["r"]},
                         initial={"p": 1})
    space = explore(grow)
    assert not space.complete and space.bounded is False and space.safe is False
    assert space.reason is not None and space.reason.startswith("unbounded")


def test_an_unbounded_weighted_net_keeps_the_covering_test() -> None:
    grow = Net.from_arcs(pre={"t": {"p": 2}, "u": ["q"]}, post={"t": {"p": 2, "q": 3},
                                                                "u": ["r"]},
                         initial={"p": 2})
    s = _explore.search(grow, Budget.of(), cover=True)
    assert isinstance(s.rep, _markings._Packed) and not s.rep.proven and s.cover
    space = explore(grow)
    assert space.method == "packed" and space.bounded is False
    assert space.reason is not None and space.reason.startswith("unbounded")


def test_packed_counts_span_several_words() -> None:
    # Ten places that may each hold 1000 tokens: 11 bits a field, two words.
    pre = {f"t{i}": {f"p{i}": 500} for i in range(10)}
    post = {f"t{i}": {f"p{(i + 1) % 10}": 500} for i in range(10)}
    net = Net.from_arcs(pre=pre, post=post, initial={"p0": 1000})
    s = _explore.search(net, Budget.of())
    assert isinstance(s.rep, _markings._Packed) and s.rep.width == 2
    space = explore(net)
    assert space.method == "packed" and space.max_tokens == 1000
    assert (space.states, space.edges, space.deadlocks, space.max_tokens) == naive(net)
    r = check_deadlock(net, por=False)
    assert r.holds


def test_packed_traces_replay_and_are_shortest() -> None:
    net = Net.from_arcs(pre={"fill": {"pool": 3}, "pour": {"jar": 2}, "spill": {"jar": 5},
                             "drain": {"pool": 2}},
                        post={"fill": {"jar": 3}, "pour": {"pool": 2}, "spill": {"out": 5},
                              "drain": {"out": 2}},
                        initial={"pool": 9})
    assert naive(net)[2] > 0
    r = check_deadlock(net, por=False)
    assert r.violated and r.trace is not None
    assert fire_sequence(net, r.trace.transitions) == r.trace.final
    assert not enabled(net, r.trace.final)
    g = reachability_graph(net)
    assert g.space.method == "packed"
    dead = [int(i) for i in g.deadlocks()]
    assert len(r.trace) == min(int(g.depth[i]) for i in dead)


def test_a_pump_behind_a_prefix_is_found_through_the_sampled_levels() -> None:
    # Three steps in, a five-step cycle adds a token to q: its first covering pair is at
    # levels 3 and 8, neither a multiple of the stride nor a parent; the pair at levels 8
    # and 13 is, and it proves the net unbounded.
    names = ["s0", "s1", "s2", "c0", "c1", "c2", "c3", "c4"]
    pre = {f"t{i}": [names[i]] for i in range(8)}
    post = {f"t{i}": [names[i + 1]] for i in range(7)} | {"t7": ["c0", "q"]}
    net = Net.from_arcs(pre=pre, post=post, initial={"s0": 1})
    assert _explore._COVER_STRIDE == 8
    s = _explore.search(net, Budget.of(), cover=True)
    assert s.rep.kind == "packed" and s.hit is not None and s.hit.kind == "cover"
    assert s.hit.level == 13 and s.hit.ancestor is not None and s.hit.ancestor[0] == 8
    assert explore(net).bounded is False
    r = check_bounded(net, 2)
    assert r.violated and r.trace is not None and max(r.trace.final) == 3
    assert fire_sequence(net, r.trace.transitions) == r.trace.final


def test_guessed_fields_widen_when_a_count_outgrows_them() -> None:
    # No invariant bounds this net (mint could add to p, were `never` ever marked), so the
    # fields are guessed; q's first one (6 bits) overflows at 64 tokens and is doubled.
    net = Net.from_arcs(pre={"move": ["p"]}, post={"move": ["q"], "mint": ["p"]},
                        read={"mint": ["never"]}, initial={"p": 200})
    s = _explore.search(net, Budget.of(), cover=True)
    assert isinstance(s.rep, _markings._Packed) and not s.rep.proven
    assert s.rep.field_bits[net.place_id("q")] == 12 and s.complete
    space = explore(net)
    assert (space.states, space.max_tokens, space.bounded) == (201, 200, True)
    assert (space.states, space.edges, space.deadlocks, space.max_tokens) == naive(net)


def test_source_transition_is_unbounded() -> None:
    space = explore(Net.from_arcs(post={"make": ["p"]}))
    assert space.bounded is False and space.states == 2


def test_max_states_is_inconclusive_with_the_numbers_reached() -> None:
    space = explore(toggles(6), max_states=20)
    assert not space.complete and space.states == 20
    assert space.reason is not None and "max_states=20" in space.reason
    assert space.safe is None and space.bounded is None
    assert explore(toggles(3), max_states=8).complete


def test_timeout_is_inconclusive() -> None:
    space = explore(toggles(22), timeout=0.05)
    assert not space.complete and 0 < space.states < 2**22
    assert space.reason is not None and "timeout" in space.reason


def test_memory_ceiling_is_inconclusive() -> None:
    space = explore(toggles(16), max_memory=20_000)
    assert not space.complete and space.states < 2**16
    assert space.reason is not None and "max_memory" in space.reason
    assert space.peak_bytes > 20_000


def test_memory_is_measured_from_the_resident_size(monkeypatch: pytest.MonkeyPatch) -> None:
    # The arrays of a 2**12-state search are a few kilobytes; a process whose resident size
    # grows by 64 MiB per look must still stop at a 100 MiB budget.
    # (Every look reads it here; see the next test for how often a search reads it.)
    grown = iter(range(0, 1 << 40, 64 << 20))
    monkeypatch.setattr(_explore, "resident_bytes", lambda: next(grown))
    monkeypatch.setattr(_explore, "_READ_EVERY", 0.0)
    space = explore(toggles(12), max_memory=100 << 20)
    assert not space.complete
    assert space.reason is not None and "max_memory=104857600 bytes reached" in space.reason
    assert space.peak_bytes > 100 << 20


def test_the_resident_size_is_read_as_the_arrays_grow(monkeypatch: pytest.MonkeyPatch) -> None:
    # Reading it cost as much as expanding a small level (Raft-PT-02: 21 reads, 7% of its
    # search).  Now it is read at the start, when the arrays grew by _READ_GROWN bytes
    # since the last read, and at the end; in between the last growth read counts on top.
    reads: list[int] = []

    def resident() -> int:
        reads.append(len(reads))
        return (8 << 20) * len(reads)  # 8 MiB more at each read

    monkeypatch.setattr(_explore, "resident_bytes", resident)
    monkeypatch.setattr(_explore, "_READ_EVERY", 1e9)
    small = explore(toggles(12))  # a few kilobytes of arrays, 13 levels
    assert small.complete and len(reads) == 2  # the start and the end
    assert small.peak_bytes == 8 << 20
    reads.clear()
    monkeypatch.setattr(_explore, "_READ_GROWN", 1)
    again = explore(toggles(12))
    assert again.complete and len(reads) > 2  # at each look the arrays grew


def test_a_tiny_memory_budget_leaves_a_deadlock_check_inconclusive() -> None:
    r = check_deadlock(toggles(16), por=False, max_memory=4096)
    assert r.inconclusive and r.reason is not None and "max_memory=4096 bytes" in r.reason


def test_the_default_memory_budget_is_a_safe_share_of_what_is_available() -> None:
    assert 0 < default_max_memory() <= _budget._available_bytes() * 0.6


def test_bad_budgets_are_refused() -> None:
    net = toggles(1)
    with pytest.raises(CheckError, match="max_states=0"):
        explore(net, max_states=0)
    with pytest.raises(CheckError, match="timeout=-1"):
        explore(net, timeout=-1)
    with pytest.raises(CheckError, match="max_memory='a lot'"):
        explore(net, max_memory="a lot")  # type: ignore[arg-type]
    assert Budget.of().max_memory == pytest.approx(default_max_memory(), rel=0.5)


@pytest.mark.parametrize("n, tokens", [(40, 1), (40, 2), (70, 2)])
def test_more_than_64_places_uses_several_words(n: int, tokens: int) -> None:
    net = ring(n, tokens)
    space = explore(net)
    assert space.method == "bits" and space.complete and space.safe
    assert (space.states, space.edges, space.deadlocks, space.max_tokens) == naive(net)


def test_progress_goes_to_stderr_when_asked(capsys: pytest.CaptureFixture[str]) -> None:
    explore(toggles(4), progress=True)
    err = capsys.readouterr().err
    assert "states/s" in err and "frontier" in err and "(done)" in err
    explore(toggles(4))
    assert capsys.readouterr().err == ""


def test_reachability_graph_edges_are_firings() -> None:
    net = Net.from_arcs(pre={"t": ["p"], "u": ["q"], "v": ["q"]},
                        post={"t": ["q"], "u": ["r"], "v": ["s"]}, initial={"p": 1})
    g = reachability_graph(net)
    assert len(g) == 4 and g.complete and g.initial == 0
    assert g.marking(0) == net.initial
    assert len(g.sources) == g.space.edges == 3
    assert g.edges.shape == (3, 3) and g.edges[:, 0].tolist() == g.sources.tolist()
    for s, t, d in zip(g.sources, g.transitions, g.targets, strict=True):
        assert fire(net, g.marking(int(s)), int(t)) == g.marking(int(d))
    assert list(g.depth) == [0, 1, 2, 2]
    assert sorted(g.deadlocks().tolist()) == [2, 3]
    assert g.index(net.marking({"r": 1})) in (2, 3)
    assert g.index(net.marking({"p": 2})) is None
    assert g.successors(1) == [(1, g.index(net.marking({"r": 1}))),
                               (2, g.index(net.marking({"s": 1})))]
    nxg = g.to_networkx()
    assert isinstance(nxg, nx.MultiDiGraph)
    assert nxg.number_of_nodes() == 4 and nxg.number_of_edges() == 3
    assert {d["label"] for _, _, d in nxg.edges(data=True)} == {"t", "u", "v"}


def test_reachability_graph_of_a_count_net() -> None:
    net = Net.from_arcs(pre={"a": {"p": 2}, "b": ["q"]}, post={"a": ["q"], "b": ["p"]},
                        initial={"p": 3})
    g = reachability_graph(net)
    assert g.space.method == "packed"
    assert len(g) == naive(net)[0]
    for s, t, d in zip(g.sources, g.transitions, g.targets, strict=True):
        assert fire(net, g.marking(int(s)), int(t)) == g.marking(int(d))


def test_partial_reachability_graph_keeps_only_stored_states() -> None:
    g = reachability_graph(toggles(5), max_states=10)
    assert not g.complete and len(g) == 10
    assert int(g.targets.max()) < 10


def test_reachability_graph_too_big_for_the_ceiling_is_inconclusive() -> None:
    whole = reachability_graph(toggles(14))
    g = reachability_graph(toggles(14), max_memory=4_000_000)
    assert not g.complete and "max_memory=4000000" in (g.space.reason or "")
    assert "depth" in (g.space.reason or "")
    # the states kept are the shallowest levels, with every edge between them
    assert 1 <= len(g) < len(whole)
    assert int(g.depth.max()) < int(whole.depth.max())
    assert np.array_equal(g.markings, whole.markings[: len(g)])
    inside = whole.targets < len(g)
    inside &= whole.sources < len(g)
    assert np.array_equal(g.targets, whole.targets[inside])


def test_index_finds_every_stored_marking_and_nothing_else() -> None:
    g = reachability_graph(toggles(6))
    for i in range(len(g)):
        assert g.index(g.marking(i)) == i
    assert g.index([2] + [0] * 11) is None
    assert g.index([0] * 5) is None  # another length
    assert g.index([0.5] * 12) is None


def test_depths_are_shortest_distances() -> None:
    net = ring(6, 2)
    g = reachability_graph(net)
    dist = nx.single_source_shortest_path_length(nx.DiGraph(
        list(zip(g.sources.tolist(), g.targets.tolist(), strict=True))), 0)
    assert all(dist[i] == g.depth[i] for i in range(len(g)))


def test_every_marking_of_a_small_product_is_found() -> None:
    net = toggles(3)
    g = reachability_graph(net)
    found = {tuple(g.marking(i)) for i in range(len(g))}
    expected = {tuple(x for bit in bits for x in ((1, 0) if bit == 0 else (0, 1)))
                for bits in itertools.product((0, 1), repeat=3)}
    assert found == expected


def test_hash_collisions_restart_on_byte_keys(monkeypatch: pytest.MonkeyPatch) -> None:
    # Every row hashes to 0: the first duplicate-looking pair of different rows is a
    # collision, and the search must still count exactly (on byte keys).
    original = _markings._Hashed.keys

    def constant_hash(self: _markings._Hashed, rows: object) -> object:
        keys = original(self, rows)  # type: ignore[arg-type]
        keys[:, 0] = 0
        return keys

    monkeypatch.setattr(_markings._Hashed, "keys", constant_hash)
    net = ring(40, 2)
    space = explore(net)
    assert space.complete and (space.states, space.edges) == naive(net)[:2]
    assert isinstance(_explore.search(net, Budget.of()).rep.keying, _markings._Bytes)
    weighted = Net.from_arcs(pre={"a": {"p": 2}, "b": ["q"]}, post={"a": ["q"], "b": ["p"]},
                             initial={"p": 3})
    assert explore(weighted).states == naive(weighted)[0]


# -- the multi-word bitset expansion: the sparse per-transition method equals the table -------


def _wide_net(seed: int, places: int, transitions: int) -> Net:
    rng = np.random.default_rng(seed)
    names = [f"p{i}" for i in range(places)]
    pre, post = {}, {}
    for t in range(transitions):
        pre[f"t{t}"] = [names[i] for i in rng.choice(places, size=rng.integers(0, 3),
                                                      replace=False)]
        post[f"t{t}"] = [names[i] for i in rng.choice(places, size=rng.integers(0, 3),
                                                       replace=False)]
    return Net.from_arcs(pre=pre, post=post, places=names, initial={names[0]: 1})


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(65, 200), st.integers(1, 40))
def test_sparse_expansion_equals_the_table(seed: int, places: int, transitions: int) -> None:
    net = _wide_net(seed, places, transitions)
    bits = _markings._Bits(net)
    rng = np.random.default_rng(seed)
    rows = rng.integers(0, 2**63, size=(700, bits.width), dtype=np.uint64)
    rows &= rng.integers(0, 2**63, size=rows.shape, dtype=np.uint64)  # sparser markings
    table = bits._expand_table(rows)
    sparse = bits._expand_sparse(rows, ordered=True)
    for name in ("source", "transition", "successors", "clash", "fired", "dead"):
        assert np.array_equal(getattr(table, name), getattr(sparse, name)), name
    loose = bits._expand_sparse(rows, ordered=False)
    assert sorted(zip(loose.source.tolist(), loose.transition.tolist(), strict=True)) == list(
        zip(table.source.tolist(), table.transition.tolist(), strict=True))


def test_bounding_the_pending_keys_changes_no_count(monkeypatch: pytest.MonkeyPatch) -> None:
    spec = importlib.util.spec_from_file_location(
        "forkjoin", Path(__file__).resolve().parents[2] / "benchmarks" / "forkjoin.py")
    if spec is None or spec.loader is None:
        raise AssertionError("benchmarks/forkjoin.py cannot be imported")
    forkjoin = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(forkjoin)
    net = forkjoin.forkjoin(4)
    before = explore(net, progress=False)
    monkeypatch.setattr(_explore, "_PENDING_KEYS", 100)
    after = explore(net, progress=False)
    assert (after.states, after.edges, after.deadlocks, after.levels) == (
        before.states, before.edges, before.deadlocks, before.levels)
    assert before.states == 4823


# -- counts beyond int64: refused, never wrapped -----------------------------------------------


def test_counts_beyond_int64_are_refused_with_the_limit() -> None:
    big = Net.from_arcs(pre={"t": ["p"]}, initial={"p": 2**64})
    with pytest.raises(CheckError, match=r"place 'p' starts with 18446744073709551616 tokens; "
                                         r"the explorer counts tokens up to 9223372036854775807"):
        explore(big)
    heavy = Net.from_arcs(pre={"t": {"p": 2**63}}, initial={"p": 2})
    with pytest.raises(CheckError, match=r"weighs 9223372036854775808; the explorer counts"):
        explore(heavy)


def test_a_count_that_would_pass_int64_stops_the_search() -> None:
    grow = Net.from_arcs(pre={"t": ["p"]}, post={"t": {"p": 2}}, initial={"p": 2**63 - 1})
    with pytest.raises(CheckError, match=r"place 'p' would hold more than 9223372036854775807 "
                                         r"tokens \(2\*\*63 - 1\), the most the explorer"):
        explore(grow)
