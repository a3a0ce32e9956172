"""Tests of petriflow.sim._simulation: the clock, sensor rates, determinism, recording."""

from __future__ import annotations

import math

import numpy as np
import pytest

from petriflow.errors import SimError
from petriflow.sim import (
    Container,
    DepthCamera,
    DiffDriveRobot,
    LaserScanner,
    OmniRobot,
    Person,
    Pose,
    Reading,
    Simulation,
    Wall,
    World,
    person_corridor,
)


def _noisy_run(seed, steps=12):
    sim = Simulation(person_corridor(), seed=seed)
    sim.add_robot("follower", OmniRobot(pose=sim.world.location("start")))
    sim.add_sensor("follower", "laser", LaserScanner(range_noise=0.01))
    sim.add_sensor(
        "follower",
        "camera",
        DepthCamera(columns=32, rows=24, depth_noise=0.02),
        mount=Pose(0.2, 0.0, 0.0),
        rate=5.0,
    )
    sim.command("follower", (0.8, 0.0, 0.1))
    readings: list[Reading] = []
    for _ in range(steps):
        readings += sim.step(0.1)
    return sim, readings


def _same(a, b):
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b, equal_nan=True)
    return all(np.array_equal(x, y, equal_nan=True) for x, y in zip(a, b, strict=True))


def test_same_seed_gives_identical_runs_and_different_seeds_differ():
    sim_a, a = _noisy_run(3)
    sim_b, b = _noisy_run(3)
    _, c = _noisy_run(4)
    assert [(r.time, r.robot, r.sensor) for r in a] == [(r.time, r.robot, r.sensor) for r in b]
    assert all(_same(x.data, y.data) for x, y in zip(a, b, strict=True))
    assert np.array_equal(sim_a.trajectory("follower"), sim_b.trajectory("follower"))
    assert not all(_same(x.data, y.data) for x, y in zip(a, c, strict=True))


def test_sensors_tick_at_their_rates_on_the_simulation_clock():
    sim, readings = _noisy_run(0, steps=20)
    laser = [r.time for r in readings if r.sensor == "laser"]
    camera = [r.time for r in readings if r.sensor == "camera"]
    # 12.5 Hz laser stepped at 10 Hz: one reading per step; 5 Hz camera: every second step
    assert laser == pytest.approx([0.1 * k for k in range(1, 21)])
    assert camera == pytest.approx([0.2 * k for k in range(1, 11)])
    assert sim.time == pytest.approx(2.0)


def test_a_slow_sensor_skips_steps_without_drift():
    sim = Simulation(World())
    sim.add_robot("r", DiffDriveRobot())
    sim.add_sensor("r", "slow", LaserScanner(angle_min=0, angle_max=0), rate=3.0)
    ticks = [r.time for _ in range(300) for r in sim.step(0.01)]
    assert ticks == pytest.approx([k / 3 for k in range(1, 10)], abs=0.011)
    assert len(ticks) == 9


def test_robots_hold_their_command_and_are_recorded():
    sim = Simulation(World())
    sim.add_robot("agv", DiffDriveRobot(max_accel=math.inf, max_alpha=math.inf))
    sim.command("agv", (0.5, 0.0))
    for _ in range(10):
        sim.step(0.1)
    sim.command("agv", (0.0, 0.0))
    sim.step(0.1)
    traj = sim.trajectory("agv")
    assert traj.shape == (12, 4)
    assert traj[:, 0] == pytest.approx(np.arange(12) * 0.1)
    assert traj[-1, 1] == pytest.approx(0.5) and traj[-2, 1] == pytest.approx(0.5)
    assert sim.robot("agv").pose.x == pytest.approx(0.5)


def test_other_robots_are_obstacles_to_each_robot_but_not_to_itself():
    sim = Simulation(World(walls=[Wall((10, -5), (10, 5))]))
    sim.add_robot("a", OmniRobot(pose=Pose(0, 0, 0)))
    sim.add_robot("b", OmniRobot(pose=Pose(3, 0, math.pi), radius=0.25))
    beam = LaserScanner(angle_min=0, angle_max=0)
    sim.add_sensor("a", "front", beam, mount=Pose(0.2, 0.0, 0.0))
    sim.add_sensor("b", "back", beam, mount=Pose(0.0, 0.0, math.pi))
    assert sim.sense("a", "front")[0] == pytest.approx(3 - 0.25 - 0.2)
    assert sim.sense("b", "back")[0] == pytest.approx(7.0)  # b sees the wall, not itself
    assert sim.sensor_pose("a", "front") == Pose(0.2, 0.0, 0.0)


