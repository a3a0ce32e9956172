"""Tests of petriflow/nodes/fetch_nodes.py beyond the missions (tests/examples/
test_fetch_delivery.py): the station behaviours reach the operators only through their
ports, and what the node factories refuse.  (The operators themselves are the simulated
world's: tests/sim/test_operators.py.)"""

from __future__ import annotations

import math

import pytest

from petriflow.errors import GraphError
from petriflow.geometry import Pose
from petriflow.messages import RobotState, StationRequest, StationView
from petriflow.nodes.fetch_nodes import (
    DeliverCube,
    Explore,
    FetchCube,
    FindDelivery,
    GoSignal,
    behaviour_switch,
)
from petriflow.nodes.following import Twist
from petriflow.nodes.generic import Delay

FILLING, STATION = Pose(0.0, 0.0, 0.0), Pose(5.0, 0.0, math.pi)


def _view(time: float, hopper: int | None = None,
          signs: tuple[tuple[int, Pose], ...] = ()) -> StationView:
    return StationView(time, hopper, FILLING, signs)


def _state(time: float, pose: Pose) -> RobotState:
    return RobotState(time, pose, (0.0, 0.0, 0.0), 0.0)


def test_fetch_cube_signals_until_the_view_shows_a_cube_then_backs_up_and_exits() -> None:
    node, events = FetchCube(), []
    node.trigger = lambda event, message: events.append((event, message))  # type: ignore[method-assign]
    node.start(None)
    backed, docked = Pose(0.7, 0.0, math.pi), Pose(0.35, 0.0, math.pi)
    node.process(_state(0.0, backed), _view(0.0))  # in front of the filling sign: dock
    node.process(_state(0.1, docked), _view(0.1))  # at the wall: signal from now on
    requests = [node.process(_state(t, docked), _view(t))[1] for t in (0.2, 0.3, 2.2)]
    assert requests == [StationRequest(signal=True)] * 3
    # served only through the view: the next one shows the cube, the lamp goes off
    assert node.process(_state(2.3, docked), _view(2.3, hopper=1))[1] is None
    assert node.process(_state(2.4, backed), _view(2.4, hopper=1))[1] is None
    assert events == [("unknown", 1)]
    assert node.process(_state(2.5, backed), _view(2.5, hopper=1)) == (None, None)


def test_fetch_cube_exits_known_with_the_sign_the_view_has_on_the_map() -> None:
    node, events = FetchCube(patience=0.25), []
    node.trigger = lambda event, message: events.append((event, message))  # type: ignore[method-assign]
    node.start(None)
    backed, docked = Pose(0.7, 0.0, math.pi), Pose(0.35, 0.0, math.pi)
    node.process(_state(0.0, backed), _view(0.0))
    for t in (0.1, 0.2, 0.3):
        node.process(_state(t, docked), _view(t))
    # never served: after ``patience`` it backs up and retries from the start
    assert node.process(_state(0.4, docked), _view(0.4))[1] == StationRequest(signal=True)
    node.process(_state(0.5, backed), _view(0.5))
    assert events == [] and node._phase == "go"
    node._phase = "back"
    node.process(_state(0.6, backed), _view(0.6, hopper=1, signs=((1, STATION),)))
    assert events == [("known", (1, STATION))]


def test_find_delivery_looks_until_the_hopper_s_sign_is_on_the_map() -> None:
    node, events = FindDelivery(), []
    node.trigger = lambda event, message: events.append((event, message))  # type: ignore[method-assign]
    node.start(1)
    pose = Pose(4.3, 0.0, 0.0)
    command, request = node.process(_state(0.0, pose), _view(0.0, hopper=1))
    assert request == StationRequest(look=True) and command is not None and events == []
    node.process(_state(0.1, pose), _view(0.1, hopper=1, signs=((1, STATION),)))
    assert events == [("found", (1, STATION))]


def test_deliver_cube_goes_to_the_sign_of_the_hopper_s_label() -> None:
    node, events = DeliverCube(), []
    node.trigger = lambda event, message: events.append((event, message))  # type: ignore[method-assign]
    node.start(None)
    backed, docked = Pose(4.3, 0.0, 0.0), Pose(4.65, 0.0, 0.0)  # in front of STATION
    node.process(_state(0.0, backed), _view(0.0, hopper=1, signs=((1, STATION),)))
    for t in (0.1, 0.2):
        node.process(_state(t, docked), _view(t, hopper=1, signs=((1, STATION),)))
    assert node._phase == "signal"
    node.process(_state(2.3, docked), _view(2.3, signs=((1, STATION),)))  # taken out
    node.process(_state(2.4, backed), _view(2.4, signs=((1, STATION),)))
    assert events == [("delivered", 1)]


def test_the_switch_has_a_slot_per_behaviour_and_their_exits_in_one_group() -> None:
    switch = behaviour_switch(wait=GoSignal, fetch=FetchCube, deliver=DeliverCube)
    assert [s.name for s in switch.spec.slots] == ["wait", "fetch", "deliver"]
    assert [(e.name, e.group) for e in switch.spec.events] == [
        ("go", "exit"), ("known", "exit"), ("unknown", "exit"), ("delivered", "exit")]
    # a behaviour in it perceives the stations: the switch has their ports
    assert [p.name for p in switch.spec.inputs] == ["state", "view"]
    assert [p.name for p in switch.spec.outputs] == ["command", "request"]
    node = switch()
    node.wait(None)
    assert node.process(_state(0.0, FILLING), _view(0.0)) == (Twist(0.0, 0.0, 0.0), None)
    blind = behaviour_switch(wait=GoSignal, explore=Explore)
    assert [p.name for p in blind.spec.inputs] == ["state"]
    assert [p.name for p in blind.spec.outputs] == ["command"]


@pytest.mark.parametrize(("kwargs", "message"), [
    ({}, "needs behaviours"),
    ({"delay": Delay}, "needs behaviours"),
    ({"one": Explore, "two": Explore}, "exit 'done' of Explore names another exit"),
    ({"go": GoSignal}, "exit 'go' of GoSignal names another exit or a behaviour"),
])
def test_the_switch_refuses_what_it_cannot_run(kwargs: dict[str, type], message: str) -> None:
    with pytest.raises(GraphError, match=message):
        behaviour_switch(**kwargs)
