"""petriflow.check._reduce: the reduced graph is branching bisimilar to the full one."""

from __future__ import annotations

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from petriflow.check import (
    LTS,
    TAU,
    ReachabilityGraph,
    Verdict,
    branching_bisimilar,
    lts_from_net,
    reachability_graph,
    reduced_graph,
    trace_equivalent,
)
from petriflow.check._confluence import (
    Confluence,
    Exclusion,
    confluent_graph,
    confluent_transitions,
    expand_path,
)
from petriflow.compile import compile_graph, fsm_to_afg
from petriflow.equiv import check_fsm_equivalence
from petriflow.errors import CheckError
from petriflow.graph import FSM, Event, Graph, Input, Node, Output
from petriflow.nets import Net, fire_sequence
from tests.properties.strategies import nets, safe_nets
from tests.properties.test_fsm_equivalence import fsms


def _labels(draw: st.DrawFn, net: Net) -> dict[str, str]:
    """A random observation: some transitions visible, under one of two labels."""
    return {t.name: draw(st.sampled_from(["a", "b"])) for t in net.transitions
            if draw(st.booleans())}


def _compare(net: Net, observe: dict[str, str]) -> None:
    full = lts_from_net(net, observe, max_states=3_000)
    assume(full.complete)
    reduced = lts_from_net(net, observe, reduce=True, max_states=3_000)
    assert reduced.complete and reduced.n_states <= full.n_states
    answer = branching_bisimilar(full, reduced)
    assert answer.holds, answer.details


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_random_safe_nets_keep_their_branching_behaviour(data: st.DataObject) -> None:
    net = data.draw(safe_nets(max_components=4, max_transitions=6))
    _compare(net, _labels(data.draw, net))


@settings(max_examples=100, deadline=None)
@given(st.data())
def test_random_weighted_nets_keep_their_branching_behaviour(data: st.DataObject) -> None:
    net = data.draw(nets(max_places=4, max_transitions=5, max_weight=2, max_tokens=2))
    _compare(net, _labels(data.draw, net))


@settings(max_examples=6, deadline=None)
@given(fsms())
def test_compiled_afgs_keep_their_branching_behaviour(fsm: object) -> None:
    net = compile_graph(fsm_to_afg(fsm), colours=True)  # type: ignore[arg-type]
    seen = {t.name: t.name.partition("/")[0] for t in net.transitions
            if "/fire[" in t.name and "active]" in t.name}
    _compare(net, seen)


def _loops(n: int, visible: bool = True) -> Net:
    """``n`` independent two-step internal loops, and one visible step."""
    pre = {f"a{i}": [f"p{i}"] for i in range(n)} | {f"b{i}": [f"q{i}"] for i in range(n)}
    post = {f"a{i}": [f"q{i}"] for i in range(n)} | {f"b{i}": [f"p{i}"] for i in range(n)}
    if visible:
        pre["go"], post["go"] = ["r"], ["s"]
    return Net.from_arcs(pre=pre, post=post,
                         initial={**{f"p{i}": 1 for i in range(n)}, "r": 1})


def test_idle_loops_of_independent_components_are_not_interleaved() -> None:
    net = _loops(10)
    internal = [t for t, tr in enumerate(net.transitions) if tr.name != "go"]
    graph = reduced_graph(net, internal)
    assert len(graph) == 2 and graph.complete  # instead of 2 * 2^10
    assert [net.transitions[t].name for t in graph.transitions] == ["go"]
    assert graph.space.method == "explicit+por(branching)"


def test_a_visible_loop_step_is_explored_in_full() -> None:
    net = _loops(2, visible=False)
    names = [t.name for t in net.transitions]
    graph = reduced_graph(net, [names.index(n) for n in ("a0", "b0")])  # loop 1 is seen
    assert len(graph) == len(reachability_graph(net)) // 2  # loop 0 idles, loop 1 does not


