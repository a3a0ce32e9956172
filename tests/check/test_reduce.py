"""petriflow.check._reduce: the reduced graph is branching bisimilar to the full one."""

from __future__ import annotations

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from petriflow.check import (
    TAU,
    branching_bisimilar,
    lts_from_net,
    reachability_graph,
    reduced_graph,
)
from petriflow.compile import compile_graph, fsm_to_afg
from petriflow.errors import CheckError
from petriflow.nets import Net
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
