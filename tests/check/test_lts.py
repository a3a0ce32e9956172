"""Tests of petriflow.check.lts: the LTS value, LTSs of nets, and tau reduction."""

from __future__ import annotations

import numpy as np
import pytest

from petriflow.check import LTS, TAU, branching_bisimilar, lts_from_net, tau_reduce
from petriflow.errors import CheckError
from petriflow.nets import Net


def test_from_transitions_numbers_labels_and_states() -> None:
    lts = LTS.from_transitions([(0, "b", 2), (0, "a", 1), (2, TAU, 0)])
    assert lts.n_states == 3
    assert lts.initial == 0
    assert lts.labels == (TAU, "b", "a")
    assert lts.visible_labels == ("b", "a")
    assert list(lts.transitions()) == [(0, "b", 2), (0, "a", 1), (2, TAU, 0)]
    assert lts.n_transitions == 3


def test_transitions_are_a_set() -> None:
    once = LTS.from_transitions([(0, "a", 1), (1, "b", 0)])
    twice = LTS.from_transitions([(1, "b", 0), (0, "a", 1), (0, "a", 1)])
    assert once.n_transitions == 2
    assert once == twice
    assert hash(once) == hash(twice)
    assert once != LTS.from_transitions([(0, "a", 1)], n_states=2)


def test_n_states_and_initial_can_be_given() -> None:
    lts = LTS.from_transitions([], n_states=4, initial=3)
    assert (lts.n_states, lts.initial, lts.n_transitions) == (4, 3, 0)
    assert LTS.from_transitions([]).n_states == 1


def test_lts_is_frozen() -> None:
    lts = LTS.from_transitions([(0, "a", 1)])
    with pytest.raises(AttributeError, match="frozen"):
        lts.initial = 1  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        lts.src[0] = 1


def test_repr_reads_like_the_call() -> None:
    lts = LTS.from_transitions([(0, "a", 1), (1, TAU, 2)], n_states=4, initial=1)
    assert eval(repr(lts), {"LTS": LTS}) == lts
    big = LTS.from_transitions([(i, "a", i + 1) for i in range(30)])
    assert repr(big) == (
        "LTS(states=31, transitions=30, labels=2, initial=0, complete=True)"
    )


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"labels": ("a",)}, "must start with 'tau'"),
        ({"labels": (TAU, "a", "a")}, "duplicate labels"),
        ({"n_states": 0}, "at least one state"),
        ({"initial": 5}, "initial state 5 is not a state"),
        ({"dst": [7]}, "transition dst 7 is not a state"),
        ({"label": [3]}, "label index 3 is not in the label table"),
        ({"src": [0, 1]}, "same length"),
    ],
)
def test_bad_lts_is_refused_with_the_rule(kwargs: dict[str, object], message: str) -> None:
    args: dict[str, object] = {
        "n_states": 2, "initial": 0, "src": [0], "label": [1], "dst": [1], "labels": (TAU, "a")
    }
    args.update(kwargs)
    with pytest.raises(CheckError, match=message):
        LTS(**args)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("transitions", "message"),
    [
        ([(0, "a")], "triple"),
        ([(0, 1, 1)], "labels must be strings"),
        ([(-1, "a", 1)], "non-negative integers"),
    ],
)
def test_bad_transitions_are_refused(transitions: list[tuple[object, ...]], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        LTS.from_transitions(transitions)  # type: ignore[arg-type]


def _ring() -> Net:
    return Net.from_arcs(
        pre={"go": ["p"], "work": ["q"], "back": ["r"]},
        post={"go": ["q"], "work": ["r"], "back": ["p"]},
        initial={"p": 1},
    )


def test_lts_from_net_labels_observed_transitions() -> None:
    lts = lts_from_net(_ring(), {"go": "start", "back": "stop"})
    assert lts.complete
    assert lts.labels == (TAU, "start", "stop")
    assert sorted(lts.transitions()) == [(0, "start", 1), (1, TAU, 2), (2, "stop", 0)]


def test_lts_from_net_accepts_a_callable_and_tau_is_internal() -> None:
    lts = lts_from_net(_ring(), lambda name: TAU if name == "work" else name.upper())
    assert sorted(lts.transitions()) == [(0, "GO", 1), (1, TAU, 2), (2, "BACK", 0)]
    hidden = lts_from_net(_ring(), lambda name: None)
    assert set(hidden.label.tolist()) == {0}


def test_lts_from_net_shares_labels_between_transitions() -> None:
    lts = lts_from_net(_ring(), {"go": "x", "back": "x", "work": "x"})
    assert lts.labels == (TAU, "x")
    assert lts.n_transitions == 3


def test_lts_from_net_refuses_unknown_transitions_and_bad_labels() -> None:
    with pytest.raises(CheckError, match=r"\['nope'\].*its transitions are: go, work, back"):
        lts_from_net(_ring(), {"nope": "a"})
    with pytest.raises(CheckError, match="transition 'go' must be a label string"):
        lts_from_net(_ring(), {"go": 3})  # type: ignore[dict-item]
    with pytest.raises(CheckError, match="mapping or a callable"):
        lts_from_net(_ring(), ["go"])  # type: ignore[arg-type]


def test_lts_from_net_under_a_budget_is_incomplete() -> None:
    counter = Net.from_arcs(post={"tick": ["p"]})
    lts = lts_from_net(counter, {"tick": "t"}, max_states=5)
    assert not lts.complete
    assert lts.reason
    assert "complete=False" in repr(lts)


def test_tau_reduce_collapses_tau_cycles_and_inert_steps() -> None:
    lts = LTS.from_transitions(
        [(0, TAU, 1), (1, TAU, 0), (0, "a", 2), (2, TAU, 3), (3, TAU, 4), (4, "b", 0)]
    )
    assert list(tau_reduce(lts).transitions()) == [(0, "a", 1), (1, "b", 0)]


def test_tau_reduce_keeps_a_tau_that_discards_an_option() -> None:
    # tau.a + b: the internal step removes b, an observer can tell.
    lts = LTS.from_transitions([(0, TAU, 1), (1, "a", 2), (0, "b", 3)])
    assert list(tau_reduce(lts).transitions()) == [(0, TAU, 1), (0, "b", 2), (1, "a", 3)]


def test_tau_reduce_keeps_distinct_states_that_are_bisimilar() -> None:
    # Two b-branches are bisimilar but not joined by an internal step: both stay.
    lts = LTS.from_transitions([(0, "a", 1), (0, "a", 2), (1, "b", 3), (2, "b", 4)])
    assert tau_reduce(lts).n_states == 5


def test_tau_reduce_drops_unreachable_states_and_renumbers_from_zero() -> None:
    lts = LTS.from_transitions([(3, "a", 1), (0, "b", 2)], n_states=5, initial=3)
    reduced = tau_reduce(lts)
    assert (reduced.n_states, reduced.initial) == (2, 0)
    assert list(reduced.transitions()) == [(0, "a", 1)]


def test_tau_reduce_of_a_net_lts_is_branching_bisimilar() -> None:
    net = Net.from_arcs(
        pre={"a": ["p"], "i1": ["q"], "i2": ["r"], "b": ["s"]},
        post={"a": ["q"], "i1": ["r"], "i2": ["s"], "b": ["p"]},
        initial={"p": 1},
    )
    lts = lts_from_net(net, {"a": "a", "b": "b"})
    reduced = tau_reduce(lts)
    assert reduced.n_states == 2
    assert branching_bisimilar(lts, reduced).holds
    assert np.array_equal(reduced.label, [1, 2])
