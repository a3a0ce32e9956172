"""Tests of petriflow/sim/_operators.py: the station operators of the simulated world, and
how a Simulation holds them."""

from __future__ import annotations

import math

import pytest

from petriflow.errors import SimError
from petriflow.geometry import Pose
from petriflow.sim import CubeOperators, OmniRobot, Simulation, World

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


def test_signs_become_known_within_sight_and_are_listed_by_label() -> None:
    ops = CubeOperators(FILLING, {1: STATION, 2: Pose(-5.0, 0.0, 0.0)}, cubes=[1],
                        known=(2,), sight=2.0)
    assert ops.look(Pose(2.0, 0.0, 0.0)) == [] and ops.known == {2}
    assert ops.look(Pose(3.5, 0.0, 0.0)) == [1] and ops.look(Pose(3.5, 0.0, 0.0)) == []
    assert ops.signs() == ((1, STATION), (2, Pose(-5.0, 0.0, 0.0)))


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"cubes": [1, 3]}, "label 3 has no delivery station; the stations are: 1"),
    ({"cubes": [1], "known": (4,)}, "label 4 has no delivery station"),
    ({"cubes": [1], "service": -1.0}, "service must be a number >= 0, got -1.0"),
    ({"cubes": [1], "sight": math.nan}, "sight must be a number >= 0"),
])
def test_operators_refuse_what_they_cannot_serve(kwargs: dict[str, object],
                                                 message: str) -> None:
    with pytest.raises(SimError, match=message) as info:
        CubeOperators(FILLING, {1: STATION}, **kwargs)  # type: ignore[arg-type]
    assert info.value.element == "CubeOperators"


def test_a_simulation_holds_the_operators_of_each_robot() -> None:
    sim = Simulation(World())
    sim.add_robot("r", OmniRobot())
    sim.add_robot("s", OmniRobot(pose=Pose(3.0, 0.0, 0.0)))
    ops = CubeOperators(FILLING, {1: STATION}, cubes=[1])
    sim.add_operators("r", ops)
    assert sim.operators("r") is ops
    with pytest.raises(SimError, match=r"robot 's' has no station operators .*Simulation\."
                                       r"add_operators.*the robots served are: r"):
        sim.operators("s")
    with pytest.raises(SimError, match="robot 'r' has operators already"):
        sim.add_operators("r", ops)
    with pytest.raises(SimError, match="operators must be CubeOperators, got 3"):
        sim.add_operators("s", 3)  # type: ignore[arg-type]
    with pytest.raises(SimError, match="no robot 'x'"):
        sim.add_operators("x", ops)
