"""Tests of petriflow.nodes.obstacles on synthetic point clouds with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.errors import ParameterError
from petriflow.nodes.obstacles import (
    ObstacleParams,
    PointClass,
    classify_points,
    euclidean_clusters,
    find_hazards,
    hazard_grid,
    new_hazard_map,
    preprocess_cloud,
    recenter_hazard_map,
    update_hazard_map,
)

FLOOR, BOX, HOLE, NONE = 0, 1, 2, 3


def _slab(origin, d, lo, hi):
    """Entry and exit ray parameters of axis-aligned boxes, vectorised over rays."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t1 = (lo - origin) / d
        t2 = (hi - origin) / d
    t1 = np.where(d == 0, np.where((origin >= lo) & (origin <= hi), -np.inf, np.inf), t1)
    t2 = np.where(d == 0, np.where((origin >= lo) & (origin <= hi), np.inf, -np.inf), t2)
    return np.minimum(t1, t2).max(axis=-1), np.maximum(t1, t2).min(axis=-1)


def synthetic_cloud(
    rows=120,
    cols=160,
    *,
    height=0.6,
    pitch=0.5235987755982988,  # 30 degrees
    box=((1.6, -0.25, 0.0), (1.9, 0.15, 0.3)),
    hole=((1.5, 0.4, -0.4), (2.1, 0.9, 0.0)),
    max_range=6.0,
):
    """A tilted depth camera over a floor with a box on it and a hole in it.

    Returns the cloud (rows, cols, 3) in the robot frame and what each pixel hit.
    """
    f = (cols / 2) / math.tan(math.radians(30))  # 60 degrees horizontal field of view
    r, c = np.mgrid[0:rows, 0:cols].astype(float)
    d_cam = np.stack(
        [np.ones_like(r), -(c - (cols - 1) / 2) / f, -(r - (rows - 1) / 2) / f], axis=-1
    )
    cp, sp = math.cos(pitch), math.sin(pitch)
    d = np.stack(
        [
            cp * d_cam[..., 0] + sp * d_cam[..., 2],
            d_cam[..., 1],
            -sp * d_cam[..., 0] + cp * d_cam[..., 2],
        ],
        axis=-1,
    )
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    o = np.array([0.0, 0.0, height])
    with np.errstate(divide="ignore", invalid="ignore"):
        t_floor = np.where(d[..., 2] < 0, -height / d[..., 2], np.inf)
    hit = np.full((rows, cols), NONE)
    t = np.full((rows, cols), np.inf)
    on_floor = np.isfinite(t_floor)
    p_floor = o + t_floor[..., None] * d
    hit[on_floor], t[on_floor] = FLOOR, t_floor[on_floor]
    if hole is not None:
        lo, hi = np.array(hole[0]), np.array(hole[1])
        in_hole = (
            on_floor
            & (p_floor[..., 0] > lo[0])
            & (p_floor[..., 0] < hi[0])
            & (p_floor[..., 1] > lo[1])
            & (p_floor[..., 1] < hi[1])
        )
        _, t_exit = _slab(o, d, lo, hi)
        hit[in_hole], t[in_hole] = HOLE, t_exit[in_hole]
    if box is not None:
        t_in, t_out = _slab(o, d, np.array(box[0]), np.array(box[1]))
        on_box = (t_in <= t_out) & (t_in > 0) & (t_in < t)
        hit[on_box], t[on_box] = BOX, t_in[on_box]
    cloud = o + t[..., None] * d
    far = ~np.isfinite(t) | (t > max_range)
    cloud[far] = np.nan
    hit[far] = NONE
    return cloud, hit


def _near(cloud, lo, hi, margin):
    x, y = cloud[..., 0], cloud[..., 1]
    return (x > lo[0] - margin) & (x < hi[0] + margin) & (y > lo[1] - margin) & (y < hi[1] + margin)


