"""Tests of petriflow/nets/_net.py: Place, Transition, Arc, Marking, Net and NetBuilder."""

from __future__ import annotations

import pickle
from collections.abc import Callable

import numpy as np
import pytest

from petriflow.errors import NetError
from petriflow.nets import Arc, Marking, Net, NetBuilder, Place, Transition


def two_step() -> Net:
    """p --t--> q --u--> r, u also reads s; p starts with one token, s with two."""
    b = NetBuilder("two-step")
    b.place("p", tokens=1, role="in", element="a->b")
    b.place("q")
    b.place("r")
    b.place("s", tokens=2)
    b.transition("t", role="i", element="a->b")
    b.transition("u")
    b.arc("p", "t")
    b.arc("t", "q", 2)
    b.arc("q", "u", 2)
    b.arc("u", "r")
    b.read_arc("s", "u", 2)
    return b.build()


# -- the small value types ---------------------------------------------------------------


def test_place_and_transition_reprs_read_like_their_calls() -> None:
    assert repr(Place("p")) == "Place('p')"
    assert repr(Place("c/buf[⊥]", role="buf", element="c", logical="c/buf", colour="⊥")) == (
        "Place('c/buf[⊥]', role='buf', element='c', logical='c/buf', colour='⊥')"
    )
    assert repr(Transition("k/ti", role="ti", element="k")) == (
        "Transition('k/ti', role='ti', element='k')"
    )
    assert eval(repr(Place("x", role="lock"))) == Place("x", role="lock")


def test_places_and_transitions_are_frozen_values() -> None:
    p = Place("p", role="lock")
    with pytest.raises(AttributeError):
        p.name = "q"  # type: ignore[misc]
    assert p == Place("p", role="lock") and hash(p) == hash(Place("p", role="lock"))
    assert Place("p") != Transition("p")


def test_marking_is_a_hashable_tuple() -> None:
    m = Marking((1, 0, 2))
    assert m == (1, 0, 2) and {m: "x"}[Marking([1, 0, 2])] == "x"
    assert m.support() == (0, 2)
    assert not m.is_safe() and Marking((1, 0, 1)).is_safe()
    assert repr(m) == "Marking((1, 0, 2))" and eval(repr(m)) == m
    assert Marking() == ()


# -- the net's tables ---------------------------------------------------------------------


def test_tables_index_arcs_by_transition() -> None:
    net = two_step()
    assert [p.name for p in net.places] == ["p", "q", "r", "s"]
    assert net.pre == (((0, 1),), ((1, 2),))
    assert net.post == (((1, 2),), ((2, 1),))
    assert net.read == ((), ((3, 2),))
    assert net.initial == Marking((1, 0, 0, 2))
    assert net.place_index == {"p": 0, "q": 1, "r": 2, "s": 3}
    assert net.transition_index == {"t": 0, "u": 1}


def test_matrices_and_incidence() -> None:
    net = two_step()
    assert net.pre_matrix.tolist() == [[1, 0, 0, 0], [0, 2, 0, 0]]
    assert net.post_matrix.tolist() == [[0, 2, 0, 0], [0, 0, 1, 0]]
    assert net.read_matrix.tolist() == [[0, 0, 0, 0], [0, 0, 0, 2]]
    assert net.need_matrix.tolist() == [[1, 0, 0, 0], [0, 2, 0, 2]]
    # read arcs leave no trace in the incidence matrix
    assert net.incidence.tolist() == [[-1, 0], [2, -2], [0, 1], [0, 0]]
    for matrix in (net.pre_matrix, net.incidence, net.need_matrix):
        assert matrix.dtype == np.int64
        with pytest.raises(ValueError, match="read-only"):
            matrix[0, 0] = 5


def test_need_is_the_larger_of_a_consumed_and_read_weight_on_one_place() -> None:
    net = Net.from_arcs(pre={"t": {"p": 1}}, read={"t": {"p": 3}})
    assert net.need_matrix.tolist() == [[3]]
    assert net.pre_bits == (1,) and net.read_bits == (1,) and net.need_bits == (1,)


def test_bitmasks_and_users_per_place() -> None:
    net = two_step()
    assert net.pre_bits == (0b0001, 0b0010)
    assert net.post_bits == (0b0010, 0b0100)
    assert net.read_bits == (0b0000, 0b1000)
    assert net.need_bits == (0b0001, 0b1010)
    assert net.consumers == ((0,), (1,), (), ())
    assert net.producers == ((), (0,), (1,), ())
    assert net.readers == ((), (), (), (1,))


