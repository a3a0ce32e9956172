"""The human operators at the stations of the SICK Robot Day arena, part of the world.

At the competition (section 4.3.7) operators put a labelled cube into the hopper of a
robot that signals at a filling station, and take it out at a delivery station when the
label matches.  :class:`CubeOperators` is that part of the world for one robot
(:meth:`Simulation.add_operators <petriflow.sim.Simulation.add_operators>`), together with
the robot's record of the delivery signs it has seen (the sign detection and mapping of
section 4.3, reduced to a range test).  A robot reaches them only through what it
perceives of them and the requests it makes (the station nodes of
:mod:`petriflow.robots`): the state here is the world's, not a node's.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from petriflow.errors import SimError
from petriflow.sim._geometry import Pose

__all__ = ["CubeOperators", "Delivery"]


@dataclass(frozen=True, slots=True)
class Delivery:
    """A cube taken out of the hopper: its ``label``, where the robot stood (``pose``) and
    when (``time``, simulated seconds)."""

    label: int
    pose: Pose
    time: float


class CubeOperators:
    """The operators at the stations, and what the robot has seen of the arena.

    ``filling`` is the pose of the filling station's sign, ``delivery`` the signs of the
    delivery stations by label (a sign's pose is on the wall, its angle the normal away
    from the wall).  ``cubes`` are the labels of the cubes handed out, in order; ``known``
    the labels whose signs the robot has on its map from the start.  A robot that signals
    (:meth:`signal`) within ``reach`` metres of a sign is served after ``service`` seconds;
    a sign becomes known (:meth:`look`) within ``sight`` metres.

    Examples
    --------
    >>> ops = CubeOperators(Pose(0, 0, 0), {1: Pose(5, 0, math.pi)}, cubes=[1])
    >>> ops.signal(Pose(0.3, 0, math.pi), 0.0), ops.signal(Pose(0.3, 0, math.pi), 3.0)
    (False, True)
    >>> ops.hopper, ops.look(Pose(3.0, 0, 0)), ops.known
    (1, [1], {1})
    """

    def __init__(self, filling: Pose, delivery: dict[int, Pose], *, cubes: Iterable[int],
                 known: Iterable[int] = (), reach: float = 0.5, sight: float = 2.5,
                 service: float = 2.0) -> None:
        cubes, known = list(cubes), list(known)
        unknown = [n for n in (*cubes, *known) if n not in delivery]
        if unknown:
            raise SimError(f"CubeOperators: label {unknown[0]!r} has no delivery station; "
                           f"the stations are: {', '.join(map(str, delivery))}",
                           element="CubeOperators")
        for name, value in (("reach", reach), ("sight", sight), ("service", service)):
            if not (isinstance(value, int | float) and value >= 0 and math.isfinite(value)):
                raise SimError(f"CubeOperators: {name} must be a number >= 0, got {value!r}",
                               element="CubeOperators")
        self.filling = filling
        self.delivery = dict(delivery)
        self.cubes = cubes
        self.known = set(known)
        self.reach, self.sight, self.service = reach, sight, service
        self.hopper: int | None = None
        self.delivered: list[Delivery] = []
        self._since: float | None = None

    def __repr__(self) -> str:
        return (f"CubeOperators(hopper={self.hopper!r}, known={sorted(self.known)!r}, "
                f"delivered={len(self.delivered)})")

    def _near(self, pose: Pose, sign: Pose) -> bool:
        return math.hypot(pose.x - sign.x, pose.y - sign.y) <= self.reach

    def signal(self, pose: Pose, time: float) -> bool:
        """The robot at ``pose`` signals at ``time``; whether an operator served it (put
        a cube in at the filling station, or took the cube out at its delivery station)."""
        if self._since is None:
            self._since = time
        if time - self._since < self.service:
            return False
        self._since = None
        if self.hopper is None and self.cubes and self._near(pose, self.filling):
            self.hopper = self.cubes.pop(0)
            return True
        if self.hopper is not None and self._near(pose, self.delivery[self.hopper]):
            self.delivered.append(Delivery(self.hopper, pose, time))
            self.hopper = None
            return True
        return False

    def look(self, pose: Pose) -> list[int]:
        """The delivery signs newly seen from ``pose`` (they are on the map from now on)."""
        seen = [n for n, sign in self.delivery.items() if n not in self.known
                and math.hypot(pose.x - sign.x, pose.y - sign.y) <= self.sight]
        self.known.update(seen)
        return seen

    def signs(self) -> tuple[tuple[int, Pose], ...]:
        """The delivery signs on the robot's map, ``(label, pose)`` by label.

        Examples
        --------
        >>> ops = CubeOperators(Pose(0, 0, 0), {2: Pose(1, 0, 0), 1: Pose(5, 0, 0)},
        ...                     cubes=[1], known=(2,))
        >>> ops.signs()
        ((2, Pose(x=1.0, y=0.0, theta=0.0)),)
        """
        return tuple((n, self.delivery[n]) for n in sorted(self.known))