@pytest.mark.parametrize("shape", [(120, 160), (240, 320)])
def test_box_is_obstacle_floor_is_floor_hole_is_negative(shape):
    box = ((1.6, -0.25, 0.0), (1.9, 0.15, 0.3))
    hole = ((1.5, 0.4, -0.4), (2.1, 0.9, 0.0))
    cloud, hit = synthetic_cloud(*shape, box=box, hole=hole)
    result = classify_points(cloud)
    labels = result.labels
    assert labels.shape == shape

    on_box = hit == BOX
    assert on_box.sum() > 50
    assert not (labels[on_box] == PointClass.FLOOR).any()
    assert (labels[on_box] == PointClass.OBSTACLE).mean() > 0.6

    in_hole = hit == HOLE
    deep = in_hole & (cloud[..., 2] < -0.06)
    assert deep.sum() > 50
    assert (labels[deep] == PointClass.NEGATIVE).all()

    # Floor away from box and hole, except where the image ends within delta_x: there is
    # no predecessor or successor far enough in x.
    step = ObstacleParams().step_x
    x = cloud[..., 0]
    edge = (np.abs(x - x[:1]) <= step) | (np.abs(x - x[-1:]) <= step)
    clear = (
        (hit == FLOOR) & ~_near(cloud, box[0], box[1], 0.1) & ~_near(cloud, hole[0], hole[1], 0.1)
    )
    assert clear.sum() > 1000
    assert (labels[clear & ~edge] == PointClass.FLOOR).all()
    assert (labels[clear & edge] == PointClass.UNKNOWN).all()
    assert (labels[hit == NONE] == PointClass.UNKNOWN).all()


def test_sensor_noise_does_not_turn_the_box_into_floor():
    box = ((1.6, -0.25, 0.0), (1.9, 0.15, 0.3))
    hole = ((1.5, 0.4, -0.4), (2.1, 0.9, 0.0))
    cloud, hit = synthetic_cloud(240, 320, box=box, hole=hole)
    noisy = cloud + np.random.default_rng(5).normal(0.0, 0.002, cloud.shape)
    labels = classify_points(noisy).labels
    assert (labels[hit == BOX] == PointClass.FLOOR).mean() < 0.005
    clear = (
        (hit == FLOOR) & ~_near(cloud, box[0], box[1], 0.1) & ~_near(cloud, hole[0], hole[1], 0.1)
    )
    assert (labels[clear] == PointClass.OBSTACLE).mean() < 0.01
    assert (labels[clear] == PointClass.FLOOR).mean() > 0.95


def test_no_obstacle_on_an_empty_floor():
    cloud, _ = synthetic_cloud(box=None, hole=None)
    labels = classify_points(cloud).labels
    assert not (labels == PointClass.OBSTACLE).any()
    assert not (labels == PointClass.NEGATIVE).any()


def test_intensity_reveals_a_flat_patch_of_other_material():
    cloud, hit = synthetic_cloud(box=None, hole=None)
    x, y = cloud[..., 0], cloud[..., 1]
    tape = (x > 1.5) & (x < 1.7) & (np.abs(y) < 0.3)
    intensity = np.where(tape, 700.0, 300.0)
    with_i = classify_points(cloud, intensity).labels
    without = classify_points(cloud).labels
    assert not (without[tape] == PointClass.OBSTACLE).any()
    edge = tape & (with_i == PointClass.OBSTACLE)
    assert edge.sum() >= 10
    # Only the rows at the material boundary differ in intensity from a neighbour.
    assert (with_i[~tape & (hit == FLOOR) & (np.abs(y) > 0.5)] != PointClass.OBSTACLE).all()


def test_intensity_above_the_scale_is_an_obstacle():
    cloud, _ = synthetic_cloud(box=None, hole=None)
    intensity = np.full(cloud.shape[:2], 100.0)
    intensity[60, 80] = 2000.0
    labels = classify_points(cloud, intensity).labels
    assert labels[60, 80] == PointClass.OBSTACLE


def test_probability_follows_equation_6_1():
    cloud, _ = synthetic_cloud()
    res = classify_points(cloud)
    p = res.probability
    scored = np.isfinite(p)
    assert ((p[scored] >= 0) & (p[scored] <= 1)).all()
    ob = res.labels == PointClass.OBSTACLE
    assert (p[ob] >= 0.92).all()
    assert (p[res.labels == PointClass.FLOOR] < 0.92).all()
    assert np.isnan(p[res.labels == PointClass.UNKNOWN]).all()
    assert not res.labels.flags.writeable


def test_too_close_points_are_removed_with_their_connected_neighbours():
    cloud, _ = synthetic_cloud(box=None, hole=None)
    blob = cloud.copy()
    # A wrapping artifact: a patch seen 5 cm away, its rim (ramping up) connected to it.
    blob[10:14, 10:14] = [0.05, 0.0, 0.58]
    blob[14, 10:14] = [0.09, 0.0, 0.58]
    blob[15, 10:14] = [0.13, 0.0, 0.58]
    out = preprocess_cloud(blob, origin=(0.0, 0.0, 0.6))
    assert np.isnan(out[10:16, 10:14]).all()
    assert np.isfinite(out[20:, :]).all()


