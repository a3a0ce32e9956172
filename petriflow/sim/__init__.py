"""A small simulated robot world to drive perception and control without hardware.

A :class:`World` is a frozen value: walls, box and cylinder obstacles with heights, holes
in the floor, payload containers on four wheels and people walking paths.  Robots
(:class:`OmniRobot`, :class:`DiffDriveRobot`) are frozen values too, moved by
``robot.step(command, dt)``.  Sensors ray-cast into a world: :class:`LaserScanner` gives
planar ranges, :class:`DepthCamera` an organised point cloud with intensities like the
TOF camera of the dissertation's chapter 6.  A :class:`Simulation` steps robots, people
and sensors (each at its rate) on one clock, deterministically under a seed, and records
trajectories that :func:`plot_trajectory` draws.  :func:`patsy_hall`,
:func:`person_corridor` and :func:`robot_day_arena` are the dissertation's scenarios;
:class:`CubeOperators` are the people at the stations of the last, who fill and empty a
robot's hopper (``Simulation.add_operators``).

Everything here is plain numpy and knows nothing of graphs: node wrappers that make the
sensors source nodes (a :class:`Reading` per tick, stamped with the simulation time) and
the robots' commands sink nodes belong to :mod:`petriflow.robots`.
"""

from petriflow.sim._geometry import Pose, wrap_angle
from petriflow.sim._operators import CubeOperators, Delivery
from petriflow.sim._plot import plot_trajectory, write_png
from petriflow.sim._robots import DiffDriveRobot, OmniRobot
from petriflow.sim._sensors import DepthCamera, DepthFrame, LaserScanner
from petriflow.sim._simulation import Reading, Robot, Sensor, Simulation
from petriflow.sim._world import Box, Container, Cylinder, Hole, Person, Wall, World
from petriflow.sim._worlds import patsy_hall, person_corridor, robot_day_arena

__all__ = [
    "Box",
    "Container",
    "CubeOperators",
    "Cylinder",
    "Delivery",
    "DepthCamera",
    "DepthFrame",
    "DiffDriveRobot",
    "Hole",
    "LaserScanner",
    "OmniRobot",
    "Person",
    "Pose",
    "Reading",
    "Robot",
    "Sensor",
    "Simulation",
    "Wall",
    "World",
    "patsy_hall",
    "person_corridor",
    "plot_trajectory",
    "robot_day_arena",
    "wrap_angle",
    "write_png",
]
