"""What the robot examples share: run a mission to its end from the command line.

``python examples/<mission>.py [--plot run.png]`` is ``petriflow run
examples/<mission>.py --sim-clock [--plot run.png]``, through the same code
(:func:`petriflow.cli._run.run_mission_main`) and with the same options: it builds the
example's graph, runs it on the reference runtime with a simulated clock until the mission
reports its end (or its time is up), prints the profile and writes the trajectory plot on
request.  Exit status 0 when the mission finished.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from petriflow.cli._run import Mission, run_mission_main
from petriflow.graph import Graph
from petriflow.robots import SimLink


def main(build: Callable[..., tuple[Graph, SimLink]], duration: float, description: str,
         argv: Sequence[str] | None = None) -> int:
    """Run the mission ``build`` makes for at most ``duration`` simulated seconds."""
    return run_mission_main(Mission(build, duration), description, argv)