def test_is_ordinary() -> None:
    assert not two_step().is_ordinary
    assert Net.from_arcs(pre={"t": ["p"]}, read={"t": ["q"]}).is_ordinary
    assert not Net.from_arcs(read={"t": {"q": 2}}).is_ordinary
    assert Net.from_arcs(places=["p"]).is_ordinary


def test_arcs_lists_consumed_produced_then_read_arcs_per_transition() -> None:
    assert list(two_step().arcs()) == [
        Arc("p", "t", 1, "consume"),
        Arc("t", "q", 2, "produce"),
        Arc("q", "u", 2, "consume"),
        Arc("u", "r", 1, "produce"),
        Arc("s", "u", 2, "read"),
    ]


def test_repr_counts_every_kind_of_arc() -> None:
    assert repr(two_step()) == "Net('two-step', places=4, transitions=2, arcs=5)"


# -- lookup --------------------------------------------------------------------------------


def test_lookup_by_name_index_or_element() -> None:
    net = two_step()
    assert net.place_id("q") == net.place_id(1) == net.place_id(Place("q")) == 1
    assert net.transition_id("u") == net.transition_id(Transition("u")) == 1
    assert net.place("p") == Place("p", role="in", element="a->b")
    assert net.transition(0).role == "i"


def test_unknown_names_suggest_close_ones() -> None:
    with pytest.raises(NetError, match=r"no transition 'tt'.*did you mean: t") as info:
        two_step().transition_id("tt")
    assert info.value.element == "tt"


# -- markings -------------------------------------------------------------------------------


def test_marking_from_names_and_back() -> None:
    net = two_step()
    assert net.marking({"q": 2, "s": 1}) == Marking((0, 2, 0, 1))
    assert net.marking(["p", "r"]) == Marking((1, 0, 1, 0))
    assert net.marking() == Marking((0, 0, 0, 0))
    assert net.describe_marking(net.initial) == {"p": 1, "s": 2}
    assert net.describe_marking(net.marking()) == {}


# -- construction ---------------------------------------------------------------------------


def test_from_arcs_orders_elements_by_first_mention() -> None:
    net = Net.from_arcs(
        pre={"b": ["y"], "a": {"x": 2}},
        post={"a": ["y"]},
        read={"c": ["z"]},
        initial={"w": 1},
        places=["v"],
        transitions=["d"],
        name="mixed",
    )
    assert [p.name for p in net.places] == ["v", "y", "x", "z", "w"]
    assert [t.name for t in net.transitions] == ["d", "b", "a", "c"]
    assert net.name == "mixed" and net.initial == Marking((0, 0, 0, 0, 1))


def test_builder_returns_names_and_keeps_building() -> None:
    b = NetBuilder("n")
    assert b.place("p", tokens=1) == "p" and b.transition("t") == "t"
    b.arc("p", "t")
    first = b.build()
    b.place("q")
    b.arc("t", "q")
    second = b.build()
    assert len(first.places) == 1 and len(second.places) == 2
    assert first == Net.from_arcs(pre={"t": ["p"]}, initial={"p": 1}, name="n")


def test_builder_keeps_roles_elements_and_colours() -> None:
    b = NetBuilder()
    b.place("c/buf[B]", role="buf", element="c", logical="c/buf", colour="B")
    b.transition("c/o[B]", role="o", element="c", logical="c/o", colour="B")
    net = b.build()
    assert net.places[0] == Place("c/buf[B]", "buf", "c", "c/buf", "B")
    assert net.transitions[0] == Transition("c/o[B]", "o", "c", "c/o", "B")


def test_consume_and_read_arcs_on_one_place_are_not_duplicates() -> None:
    b = NetBuilder()
    b.place("p")
    b.transition("t")
    b.arc("p", "t")
    b.read_arc("p", "t", 2)
    b.arc("t", "p")
    net = b.build()
    assert (net.pre, net.read, net.post) == ((((0, 1),),), (((0, 2),),), (((0, 1),),))


# -- nets are values -----------------------------------------------------------------------


def test_equal_by_value_and_hashable() -> None:
    a, b = two_step(), two_step()
    assert a is not b and a == b and hash(a) == hash(b)
    assert len({a, b}) == 1
    assert a != a.with_initial({"q": 1})
    assert a != Net.from_arcs(pre={"t": ["p"]})
    assert a.__eq__("two-step") is NotImplemented


