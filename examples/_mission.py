"""What the robot examples share: run a mission to its end from the command line.

``python examples/<mission>.py [--plot run.png]`` builds the example's graph, runs it on
the reference runtime with a simulated clock until the mission reports its end (or its
time is up), and writes the trajectory plot on request.  Exit status 0 when the mission
finished.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence

from petriflow.graph import Graph
from petriflow.nodes.sim_nodes import SimLink, run_mission


def main(build: Callable[..., tuple[Graph, SimLink]], duration: float, description: str,
         argv: Sequence[str] | None = None) -> int:
    """Run the mission ``build`` makes for at most ``duration`` simulated seconds."""
    from petriflow.runtime import Runtime, SimClock
    from petriflow.sim import plot_trajectory

    parser = argparse.ArgumentParser(description=description.splitlines()[0])
    parser.add_argument("--plot", metavar="PNG", help="write the trajectory plot here")
    args = parser.parse_args(argv)
    graph, link = build(echo=print)
    with Runtime(graph, clock=SimClock()) as runtime:
        finished = run_mission(runtime, link, duration=duration)
    if args.plot:
        print(f"trajectory: {plot_trajectory(link.sim, args.plot)}")
    return 0 if finished else 1