def test_a_cycle_of_internal_steps_never_hides_a_visible_choice() -> None:
    # p -> q -> p internally, while "go" waits on r; the proviso keeps "go" reachable
    net = Net.from_arcs(pre={"t": ["p"], "u": ["q"], "go": ["r", "q"]},
                        post={"t": ["q"], "u": ["p"], "go": ["s", "q"]},
                        initial={"p": 1, "r": 1})
    full = lts_from_net(net, {"go": "go"})
    reduced = lts_from_net(net, {"go": "go"}, reduce=True)
    assert "go" in reduced.visible_labels
    assert branching_bisimilar(full, reduced).holds


def test_internal_steps_that_decide_something_stay_branching() -> None:
    # tau.a + b: the internal step discards b and must stay (it is not inert)
    net = Net.from_arcs(pre={"t": ["p"], "a": ["q"], "b": ["p"]},
                        post={"t": ["q"], "a": ["r"], "b": ["s"]}, initial={"p": 1})
    reduced = lts_from_net(net, {"a": "a", "b": "b"}, reduce=True)
    assert sorted(label for _, label, _ in reduced.transitions()) == ["a", "b", TAU]


def test_budgets_and_bad_arguments() -> None:
    net = _loops(3)
    visible_only = [t for t, tr in enumerate(net.transitions) if tr.name == "go"]
    cut = reduced_graph(net, visible_only, max_states=5)  # nothing internal: no reduction
    assert not cut.complete and cut.space.reason == "max_states=5 reached" and len(cut) == 5
    assert all(d < 5 for d in cut.targets)
    with pytest.raises(CheckError, match="invisible names transition 99"):
        reduced_graph(net, [99])
    with pytest.raises(CheckError, match="max_states must be an int > 0"):
        reduced_graph(net, [], max_states=0)


# -- tau-confluence (petriflow.check._confluence) -----------------------------------------

def _confluent_lts(net: Net, observe: dict[str, str]) -> tuple[LTS, ReachabilityGraph,
                                                              Confluence]:
    names = [t.name for t in net.transitions]
    table = {TAU: 0}
    codes = [table.setdefault(observe[n], len(table)) if n in observe else 0 for n in names]
    invisible = [t for t, c in enumerate(codes) if c == 0]
    graph, confluence = confluent_graph(net, invisible, max_states=3_000)
    lts = LTS(len(graph), 0, graph.sources, [codes[t] for t in graph.transitions.tolist()],
              graph.targets, tuple(table), complete=graph.complete)
    return lts, graph, confluence


def _replays(net: Net, graph: ReachabilityGraph, confluence: Confluence) -> None:
    """The firings behind a path to every state of the reduced graph fire on the net and
    end in the state's marking."""
    parent: dict[int, tuple[int, int]] = {}
    for s, t, d in zip(graph.sources.tolist(), graph.transitions.tolist(),
                       graph.targets.tolist(), strict=True):
        if d and d not in parent:
            parent[d] = (s, t)
    for state in range(len(graph)):
        path, at = [], state
        while at:
            at, t = parent[at]
            path.append(t)
        fired, cut = expand_path(confluence, path[::-1])
        assert tuple(fire_sequence(net, fired)) == tuple(graph.marking(state))
        assert all(confluence.mask >> t & 1 for t in fired[cut:])  # bookkeeping only


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_confluence_keeps_the_branching_behaviour_of_random_safe_nets(
        data: st.DataObject) -> None:
    net = data.draw(safe_nets())
    observe = _labels(data.draw, net)
    full = lts_from_net(net, observe, max_states=3_000)
    assume(full.complete)
    reduced, graph, confluence = _confluent_lts(net, observe)
    assert reduced.complete and reduced.n_states <= full.n_states
    for decide in (branching_bisimilar, trace_equivalent):
        answer = decide(full, reduced)
        assert answer.holds, answer.details
    _replays(net, graph, confluence)


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_confluence_keeps_the_branching_behaviour_of_random_weighted_nets(
        data: st.DataObject) -> None:
    net = data.draw(nets(max_weight=2))
    observe = _labels(data.draw, net)
    full = lts_from_net(net, observe, max_states=300)
    assume(full.complete)
    reduced, graph, confluence = _confluent_lts(net, observe)
    assume(reduced.complete)
    answer = branching_bisimilar(full, reduced)
    assert answer.holds, answer.details
    _replays(net, graph, confluence)


