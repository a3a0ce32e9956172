"""Properties of the net core over random nets: the state equation, the two marking
representations, and nets as values."""

from __future__ import annotations

import pickle

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.nets import (
    Marking,
    Net,
    NetBuilder,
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
from tests.properties.strategies import firing_sequences, nets, safe_nets

SETTINGS = settings(max_examples=100, deadline=None)


def rebuild(net: Net) -> Net:
    """The same net built again through the builder, from its public parts only."""
    builder = NetBuilder(net.name)
    for place, tokens in zip(net.places, net.initial, strict=True):
        builder.place(place.name, tokens=tokens, role=place.role, element=place.element,
                      logical=place.logical, colour=place.colour)
    for t in net.transitions:
        builder.transition(t.name, role=t.role, element=t.element, logical=t.logical,
                           colour=t.colour)
    for arc in net.arcs():
        if arc.kind == "read":
            builder.read_arc(arc.source, arc.target, arc.weight)
        else:
            builder.arc(arc.source, arc.target, arc.weight)
    return builder.build()


@st.composite
def nets_and_sequences(draw: st.DrawFn, net_strategy: st.SearchStrategy[Net]) -> tuple[
    Net, tuple[str, ...]
]:
    net = draw(net_strategy)
    return net, draw(firing_sequences(net))


@SETTINGS
@given(nets_and_sequences(nets()))
def test_marking_after_a_sequence_is_the_state_equation(case: tuple[Net, tuple[str, ...]]) -> None:
    net, sequence = case
    counts = np.zeros(len(net.transitions), dtype=np.int64)
    for name in sequence:
        counts[net.transition_id(name)] += 1
    expected = np.asarray(net.initial) + incidence_matrix(net) @ counts
    assert list(fire_sequence(net, sequence)) == expected.tolist()


@SETTINGS
@given(nets_and_sequences(nets()))
def test_enabling_is_the_need_matrix_and_firing_never_goes_negative(
    case: tuple[Net, tuple[str, ...]],
) -> None:
    net, sequence = case
    marking = net.initial
    for name in (*sequence, None):
        m = np.asarray(marking)
        for t in range(len(net.transitions)):
            assert is_enabled(net, marking, t) == bool(np.all(m >= net.need_matrix[t]))
        assert all(n >= 0 for n in marking)
        if name is not None:
            marking = fire(net, marking, name)


@SETTINGS
@given(nets_and_sequences(safe_nets()))
def test_safe_nets_stay_safe(case: tuple[Net, tuple[str, ...]]) -> None:
    net, sequence = case
    marking = net.initial
    assert net.is_ordinary and marking.is_safe()
    for name in sequence:
        marking = fire(net, marking, name)
        assert marking.is_safe()


@SETTINGS
@given(nets_and_sequences(safe_nets()))
def test_bitsets_and_markings_agree_on_every_step(case: tuple[Net, tuple[str, ...]]) -> None:
    net, sequence = case
    marking, bits = net.initial, to_bits(net, net.initial)
    for name in (*sequence, None):
        assert from_bits(net, bits) == marking
        assert to_bits(net, marking) == bits
        general = tuple(net.transition_id(t) for t in enabled(net, marking))
        assert enabled_bits(net, bits) == general
        if name is not None:
            marking, bits = fire(net, marking, name), fire_bits(net, bits, name)


@SETTINGS
@given(nets())
def test_a_net_is_a_value(net: Net) -> None:
    again = rebuild(net)
    assert again == net and hash(again) == hash(net)
    assert {net: 1}[again] == 1
    copy = pickle.loads(pickle.dumps(net))
    assert copy == net and hash(copy) == hash(net)
    assert copy.pre_bits == net.pre_bits
    assert np.array_equal(copy.incidence, net.incidence)


@SETTINGS
@given(nets(), st.data())
def test_with_initial_makes_a_new_value(net: Net, data: st.DataObject) -> None:
    counts = data.draw(st.lists(st.integers(0, 5), min_size=len(net.places),
                                max_size=len(net.places)))
    before = net.initial
    other = net.with_initial(counts)
    assert other.initial == Marking(counts)
    assert net.initial == before
    assert (other == net) == (tuple(counts) == tuple(before))
    assert other.pre == net.pre and other.places == net.places
    assert net.with_initial(net.initial) == net
