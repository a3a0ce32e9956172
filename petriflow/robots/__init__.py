"""Robots in the simulated world: the nodes that tie a graph to :mod:`petriflow.sim`.

A layer above :mod:`petriflow.nodes` (the algorithms and node types, which know only the
messages of :mod:`petriflow.messages`) and :mod:`petriflow.sim` (the world): a
:class:`SimLink` owns one simulation and steps it along the runtime's clock; :func:`bind`
makes the sensor sources and actuator sinks of one of its robots; a :class:`Mission`
(:mod:`~petriflow.robots.mission`) is a graph file's robot run to the end of its task.
"""

from petriflow.robots.mission import Mission, find_mission
from petriflow.robots.sim_nodes import (
    DepthReader,
    DepthSource,
    LaserReader,
    LaserSource,
    LiftCommand,
    OdometrySource,
    SimLink,
    StationReader,
    StationSignal,
    VelocityCommand,
    bind,
    occupancy_grid,
    run_mission,
)

__all__ = [
    "DepthReader",
    "DepthSource",
    "LaserReader",
    "LaserSource",
    "LiftCommand",
    "Mission",
    "OdometrySource",
    "SimLink",
    "StationReader",
    "StationSignal",
    "VelocityCommand",
    "bind",
    "find_mission",
    "occupancy_grid",
    "run_mission",
]
