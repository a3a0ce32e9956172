"""Tests of petriflow.nodes.planning: cost map, A*, simplification, interpolation."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from petriflow.errors import ParameterError
from petriflow.nodes.planning import (
    cells_to_points,
    cost_map,
    find_path,
    grow_obstacles,
    interpolate_path,
    simplify_path,
    smooth_path,
)


def _room():
    occ = np.zeros((60, 60), dtype=bool)
    occ[[0, -1], :] = True
    occ[:, [0, -1]] = True
    occ[20, :45] = True  # a wall with a gap on the right
    occ[40, 15:] = True  # a wall with a gap on the left
    occ[28:33, 28:33] = True  # a pillar
    return occ


def _path_cost(path, cost):
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    return float(steps.sum() + cost[path[1:, 0], path[1:, 1]].sum())


def test_path_avoids_obstacles_and_reaches_the_goal():
    occ = _room()
    cost = cost_map(occ, 0.05, max_distance=0.5)
    path = find_path(cost, (5, 5), (55, 55))
    assert path is not None
    assert path[0].tolist() == [5, 5] and path[-1].tolist() == [55, 55]
    assert not occ[path[:, 0], path[:, 1]].any()
    assert (np.abs(np.diff(path, axis=0)).max(axis=1) == 1).all()  # 8-connected steps
    # It must pass both gaps.
    assert (path[:, 1] >= 45).any() and (path[:, 1] < 15).any()


def test_cost_keeps_the_path_away_from_walls():
    occ = np.zeros((30, 60), dtype=bool)
    occ[0, :] = occ[-1, :] = True
    occ[:, 0] = occ[:, -1] = True
    cheap = find_path(cost_map(occ, 0.1, scale=0.0), (2, 5), (2, 55))
    costly = find_path(cost_map(occ, 0.1, max_distance=2.5, scale=10.0), (2, 5), (2, 55))
    assert cheap is not None and costly is not None
    # Without costs the path hugs the wall it starts at; with them it moves to the middle.
    assert np.abs(cheap[:, 0] - 2).max() <= 1
    assert costly[:, 0].max() >= 12


def test_no_path_through_a_closed_wall():
    occ = _room()
    occ[20, :] = True
    cost = cost_map(occ, 0.05)
    assert find_path(cost, (5, 5), (55, 55)) is None
    assert find_path(cost, (5, 5), (0, 0)) is None  # the goal is inside a wall


def test_out_of_grid_raises():
    with pytest.raises(ParameterError, match="outside the grid"):
        find_path(np.zeros((3, 3)), (0, 0), (3, 0))
    with pytest.raises(ParameterError, match=">= 0"):
        find_path(-np.ones((3, 3)), (0, 0), (1, 1))


def _dijkstra_cost(cost, start, goal):
    h, w = cost.shape
    rows, cols, vals = [], [], []
    for x in range(h):
        for y in range(w):
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    nx, ny = x + dx, y + dy
                    if (
                        (dx or dy)
                        and 0 <= nx < h
                        and 0 <= ny < w
                        and math.isfinite(cost[nx, ny])
                        and math.isfinite(cost[x, y])
                    ):
                        rows.append(x * w + y)
                        cols.append(nx * w + ny)
                        vals.append(math.hypot(dx, dy) + cost[nx, ny])
    g = coo_matrix((vals, (rows, cols)), shape=(h * w, h * w)).tocsr()
    return dijkstra(g, indices=start[0] * w + start[1])[goal[0] * w + goal[1]]


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 9), st.integers(2, 9), st.integers(0, 2**32 - 1))
def test_astar_is_optimal(h, w, seed):
    rng = np.random.default_rng(seed)
    cost = rng.uniform(0, 3, size=(h, w))
    cost[rng.random((h, w)) < 0.3] = np.inf
    start, goal = (0, 0), (h - 1, w - 1)
    cost[start] = cost[goal] = 0.0
    path = find_path(cost, start, goal)
    best = _dijkstra_cost(cost, start, goal)
    if not math.isfinite(best):
        assert path is None
    else:
        assert path is not None
        assert np.isfinite(cost[path[:, 0], path[:, 1]]).all()
        assert abs(_path_cost(path, cost) - best) < 1e-9


def test_grow_obstacles_spares_start_and_goal():
    occ = np.zeros((20, 20), dtype=bool)
    occ[10, :] = True
    grown = grow_obstacles(occ, 2)
    assert grown[8:13].all() and not grown[7].any()
    kept = grow_obstacles(occ, 2, keep=[(8, 5)], keep_radius=1)
    assert not kept[8, 5] and kept[8, 15]
    assert (kept[occ]).all()


def test_cost_map_profile():
    occ = np.zeros((1, 40), dtype=bool)
    occ[0, 0] = True
    c = cost_map(occ, 0.1, max_distance=2.5, scale=1.0)
    assert c[0, 0] == math.inf
    assert np.all(np.diff(c[0, 1:]) <= 0)  # falls with distance
    assert c[0, 25:].max() == 0.0  # and is zero beyond 2.5 m
    assert cost_map(np.zeros((3, 3), dtype=bool), 0.1).max() == 0.0


def _line_ok(cost, a, b):
    n = int(max(abs(b - a))) * 4 + 2
    t = np.linspace(0, 1, n)[:, None]
    cells = np.rint(a + t * (b - a)).astype(int)
    return (cost[cells[:, 0], cells[:, 1]] <= 0).all()


def test_simplified_path_is_a_valid_subsequence():
    occ = _room()
    cost = cost_map(occ, 0.05, max_distance=0.2)
    path = find_path(cost, (5, 5), (55, 55))
    simple = simplify_path(path, cost)
    assert len(simple) < len(path) / 3
    assert simple[0].tolist() == path[0].tolist() and simple[-1].tolist() == path[-1].tolist()
    # A subsequence: every kept cell is on the path, in order.
    index = {tuple(c): i for i, c in enumerate(path.tolist())}
    order = [index[tuple(c)] for c in simple.tolist()]
    assert order == sorted(order)
    # Every chord is free, or the cells were neighbours on the path already.
    for a, b in itertools.pairwise(order):
        assert b == a + 1 or _line_ok(cost, path[a].astype(float), path[b].astype(float))


def test_simplify_in_open_space_keeps_only_the_ends():
    path = find_path(np.zeros((30, 30)), (0, 0), (29, 13))
    assert simplify_path(path, np.zeros((30, 30))).tolist() == [[0, 0], [29, 13]]


def test_interpolate_and_smooth():
    pts = cells_to_points([[0, 0], [10, 0], [10, 10]], 0.1)
    dense = interpolate_path(pts, 0.05)
    steps = np.linalg.norm(np.diff(dense, axis=0), axis=1)
    assert np.allclose(steps, 0.05)
    assert np.allclose(dense[0], pts[0]) and np.allclose(dense[-1], pts[-1])
    smooth = smooth_path(dense)
    assert np.allclose(smooth[[0, -1]], dense[[0, -1]])
    # Smoothing cuts the corner: the corner point moves inwards.
    corner = int(np.argmin(np.linalg.norm(dense - pts[1], axis=1)))
    assert np.linalg.norm(smooth[corner] - pts[1]) > 0.01
    with pytest.raises(ParameterError, match="stable"):
        smooth_path(dense, data_weight=0.9, smooth_weight=0.2)
