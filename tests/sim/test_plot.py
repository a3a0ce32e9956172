"""Tests of petriflow.sim._plot: the PNG writer and the trajectory picture."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest

from petriflow.errors import SimError
from petriflow.sim import DiffDriveRobot, Simulation, patsy_hall, plot_trajectory, write_png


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
    image = _read_png(plot_trajectory(sim, tmp_path / "run.png", size=400, margin=0.5))
    # the hall spans 0..20 x 0..12 m; with the margin 21 m map onto 400 pixels
    scale = 400 / 21
    assert image.shape[:2] == (round(13 * scale), 400)
    black = np.all(image == (0, 0, 0), axis=-1)
    assert black[:, round(0.5 * scale)].mean() > 0.9  # the west wall, top to bottom
    red = np.all(image == (220, 30, 30), axis=-1)  # the first robot's colour
    rows, cols = np.nonzero(red)
    end = sim.robot("agv")
    # a straight drive east along y = 2, ending in the footprint circle at the final pose
    row_y2 = (12.5 - 2.0) * scale
    assert cols.min() >= (0.5 + 2.0) * scale - 2
    assert cols.max() <= (0.5 + end.pose.x + end.radius) * scale + 2
    straight = cols < (0.5 + end.pose.x - end.radius) * scale - 2
    assert straight.sum() > 50
    assert np.all(np.abs(rows[straight] - row_y2) <= 2)


def test_plot_checks_its_arguments(tmp_path):
    with pytest.raises(SimError, match="needs a Simulation"):
        plot_trajectory("sim", tmp_path / "x.png")  # type: ignore[arg-type]
    sim = Simulation(patsy_hall())
    with pytest.raises(SimError, match="size must be an int"):
        plot_trajectory(sim, tmp_path / "x.png", size=3)