def test_a_confluent_step_is_one_whose_rivals_are_never_enabled_with_it() -> None:
    # c/i[B] and c/i[⊥] both take c/enabled, but need different colours of c/in, which
    # a place invariant proves exclusive: both are confluent
    g, fsm = _sdf_with_maybe()
    net = compile_graph(g, colours=True)
    confluent = confluent_transitions(net, range(len(net.transitions)))
    names = {net.transitions[t].name for t in confluent}
    assert {"a.out->b.x/i[B]", "a.out->b.x/i[⊥]"} <= names
    # the two colours a node's output may take are a real choice
    assert not {"a/to[B:B]", "a/to[B:⊥]"} & names
    assert fsm is g.fsms["m"]


def _sdf_with_maybe() -> tuple[Graph, FSM]:
    class A(Node):
        out = Output(int, emits="maybe")

        def process(self) -> int:
            return 0

    class B(Node):
        x = Input(int)
        go = Event(triggered_by="process")

        def process(self, x: int) -> None:
            return None

    g = Graph("maybe", level="sdf+")
    a, b = g.add(A, "a"), g.add(B, "b")
    g.connect(a.out, b.x)
    fsm = g.fsm("m", states=["one", "two"], initial="one")
    fsm.transition("one", "two", on=b.go)
    fsm.transition("two", "one", on=b.go, name="back")
    return g, fsm


def test_an_sdf_graph_with_a_maybe_output_is_proved_alike_reduced_and_not() -> None:
    g, fsm = _sdf_with_maybe()
    for equivalence in ("branching", "weak", "trace"):
        reduced = check_fsm_equivalence(fsm, g, equivalence=equivalence)
        full = check_fsm_equivalence(fsm, g, equivalence=equivalence, reduce=False)
        assert reduced.verdict is full.verdict is Verdict.HOLDS
        assert reduced.stats.states < full.stats.states


def test_a_cycle_of_confluent_steps_gets_one_representative() -> None:
    # a source feeding a sink, nothing chooses: every step is confluent and they go round
    net = Net.from_arcs(pre={"a": ["p"], "b": ["q"], "c": ["r"], "go": ["s"]},
                        post={"a": ["q"], "b": ["r"], "c": ["p"], "go": ["u"]},
                        initial={"p": 1, "s": 1})
    graph, confluence = confluent_graph(net, [0, 1, 2])
    full = lts_from_net(net, {"go": "go"})
    reduced = LTS(len(graph), 0, graph.sources,
                  [1 if t == 3 else 0 for t in graph.transitions.tolist()], graph.targets,
                  (TAU, "go"))
    assert len(graph) == 2 and branching_bisimilar(full, reduced).holds
    _replays(net, graph, confluence)


def test_exclusion_needs_a_bounding_invariant() -> None:
    net = Net.from_arcs(pre={"go": ["idle"], "back": ["busy"]},
                        post={"go": ["busy"], "back": ["idle"]}, initial={"idle": 1})
    assert Exclusion(net).exclusive({0, 1})
    assert not Exclusion(net.with_initial({"idle": 2})).exclusive({0, 1})
    assert not Exclusion(net, budget=0).exclusive({0, 1})


def test_a_cycle_of_confluent_steps_too_large_to_search_is_explored_in_full(
        monkeypatch: pytest.MonkeyPatch) -> None:
    from petriflow.check import _confluence

    monkeypatch.setattr(_confluence, "_CYCLE_STATES", 1)
    net = Net.from_arcs(pre={"a": ["p"], "b": ["q"], "c": ["r"], "go": ["s"]},
                        post={"a": ["q"], "b": ["r"], "c": ["p"], "go": ["u"]},
                        initial={"p": 1, "s": 1})
    graph, confluence = confluent_graph(net, [0, 1, 2])
    assert graph.complete and graph.space.method == "explicit"
    assert len(graph) == len(reachability_graph(net))
    _replays(net, graph, confluence)
