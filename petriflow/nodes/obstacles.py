"""Generic 3D obstacle detection on structured point clouds, the local hazard map, clustering.

Section 6.5 of the dissertation: an organised point cloud (H, W, 3) from a horizontally
mounted depth camera, in the robot frame (x forward, z up), is cleaned of sensor artifacts
(6.5.1), each point is scored by the depth and intensity hazard functions of equations
6.1-6.10 from a neighbour search along its image column (6.5.2), and the labelled points are
accumulated in a rolling-window local hazard map that also reveals negative obstacles by
missing floor (6.5.3).  Euclidean clustering (section 6.6.2) groups obstacle points.

Everything is vectorised over the whole image: the column-wise neighbour search of figure
6.10 is a sequence of shifted copies of the image, the recursive artifact removal a
breadth-first search that expands whole frontiers at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from enum import IntEnum

import numpy as np
import numpy.typing as npt
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from petriflow.errors import ParameterError

__all__ = [
    "HazardMap",
    "HazardReport",
    "ObstacleClassification",
    "ObstacleParams",
    "PointClass",
    "classify_points",
    "euclidean_clusters",
    "find_hazards",
    "hazard_grid",
    "new_hazard_map",
    "preprocess_cloud",
    "recenter_hazard_map",
    "update_hazard_map",
]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
IntArray = npt.NDArray[np.intp]


class PointClass(IntEnum):
    """The label of one pixel of a classified point cloud."""

    FLOOR = 0
    OBSTACLE = 1
    NEGATIVE = 2
    UNKNOWN = 3


@dataclass(frozen=True, slots=True)
class ObstacleParams:
    """Parameters of the obstacle detection of section 6.5 (defaults: the dissertation's).

    Pre-processing (6.5.1): ``min_range`` ``d_min`` (the camera's minimum range; the E70P's
    is not stated, 0.1 m assumed), ``edge_distance`` ``delta_edge`` = 7 cm,
    ``overhang_height`` ``z0`` = 0.12 m, ``max_intensity`` ``delta_I`` = 1024 - 3,
    ``smooth``: the low-pass filter in z (a 1-2-1 kernel along the column over neighbours
    closer than ``edge_distance``; the dissertation does not name its filter).

    Classification (6.5.2): ``step_x`` ``delta_x`` = 1.2 cm (printed as 0.12 cm, which
    with 2 mm sensor noise lets the noise choose the neighbours on vertical faces: 20 % of
    a box's pixels became floor in a 640x480 simulation, none at 1.2 cm), ``max_search`` =
    16 steps, ``min_height_step`` ``epsilon_z`` = 1 cm, ``max_curvature`` ``kappa_max`` in
    radians and ``intensity_scale`` (the ``I_max`` of equation 6.8), both not given, 1 rad
    and 1024 assumed, ``depth_weight`` ``alpha`` = 25.57, ``intensity_weight`` ``beta`` =
    19.18, ``threshold`` ``P_t`` = 0.92.

    ``negative_depth``: a point more than this below the floor plane z = 0 is labelled
    a negative obstacle (an addition: the dissertation finds negative obstacles only in
    the map, :func:`find_hazards`).

    Examples
    --------
    >>> ObstacleParams().threshold
    0.92
    """

    min_range: float = 0.1
    edge_distance: float = 0.07
    overhang_height: float = 0.12
    max_intensity: float = 1021.0
    smooth: bool = True
    step_x: float = 0.012
    max_search: int = 16
    min_height_step: float = 0.01
    max_curvature: float = 1.0
    intensity_scale: float = 1024.0
    depth_weight: float = 25.57
    intensity_weight: float = 19.18
    threshold: float = 0.92
    negative_depth: float = 0.05

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "smooth":
                continue
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ParameterError(
                    f"ObstacleParams.{f.name} must be a finite number, got {value!r}",
                    parameter=f.name,
                )
            if value < 0 and f.name != "overhang_height":
                raise ParameterError(
                    f"ObstacleParams.{f.name} must be >= 0, got {value!r}", parameter=f.name
                )
        if self.max_search < 1 or self.max_curvature <= 0 or self.intensity_scale <= 0:
            raise ParameterError(
                "ObstacleParams.max_search must be >= 1 and max_curvature, intensity_scale "
                f"> 0, got {self.max_search}, {self.max_curvature}, {self.intensity_scale}",
                parameter="max_search",
            )


@dataclass(frozen=True, slots=True, eq=False)
class ObstacleClassification:
    """The result of :func:`classify_points`; all arrays are read-only, shaped (H, W).

    ``labels`` holds :class:`PointClass` values, ``probability`` the obstacle probability
    ``P_i`` of equation 6.1 (1 for overhanging obstacles, nan where none was computed),
    ``points`` (H, W, 3) the pre-processed cloud (removed points nan, z low-pass filtered).
    """

    labels: npt.NDArray[np.int8]
    probability: FloatArray
    points: FloatArray

    def of(self, label: PointClass) -> FloatArray:
        """The points (n, 3) with the given label.

        Examples
        --------
        >>> cloud = np.zeros((2, 2, 3)) + np.nan
        >>> classify_points(cloud).of(PointClass.UNKNOWN).shape
        (4, 3)
        """
        return np.asarray(self.points[self.labels == label], dtype=np.float64)


def _check_cloud(
    cloud: npt.ArrayLike, intensity: npt.ArrayLike | None
) -> tuple[FloatArray, FloatArray | None]:
    pc = np.asarray(cloud, dtype=np.float64)
    if pc.ndim != 3 or pc.shape[2] != 3:
        raise ParameterError(
            f"cloud must be an organised point cloud (H, W, 3), got shape {pc.shape}",
            parameter="cloud",
        )
    if intensity is None:
        return pc, None
    inten = np.asarray(intensity, dtype=np.float64)
    if inten.shape != pc.shape[:2]:
        raise ParameterError(
            f"intensity must be (H, W) = {pc.shape[:2]}, got shape {inten.shape}",
            parameter="intensity",
        )
    return pc, inten


def _flood_remove(
    flat: FloatArray, member: BoolArray, seeds: BoolArray, shape: tuple[int, int], limit: float
) -> BoolArray:
    """Pixels connected to a seed through adjacent members closer than ``limit``.

    This is the recursive removal of 6.5.1 (a seed's direct neighbours within
    ``delta_edge``, their neighbours, ...) as a breadth-first search that expands the whole
    frontier at once: the work is proportional to the removed region, not to the image.
    """
    h, w = shape
    m = member.ravel()
    seen = seeds.ravel() & m
    frontier = np.flatnonzero(seen)
    while frontier.size:
        r, c = np.divmod(frontier, w)
        reached = []
        for inside, step in ((r > 0, -w), (r < h - 1, w), (c > 0, -1), (c < w - 1, 1)):
            src = frontier[inside]
            dst = src + step
            fresh = m[dst] & ~seen[dst]
            src, dst = src[fresh], dst[fresh]
            reached.append(dst[_norm(flat[src] - flat[dst]) < limit])
        frontier = np.unique(np.concatenate(reached))
        seen[frontier] = True
    return np.asarray(seen.reshape(shape), dtype=np.bool_)


def _norm(d: FloatArray) -> FloatArray:
    return np.asarray(np.sqrt(np.einsum("...i,...i->...", d, d)), dtype=np.float64)


def _min_neighbour_distance(pc: FloatArray) -> FloatArray:
    """Distance of every pixel to its nearest 4-neighbour, inf without valid neighbours."""
    h, w = pc.shape[:2]
    out = np.full((h, w), np.inf)
    with np.errstate(invalid="ignore"):
        vertical = np.nan_to_num(_norm(pc[1:] - pc[:-1]), nan=np.inf)
        horizontal = np.nan_to_num(_norm(pc[:, 1:] - pc[:, :-1]), nan=np.inf)
    np.minimum(out[1:], vertical, out=out[1:])
    np.minimum(out[:-1], vertical, out=out[:-1])
    np.minimum(out[:, 1:], horizontal, out=out[:, 1:])
    np.minimum(out[:, :-1], horizontal, out=out[:, :-1])
    return out


def preprocess_cloud(
    cloud: npt.ArrayLike,
    intensity: npt.ArrayLike | None = None,
    params: ObstacleParams = ObstacleParams(),
    *,
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> FloatArray:
    """The cloud (H, W, 3) cleaned of artifacts by the heuristics of section 6.5.1.

    1. points closer than ``min_range`` to the sensor at ``origin`` (wrapping artifacts) are
       removed with every point reachable from them through neighbours closer than
       ``edge_distance``;
    2. z is low-pass filtered (when ``smooth``);
    3. points above ``overhang_height`` are the overhanging volume, the rest unknown;
    4. an overhanging point farther than ``edge_distance`` from all its neighbours is an
       interpolation artifact and removed;
    5. an overhanging point brighter than ``max_intensity`` (retro-reflective wrapping) is
       removed, recursively with its overhanging neighbours within ``edge_distance``.

    Removed points become nan.

    Examples
    --------
    >>> cloud = np.zeros((3, 3, 3)); cloud[..., 0] = 2.0
    >>> cloud[1, 1] = [0.05, 0.0, 0.0]  # closer than min_range
    >>> int(np.isnan(preprocess_cloud(cloud)[..., 0]).sum())
    1
    """
    pc, inten = _check_cloud(cloud, intensity)
    return _preprocess(pc, inten, params, origin)


def _preprocess(
    pc: FloatArray,
    inten: FloatArray | None,
    params: ObstacleParams,
    origin: tuple[float, float, float],
) -> FloatArray:
    shape = (pc.shape[0], pc.shape[1])
    pc = pc.copy()
    valid: BoolArray = np.asarray(np.isfinite(pc).all(axis=2), dtype=np.bool_)
    flat = pc.reshape(-1, 3)
    rng = _norm(pc - np.asarray(origin, dtype=np.float64))
    close = valid & (rng < params.min_range)
    valid &= ~_flood_remove(flat, valid, close, shape, params.edge_distance)
    pc[~valid] = np.nan

    if params.smooth and shape[0] > 2:
        z = pc[..., 2]
        up = np.full(shape, np.nan)
        down = np.full(shape, np.nan)
        d_up = np.full(shape, np.inf)
        d_down = np.full(shape, np.inf)
        up[1:], down[:-1] = z[:-1], z[1:]
        d_up[1:] = _norm(pc[1:] - pc[:-1])
        d_down[:-1] = d_up[1:]
        w_up = (d_up < params.edge_distance) & valid
        w_down = (d_down < params.edge_distance) & valid
        total = 2.0 * z + np.where(w_up, up, 0.0) + np.where(w_down, down, 0.0)
        pc[..., 2] = np.where(valid, total / (2.0 + w_up + w_down), np.nan)

    over = valid & (pc[..., 2] > params.overhang_height)
    isolated = over & (_min_neighbour_distance(pc) > params.edge_distance)
    valid &= ~isolated
    over &= ~isolated
    if inten is not None:
        bright = over & (inten > params.max_intensity)
        valid &= ~_flood_remove(flat, over, bright, shape, params.edge_distance)
    pc[~valid] = np.nan
    return pc


def _search(x: FloatArray, step: float, limit: int, sign: int) -> IntArray:
    """Row of the nearest point at most ``limit`` rows away (towards row 0 for ``sign`` -1)
    whose x differs by more than ``step``, or -1: the search of figure 6.10a for all pixels.

    Each step looks one row farther for the pixels still without a neighbour; on the floor
    nearly all find theirs in the first, so the later steps touch few pixels.  Missing
    points are nan in ``x`` and so never qualify.
    """
    h, w = x.shape
    flat_x = x.ravel()
    found = np.full(h * w, -1, dtype=np.intp)
    pending = np.flatnonzero(np.isfinite(flat_x))
    row = pending // w
    with np.errstate(invalid="ignore"):
        for k in range(1, min(limit, h - 1) + 1):
            target = row + sign * k
            inside = (target >= 0) & (target < h)
            pending, row, target = pending[inside], row[inside], target[inside]
            ok = np.abs(flat_x[pending + sign * k * w] - flat_x[pending]) > step
            found[pending[ok]] = target[ok]
            pending, row = pending[~ok], row[~ok]
            if not pending.size:
                break
    return found.reshape(h, w)


def classify_points(
    cloud: npt.ArrayLike,
    intensity: npt.ArrayLike | None = None,
    params: ObstacleParams = ObstacleParams(),
    *,
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> ObstacleClassification:
    """Label every pixel of an organised cloud floor, obstacle, negative obstacle or unknown.

    The cloud (H, W, 3) is in the robot frame (x forward, z up, the floor at z = 0), its
    columns leading away from the robot; ``intensity`` (H, W) is optional.  After
    :func:`preprocess_cloud`, every point ``p`` of the unknown volume gets a predecessor
    ``p-`` and a successor ``p+`` in its column: the nearest points, at most ``max_search``
    rows away, whose x differs from ``p``'s by more than ``step_x``.  With
    ``alpha* = atan(Delta*_z / Delta*_x)`` and ``Delta_z = Delta-_z + Delta+_z``
    (6.4-6.7) the depth score is

        g_D = 0                            if Delta_z < epsilon_z
              |alpha- - alpha+|            if p_z >= (p-_z + p+_z) / 2      (6.2)
              min(|alpha-|, |alpha+|)      otherwise,
        h_D = min(1, g_D / kappa_max)                                      (6.3)

    the intensity score ``h_I = 1`` if ``I(p) > I_max``, else
    ``min(1, max(|I(p+) - I(p)|, |I(p) - I(p-)|) / I_max)`` (6.8-6.10), and the obstacle
    probability ``P = min(1, alpha h_D + beta h_I)`` (6.1).  A point is an obstacle when
    ``P >= P_t``; overhanging points that survive pre-processing are obstacles; points
    below ``-negative_depth`` are negative obstacles; removed points and points without
    both neighbours are unknown.

    Examples
    --------
    A floor seen by a column of 6 points with a 5 cm step in the middle:

    >>> x = np.linspace(1.0, 2.0, 6)
    >>> z = np.array([0.0, 0.0, 0.0, 0.05, 0.05, 0.05])
    >>> cloud = np.stack([x, np.zeros(6), z], axis=1)[:, None, :]
    >>> classify_points(cloud, params=ObstacleParams(smooth=False)).labels.ravel().tolist()
    [3, 0, 0, 1, 0, 3]
    """
    raw, inten = _check_cloud(cloud, intensity)
    pc = _preprocess(raw, inten, params, origin)
    h, w = pc.shape[:2]
    valid: BoolArray = np.asarray(np.isfinite(pc).all(axis=2), dtype=np.bool_)
    x, z = pc[..., 0], pc[..., 2]
    cols = np.arange(w)[None, :]
    prev = _search(x, params.step_x, params.max_search, -1)
    nxt = _search(x, params.step_x, params.max_search, +1)
    both = (prev >= 0) & (nxt >= 0)
    pr, nr = np.maximum(prev, 0), np.maximum(nxt, 0)
    dxm, dxp = np.abs(x[pr, cols] - x), np.abs(x[nr, cols] - x)  # (6.5)
    dzm, dzp = np.abs(z[pr, cols] - z), np.abs(z[nr, cols] - z)
    with np.errstate(invalid="ignore", divide="ignore"):
        am, ap = np.arctan2(dzm, dxm), np.arctan2(dzp, dxp)  # (6.7)
        mean_z = 0.5 * (z[pr, cols] + z[nr, cols])  # (6.4)
        g = np.where(
            dzm + dzp < params.min_height_step,  # (6.6)
            0.0,
            np.where(z >= mean_z, np.abs(am - ap), np.minimum(np.abs(am), np.abs(ap))),
        )  # (6.2)
    hd = np.minimum(1.0, g / params.max_curvature)  # (6.3)
    if inten is None:
        hi = np.zeros_like(hd)
    else:
        dip = inten[nr, cols] - inten  # (6.9)
        dim = inten - inten[pr, cols]  # (6.10)
        hi = np.where(
            inten > params.intensity_scale,
            1.0,
            np.minimum(1.0, np.maximum(np.abs(dip), np.abs(dim)) / params.intensity_scale),
        )  # (6.8)
    prob = np.minimum(1.0, params.depth_weight * hd + params.intensity_weight * hi)  # (6.1)

    over = valid & (z > params.overhang_height)
    negative = valid & ~over & (z < -params.negative_depth)
    scored = valid & ~over & ~negative & both
    labels = np.full((h, w), PointClass.UNKNOWN, dtype=np.int8)
    labels[scored] = np.where(
        prob[scored] >= params.threshold, PointClass.OBSTACLE, PointClass.FLOOR
    )
    labels[over] = PointClass.OBSTACLE
    labels[negative] = PointClass.NEGATIVE
    probability = np.where(scored, prob, np.nan)
    probability[over] = 1.0
    for arr in (labels, probability, pc):
        arr.setflags(write=False)
    return ObstacleClassification(labels=labels, probability=probability, points=pc)


def euclidean_clusters(
    points: npt.ArrayLike,
    tolerance: float,
    *,
    min_size: int = 1,
    max_size: int | None = None,
) -> IntArray:
    """Cluster label of every point: points closer than ``tolerance`` share a cluster.

    Euclidean clustering (section 6.6.2, after Trevor et al. 2013) as connected components
    of the ``tolerance`` neighbour graph found with a k-d tree.  Clusters with fewer than
    ``min_size`` or more than ``max_size`` points, and non-finite points, get -1; the
    others are numbered 0, 1, ... by their first point.

    Examples
    --------
    >>> euclidean_clusters([[0, 0], [0.1, 0], [5, 5], [5.1, 5], [9, 9]], 0.5,
    ...                    min_size=2).tolist()
    [0, 0, 1, 1, -1]
    """
    if not tolerance > 0 or not math.isfinite(tolerance):
        raise ParameterError(
            f"tolerance must be finite and > 0, got {tolerance!r}", parameter="tolerance"
        )
    if min_size < 1 or (max_size is not None and max_size < min_size):
        raise ParameterError(
            f"need 1 <= min_size <= max_size, got min_size={min_size}, max_size={max_size}",
            parameter="min_size",
        )
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2:
        raise ParameterError(f"points must be (N, D), got shape {p.shape}", parameter="points")
    labels = np.full(p.shape[0], -1, dtype=np.intp)
    ok = np.flatnonzero(np.isfinite(p).all(axis=1))
    if ok.size == 0:
        return labels
    pairs = cKDTree(p[ok]).query_pairs(tolerance, output_type="ndarray")
    n = ok.size
    graph = coo_matrix(
        (np.ones(len(pairs), dtype=np.int8), (pairs[:, 0], pairs[:, 1])), shape=(n, n)
    )
    _, comp = connected_components(graph, directed=False)
    sizes = np.bincount(comp)
    keep = (sizes >= min_size) & (sizes <= (max_size if max_size is not None else n))
    # Renumber kept components in order of their first point.
    first = np.full(sizes.size, n, dtype=np.intp)
    np.minimum.at(first, comp, np.arange(n))
    kept = np.flatnonzero(keep)
    rank = np.full(sizes.size, -1, dtype=np.intp)
    rank[kept[np.argsort(first[kept])]] = np.arange(kept.size)
    labels[ok] = rank[comp]
    return labels


@dataclass(frozen=True, slots=True, eq=False)
class HazardMap:
    """A rolling-window local hazard map (section 6.5.3), a value: updates return a new map.

    The window covers ``size`` x ``size`` cells of ``resolution`` metres starting at the
    world cell ``origin`` (ix, iy).  Cells are stored in cyclic buffers indexed by the world
    cell index modulo ``size``, so moving the window only clears the cells that leave it.
    ``floor`` counts the floor points per cell (the map ``m_f``), ``hazard`` sums the
    obstacle probabilities and ``hits`` counts the classified points (together ``m_o``:
    a cell's obstacle probability is their mean, which smooths out single false
    detections).  Make one with :func:`new_hazard_map`.
    """

    resolution: float
    size: int
    origin: tuple[int, int]
    floor: npt.NDArray[np.int32]
    hazard: FloatArray
    hits: npt.NDArray[np.int32]


def _frozen(*arrays: npt.NDArray[np.generic]) -> None:
    for a in arrays:
        a.setflags(write=False)


def new_hazard_map(
    size: int, resolution: float, centre: tuple[float, float] = (0.0, 0.0)
) -> HazardMap:
    """An empty hazard map of ``size`` x ``size`` cells centred on ``centre`` (x, y).

    Examples
    --------
    >>> m = new_hazard_map(100, 0.05)
    >>> m.origin, m.floor.shape
    ((-50, -50), (100, 100))
    """
    if size < 1 or not resolution > 0 or not math.isfinite(resolution):
        raise ParameterError(
            f"size must be >= 1 and resolution > 0, got {size} and {resolution!r}",
            parameter="size" if size < 1 else "resolution",
        )
    floor = np.zeros((size, size), dtype=np.int32)
    hazard = np.zeros((size, size), dtype=np.float64)
    hits = np.zeros((size, size), dtype=np.int32)
    _frozen(floor, hazard, hits)
    return HazardMap(resolution, size, _origin_for(size, resolution, centre), floor, hazard, hits)


def _origin_for(size: int, resolution: float, centre: tuple[float, float]) -> tuple[int, int]:
    cx, cy = (math.floor(c / resolution) for c in centre)
    return (cx - size // 2, cy - size // 2)


def recenter_hazard_map(m: HazardMap, centre: tuple[float, float]) -> HazardMap:
    """The map with its window moved to be centred on ``centre``; cells that left are cleared.

    Examples
    --------
    >>> m = update_hazard_map(new_hazard_map(10, 1.0), [[0.5, 0.5, 0.0]], [0], [0.0])
    >>> int(recenter_hazard_map(m, (3.0, 0.0)).floor.sum())
    1
    >>> int(recenter_hazard_map(m, (20.0, 0.0)).floor.sum())
    0
    """
    new = _origin_for(m.size, m.resolution, centre)
    buf = np.arange(m.size)
    stale = []
    for old_o, new_o in zip(m.origin, new, strict=True):
        # World index a buffer slot holds in the old and in the new window.
        old_w = old_o + (buf - old_o) % m.size
        new_w = new_o + (buf - new_o) % m.size
        stale.append(old_w != new_w)
    clear = stale[0][:, None] | stale[1][None, :]
    floor = np.where(clear, 0, m.floor).astype(np.int32)
    hazard = np.where(clear, 0.0, m.hazard)
    hits = np.where(clear, 0, m.hits).astype(np.int32)
    _frozen(floor, hazard, hits)
    return HazardMap(m.resolution, m.size, new, floor, hazard, hits)


def update_hazard_map(
    m: HazardMap,
    points: npt.ArrayLike,
    labels: npt.ArrayLike,
    probability: npt.ArrayLike,
    *,
    pose: tuple[float, float, float] | None = None,
) -> HazardMap:
    """The map with classified points added: floor points into ``m_f``, floor and obstacle
    points with their probability into ``m_o``; other labels and points outside the window
    are ignored.  Points (..., 3) or (..., 2) are in the map's frame, or in the robot's
    frame when the robot's ``pose`` (x, y, theta) in the map is given; labels and
    probabilities are shaped like the points without their last axis (as from
    :class:`ObstacleClassification`).

    Examples
    --------
    >>> m = update_hazard_map(new_hazard_map(4, 1.0), [[0.5, 0.5, 0.0], [0.6, 0.5, 0.3]],
    ...                       [PointClass.FLOOR, PointClass.OBSTACLE], [0.0, 1.0])
    >>> prob, seen = hazard_grid(m)
    >>> float(prob[2, 2]), bool(seen[2, 2])
    (0.5, True)
    """
    p = np.asarray(points, dtype=np.float64)
    lab = np.asarray(labels).reshape(-1)
    pr = np.asarray(probability, dtype=np.float64).reshape(-1)
    if p.ndim < 1 or p.shape[-1] not in (2, 3):
        raise ParameterError(
            f"points must be (..., 2) or (..., 3), got shape {p.shape}", parameter="points"
        )
    p = p.reshape(-1, p.shape[-1])[:, :2]
    if pose is not None:
        c, s = math.cos(pose[2]), math.sin(pose[2])
        p = np.stack(
            [pose[0] + c * p[:, 0] - s * p[:, 1], pose[1] + s * p[:, 0] + c * p[:, 1]], axis=1
        )
    if lab.size != p.shape[0] or pr.size != p.shape[0]:
        raise ParameterError(
            f"need one label and one probability per point: {p.shape[0]} points, "
            f"{lab.size} labels, {pr.size} probabilities",
            parameter="labels",
        )
    ok = np.isfinite(p).all(axis=1)
    cell = np.zeros((p.shape[0], 2), dtype=np.int64)
    cell[ok] = np.floor(p[ok] / m.resolution).astype(np.int64)
    o = np.asarray(m.origin)
    ok &= ((cell >= o) & (cell < o + m.size)).all(axis=1)
    slot = (cell % m.size)[:, 0] * m.size + (cell % m.size)[:, 1]
    n = m.size * m.size
    is_floor = ok & (lab == PointClass.FLOOR)
    scored = ok & ((lab == PointClass.FLOOR) | (lab == PointClass.OBSTACLE))
    floor = m.floor + np.bincount(slot[is_floor], minlength=n).reshape(m.size, m.size).astype(
        np.int32
    )
    hits = m.hits + np.bincount(slot[scored], minlength=n).reshape(m.size, m.size).astype(np.int32)
    hazard = m.hazard + np.bincount(
        slot[scored], weights=np.nan_to_num(pr[scored]), minlength=n
    ).reshape(m.size, m.size)
    _frozen(floor, hazard, hits)
    return HazardMap(m.resolution, m.size, m.origin, floor, hazard, hits)


def hazard_grid(m: HazardMap) -> tuple[FloatArray, BoolArray]:
    """The window as arrays indexed ``[ix - origin_x, iy - origin_y]``: the obstacle
    probability of each cell (nan where no point was classified) and whether floor was
    seen there.

    Examples
    --------
    >>> prob, seen = hazard_grid(new_hazard_map(3, 0.1))
    >>> bool(np.isnan(prob).all()), bool(seen.any())
    (True, False)
    """
    shift = (-(m.origin[0] % m.size), -(m.origin[1] % m.size))
    with np.errstate(invalid="ignore", divide="ignore"):
        prob = np.where(m.hits > 0, m.hazard / np.maximum(m.hits, 1), np.nan)
    return (np.roll(prob, shift, axis=(0, 1)), np.roll(m.floor > 0, shift, axis=(0, 1)))


@dataclass(frozen=True, slots=True, eq=False)
class HazardReport:
    """Hazards inside the watched area: cell centres (k, 2) in the map frame."""

    obstacle_cells: FloatArray
    unmapped_cells: FloatArray

    @property
    def obstacle(self) -> bool:
        """Whether a cell of the area exceeds the obstacle threshold."""
        return bool(self.obstacle_cells.shape[0])

    @property
    def negative(self) -> bool:
        """Whether a cell of the area has no floor (a negative obstacle or no information)."""
        return bool(self.unmapped_cells.shape[0])


def find_hazards(
    m: HazardMap,
    pose: tuple[float, float, float],
    area: tuple[float, float, float, float],
    threshold: float = 0.92,
) -> HazardReport:
    """The obstacle and the unmapped cells of the area ``A`` in front of the robot (6.5.3).

    ``pose`` (x, y, theta) is the robot in the map frame, ``area`` the rectangle
    ``(x_min, x_max, y_min, y_max)`` in the robot frame.  A cell whose centre lies in ``A``
    is an obstacle when its mean obstacle probability reaches ``threshold`` (``P_t``), and
    unmapped when no floor was seen there: negative information, a hole or a blind spot.
    The area must lie inside the window.

    Examples
    --------
    >>> m = new_hazard_map(20, 0.1)
    >>> find_hazards(m, (0.0, 0.0, 0.0), (0.2, 0.5, -0.1, 0.1)).negative
    True
    """
    x0, x1, y0, y1 = area
    if not (x0 < x1 and y0 < y1):
        raise ParameterError(
            f"area must be (x_min, x_max, y_min, y_max) with min < max, got {area}",
            parameter="area",
        )
    prob, seen = hazard_grid(m)
    ix, iy = np.meshgrid(np.arange(m.size), np.arange(m.size), indexing="ij")
    cx = (ix + m.origin[0] + 0.5) * m.resolution
    cy = (iy + m.origin[1] + 0.5) * m.resolution
    c, s = math.cos(pose[2]), math.sin(pose[2])
    rx = c * (cx - pose[0]) + s * (cy - pose[1])
    ry = -s * (cx - pose[0]) + c * (cy - pose[1])
    inside = (rx >= x0) & (rx <= x1) & (ry >= y0) & (ry <= y1)
    corners = np.array([[x0, y0], [x0, y1], [x1, y0], [x1, y1]])
    wx = pose[0] + c * corners[:, 0] - s * corners[:, 1]
    wy = pose[1] + s * corners[:, 0] + c * corners[:, 1]
    lo = np.asarray(m.origin) * m.resolution
    hi = lo + m.size * m.resolution
    if wx.min() < lo[0] or wx.max() > hi[0] or wy.min() < lo[1] or wy.max() > hi[1]:
        raise ParameterError(
            f"area {area} at pose {pose} leaves the map window x in [{lo[0]}, {hi[0]}], "
            f"y in [{lo[1]}, {hi[1]}]; recenter the map first",
            parameter="area",
        )
    obstacle = inside & (np.nan_to_num(prob, nan=0.0) >= threshold)
    unmapped = inside & ~seen
    return HazardReport(
        obstacle_cells=np.stack([cx[obstacle], cy[obstacle]], axis=1),
        unmapped_cells=np.stack([cx[unmapped], cy[unmapped]], axis=1),
    )