def test_isolated_overhanging_points_are_removed_and_low_ones_kept():
    cloud, _ = synthetic_cloud(box=None, hole=None)
    spiky = cloud.copy()
    spiky[50, 50, 2] = 0.5  # an interpolation artifact above the floor
    spiky[70, 70, 2] = 0.1  # the same below z0 stays: edge filtering spares that volume
    out = preprocess_cloud(spiky)
    assert np.isnan(out[50, 50]).all()
    assert np.isfinite(out[70, 70]).all()


def test_retro_reflective_overhangs_are_removed_but_bright_floor_is_kept():
    cloud, hit = synthetic_cloud(box=((1.6, -0.25, 0.0), (1.9, 0.15, 0.3)), hole=None)
    intensity = np.full(cloud.shape[:2], 300.0)
    face = (hit == BOX) & (cloud[..., 0] < 1.6 + 1e-9)
    high_face = face & (cloud[..., 2] > 0.13)
    low_face = face & (cloud[..., 2] < 0.11)
    assert high_face.sum() > 50 and low_face.sum() > 20
    intensity[tuple(np.argwhere(high_face & (cloud[..., 2] > 0.25))[0])] = 1024.0
    floor_px = tuple(np.argwhere(hit == FLOOR)[100])
    intensity[floor_px] = 1024.0
    out = preprocess_cloud(cloud, intensity)
    # The recursion removes the whole connected overhanging part of the face, and stops at
    # the unknown volume below z0, where bright points are never removed.
    assert np.isnan(out[high_face]).all()
    assert np.isfinite(out[low_face]).all()
    assert np.isfinite(out[floor_px]).all()


def test_bad_input_raises_parameter_error():
    with pytest.raises(ParameterError, match=r"\(H, W, 3\)"):
        classify_points(np.zeros((4, 3)))
    with pytest.raises(ParameterError, match="intensity"):
        classify_points(np.zeros((4, 3, 3)), np.zeros((3, 4)))
    with pytest.raises(ParameterError, match="step_x"):
        ObstacleParams(step_x=-1.0)


@settings(max_examples=25, deadline=None)
@given(st.integers(1, 12), st.integers(1, 12), st.integers(0, 2**32 - 1))
def test_labels_cover_every_pixel(rows, cols, seed):
    rng = np.random.default_rng(seed)
    cloud = rng.normal(size=(rows, cols, 3))
    cloud[rng.random((rows, cols)) < 0.2] = np.nan
    res = classify_points(cloud)
    assert res.labels.shape == (rows, cols)
    assert set(np.unique(res.labels)) <= {int(c) for c in PointClass}
    # Removed and missing points are unknown.
    assert (res.labels[np.isnan(res.points).any(axis=2)] == PointClass.UNKNOWN).all()


def test_clustering_separates_two_blobs():
    rng = np.random.default_rng(3)
    a = rng.normal([0, 0, 0], 0.05, size=(200, 3))
    b = rng.normal([1, 0.5, 0], 0.05, size=(150, 3))
    pts = np.concatenate([a, b, [[5.0, 5.0, 5.0], [np.nan, 0, 0]]])
    labels = euclidean_clusters(pts, 0.1, min_size=5)
    assert (labels[:200] == 0).all()
    assert (labels[200:350] == 1).all()
    assert labels[350] == -1 and labels[351] == -1
    assert (euclidean_clusters(pts, 0.1, min_size=5, max_size=180)[:200] == -1).all()


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=1, max_size=40),
    st.floats(0.05, 2.0),
)
def test_clusters_are_the_connected_components(points, tol):
    pts = np.array(points)
    labels = euclidean_clusters(pts, tol)
    d = np.linalg.norm(pts[:, None] - pts[None, :], axis=2)
    close = d <= tol
    # Points within tolerance share a cluster; clusters are numbered in first-point order.
    assert (labels[:, None] == labels[None, :])[close].all()
    firsts = [int(np.flatnonzero(labels == k)[0]) for k in range(labels.max() + 1)]
    assert firsts == sorted(firsts)
    # Every cluster is connected: a cluster cannot be split into two far-apart parts.
    for k in range(labels.max() + 1):
        members = np.flatnonzero(labels == k)
        reached = {int(members[0])}
        frontier = [int(members[0])]
        while frontier:
            i = frontier.pop()
            for j in np.flatnonzero(close[i]):
                if int(j) not in reached:
                    reached.add(int(j))
                    frontier.append(int(j))
        assert reached == set(members.tolist())


