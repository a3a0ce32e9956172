"""``fire_prefix``: the fast re-firing of long sequences agrees with ``fire`` step by step."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.errors import FiringError, NetError
from petriflow.nets import Marking, Net, fire, fire_prefix
from tests.properties.strategies import nets, safe_nets


def _by_fire(net: Net, sequence: list[int]) -> tuple[Marking, int, str | None]:
    """The reference: ``fire`` step by step until one raises (its message)."""
    marking = Marking(net.initial)
    for i, t in enumerate(sequence):
        try:
            marking = fire(net, marking, t)
        except FiringError as error:
            return marking, i, str(error)
    return marking, len(sequence), None


@st.composite
def walks(draw: st.DrawFn, net: Net) -> list[int]:
    """Mostly enabled steps (a random walk), with an arbitrary transition now and then, so
    that sequences end both enabled and refused."""
    from petriflow.nets import enabled

    marking, steps = net.initial, []
    for _ in range(draw(st.integers(0, 30))):
        choices = [net.transition_id(t.name) for t in enabled(net, marking)]
        if choices and draw(st.integers(0, 9)) < 9:
            t = draw(st.sampled_from(choices))
        else:
            t = draw(st.integers(0, len(net.transitions) - 1))
        steps.append(t)
        try:
            marking = fire(net, marking, t)
        except FiringError:
            break
    return steps


@settings(max_examples=300, deadline=None)
@given(st.one_of(nets(), nets(max_weight=1), safe_nets()), st.data())
def test_fire_prefix_is_fire_step_by_step_and_stops_where_fire_refuses(
        net: Net, data: st.DataObject) -> None:
    sequence = data.draw(walks(net))
    expected, count, error = _by_fire(net, sequence)
    marking, fired = fire_prefix(net, net.initial, sequence)
    assert (marking, fired) == (expected, count)
    if error is not None:
        with pytest.raises(FiringError) as info:
            fire(net, marking, sequence[fired])
        assert str(info.value) == error


def test_a_second_token_leaves_the_bitsets_and_counts_on_exactly() -> None:
    # an ordinary net that is not 1-safe: "more" puts a second token on p
    net = Net.from_arcs(pre={"take": ["p"]}, post={"more": ["p"], "take": ["q"]},
                        initial={"p": 1})
    more, take = net.transition_id("more"), net.transition_id("take")
    marking, fired = fire_prefix(net, net.initial, [more, more, take, take, take, take])
    assert net.describe_marking(marking) == {"q": 3} and fired == 5


def test_long_sequences_stop_at_the_first_refusal() -> None:
    net = Net.from_arcs(pre={"go": ["a"], "back": ["b"]}, post={"go": ["b"], "back": ["a"]},
                        initial={"a": 1})
    go, back = net.transition_id("go"), net.transition_id("back")
    cycle = [go, back] * 20_000
    assert fire_prefix(net, net.initial, cycle) == (net.initial, 40_000)
    assert fire_prefix(net, net.initial, [*cycle, go, back, back, go]) == (net.initial, 40_002)
    assert fire_prefix(net, net.initial, [*cycle[:30_001], 5, go]) == \
        (net.marking({"b": 1}), 30_001)


def test_numbers_that_are_no_transition_stop_the_prefix_and_markings_are_checked() -> None:
    net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, initial={"p": 1})
    assert fire_prefix(net, net.initial, [7, 0])[1] == 0
    assert fire_prefix(net, net.initial, [-1])[1] == 0
    with pytest.raises(NetError):
        fire_prefix(net, [1], [0])  # a marking of another size