def test_name_and_roles_are_part_of_the_value() -> None:
    plain = Net.from_arcs(pre={"t": ["p"]}, name="a")
    assert plain != Net.from_arcs(pre={"t": ["p"]}, name="b")
    b = NetBuilder("a")
    b.place("p", role="lock")
    b.transition("t")
    b.arc("p", "t")
    assert b.build() != plain


def test_frozen() -> None:
    net = two_step()
    with pytest.raises(AttributeError, match="frozen"):
        net.name = "other"  # type: ignore[misc]
    with pytest.raises(AttributeError, match="frozen"):
        del net.places
    with pytest.raises(AttributeError):
        net.extra = 1  # type: ignore[attr-defined]


def test_pickle_round_trip() -> None:
    net = two_step()
    copy = pickle.loads(pickle.dumps(net))
    assert copy == net and hash(copy) == hash(net)
    assert copy.place("p").element == "a->b"
    assert np.array_equal(copy.need_matrix, net.need_matrix)


def test_with_initial_makes_a_new_net() -> None:
    net = two_step()
    other = net.with_initial({"q": 2})
    assert other.initial == Marking((0, 2, 0, 0))
    assert net.initial == Marking((1, 0, 0, 2))
    assert net.with_initial([0, 0, 1, 0]).initial == Marking((0, 0, 1, 0))
    assert other.pre is net.pre and other.places == net.places
    assert net.with_initial(net.initial) == net


# -- malformed nets are refused -------------------------------------------------------------


def builder_with(*steps: Callable[[NetBuilder], object]) -> Callable[[], object]:
    """A case: a fresh builder with places ``p``, ``q`` and transitions ``t``, ``u``, then
    ``steps`` applied in order (the last one is expected to be refused)."""

    def run() -> object:
        b = NetBuilder("bad")
        b.place("p")
        b.place("q")
        b.transition("t")
        b.transition("u")
        result: object = None
        for step in steps:
            result = step(b)
        return result

    return run


MALFORMED = [
    ("duplicate place", builder_with(lambda b: b.place("p")), "p", "already has a place"),
    ("place named like a transition", builder_with(lambda b: b.place("t")), "t",
     "already has a transition"),
    ("duplicate transition", builder_with(lambda b: b.transition("u")), "u",
     "already has a transition"),
    ("empty name", builder_with(lambda b: b.place("")), "''", "non-empty strings"),
    ("name not a string", builder_with(lambda b: b.transition(3)), "3", "non-empty strings"),
    ("arc from unknown element", builder_with(lambda b: b.arc("x", "t")), "x", "no place or"),
    ("arc to unknown element", builder_with(lambda b: b.arc("t", "nowhere")), "nowhere",
     "no place or transition 'nowhere'"),
    ("read arc to unknown transition", builder_with(lambda b: b.read_arc("p", "v")), "v",
     "no place or"),
    ("place -> place arc", builder_with(lambda b: b.arc("p", "q")), "p->q", "two places"),
    ("transition -> transition arc", builder_with(lambda b: b.arc("t", "u")), "t->u",
     "two transitions"),
    ("read arc from a transition", builder_with(lambda b: b.read_arc("t", "p")), "t->p",
     "from a place to a transition"),
    ("zero weight", builder_with(lambda b: b.arc("p", "t", 0)), "p->t", "weights are ints >= 1"),
    ("negative weight", builder_with(lambda b: b.arc("t", "p", -2)), "t->p", "weight -2"),
    ("bool weight", builder_with(lambda b: b.arc("p", "t", True)), "p->t", "weight True"),
    ("float weight", builder_with(lambda b: b.arc("p", "t", 1.0)), "p->t", "weight 1.0"),
    ("zero read weight", builder_with(lambda b: b.read_arc("p", "t", 0)), "p->t",
     "weights are ints >= 1"),
    ("negative tokens", builder_with(lambda b: b.place("r", tokens=-1)), "r", "-1 tokens"),
    ("bool tokens", builder_with(lambda b: b.place("r", tokens=True)), "r", "True tokens"),
    ("duplicate consuming arc", builder_with(lambda b: b.arc("p", "t"), lambda b: b.arc("p", "t")),
     "p->t", "already has a consume arc"),
    ("duplicate read arc",
     builder_with(lambda b: b.read_arc("p", "u"), lambda b: b.read_arc("p", "u")),
     "p->u", "already has a read arc"),
    ("marking of an unknown place", lambda: Net.from_arcs(places=["p"]).marking({"x": 1}), "x",
     "no place 'x'"),
    ("marking with a negative count", lambda: Net.from_arcs(places=["p"]).marking({"p": -1}),
     "p", "-1 tokens"),
    ("marking with a bool count", lambda: Net.from_arcs(places=["p"]).marking({"p": True}),
     "p", "True tokens"),
    ("from_arcs with a negative initial count",
     lambda: Net.from_arcs(pre={"t": ["p"]}, initial={"p": -3}), "p", "-3 tokens"),
    ("from_arcs with a zero weight", lambda: Net.from_arcs(pre={"t": {"p": 0}}), "p->t",
     "weight 0"),
]


