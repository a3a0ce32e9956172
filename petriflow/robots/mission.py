"""Missions: a graph that drives a simulated robot until the robot says it is done.

A mission file (``examples/patsy_mission.py``) declares, at module level, ::

    MISSION = Mission(build, time=120.0)
    graph, link = MISSION.prepare()

where ``build(echo=...)`` returns a fresh ``(Graph, SimLink)``: the graph that drives the
:class:`~petriflow.robots.SimLink`'s simulation, a node of which calls
:meth:`~petriflow.robots.SimLink.finish` when the mission is over (``echo`` receives the
mission's progress lines); ``time`` is how many seconds of the runtime's clock the mission
may take.  :meth:`Mission.prepare` builds the pair the file shows to ``petriflow check``,
and the first :meth:`Mission.start` hands out that same pair, so a mission is built once
per command.  ``petriflow run FILE`` runs the mission until it is finished or its time is
up; :func:`petriflow.cli.run_mission_main` is the same run for a mission file run as a
script.  (The older form, a module-level ``MISSION_TIME`` beside ``build``, still works.)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from petriflow.errors import GraphFileError
from petriflow.graph import Graph
from petriflow.graph._load import run_user_code
from petriflow.robots.sim_nodes import SimLink

__all__ = ["Mission", "find_mission"]

Echo = Callable[[str], None] | None


@dataclass(eq=True)
class Mission:
    """A mission: ``build(echo=...)`` makes a fresh ``(Graph, SimLink)``, and the mission may
    take ``time`` seconds of the runtime's clock (see the module docstring).

    Examples
    --------
    >>> from petriflow.robots import OdometrySource, bind
    >>> from petriflow.sim import OmniRobot, Simulation, World
    >>> def build(echo=None):
    ...     link = SimLink(Simulation(World()))
    ...     link.sim.add_robot("r", OmniRobot())
    ...     g = Graph("idle")
    ...     _ = g.add(bind(OdometrySource, link, "r"), "odom")
    ...     return g, link
    >>> mission = Mission(build, 5.0)
    >>> graph, link = mission.prepare()
    >>> mission.start() == (graph, link), mission.start() == (graph, link)
    (True, False)
    """

    build: Callable[..., tuple[Graph, SimLink]]
    time: float
    file: str = "<mission>"
    # the pair prepare() built and no start() has handed out yet, and the echo it was built for
    _fresh: tuple[Graph, SimLink, Echo] | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        if (not isinstance(self.time, int | float) or isinstance(self.time, bool)
                or not self.time > 0 or not math.isfinite(self.time)):
            raise GraphFileError(f"{self.file!r}: the mission's time is {self.time!r}; give the "
                                 f"seconds the mission may take (a number > 0)", file=self.file)
        if not callable(self.build):
            raise GraphFileError(f"{self.file!r}: the mission's build is {self.build!r}; give a "
                                 f"function build(echo) returning (Graph, SimLink)",
                                 file=self.file)
        self.time = float(self.time)

    @property
    def prepared(self) -> Graph | None:
        """The graph :meth:`prepare` built and no :meth:`start` has handed out, if any."""
        return None if self._fresh is None else self._fresh[0]

    @property
    def prepared_link(self) -> SimLink | None:
        """The link of :attr:`prepared` (what a deployed part runs the graph file's own
        graph with), if any."""
        return None if self._fresh is None else self._fresh[1]

    def prepare(self, echo: Echo = print) -> tuple[Graph, SimLink]:
        """Build the mission's graph now and keep it for the next :meth:`start` with the
        same ``echo`` (what a mission file does at module level)."""
        graph, link = self._build(echo)
        self._fresh = (graph, link, echo)
        return graph, link

    def start(self, echo: Echo = print) -> tuple[Graph, SimLink]:
        """A graph and the link to its simulation that no run has used: the one
        :meth:`prepare` built, the first time, and a fresh ``build(echo=echo)`` after."""
        fresh, self._fresh = self._fresh, None
        if fresh is not None and fresh[2] is echo:
            return fresh[0], fresh[1]
        return self._build(echo)

    def _build(self, echo: Echo) -> tuple[Graph, SimLink]:
        # as for a failing import of the file: one line naming the file, then the file's
        # own traceback
        built = run_user_code(Path(self.file).resolve(), self.file, "build(echo)",
                              f"{self.file!r}: build(echo) failed",
                              lambda: self.build(echo=echo))
        if not (isinstance(built, tuple) and len(built) == 2 and isinstance(built[0], Graph)
                and isinstance(built[1], SimLink)):
            raise GraphFileError(f"{self.file!r}: build(echo) returned {built!r:.80}; a mission's "
                                 f"build returns (Graph, SimLink)", file=self.file)
        return built[0], built[1]


def find_mission(namespace: Mapping[str, Any], file: str) -> Mission | None:
    """The mission the namespace of graph file ``file`` declares (``MISSION``, or the older
    ``MISSION_TIME`` beside ``build``), or ``None``.

    >>> find_mission({"graph": None}, "plain.py") is None
    True
    >>> find_mission({"MISSION_TIME": 20, "build": lambda echo=None: None}, "m.py").time
    20.0
    """
    declared = namespace.get("MISSION")
    if declared is not None:
        if not isinstance(declared, Mission):
            raise GraphFileError(f"{file!r}: MISSION is {declared!r:.80}; declare "
                                 f"MISSION = Mission(build, time=SECONDS)", file=file)
        if declared.file == "<mission>":
            declared.file = file
        return declared
    if "MISSION_TIME" not in namespace:
        return None
    limit, build = namespace["MISSION_TIME"], namespace.get("build")
    if (not isinstance(limit, int | float) or isinstance(limit, bool) or not limit > 0
            or not math.isfinite(limit)):
        raise GraphFileError(f"{file!r}: MISSION_TIME is {limit!r}; give the seconds the "
                             f"mission may take (a number > 0)", file=file)
    if not callable(build):
        raise GraphFileError(f"{file!r} defines MISSION_TIME but no function build(echo) "
                             f"returning (Graph, SimLink); a mission needs both", file=file)
    return Mission(build, float(limit), file)
