"""Tests of petriflow/nets/_firing.py: the token game, the incidence matrix, bitsets."""

from __future__ import annotations

import pytest

from petriflow.errors import FiringError, NetError
from petriflow.nets import (
    Marking,
    Net,
    Transition,
    enabled,
    enabled_bits,
    fire,
    fire_bits,
    fire_sequence,
    from_bits,
    incidence_matrix,
    is_enabled,
    to_bits,
)


def guarded() -> Net:
    """``go`` consumes ``p`` (weight 2) and reads ``guard``; ``back`` returns the tokens."""
    return Net.from_arcs(
        pre={"go": {"p": 2}, "back": ["q"]},
        post={"go": ["q"], "back": {"p": 2}},
        read={"go": ["guard"]},
        initial={"p": 2, "guard": 1},
    )


def ring() -> Net:
    """A 1-safe ring a -> b -> c -> a with a read arc of ``b`` on ``flag``."""
    return Net.from_arcs(
        pre={"ab": ["a"], "bc": ["b"], "ca": ["c"], "raise": ["down"], "lower": ["flag"]},
        post={"ab": ["b"], "bc": ["c"], "ca": ["a"], "raise": ["flag"], "lower": ["down"]},
        read={"bc": ["flag"]},
        initial={"a": 1, "down": 1},
    )


# -- enabling --------------------------------------------------------------------------------


def test_enabling_needs_consumed_and_read_tokens() -> None:
    net = guarded()
    assert is_enabled(net, net.initial, "go")
    assert not is_enabled(net, net.marking({"p": 1, "guard": 1}), "go")
    assert not is_enabled(net, net.marking({"p": 2}), "go")
    assert not is_enabled(net, net.initial, "back")


def test_enabled_lists_transitions_in_net_order() -> None:
    net = ring()
    assert enabled(net, net.initial) == (Transition("ab"), Transition("raise"))
    assert enabled(net, net.marking()) == ()


def test_transitions_by_name_index_or_value() -> None:
    net = guarded()
    assert is_enabled(net, net.initial, 0) and is_enabled(net, net.initial, Transition("go"))


# -- firing ----------------------------------------------------------------------------------


def test_firing_moves_weighted_tokens_and_keeps_read_ones() -> None:
    net = guarded()
    after = fire(net, net.initial, "go")
    assert net.describe_marking(after) == {"q": 1, "guard": 1}
    assert net.describe_marking(fire(net, after, "back")) == {"p": 2, "guard": 1}
    assert isinstance(after, Marking)


def test_read_and_consume_on_one_place_need_the_larger_weight_and_take_the_consumed() -> None:
    net = Net.from_arcs(pre={"t": {"p": 1}}, read={"t": {"p": 3}}, initial={"p": 3})
    assert fire(net, net.initial, "t") == Marking((2,))
    assert not is_enabled(net, (2,), "t")


def test_a_self_loop_needs_its_token_and_puts_it_back() -> None:
    net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["p"]}, initial={"p": 1})
    assert fire(net, net.initial, "t") == net.initial
    assert not is_enabled(net, (0,), "t")


def test_a_source_transition_is_always_enabled() -> None:
    net = Net.from_arcs(post={"make": ["p"]})
    assert fire_sequence(net, ["make"] * 4) == Marking((4,))


def test_firing_a_disabled_transition_names_the_empty_pre_place() -> None:
    net = guarded()
    with pytest.raises(FiringError, match="place 'q' holds 0 tokens, it needs 1") as info:
        fire(net, net.initial, "back")
    assert (info.value.transition, info.value.place, info.value.element) == ("back", "q", "back")


def test_firing_a_disabled_transition_names_the_short_weighted_place() -> None:
    net = guarded()
    with pytest.raises(FiringError, match="place 'p' holds 1 tokens, it needs 2") as info:
        fire(net, net.marking({"p": 1, "guard": 1}), "go")
    assert info.value.place == "p"


def test_firing_a_disabled_transition_names_the_empty_read_place() -> None:
    net = guarded()
    with pytest.raises(FiringError, match="place 'guard' holds 0 tokens") as info:
        fire(net, net.marking({"p": 2}), "go")
    assert (info.value.transition, info.value.place) == ("go", "guard")
    assert isinstance(info.value, NetError) and isinstance(info.value, ValueError)


def test_fire_sequence_from_the_initial_or_a_given_marking() -> None:
    net = ring()
    assert fire_sequence(net, []) == net.initial
    assert net.describe_marking(fire_sequence(net, ["ab", "raise", "bc"])) == {"c": 1, "flag": 1}
    assert fire_sequence(net, ["ca"], net.marking(["c"])) == net.marking(["a"])


