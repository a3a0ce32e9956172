"""Tests of petriflow.sim._plot: the PNG writer and the trajectory picture."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest

from petriflow.errors import SimError
from petriflow.sim import (
    DiffDriveRobot,
    OmniRobot,
    Simulation,
    patsy_hall,
    person_corridor,
    plot_trajectory,
    write_png,
)
from petriflow.sim._plot import _BOTTOM, _GAP, _LEFT, _TOP


def _read_png(path):
    """Decode the PNGs write_png makes (8-bit RGB, filter 0): (H, W, 3) uint8."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, chunks = 8, {}
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        (crc,) = struct.unpack(">I", data[pos + 8 + length : pos + 12 + length])
        assert crc == zlib.crc32(kind + body)
        chunks.setdefault(kind, b"")
        chunks[kind] += body
        pos += 12 + length
    width, height, depth, colour, _, _, _ = struct.unpack(">IIBBBBB", chunks[b"IHDR"])
    assert (depth, colour) == (8, 2) and b"IEND" in chunks
    raw = zlib.decompress(chunks[b"IDAT"])
    rows = np.frombuffer(raw, np.uint8).reshape(height, 1 + 3 * width)
    assert np.all(rows[:, 0] == 0)
    return rows[:, 1:].reshape(height, width, 3)


def test_write_png_round_trips(tmp_path):
    image = np.random.default_rng(0).integers(0, 256, size=(7, 5, 3), dtype=np.uint8)
    out = write_png(tmp_path / "noise.png", image)
    assert np.array_equal(_read_png(out), image)


def test_write_png_rejects_what_is_not_an_rgb_image(tmp_path):
    with pytest.raises(SimError, match=r"\(H, W, 3\) uint8"):
        write_png(tmp_path / "x.png", np.zeros((4, 4), np.uint8))


def test_plot_draws_the_world_and_the_trajectory(tmp_path):
    hall = patsy_hall()
    sim = Simulation(hall)
    sim.add_robot("agv", DiffDriveRobot(pose=hall.location("start")))
    sim.command("agv", (0.8, 0.0))
    for _ in range(60):
        sim.step(0.1)
    picture = _read_png(plot_trajectory(sim, tmp_path / "run.png", size=400, margin=0.5))
    # the hall spans 0..20 x 0..12 m; with the margin 21 m map onto 400 pixels, framed by
    # the title above, the axes left and below and the legend right
    scale = 400 / 21
    assert picture.shape[0] >= _TOP + round(13 * scale) + _BOTTOM
    assert picture.shape[1] > _LEFT + 400 + _GAP
    image = picture[_TOP:_TOP + round(13 * scale), _LEFT:_LEFT + 400]
    black = np.all(image == (0, 0, 0), axis=-1)
    assert black[:, round(0.5 * scale)].mean() > 0.9  # the west wall, top to bottom
    red = np.all(image == (220, 30, 30), axis=-1)  # the first robot's colour
    rows, cols = np.nonzero(red)
    end = sim.robot("agv")
    # a straight drive east along y = 2, ending in the footprint circle at the final pose
    row_y2 = (12.5 - 2.0) * scale
    assert cols.min() >= (0.5 + 2.0) * scale - 6  # the ring marking where it started
    assert cols.max() <= (0.5 + end.pose.x + end.radius) * scale + 2
    straight = (cols < (0.5 + end.pose.x - end.radius) * scale - 2) & (
        cols > (0.5 + 2.0) * scale + 6)
    assert straight.sum() > 50
    assert np.all(np.abs(rows[straight] - row_y2) <= 2)


def test_plot_checks_its_arguments(tmp_path):
    with pytest.raises(SimError, match="needs a Simulation"):
        plot_trajectory("sim", tmp_path / "x.png")  # type: ignore[arg-type]
    sim = Simulation(patsy_hall())
    with pytest.raises(SimError, match="size must be an int"):
        plot_trajectory(sim, tmp_path / "x.png", size=3)


def _corridor_run(steps: int = 80) -> Simulation:
    sim = Simulation(person_corridor())
    sim.add_robot("robot", OmniRobot(pose=sim.world.location("start")))
    sim.command("robot", (0.8, 0.0, 0.0))
    for _ in range(steps):
        sim.step(0.1)
    return sim


def test_the_svg_explains_itself(tmp_path):
    svg = plot_trajectory(_corridor_run(), tmp_path / "run.svg", size=600).read_text()
    assert svg.startswith("<svg") and "<title>trajectories, t = 8.0 s</title>" in svg
    for text in ("x [m]", "y [m]", "legend", "robot", "person", "start", "goal", "end",
                 "time mark (s)", "wall", "obstacle", "scale: "):
        assert f">{text}" in svg, text
    # axis ticks in metres along x: 0, 10, 20, 30 (the corridor is 30 m long)
    for tick in ("0", "10", "20", "30"):
        assert f'text-anchor="middle" fill="#282828">{tick}</text>' in svg, tick
    # time marks along the robot's track, labelled in seconds
    assert '>2</text>' in svg and '>8</text>' in svg


def test_every_track_stays_visible_and_places_have_their_own_markers(tmp_path):
    svg = plot_trajectory(_corridor_run(), tmp_path / "run.svg", size=600).read_text()
    robot = svg.index('stroke="#dc1e1e" stroke-width="3.0"')  # the robot's track, wide
    person = svg.index('stroke="#c800a0" stroke-width="2.0" stroke-linecap="round" '
                       'stroke-linejoin="round" stroke-dasharray="6 6"')
    assert robot < person  # the person's dashed path is drawn over the robot's track
    goal_flag = 'fill="#006e00"/>'
    assert goal_flag in svg  # the goal's flag
    assert svg.count('stroke="#009600" stroke-width="2.5"') >= 1  # the start's square


def test_waypoints_are_diamonds_and_named(tmp_path):
    hall = patsy_hall()
    sim = Simulation(hall)
    sim.add_robot("agv", DiffDriveRobot(pose=hall.location("start")))
    sim.step(0.1)
    svg = plot_trajectory(sim, tmp_path / "hall.svg", size=400, title="PATSY").read_text()
    assert "<title>PATSY</title>" in svg
    for name in ("pickup", "container", "drop_off"):
        assert f">{name}</text>" in svg
    assert ">named place</text>" in svg and ">container</text>" in svg


def test_the_png_has_its_title_legend_and_axes(tmp_path):
    image = _read_png(plot_trajectory(_corridor_run(), tmp_path / "run.png", size=600))
    ink = np.all(image == (40, 40, 40), axis=-1)
    assert ink[:_TOP].any()  # the title
    assert ink[:, :_LEFT].any()  # the y tick labels
    assert ink[-_BOTTOM:].any()  # the x tick labels and the axis name
    red = np.all(image == (220, 30, 30), axis=-1)
    assert red[:, _LEFT + 600 + _GAP:].any()  # the robot's sample in the legend