def _scene_map(cloud, labels, prob):
    m = new_hazard_map(80, 0.05, centre=(1.5, 0.0))
    return update_hazard_map(m, cloud, labels, prob)


def test_hazard_map_signals_the_box_and_the_hole():
    box = ((1.6, -0.25, 0.0), (1.9, 0.15, 0.3))
    hole = ((1.5, 0.4, -0.4), (2.1, 0.9, 0.0))
    cloud, _ = synthetic_cloud(box=box, hole=hole)
    res = classify_points(cloud)
    m = _scene_map(res.points, res.labels, res.probability)
    # Around the box: an obstacle (and no floor under the box itself).
    report = find_hazards(m, (0.0, 0.0, 0.0), (1.4, 1.7, -0.2, 0.1))
    assert report.obstacle
    # Over the hole: no floor was seen, a negative obstacle.
    report = find_hazards(m, (0.0, 0.0, 0.0), (1.6, 2.0, 0.5, 0.8))
    assert report.negative and not report.obstacle
    # Open floor: neither.
    report = find_hazards(m, (0.0, 0.0, 0.0), (1.0, 1.3, -0.3, 0.3))
    assert not report.negative and not report.obstacle


def test_points_in_the_robot_frame_are_placed_by_the_pose():
    m = new_hazard_map(20, 0.5)
    # A point 1 m ahead of a robot at (2, 1) facing +y lies at (2, 2) in the map.
    m = update_hazard_map(
        m, [[1.0, 0.0, 0.0]], [PointClass.OBSTACLE], [1.0], pose=(2.0, 1.0, math.pi / 2)
    )
    prob, _ = hazard_grid(m)
    ix, iy = np.argwhere(np.isfinite(prob))[0]
    assert (ix + m.origin[0], iy + m.origin[1]) == (4, 4)


def test_a_single_false_detection_is_smoothed_out():
    m = new_hazard_map(10, 1.0)
    pts = np.array([[0.5, 0.5, 0.0]] * 19 + [[0.5, 0.5, 0.0]])
    labels = [PointClass.FLOOR] * 19 + [PointClass.OBSTACLE]
    prob = [0.0] * 19 + [1.0]
    m = update_hazard_map(m, pts, labels, prob)
    assert not find_hazards(m, (0.0, 0.0, 0.0), (0.1, 0.9, 0.1, 0.9)).obstacle


def test_hazard_area_outside_the_window_raises():
    with pytest.raises(ParameterError, match="recenter"):
        find_hazards(new_hazard_map(10, 0.1), (0.0, 0.0, 0.0), (0.0, 5.0, -0.1, 0.1))


@settings(max_examples=40, deadline=None)
@given(st.integers(-15, 15), st.integers(-15, 15), st.integers(0, 2**32 - 1))
def test_recentering_keeps_the_overlap_and_clears_the_rest(sx, sy, seed):
    rng = np.random.default_rng(seed)
    size = 12
    pts = rng.uniform(-8, 8, size=(200, 2))
    labels = rng.choice([PointClass.FLOOR, PointClass.OBSTACLE, PointClass.UNKNOWN], 200)
    prob = rng.random(200)
    m = update_hazard_map(new_hazard_map(size, 1.0), pts, labels, prob)
    moved = recenter_hazard_map(m, (float(sx), float(sy)))
    # Reference: a map built directly in the new window from the points seen by the old one.
    ox, oy = m.origin
    cell = np.floor(pts).astype(int)
    seen = (
        (cell[:, 0] >= ox)
        & (cell[:, 0] < ox + size)
        & (cell[:, 1] >= oy)
        & (cell[:, 1] < oy + size)
    )
    ref = update_hazard_map(
        new_hazard_map(size, 1.0, centre=(float(sx), float(sy))),
        pts[seen],
        labels[seen],
        prob[seen],
    )
    assert moved.origin == ref.origin
    a, b = hazard_grid(moved), hazard_grid(ref)
    np.testing.assert_allclose(a[0], b[0], equal_nan=True)
    assert (a[1] == b[1]).all()
