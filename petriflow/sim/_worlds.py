"""Ready-made worlds for the dissertation's three robot systems."""

from __future__ import annotations

import math

from petriflow.sim._geometry import Pose
from petriflow.sim._world import Box, Container, Cylinder, Hole, Person, Wall, World

__all__ = ["patsy_hall", "person_corridor", "robot_day_arena"]


def _room(corners: list[tuple[float, float]], height: float) -> list[Wall]:
    return [Wall(corners[i], corners[(i + 1) % len(corners)], height) for i in range(len(corners))]


def patsy_hall() -> World:
    """A 20 m x 12 m hall for the PATSY AGV mission (sections 6.1 and 8.2).

    The AGV starts at ``"start"``, fetches the container (its pose is ``"container"``;
    ``"pickup"`` is 2.5 m in front of it, facing it, where the laser sees its wheels) and
    brings it to ``"drop_off"``.  On the way are the obstacle types of section 6.3.4: a
    pillar and a pole (objects), a table top (overhanging), a 4 cm toolbox (small, below
    the laser plane) and a descending staircase (negative: a hole without a bottom).

    Examples
    --------
    >>> hall = patsy_hall()
    >>> len(hall.containers), [name for name, _ in hall.locations]
    (1, ['start', 'pickup', 'container', 'drop_off'])
    """
    walls = _room([(0, 0), (20, 0), (20, 12), (0, 12)], 3.0)
    walls.append(Wall((10, 12), (10, 8.5), 3.0))
    container = Container(Pose(15.0, 9.0, -math.pi / 2))
    return World(
        walls=walls,
        boxes=[
            Box((7.0, 6.0), (0.5, 0.5), height=3.0),
            Box((5.0, 9.5), (1.6, 0.8), height=0.75, base=0.7),
            Box((11.0, 3.0), (0.3, 0.2), height=0.04, yaw=0.4),
        ],
        cylinders=[Cylinder((12.5, 6.0), 0.08, height=2.0)],
        holes=[Hole([(1.0, 9.5), (3.5, 9.5), (3.5, 11.5), (1.0, 11.5)])],
        containers=[container],
        locations={
            "start": Pose(2.0, 2.0, 0.0),
            "pickup": container.pose.compose(Pose(2.5, 0.0, math.pi)),
            "container": container.pose,
            "drop_off": Pose(17.5, 2.5, 0.0),
        },
    )


def person_corridor() -> World:
    """A 30 m x 3 m corridor with a person walking ahead of the robot (section 8.4).

    The person sets off from 2 m ahead of ``"start"`` at 1.2 m/s (within the following
    speeds section 8.4.1 quotes) and weaves a little down the corridor towards ``"end"``;
    a bench and a pillar stand along the walls.

    Examples
    --------
    >>> corridor = person_corridor()
    >>> corridor.people[0].pose(0.0).x - corridor.location("start").x
    2.0
    """
    return World(
        walls=_room([(0, -1.5), (30, -1.5), (30, 1.5), (0, 1.5)], 2.5),
        boxes=[
            Box((12.0, 1.25), (1.5, 0.4), height=0.45),
            Box((21.0, -1.3), (0.4, 0.4), height=2.5),
        ],
        people=[Person([(2.5, 0.0), (11.0, 0.3), (19.0, -0.4), (28.0, 0.0)], speed=1.2)],
        locations={"start": Pose(0.5, 0.0, 0.0), "end": Pose(29.0, 0.0, 0.0)},
    )


def robot_day_arena() -> World:
    """The SICK Robot Day 2014 fetch-and-delivery arena (section 4.2).

    A circular arena of 12 m diameter (a 24-sided wall, 0.5 m high like the border the
    target detection relies on) around an octagonal collection island.  Filling stations
    are on every second side of the island, the one facing ``"start"`` among them
    (``"filling_1"`` .. ``"filling_4"``, 0.6 m off the island, facing it); the four
    delivery stations are on the border (``"delivery_1"`` .. ``"delivery_4"``, 0.6 m off
    the wall, facing it).  The competing robots are robots of a
    :class:`~petriflow.sim.Simulation`, not part of the world.

    Examples
    --------
    >>> arena = robot_day_arena()
    >>> len(arena.walls), round(arena.location("filling_1").y, 3)
    (32, -1.986)
    """
    radius, island = 6.0, 1.5
    # vertices half a side off the multiples of 15 degrees, so that a side faces 45 degrees
    border = [
        (
            radius * math.cos(math.pi / 24 * (2 * k + 1)),
            radius * math.sin(math.pi / 24 * (2 * k + 1)),
        )
        for k in range(24)
    ]
    # vertices half a side off the axes, so that sides face 0, 45, 90, ... degrees
    octagon = [
        (
            island * math.cos(math.pi / 8 + k * math.pi / 4),
            island * math.sin(math.pi / 8 + k * math.pi / 4),
        )
        for k in range(8)
    ]
    apothem = island * math.cos(math.pi / 8)
    locations = {"start": Pose(0.0, -4.5, math.pi / 2)}
    for i, angle in enumerate((-math.pi / 2, 0.0, math.pi / 2, math.pi), start=1):
        out = apothem + 0.6
        locations[f"filling_{i}"] = Pose(
            out * math.cos(angle), out * math.sin(angle), angle + math.pi
        )
    for i, angle in enumerate(
        (math.pi / 4, 3 * math.pi / 4, 5 * math.pi / 4, 7 * math.pi / 4), start=1
    ):
        # the border facing this angle is the middle of a side, a little inside the radius
        inside = radius * math.cos(math.pi / 24) - 0.6
        locations[f"delivery_{i}"] = Pose(inside * math.cos(angle), inside * math.sin(angle), angle)
    return World(
        walls=_room(border, 0.5) + _room(octagon, 0.5),
        locations=locations,
    )