@pytest.mark.parametrize(
    ("build", "element", "message"),
    [case[1:] for case in MALFORMED],
    ids=[case[0] for case in MALFORMED],
)
def test_malformed_nets_are_refused(build: Callable[[], object], element: str,
                                    message: str) -> None:
    with pytest.raises(NetError, match=message) as info:
        build()
    assert info.value.element == element
    assert isinstance(info.value, ValueError)
    assert "\n" not in str(info.value)


def test_a_refused_call_leaves_the_builder_as_it_was() -> None:
    b = NetBuilder("n")
    b.place("p", tokens=1)
    b.transition("t")
    b.arc("p", "t")
    before = b.build()
    for bad in (lambda: b.arc("p", "t"), lambda: b.arc("p", "x"), lambda: b.place("p", tokens=2),
                lambda: b.arc("t", "p", 0), lambda: b.read_arc("t", "p")):
        with pytest.raises(NetError):
            bad()
    assert b.build() == before


@pytest.mark.parametrize(
    ("initial", "message"),
    [([1, -1], "cannot hold -1 tokens"), ([1], "has 2 counts, not 1"),
     ([0, 0, 0], "has 2 counts, not 3")],
    ids=["negative", "too short", "too long"],
)
def test_with_initial_refuses_bad_markings(initial: list[int], message: str) -> None:
    net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]})
    with pytest.raises(NetError, match=message):
        net.with_initial(initial)


def test_the_constructor_refuses_duplicate_names() -> None:
    with pytest.raises(NetError, match="two places named 'a'"):
        Net("n", [Place("a"), Place("a")], [], (), (), (), [0, 0])
    with pytest.raises(NetError, match="two transitions named 't'"):
        Net("n", [], [Transition("t"), Transition("t")], ((), ()), ((), ()), ((), ()), [])


def test_the_constructor_checks_its_arc_tables_as_an_invariant() -> None:
    with pytest.raises(AssertionError, match="one entry per transition"):
        Net("n", [Place("a")], [Transition("t")], (), (), (), [0])


@pytest.mark.parametrize(
    ("ref", "message"),
    [(4, r"nor an index in 0\.\.3"), (-1, "nor an index"), (True, "nor an index"),
     (1.0, "nor an index")],
)
def test_place_indices_out_of_range(ref: object, message: str) -> None:
    with pytest.raises(NetError, match=message):
        two_step().place_id(ref)  # type: ignore[arg-type]


def test_transition_index_out_of_range() -> None:
    with pytest.raises(NetError, match=r"transition 2 is neither a name nor an index in 0\.\.1"):
        two_step().transition_id(2)


# -- defects found in review, fixed; these pin the fixes ------------------------------------


def test_a_duplicate_producing_arc_is_named_as_written() -> None:
    with pytest.raises(NetError, match="produce arc 't' -> 'q'") as info:
        builder_with(lambda b: b.arc("t", "q"), lambda b: b.arc("t", "q", 2))()
    assert info.value.element == "t->q"


def test_numpy_integer_indices_are_indices() -> None:
    net = two_step()
    assert net.transition_id(np.int64(1)) == 1  # type: ignore[arg-type]
    assert net.place_id(np.intp(2)) == 2  # type: ignore[arg-type]


def test_a_single_name_is_not_split_into_characters() -> None:
    net = Net.from_arcs(places=["p", "q", "pq"])
    try:
        marking = net.marking("pq")
    except NetError:
        return
    assert marking == net.marking(["pq"])


def test_from_arcs_does_not_split_a_place_name() -> None:
    try:
        net = Net.from_arcs(pre={"t": "pq"})  # type: ignore[dict-item]
    except NetError:
        return
    assert [p.name for p in net.places] == ["pq"]


def test_with_initial_refuses_non_integer_counts() -> None:
    net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]})
    with pytest.raises(NetError):
        net.with_initial([0.5, 1.7])  # type: ignore[list-item]


def test_the_constructor_names_the_duplicate() -> None:
    with pytest.raises(NetError, match="'a'") as info:
        Net("n", [Place("a"), Place("a")], [], (), (), (), [0, 0])
    assert info.value.element == "a"
