"""The fetch-and-delivery robot of section 4.3.7 as an SDF+ graph driven by its FSM.

The SICK Robot Day 2014 robot fetches a labelled cube at a filling station of
:func:`petriflow.sim.robot_day_arena` and delivers it to the station of its label.  One
source, the odometry (``odom``, 10 Hz), clocks one node, ``behaviours``
(:func:`~petriflow.nodes.fetch_nodes.behaviour_switch`), which runs the behaviour of the
FSM's current state and commands the robot (``drive``), reading the stations (``stations``,
on each odometry message) and asking them (``signal``): as in chapter 4, the states of
the FSM ``control`` of figure 4.9 beside the graph do the control.  Each state arms its
behaviour on entry (an event into the slot of ``behaviours`` named after it) and waits
for the behaviour's exits (events of ``behaviours``):

``wait for go signal`` -(go)-> ``explore centre`` -(timeout: the drive is done)->
``fetch cube`` -(received cube N, station N is known)-> ``deliver cube``, or -(received
cube N, station N is unknown)-> ``find delivery for N`` -(station N found)-> ``deliver
cube`` -(cube delivered)-> ``fetch cube``.

What is simplified, and why:

* ``fetch cube`` is one state whose behaviour runs the sub-machine of figure 4.10 inside
  (go to free filling station -> position to target / drive to wall -> signal on, wait,
  signal off -> back up -> evaluate cube; no cube: retry), as Fetch Cube is one node of
  figure 8.3: so the two control structures compared have the same states.  "Received
  cube N" and the lookup of station N are one step with two exits (the events
  ``known``/``unknown``); the figure's decision after "received cube N" has no behaviour
  of its own.  The retries after "no target found" and "error or timeout" cannot happen
  in the simulation and are left out.
* The error exits of figure 4.9 ("no cube", "cube still inside hopper"; the figure omits
  the error states themselves) cannot happen in the simulation and are left out.

The mission ends when the cube has been taken out at its delivery station (``watch``).
``petriflow check examples/fetch_delivery_sdf.py`` proves both graphs of the file
deadlock-free and 1-safe in a few seconds (the state equation and place invariants; the
stubborn-set search run alone, ``--no-structural --no-symbolic``, agrees over the 5,950
markings it explores of the mission graph);
``python examples/fetch_delivery_sdf.py --plot run.png`` runs the mission and draws the
trajectory. ``control`` is the control sub-graph that ``petriflow equiv`` compares with
the AFG version (``examples/fetch_delivery.toml``): the FSM over a stand-in per
behaviour (its slot and its exits; :func:`_fetch_delivery.stand_in`), the switch split
into its behaviours, so that the FSM sees the same slots and events. The two control
sub-graphs are trace-equivalent but not branching bisimilar: a behaviour here commits to
its exit (triggers the event) before the FSM takes the transition, while in the AFG the
exit and the handover of the activity are one firing.
"""

from __future__ import annotations

import sys
from typing import Any

import _fetch_delivery
from _fetch_delivery import BEHAVIOURS

from petriflow.cli import run_mission_main
from petriflow.graph import Graph, PortRef
from petriflow.nodes.fetch_nodes import behaviour_switch
from petriflow.robots import Mission, SimLink

#: Simulated seconds the mission may take.
MISSION_TIME = _fetch_delivery.MISSION_TIME

#: The states of figure 4.9 and the behaviour each arms on entry.
STATES = {
    "wait for go signal": "wait",
    "explore centre": "explore",
    "fetch cube": "fetch",
    "find delivery for N": "find",
    "deliver cube": "deliver",
}

#: The transitions of figure 4.9: (source, target, event waited for, name).
TRANSITIONS = [
    ("wait for go signal", "explore centre", "go", "go"),
    ("explore centre", "fetch cube", "done", "timeout"),
    ("fetch cube", "deliver cube", "known", "station N is known"),
    ("fetch cube", "find delivery for N", "unknown", "station N is unknown"),
    ("find delivery for N", "deliver cube", "found", "station N found"),
    ("deliver cube", "fetch cube", "delivered", "cube delivered"),
]


def _control(g: Graph, arm: dict[str, PortRef], exits: dict[str, PortRef]) -> None:
    """The FSM beside ``g``: ``arm`` is the slot arming each behaviour, ``exits`` the event
    of each exit."""
    fsm = g.fsm("control", states=list(STATES), initial="wait for go signal")
    for state, behaviour in STATES.items():
        fsm.on_entry(state, arm[behaviour])
    for src, dst, event, name in TRANSITIONS:
        fsm.transition(src, dst, on=exits[event], name=name)


def build(echo: Any = None) -> tuple[Graph, SimLink]:
    """A fresh simulation and the mission graph with its FSM."""
    g, link, odom, drive, view = _fetch_delivery.mission("fetch_sdf", "sdf+", echo=echo)
    request = _fetch_delivery.station_signal(g, link, "signal")
    switch = g.add(behaviour_switch(**BEHAVIOURS), "behaviours")
    g.connect(odom.state, switch.state)
    g.connect(view.view, switch.view)
    g.connect(switch.command, drive.command)
    g.connect(switch.request, request.request)
    _control(g, {b: switch[b] for b in BEHAVIOURS},
             {e: switch[e] for _, _, e, _ in TRANSITIONS})
    return g, link


MISSION = Mission(build, MISSION_TIME)
graph, link = MISSION.prepare()
#: The control sub-graph: the FSM over the behaviours' stand-ins, wired by ``_control``
#: (the switch split into its behaviours: the FSM sees the same slots and events).
control, _stand_ins = _fetch_delivery.control_graph("fetch_sdf_control", "sdf+", BEHAVIOURS)
_control(control, {b: n.start for b, n in _stand_ins.items()},
         {e.name: _stand_ins[k][e.name] for k, t in BEHAVIOURS.items() for e in t.spec.events})
graphs = [graph, control]


def main(argv: list[str] | None = None) -> int:
    """Run the mission to its end; ``--plot FILE`` draws the trajectory."""
    return run_mission_main(MISSION, __doc__ or "", argv)


if __name__ == "__main__":
    sys.exit(main())