def test_fire_sequence_stops_at_the_first_disabled_step() -> None:
    with pytest.raises(FiringError) as info:
        fire_sequence(ring(), ["ab", "bc"])
    assert (info.value.transition, info.value.place) == ("bc", "flag")


@pytest.mark.parametrize(
    "call",
    [
        lambda net: fire(net, (1, 0), "ab"),
        lambda net: is_enabled(net, (1,) * 6, "ab"),
        lambda net: enabled(net, ()),
        lambda net: to_bits(net, (1, 0, 0)),
    ],
    ids=["fire", "is_enabled", "enabled", "to_bits"],
)
def test_markings_of_the_wrong_length_are_refused(call: object) -> None:
    with pytest.raises(NetError, match="has 5 counts"):
        call(ring())  # type: ignore[operator]


def test_unknown_transitions_are_refused_by_name() -> None:
    with pytest.raises(NetError, match="no transition 'abc'") as info:
        fire(ring(), ring().initial, "abc")
    assert info.value.element == "abc"


# -- the incidence matrix ----------------------------------------------------------------------


def test_incidence_matrix_is_post_minus_pre_without_read_arcs() -> None:
    net = guarded()
    c = incidence_matrix(net)
    assert c.shape == (3, 2)
    assert c.tolist() == [[-2, 2], [1, -1], [0, 0]]
    assert (c == net.post_matrix.T - net.pre_matrix.T).all()


# -- bitsets -----------------------------------------------------------------------------------


def test_bits_round_trip() -> None:
    net = ring()
    assert to_bits(net, net.initial) == 0b01001
    assert from_bits(net, 0b01001) == net.initial
    assert from_bits(net, 0) == net.marking()


def test_enabled_and_fire_bits_follow_the_general_game() -> None:
    net = ring()
    bits = to_bits(net, net.initial)
    assert enabled_bits(net, bits) == (0, 3)
    bits = fire_bits(net, bits, "ab")
    assert enabled_bits(net, bits) == (3,)  # bc waits for the flag it reads
    bits = fire_bits(net, bits, "raise")
    assert enabled_bits(net, bits) == (1, 4)
    bits = fire_bits(net, bits, "bc")
    assert from_bits(net, bits) == fire_sequence(net, ["ab", "raise", "bc"])


def test_fire_bits_refuses_a_disabled_transition_like_fire() -> None:
    net = ring()
    with pytest.raises(FiringError) as info:
        fire_bits(net, to_bits(net, net.initial), "bc")
    assert info.value.place == "b"


def test_fire_bits_refuses_a_second_token() -> None:
    net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, initial={"p": 1, "q": 1})
    with pytest.raises(NetError, match="second token on place 'q'") as info:
        fire_bits(net, to_bits(net, net.initial), "t")
    assert info.value.element == "q"


def test_producing_into_a_read_place_is_a_second_token() -> None:
    net = Net.from_arcs(read={"t": ["p"]}, post={"t": ["p"]}, initial={"p": 1})
    with pytest.raises(NetError, match="second token on place 'p'"):
        fire_bits(net, to_bits(net, net.initial), "t")


def test_bitsets_refuse_counts_above_one() -> None:
    net = guarded()
    with pytest.raises(NetError, match="place 'p' holds 2 tokens") as info:
        to_bits(net, net.initial)
    assert info.value.element == "p"


def test_bitsets_refuse_bits_beyond_the_places() -> None:
    with pytest.raises(NetError, match="beyond the 5 places"):
        from_bits(ring(), 1 << 5)
    with pytest.raises(NetError, match="beyond"):
        from_bits(ring(), -1)


@pytest.mark.parametrize(
    "call", [lambda net: enabled_bits(net, 0), lambda net: fire_bits(net, 0, "go")],
    ids=["enabled_bits", "fire_bits"],
)
def test_bitsets_refuse_weighted_nets(call: object) -> None:
    with pytest.raises(NetError, match="arc weights above 1"):
        call(guarded())  # type: ignore[operator]


# -- defects found in review, fixed; these pin the fixes ------------------------------------


@pytest.mark.parametrize("marking", [(1.5, 0), (1, -1)], ids=["float", "negative"])
def test_markings_with_bad_counts_are_refused(marking: tuple[float, ...]) -> None:
    net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]})
    with pytest.raises(NetError) as info:
        fire(net, marking, "t")
    assert not isinstance(info.value, FiringError)


def test_to_bits_refuses_negative_counts() -> None:
    with pytest.raises(NetError):
        to_bits(Net.from_arcs(places=["p", "q"]), (-1, 0))
