"""Structural place bounds (petriflow/check/_bounds.py): sound on every net they bound."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.check._bounds import structural_bounds
from petriflow.nets import Net
from tests.oracle import breadth_first
from tests.properties.strategies import nets
from tests.properties.test_explore import LIMIT


def test_a_conserving_net_is_bounded_by_its_token_count() -> None:
    net = Net.from_arcs(pre={"go": ["a"], "back": ["b"]}, post={"go": ["b"], "back": ["a"]},
                        initial={"a": 3})
    assert structural_bounds(net) == (3, 3)


def test_weights_need_a_weighted_invariant() -> None:
    # 2 a <-> b: the invariant a + 2 b bounds a by 4 and b by 2.
    net = Net.from_arcs(pre={"pair": {"a": 2}, "split": ["b"]},
                        post={"pair": ["b"], "split": {"a": 2}}, initial={"a": 4})
    assert structural_bounds(net) == (4, 2)


def test_a_net_that_can_grow_has_no_bounds() -> None:
    assert structural_bounds(Net.from_arcs(post={"make": ["p"]})) is None


def test_tightening_gives_each_place_its_own_bound() -> None:
    # One invariant over all places bounds each by 41; per place, idle + busy and
    # idle + held bound three of them by 1.
    net = Net.from_arcs(pre={"take": ["idle", "pool"], "give": ["busy", "held"]},
                        post={"take": ["busy", "held"], "give": ["idle", "pool"]},
                        initial={"idle": 1, "pool": 40})
    assert structural_bounds(net, tighten_above_bits=0) == (1, 40, 1, 1)
    assert structural_bounds(net) == (41, 41, 41, 41)


@settings(max_examples=150, deadline=None)
@given(nets(max_tokens=5), st.booleans())
def test_no_reachable_marking_exceeds_its_bounds(net: Net, tighten: bool) -> None:
    bounds = structural_bounds(net, tighten_above_bits=0 if tighten else 64)
    reach = breadth_first(net, LIMIT)
    if bounds is None or reach is None:
        return
    for marking in reach:
        assert all(n <= b for n, b in zip(marking, bounds, strict=True)), (marking, bounds)