def test_people_move_on_the_simulation_clock():
    person = Person([(3.0, 0.0), (3.0, 10.0)], speed=1.0)
    sim = Simulation(World(people=[person]))
    sim.add_robot("r", DiffDriveRobot())
    sim.add_sensor("r", "laser", LaserScanner(angle_min=0, angle_max=0))
    assert np.isfinite(sim.sense("r", "laser")[0])
    for _ in range(10):
        sim.step(0.1)
    assert sim.world.time == pytest.approx(1.0)
    assert sim.world.people[0].pose(sim.time).y == pytest.approx(1.0)
    assert sim.sense("r", "laser")[0] == math.inf  # the person walked out of the beam


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda s: s.command("ghost", (0, 0)), "has no robot 'ghost'; its robots are: r"),
        (lambda s: s.add_robot("r", DiffDriveRobot()), "already has a robot 'r'"),
        (lambda s: s.add_robot("x", "robot"), "must have pose, velocity"),
        (lambda s: s.command("r", (1, 2, 3)), "takes a command of 2 numbers, got 3"),
        (lambda s: s.sense("r", "lidar"), "has no sensor 'lidar'; its sensors are: laser"),
        (lambda s: s.add_sensor("r", "laser", LaserScanner()), "already has a sensor 'laser'"),
        (lambda s: s.add_sensor("r", "cam", DepthCamera(), rate=0), "rate must be > 0"),
        (lambda s: s.add_sensor("r", "x", object()), "must have rate and read"),
        (lambda s: s.step(-0.1), "dt must be > 0"),
    ],
)
def test_bad_calls_are_named(call, message):
    sim = Simulation(World())
    sim.add_robot("r", DiffDriveRobot())
    sim.add_sensor("r", "laser", LaserScanner())
    with pytest.raises(SimError, match=message):
        call(sim)


def test_simulation_needs_a_world_and_a_seed():
    with pytest.raises(SimError, match="needs a World"):
        Simulation("hall")  # type: ignore[arg-type]
    with pytest.raises(SimError, match="seed must be a non-negative int"):
        Simulation(World(), seed=-1)


def test_a_robot_stops_at_a_wall_and_the_collision_is_recorded():
    sim = Simulation(World(walls=[Wall((3, -5), (3, 5))]))
    sim.add_robot("agv", DiffDriveRobot(radius=0.4))
    sim.command("agv", (1.0, 0.0))
    for _ in range(60):
        sim.step(0.1)
    robot = sim.robot("agv")
    assert 3.0 - robot.radius - 0.1 <= robot.pose.x < 3.0 - robot.radius
    assert robot.velocity == (0.0, 0.0)
    assert sim.collisions and all(name == "agv" for _, name in sim.collisions)
    assert sim.collisions[0][0] < 6.0


def test_a_low_agv_drives_under_a_container_a_tall_robot_does_not():
    container = Container(Pose(3.0, 0.0, 0.0))
    for robot, gets_under in ((DiffDriveRobot(radius=0.2), True), (OmniRobot(radius=0.2), False)):
        sim = Simulation(World(containers=[container]))
        sim.add_robot("r", robot)
        sim.command("r", (1.0, 0.0) if gets_under else (1.0, 0.0, 0.0))
        x_reached = 0.0
        for _ in range(50):
            sim.step(0.1)
            x_reached = max(x_reached, sim.robot("r").pose.x)
            if sim.robot("r").pose.x >= 3.0:
                break
        assert (x_reached >= 3.0) is gets_under
        assert bool(sim.collisions) is not gets_under


def test_robots_cannot_start_inside_obstacles_or_drive_into_each_other():
    sim = Simulation(World(walls=[Wall((1, -1), (1, 1))]))
    with pytest.raises(SimError, match="overlaps an obstacle"):
        sim.add_robot("stuck", OmniRobot(pose=Pose(1.1, 0.0, 0.0)))
    sim.add_robot("a", OmniRobot(pose=Pose(-3.0, 0.0, 0.0), radius=0.3))
    sim.add_robot("b", OmniRobot(pose=Pose(-1.0, 0.0, math.pi), radius=0.3))
    sim.command("a", (1.0, 0.0, 0.0))
    sim.command("b", (1.0, 0.0, 0.0))
    for _ in range(30):
        sim.step(0.1)
    gap = sim.robot("a").pose.distance(sim.robot("b").pose)
    assert 0.6 <= gap < 0.9
    assert {name for _, name in sim.collisions} == {"a", "b"}


def test_a_long_run_keeps_its_whole_trajectory_in_bounded_memory():
    from petriflow.sim._simulation import TRACK_POINTS

    sim = Simulation(World())
    sim.add_robot("r", OmniRobot())
    sim.command("r", (0.5, 0.0, 0.0))
    steps = TRACK_POINTS + TRACK_POINTS // 2
    for _ in range(steps):
        sim.step(0.01)
    track = sim.trajectory("r")
    assert len(track) <= TRACK_POINTS + 1
    # from the start to now, in time order, at one coarser step
    assert track[0, 0] == 0.0 and track[-1, 0] == pytest.approx(steps * 0.01)
    assert np.all(np.diff(track[:, 0]) > 0)
    assert track[-1, 1] == pytest.approx(sim.robot("r").pose.x)
