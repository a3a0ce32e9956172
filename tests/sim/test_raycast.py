"""Tests of petriflow.sim._raycast: every primitive kind at a known distance."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.sim._raycast import Scene, cast, cull


def _scene(**kw):
    return Scene.build(
        walls=kw.get("walls", []),
        boxes=kw.get("boxes", []),
        cylinders=kw.get("cylinders", []),
        holes=kw.get("holes", []),
    )


def _dir(azimuth, elevation=0.0):
    return np.array(
        [
            [
                math.cos(elevation) * math.cos(azimuth),
                math.cos(elevation) * math.sin(azimuth),
                math.sin(elevation),
            ]
        ]
    )


@settings(max_examples=40, deadline=None)
@given(st.floats(0.5, 20), st.floats(-1.0, 1.0))
def test_vertical_face_hit_at_known_distance_with_unit_normal(x, azimuth):
    scene = _scene(walls=[((x, -100.0), (x, 100.0), 0.0, 2.0)])
    dist, normal = cast(scene, np.array([0.0, 0.0, 0.5]), _dir(azimuth))
    assert dist[0] == pytest.approx(x / math.cos(azimuth), rel=1e-9)
    assert np.abs(normal[0]) == pytest.approx([1.0, 0.0, 0.0], abs=1e-12)


def test_a_ray_over_a_wall_or_past_its_end_misses():
    scene = _scene(walls=[((3.0, -1.0), (3.0, 1.0), 0.0, 0.4)])
    over, _ = cast(scene, np.array([0.0, 0.0, 0.5]), _dir(0.0))
    past, _ = cast(scene, np.array([0.0, 0.0, 0.2]), _dir(math.atan2(1.5, 3.0)))
    assert over[0] == math.inf and past[0] == math.inf


def test_cylinder_side_and_cap():
    scene = _scene(cylinders=[((4.0, 0.0), 0.5, 0.0, 1.0)])
    side, n = cast(scene, np.array([0.0, 0.0, 0.5]), _dir(0.0))
    assert side[0] == pytest.approx(3.5)
    assert n[0] == pytest.approx([-1.0, 0.0, 0.0])
    # looking straight down from above the cap
    cap, n = cast(scene, np.array([4.2, 0.0, 3.0]), np.array([[0.0, 0.0, -1.0]]))
    assert cap[0] == pytest.approx(2.0)
    assert n[0] == pytest.approx([0.0, 0.0, 1.0])


def test_rotated_box_top_and_overhang_underside():
    box = ((2.0, 0.0), (1.0, 0.4), math.pi / 4, 0.5, 0.8)
    scene = _scene(boxes=[box])
    top, _ = cast(scene, np.array([2.0, 0.0, 2.0]), np.array([[0.0, 0.0, -1.0]]))
    assert top[0] == pytest.approx(1.2)
    under, _ = cast(scene, np.array([2.0, 0.0, 0.1]), np.array([[0.0, 0.0, 1.0]]))
    assert under[0] == pytest.approx(0.4)
    # outside the rotated footprint (along the unrotated long axis) there is no box
    miss, _ = cast(scene, np.array([2.45, 0.0, 2.0]), np.array([[0.0, 0.0, -1.0]]))
    assert miss[0] == pytest.approx(2.0)  # the floor


def test_floor_is_cut_out_by_holes_whose_bottom_is_seen():
    square = np.array([(1.0, -1.0), (3.0, -1.0), (3.0, 1.0), (1.0, 1.0)])
    down = _dir(0.0, -math.pi / 4)
    flat, _ = cast(_scene(), np.array([0.0, 0.0, 2.0]), down)
    assert flat[0] == pytest.approx(2.0 * math.sqrt(2))
    pit, normal = cast(_scene(holes=[(square, 0.5)]), np.array([0.0, 0.0, 2.0]), down)
    assert pit[0] == pytest.approx(2.5 * math.sqrt(2))
    assert normal[0] == pytest.approx([0.0, 0.0, 1.0])
    # a bottomless hole: the ray ends on the hole's far inner wall, below the floor
    deep, _ = cast(_scene(holes=[(square, math.inf)]), np.array([0.0, 0.0, 2.0]), down)
    assert deep[0] == pytest.approx(3.0 * math.sqrt(2))


def test_the_nearest_of_many_primitives_wins_in_blocks():
    walls = [((x, -50.0), (x, 50.0), 0.0, 2.0) for x in (9.0, 5.0, 7.0)]
    scene = _scene(walls=walls, cylinders=[((6.0, 0.0), 0.2, 0.0, 2.0)])
    az = np.linspace(-0.3, 0.3, 10_001)  # more rays than one block
    dirs = np.column_stack([np.cos(az), np.sin(az), np.zeros_like(az)])
    dist, _ = cast(scene, np.array([0.0, 0.0, 1.0]), dirs)
    assert dist == pytest.approx(5.0 / np.cos(az))


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-8, 8), st.floats(-8, 8)), min_size=2, max_size=12),
    st.floats(-math.pi, math.pi),
    st.floats(2.0, 12.0),
)
def test_culling_keeps_every_hit_within_range(centres, heading, max_range):
    from petriflow.sim import Box, Container, Cylinder, DepthCamera, Pose, Wall, World

    half = len(centres) // 2
    world = World(
        walls=[Wall((x, y), (x + 1.0, y + 2.0)) for x, y in centres[:half]],
        cylinders=[Cylinder((x, y), 0.3, height=1.0) for x, y in centres[half:]],
        boxes=[Box((x, -y), (0.5, 1.0), height=0.6, yaw=x) for x, y in centres],
        containers=[Container(Pose(3.0, 0.0, heading))],
    )
    _, base = DepthCamera(columns=24, rows=18).rays()
    flat = base.reshape(-1, 3)
    c, s = math.cos(heading), math.sin(heading)
    dirs = np.column_stack(
        [c * flat[:, 0] - s * flat[:, 1], s * flat[:, 0] + c * flat[:, 1], flat[:, 2]]
    )
    origin = np.array([0.0, 0.0, 0.1])
    scene = world._scene()
    full, _ = cast(scene, origin, dirs)
    culled, _ = cast(cull(scene, origin, dirs, max_range), origin, dirs)
    near = full <= max_range
    assert np.array_equal(full[near], culled[near])
    assert np.all(culled[~near] > max_range)
