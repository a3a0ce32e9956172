"""Tests of petriflow/nodes/fetch_nodes.py beyond the missions (tests/examples/
test_fetch_delivery.py): the operators, and what the node factories refuse."""

from __future__ import annotations

import math

import pytest

from petriflow.errors import GraphError
from petriflow.geometry import Pose
from petriflow.nodes.fetch_nodes import (
    CubeOperators,
    DeliverCube,
    Explore,
    FetchCube,
    GoSignal,
    behaviour_switch,
)
from petriflow.nodes.generic import Delay

FILLING, STATION = Pose(0.0, 0.0, 0.0), Pose(5.0, 0.0, math.pi)


def test_the_operators_serve_only_at_the_right_station_after_the_service_time() -> None:
    ops = CubeOperators(FILLING, {1: STATION}, cubes=[1], service=2.0)
    far = Pose(2.0, 0.0, 0.0)
    assert not ops.signal(far, 0.0) and not ops.signal(far, 2.5)  # nobody there
    assert ops.hopper is None
    assert not ops.signal(Pose(0.3, 0.0, math.pi), 3.0)  # served 2 s after signalling
    assert ops.signal(Pose(0.3, 0.0, math.pi), 5.0) and ops.hopper == 1
    assert not ops.signal(Pose(0.3, 0.0, math.pi), 5.5) and not ops.signal(FILLING, 8.0)
    at = Pose(4.7, 0.0, 0.0)
    assert not ops.signal(at, 9.0) and ops.signal(at, 11.0)
    assert ops.hopper is None and [(d.label, d.time) for d in ops.delivered] == [(1, 11.0)]


def test_signs_become_known_within_sight() -> None:
    ops = CubeOperators(FILLING, {1: STATION, 2: Pose(-5.0, 0.0, 0.0)}, cubes=[1],
                        known=(2,), sight=2.0)
    assert ops.look(Pose(2.0, 0.0, 0.0)) == [] and ops.known == {2}
    assert ops.look(Pose(3.5, 0.0, 0.0)) == [1] and ops.look(Pose(3.5, 0.0, 0.0)) == []


def test_operators_refuse_a_label_without_a_station() -> None:
    with pytest.raises(GraphError, match="label 3 has no delivery station; the stations "
                                         "are: 1"):
        CubeOperators(FILLING, {1: STATION}, cubes=[1, 3])


def test_the_switch_has_a_slot_per_behaviour_and_their_exits_in_one_group() -> None:
    switch = behaviour_switch(wait=GoSignal, fetch=FetchCube, deliver=DeliverCube)
    assert [s.name for s in switch.spec.slots] == ["wait", "fetch", "deliver"]
    assert [(e.name, e.group) for e in switch.spec.events] == [
        ("go", "exit"), ("known", "exit"), ("unknown", "exit"), ("delivered", "exit")]
    ops = CubeOperators(FILLING, {1: STATION}, cubes=[1])
    node = switch(operators=ops)
    assert node._behaviours["fetch"].params["operators"] is ops


@pytest.mark.parametrize(("kwargs", "message"), [
    ({}, "needs behaviours"),
    ({"delay": Delay}, "needs behaviours"),
    ({"one": Explore, "two": Explore}, "exit 'done' of Explore names another exit"),
    ({"go": GoSignal}, "exit 'go' of GoSignal names another exit or a behaviour"),
])
def test_the_switch_refuses_what_it_cannot_run(kwargs: dict[str, type], message: str) -> None:
    with pytest.raises(GraphError, match=message):
        behaviour_switch(**kwargs)
