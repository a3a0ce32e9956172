"""Tests of petriflow/nets/structure.py: structural classes and the facts ``info`` shows."""

from __future__ import annotations

import json

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given, settings

from petriflow.nets import (
    Net,
    StructuralFacts,
    is_extended_free_choice,
    is_free_choice,
    is_marked_graph,
    is_ordinary,
    is_pure,
    is_state_machine,
    structural_facts,
)
from tests.properties.strategies import nets, safe_nets

CLASSES = {
    "state_machine": is_state_machine,
    "marked_graph": is_marked_graph,
    "free_choice": is_free_choice,
    "extended_free_choice": is_extended_free_choice,
    "pure": is_pure,
}

# name: (net, the classes it belongs to)
EXAMPLES: dict[str, tuple[Net, set[str]]] = {
    "empty": (Net.from_arcs(), set(CLASSES)),
    "cycle": (
        Net.from_arcs(pre={"a": ["p"], "b": ["q"]}, post={"a": ["q"], "b": ["p"]}),
        {"state_machine", "marked_graph", "free_choice", "extended_free_choice", "pure"},
    ),
    "choice": (
        Net.from_arcs(pre={"a": ["p"], "b": ["p"]}, post={"a": ["q"], "b": ["r"]}),
        {"state_machine", "free_choice", "extended_free_choice", "pure"},
    ),
    "fork-join": (
        Net.from_arcs(pre={"fork": ["p"], "join": ["q", "r"]},
                      post={"fork": ["q", "r"], "join": ["p"]}),
        {"marked_graph", "free_choice", "extended_free_choice", "pure"},
    ),
    "shared pair": (
        Net.from_arcs(pre={"a": ["p", "q"], "b": ["p", "q"]}),
        {"extended_free_choice", "pure"},
    ),
    "asymmetric confusion": (
        Net.from_arcs(pre={"a": ["p"], "b": ["p", "q"]}),
        {"pure"},
    ),
    "self-loop": (
        Net.from_arcs(pre={"t": ["p"]}, post={"t": ["p"]}),
        {"state_machine", "marked_graph", "free_choice", "extended_free_choice"},
    ),
    "weighted cycle": (
        Net.from_arcs(pre={"a": {"p": 2}, "b": ["q"]}, post={"a": ["q"], "b": {"p": 2}}),
        {"pure"},
    ),
    # a read arc is a self-loop: t reads p, so p is in both •t and t•
    "read only": (
        Net.from_arcs(read={"t": ["p"]}),
        {"state_machine", "marked_graph", "free_choice", "extended_free_choice"},
    ),
    # t consumes q and reads p: two input places, and p's only output is t
    "read and consume": (
        Net.from_arcs(pre={"t": ["q"]}, read={"t": ["p"]}, post={"t": ["r"]}),
        {"free_choice", "extended_free_choice"},
    ),
    # a reader competes with a consumer of the same place
    "reader and consumer": (
        Net.from_arcs(pre={"take": ["p"], "look": ["q"]}, read={"look": ["p"]}),
        set(),
    ),
    # reading no more than t consumes from the same place adds nothing to the flow relation
    "read within consume": (
        Net.from_arcs(pre={"t": {"p": 1}}, read={"t": {"p": 1}}, post={"t": ["q"]}),
        {"state_machine", "free_choice", "extended_free_choice", "pure"},
    ),
}


@pytest.mark.parametrize("name", list(EXAMPLES))
def test_classes_of_small_nets(name: str) -> None:
    net, expected = EXAMPLES[name]
    found = {cls for cls, test in CLASSES.items() if test(net)}
    assert found == expected


def test_ordinary_counts_read_arc_weights() -> None:
    assert is_ordinary(EXAMPLES["read and consume"][0])
    assert not is_ordinary(Net.from_arcs(read={"t": {"p": 2}}))
    assert not is_ordinary(EXAMPLES["weighted cycle"][0])


def test_facts_of_a_small_net() -> None:
    net = Net.from_arcs(
        pre={"t": {"p": 2}, "u": ["q"]},
        post={"t": ["q"]},
        read={"u": ["r"]},
        initial={"p": 3, "r": 1},
    )
    facts = structural_facts(net)
    assert facts == StructuralFacts(
        places=3, transitions=2, consume_arcs=2, produce_arcs=1, read_arcs=1, max_weight=2,
        initial_tokens=4, marked_places=2, ordinary=False, pure=False, state_machine=False,
        marked_graph=False, free_choice=False, extended_free_choice=False,
    )
    assert facts.arcs == 4


def test_facts_as_a_json_ready_dict() -> None:
    facts = structural_facts(EXAMPLES["cycle"][0])
    as_dict = facts.as_dict()
    assert json.loads(json.dumps(as_dict)) == as_dict
    assert list(as_dict)[:3] == ["places", "transitions", "consume_arcs"]
    assert as_dict["arcs"] == 4 and as_dict["state_machine"] is True


def test_facts_of_a_net_without_arcs() -> None:
    facts = structural_facts(Net.from_arcs(places=["p"], initial={"p": 5}))
    assert (facts.max_weight, facts.arcs, facts.initial_tokens, facts.marked_places) == (0, 0, 5, 1)


def test_facts_are_frozen() -> None:
    facts = structural_facts(Net.from_arcs())
    with pytest.raises(AttributeError):
        facts.places = 3  # type: ignore[misc]


# -- against an independent formulation with matrices ---------------------------------------


def flow(net: Net) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    """``(T, P)`` boolean matrices of ``•t`` and ``t•`` with read arcs as self-loops."""
    into = net.need_matrix > 0
    out = (net.post_matrix > 0) | (net.read_matrix > net.pre_matrix)
    return into, out


def reference_classes(net: Net) -> set[str]:
    into, out = flow(net)
    found = set()
    if not (into & out).any():
        found.add("pure")
    if net.is_ordinary:
        if (into.sum(axis=1) == 1).all() and (out.sum(axis=1) == 1).all():
            found.add("state_machine")
        if (out.sum(axis=0) == 1).all() and (into.sum(axis=0) == 1).all():
            found.add("marked_graph")
        postsets = into.T  # (P, T): p• as rows
        shared = [(p1, p2) for p1 in range(len(net.places)) for p2 in range(len(net.places))
                  if (postsets[p1] & postsets[p2]).any()]
        if all(postsets[p1].sum() == 1 == postsets[p2].sum() for p1, p2 in shared if p1 != p2):
            found.add("free_choice")
        if all((postsets[p1] == postsets[p2]).all() for p1, p2 in shared):
            found.add("extended_free_choice")
    return found


@settings(max_examples=200, deadline=None)
@given(nets(max_weight=2))
def test_classes_agree_with_the_matrix_formulation(net: Net) -> None:
    assert {cls for cls, test in CLASSES.items() if test(net)} == reference_classes(net)


@settings(max_examples=100, deadline=None)
@given(safe_nets() | nets(max_weight=1))
def test_inclusions_between_classes(net: Net) -> None:
    facts = structural_facts(net)
    if facts.state_machine or facts.marked_graph:
        assert facts.free_choice
    if facts.free_choice:
        assert facts.extended_free_choice
    if facts.extended_free_choice:
        assert facts.ordinary
    loops = any(w > dict(net.pre[t]).get(p, 0)
                for t in range(len(net.transitions)) for p, w in net.read[t])
    if loops:
        assert not facts.pure
