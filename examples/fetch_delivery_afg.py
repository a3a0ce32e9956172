"""The fetch-and-delivery robot of section 8.1 (figure 8.3) as an activity flow graph.

The SICK Robot Day 2014 robot (chapter 4) fetches a labelled cube at a filling station of
:func:`petriflow.sim.robot_day_arena` and delivers it to the station of its label.  One
source, the odometry (``odom``, 10 Hz), clocks the behaviours of
:mod:`petriflow.nodes.fetch_nodes`; the one that holds the activity commands the robot
(``motion`` -> ``drive``) and, when it perceives the stations (``stations``, read on each
odometry message), asks them (``signal_fetch``, ``signal_find``, ``signal_deliver``).  No
FSM: the activity walks the nodes of figure 8.3,

``*init`` -> ``wait`` (Wait for Start: the go signal) -> ``explore`` (Explore: MoveRobot
2 m diagonally) -> ``fetch`` (Fetch Cube) -> ``deliver`` (Deliver Cube) when the map
knows the cube's station, else ``find`` (Find Delivery: drive around the arena
counter-clockwise until the station's sign is seen) -> ``deliver``; ``deliver`` hands the
activity back to ``fetch`` for the next cube.

What is simplified, and why:

* Fetch Cube is one node that runs the sub-machine of figure 4.10 inside (go to the
  free filling station -> position to target / drive to wall -> signal on, wait, signal
  off -> back up -> evaluate cube; no cube: retry from the start), not a sub-graph of
  five nodes: every node that cycles multiplies the compiled state space (about 16
  times), and the deadlock proof of the mission is meant to take seconds.  Wait for
  Start (the sub-graph of figure 8.1) is one node too.  "Position to target" and "drive to
  wall" are one PositionToTarget approach each (the simulation has no target signs to
  detect); the retries after "no target found" and "error or timeout" cannot happen in
  the simulation and are left out.  Deliver Cube runs the same routine at the delivery
  station.
* The sign mapping and map lookup of figure 8.2 are the simulated world's record of seen
  signs (:class:`~petriflow.sim.CubeOperators`, reached through the ``stations`` view and
  the ``signal_*`` requests); Fetch Cube's two exits ``known``/``unknown`` are the lookup's
  two activity flows.
* The perception nodes of figure 8.3 (cube, sign and target detection) are left out: the
  simulation tells the behaviours what they would detect.

The mission ends when the cube has been taken out at its delivery station (``watch``).
``petriflow check examples/fetch_delivery_afg.py`` proves both graphs of the file
deadlock-free and 1-safe in a few seconds (the state equation and place invariants; the
stubborn-set search run alone, ``--no-structural --no-symbolic``, agrees over the 6,923
markings it explores of the mission graph);
``python examples/fetch_delivery_afg.py --plot run.png`` runs the mission and draws the
trajectory. ``control`` is the control sub-graph that ``petriflow equiv`` compares with
the SDF+ version (``examples/fetch_delivery.toml``): the activity's connections of
figure 8.3 over a stand-in per behaviour (its slot and its exits;
:func:`_fetch_delivery.stand_in`).
"""

from __future__ import annotations

import sys
from typing import Any

import _fetch_delivery
from _fetch_delivery import BEHAVIOURS

from petriflow.cli import run_mission_main
from petriflow.graph import Graph, NodeHandle
from petriflow.nodes.generic import first_of
from petriflow.robots import Mission, SimLink

#: Simulated seconds the mission may take.
MISSION_TIME = _fetch_delivery.MISSION_TIME

#: The control of figure 8.3: (event, behaviour it hands the activity to).
HANDOVERS = [
    ("wait.go", "explore"),
    ("explore.done", "fetch"),
    ("fetch.known", "deliver"),
    ("fetch.unknown", "find"),
    ("find.found", "deliver"),
    ("deliver.delivered", "fetch"),
]


def _control(g: Graph, nodes: dict[str, NodeHandle],
             handovers: list[tuple[str, str]] = HANDOVERS) -> None:
    g.add_init()
    g.connect("*init", nodes["wait"].start, active=True)
    for event, target in handovers:
        owner, port = event.split(".")
        g.connect(nodes[owner][port], nodes[target].start, active=True)


def build(echo: Any = None) -> tuple[Graph, SimLink]:
    """A fresh simulation and the mission graph that drives the robot in it."""
    g, link, odom, drive, view = _fetch_delivery.mission("fetch_afg", "afg", echo=echo)
    motion = g.add(first_of(len(BEHAVIOURS)), "motion")  # the active behaviour is in charge
    g.connect(motion.out, drive.command)
    nodes = {}
    for i, (k, node_type) in enumerate(BEHAVIOURS.items()):
        nodes[k] = g.add(node_type, k)
        g.connect(odom.state, nodes[k].state)
        g.connect(nodes[k].command, motion[f"in{i}"])
        if "view" in {p.name for p in node_type.spec.inputs}:
            # a sink per behaviour that asks: a merge of the three would join concurrent
            # outputs, and its interleavings multiply the explored state space by seven
            g.connect(view.view, nodes[k].view)
            g.connect(nodes[k].request,
                      _fetch_delivery.station_signal(g, link, f"signal_{k}").request)
    _control(g, nodes)
    return g, link


MISSION = Mission(build, MISSION_TIME)
graph, link = MISSION.prepare()
#: The control sub-graph: the behaviours' stand-ins, wired by the same ``_control``.
control, _stand_ins = _fetch_delivery.control_graph("fetch_afg_control", "afg", BEHAVIOURS)
_control(control, _stand_ins)
graphs = [graph, control]


def main(argv: list[str] | None = None) -> int:
    """Run the mission to its end; ``--plot FILE`` draws the trajectory."""
    return run_mission_main(MISSION, __doc__ or "", argv)


if __name__ == "__main__":
    sys.exit(main())
