"""Grid path planning: cost map, A*, path simplification, smoothing and interpolation.

The navigation stack of section 4.3.6 of the dissertation.  A grid is indexed
``grid[ix, iy]``; cell ``(ix, iy)`` covers ``[ix, ix + 1) * resolution`` in x and likewise
in y (the convention of :mod:`petriflow.nodes.obstacles`).  Occupancy grids are boolean
(True: occupied); cost maps are floats with ``inf`` for cells that may not be entered.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
from scipy.ndimage import binary_dilation, distance_transform_edt

from petriflow.errors import ParameterError

__all__ = [
    "cells_to_points",
    "cost_map",
    "find_path",
    "grow_obstacles",
    "interpolate_path",
    "simplify_path",
    "smooth_path",
]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.intp]


def _grid(grid: npt.ArrayLike, name: str, dtype: type) -> npt.NDArray[np.generic]:
    g: npt.NDArray[np.generic] = np.asarray(grid, dtype=dtype)
    if g.ndim != 2 or g.size == 0:
        raise ParameterError(
            f"{name} must be a non-empty 2-D grid, got shape {g.shape}", parameter=name
        )
    return g


def _disk(radius: int) -> npt.NDArray[np.bool_]:
    r = np.arange(-radius, radius + 1)
    return np.asarray(r[:, None] ** 2 + r[None, :] ** 2 <= radius * radius, dtype=np.bool_)


def grow_obstacles(
    occupancy: npt.ArrayLike,
    radius: int,
    *,
    keep: Sequence[tuple[int, int]] = (),
    keep_radius: int = 0,
) -> npt.NDArray[np.bool_]:
    """Obstacles grown by a disk of ``radius`` cells, except in disks around ``keep`` cells.

    Section 4.3.6 grows obstacles with a morphological operation while the regions around
    the start and the goal stay unchanged, so that the planner may start and end close to
    obstacles.  The closing of small unknown regions is left to the caller, who knows what
    unknown means in his map.

    Examples
    --------
    >>> occ = np.zeros((5, 5), dtype=bool); occ[2, 2] = True
    >>> int(grow_obstacles(occ, 1).sum()), int(grow_obstacles(occ, 1, keep=[(2, 3)]).sum())
    (5, 4)
    """
    occ = _grid(occupancy, "occupancy", bool).astype(bool)
    if radius < 0 or keep_radius < 0:
        raise ParameterError(
            f"radius and keep_radius must be >= 0, got {radius}, {keep_radius}", parameter="radius"
        )
    grown = binary_dilation(occ, structure=_disk(radius)) if radius else occ.copy()
    if keep:
        ix, iy = np.meshgrid(np.arange(occ.shape[0]), np.arange(occ.shape[1]), indexing="ij")
        for cx, cy in keep:
            near = (ix - cx) ** 2 + (iy - cy) ** 2 <= keep_radius * keep_radius
            grown[near] = occ[near]
    return np.asarray(grown, dtype=np.bool_)


def cost_map(
    occupancy: npt.ArrayLike,
    resolution: float,
    *,
    max_distance: float = 2.5,
    scale: float = 10.0,
) -> FloatArray:
    """The cost map ``m_c`` of section 4.3.6 from the distance transform of an occupancy grid.

    A free cell at distance ``d`` (metres) from the nearest obstacle costs
    ``scale * max(0, 1 - d / max_distance)``: highest next to obstacles, 0 beyond
    ``max_distance`` (2.5 m in the dissertation).  Occupied cells cost ``inf``.  ``scale``
    is the hand-tuned weight of the cost against the path length (in cells).

    Examples
    --------
    >>> occ = np.zeros((1, 5), dtype=bool); occ[0, 0] = True
    >>> cost_map(occ, 1.0, max_distance=4.0, scale=1.0).tolist()
    [[inf, 0.75, 0.5, 0.25, 0.0]]
    """
    occ = _grid(occupancy, "occupancy", bool).astype(bool)
    if not resolution > 0 or not max_distance > 0 or not scale >= 0:
        raise ParameterError(
            f"resolution and max_distance must be > 0 and scale >= 0, got {resolution!r}, "
            f"{max_distance!r}, {scale!r}",
            parameter="resolution",
        )
    if not occ.any():
        return np.zeros(occ.shape)
    d = np.asarray(distance_transform_edt(~occ), dtype=np.float64) * resolution
    cost = scale * np.clip(1.0 - d / max_distance, 0.0, 1.0)
    cost[occ] = np.inf
    return cost


_STEPS = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


def _cell(grid_shape: tuple[int, ...], cell: tuple[int, int], name: str) -> tuple[int, int]:
    ix, iy = (int(v) for v in cell)
    if not (0 <= ix < grid_shape[0] and 0 <= iy < grid_shape[1]):
        raise ParameterError(
            f"{name} {tuple(cell)} lies outside the grid of shape {grid_shape}", parameter=name
        )
    return ix, iy


def find_path(
    cost: npt.ArrayLike, start: tuple[int, int], goal: tuple[int, int]
) -> IntArray | None:
    """A shortest path of cells (k, 2) from ``start`` to ``goal``, or ``None`` if there is none.

    A* over the 8-neighbourhood of the grid (the omnidirectional motion model of section
    4.3.6): a step costs its euclidean length in cells plus the cost ``m_c(q)`` of the cell
    it enters (the past cost ``g'(q) = g(q) + m_c(q)``); the heuristic is the L2 distance to
    the goal, admissible because costs are non-negative.  Cells of infinite cost are
    impassable; a blocked start or goal has no path.

    Examples
    --------
    >>> cost = np.zeros((3, 3)); cost[1, :2] = np.inf
    >>> find_path(cost, (0, 0), (2, 0)).tolist()
    [[0, 0], [0, 1], [1, 2], [2, 1], [2, 0]]
    >>> cost[1, 2] = np.inf
    >>> find_path(cost, (0, 0), (2, 0)) is None
    True
    """
    c = _grid(cost, "cost", float).astype(np.float64)
    if (c < 0).any() or np.isnan(c).any():
        raise ParameterError(
            "cost must be >= 0 everywhere (inf for blocked cells), got negative or nan entries",
            parameter="cost",
        )
    s = _cell(c.shape, start, "start")
    g = _cell(c.shape, goal, "goal")
    if not (math.isfinite(c[s]) and math.isfinite(c[g])):
        return None
    h, w = c.shape
    # A border of blocked cells removes every bounds check from the inner loop.
    padded = np.full((h + 2, w + 2), np.inf)
    padded[1:-1, 1:-1] = c
    pw = w + 2
    flat = padded.ravel().tolist()
    offsets = [(dx * pw + dy, math.hypot(dx, dy)) for dx, dy in _STEPS]
    src = (s[0] + 1) * pw + s[1] + 1
    dst = (g[0] + 1) * pw + g[1] + 1
    gx, gy = g[0] + 1, g[1] + 1
    best = {src: 0.0}
    parent = {src: -1}
    closed: set[int] = set()
    frontier = [(math.hypot(s[0] - g[0], s[1] - g[1]), 0.0, src)]
    while frontier:
        _, dist, node = heapq.heappop(frontier)
        if node in closed:
            continue
        if node == dst:
            break
        closed.add(node)
        for off, length in offsets:
            nb = node + off
            step = flat[nb]
            if step == math.inf or nb in closed:
                continue
            nd = dist + length + step
            if nd < best.get(nb, math.inf):
                best[nb] = nd
                parent[nb] = node
                bx, by = divmod(nb, pw)
                heapq.heappush(frontier, (nd + math.hypot(bx - gx, by - gy), nd, nb))
    else:
        return None
    cells = []
    node = dst
    while node != -1:
        bx, by = divmod(node, pw)
        cells.append((bx - 1, by - 1))
        node = parent[node]
    return np.asarray(cells[::-1], dtype=np.intp)


def _line_free(cost: FloatArray, a: FloatArray, b: FloatArray, limit: float) -> bool:
    n = max(2, math.ceil(4.0 * float(np.abs(b - a).max())) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    cells = np.rint(a + t * (b - a)).astype(np.intp)
    return bool((cost[cells[:, 0], cells[:, 1]] <= limit).all())


def simplify_path(path: npt.ArrayLike, cost: npt.ArrayLike, *, max_cost: float = 0.0) -> IntArray:
    """The path with the cells removed that a straight line through cheap cells can skip.

    The post-processing of section 4.3.6: a stretch of the path is replaced by its chord
    when every cell the chord crosses costs at most ``max_cost`` ("regions with no costs
    associated"); otherwise it is split at the cell farthest from the chord and both halves
    are simplified again (Douglas-Peucker with a validity test instead of a tolerance).
    This removes the 45-degree raggedness of 8-neighbourhood paths in open space while
    keeping the cells near obstacles.

    Examples
    --------
    >>> path = np.array([[0, 0], [1, 1], [2, 1], [3, 2], [4, 2]])
    >>> simplify_path(path, np.zeros((5, 3))).tolist()
    [[0, 0], [4, 2]]
    """
    p = np.asarray(path, dtype=np.intp)
    c = _grid(cost, "cost", float).astype(np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] == 0:
        raise ParameterError(
            f"path must be a non-empty (k, 2) array of cells, got shape {p.shape}", parameter="path"
        )
    if (p < 0).any() or (p[:, 0] >= c.shape[0]).any() or (p[:, 1] >= c.shape[1]).any():
        raise ParameterError(f"path leaves the grid of shape {c.shape}", parameter="path")
    if p.shape[0] <= 2:
        return p.copy()
    pf = p.astype(np.float64)
    keep = np.zeros(p.shape[0], dtype=bool)
    keep[[0, -1]] = True
    stack = [(0, p.shape[0] - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2 or _line_free(c, pf[i], pf[j], max_cost):
            continue
        chord = pf[j] - pf[i]
        rel = pf[i + 1 : j] - pf[i]
        norm = float(np.hypot(*chord)) or 1.0
        dev = np.abs(chord[0] * rel[:, 1] - chord[1] * rel[:, 0]) / norm
        k = i + 1 + int(np.argmax(dev))
        keep[k] = True
        stack.extend([(i, k), (k, j)])
    return p[keep]


def cells_to_points(
    path: npt.ArrayLike, resolution: float, origin: tuple[float, float] = (0.0, 0.0)
) -> FloatArray:
    """Metric centres (k, 2) of grid cells: ``origin + (cell + 0.5) * resolution``.

    Examples
    --------
    >>> cells_to_points([[0, 0], [2, 1]], 0.5).tolist()
    [[0.25, 0.25], [1.25, 0.75]]
    """
    p = np.asarray(path, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or not resolution > 0:
        raise ParameterError(
            f"path must be (k, 2) and resolution > 0, got shape {p.shape} and {resolution!r}",
            parameter="path",
        )
    return np.asarray(origin, dtype=np.float64) + (p + 0.5) * resolution


def smooth_path(
    points: npt.ArrayLike,
    *,
    data_weight: float = 0.5,
    smooth_weight: float = 0.2,
    iterations: int = 100,
) -> FloatArray:
    """The polyline (k, 2) smoothed with its end points fixed.

    Each iteration pulls every inner point towards its original position (``data_weight``)
    and towards the midpoint of its neighbours (``smooth_weight``), a gradient step on the
    usual smoothness-plus-fidelity objective; the dissertation smooths without naming the
    method.  Check the result against the cost map where clearance matters.

    Examples
    --------
    >>> smooth_path([[0, 0], [1, 1], [2, 0]], iterations=50).round(2).tolist()
    [[0.0, 0.0], [1.0, 0.56], [2.0, 0.0]]
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ParameterError(f"points must be (k, 2), got shape {p.shape}", parameter="points")
    if not (data_weight >= 0 and smooth_weight >= 0 and data_weight + 2 * smooth_weight <= 1):
        raise ParameterError(
            f"need data_weight, smooth_weight >= 0 with data_weight + 2 * smooth_weight <= 1 "
            f"(a stable step), got {data_weight} and {smooth_weight}",
            parameter="smooth_weight",
        )
    y = p.copy()
    for _ in range(iterations):
        y[1:-1] += data_weight * (p[1:-1] - y[1:-1]) + smooth_weight * (
            y[:-2] + y[2:] - 2.0 * y[1:-1]
        )
    return y


def interpolate_path(points: npt.ArrayLike, spacing: float) -> FloatArray:
    """The polyline resampled at equal arc-length steps of at most ``spacing``, ends kept.

    Examples
    --------
    >>> interpolate_path([[0, 0], [1, 0]], 0.25).tolist()
    [[0.0, 0.0], [0.25, 0.0], [0.5, 0.0], [0.75, 0.0], [1.0, 0.0]]
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] == 0:
        raise ParameterError(
            f"points must be a non-empty (k, 2) array, got shape {p.shape}", parameter="points"
        )
    if not spacing > 0:
        raise ParameterError(f"spacing must be > 0, got {spacing!r}", parameter="spacing")
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] == 0:
        return p[:1].copy()
    n = max(1, math.ceil(s[-1] / spacing - 1e-9))
    t = np.linspace(0.0, s[-1], n + 1)
    return np.stack([np.interp(t, s, p[:, 0]), np.interp(t, s, p[:, 1])], axis=1)
