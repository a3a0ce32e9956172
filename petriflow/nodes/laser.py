"""Planar laser scans: jump-distance segmentation and 2D container detection.

The algorithms of the dissertation's sections 4.3.5 (segment filter for SLAM) and 6.6.1
(detecting a payload container from the laser segments of its wheels, equations
6.11-6.18), written as pure functions over numpy arrays.

A scan is given as ``ranges`` (N,) and ``angles`` (N,) in the scanner frame L; rays
without a return are ``nan`` or ``inf``.  :func:`scan_points` turns them into points
(N, 2); segments are tuples of point arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from petriflow.errors import ParameterError

__all__ = [
    "ContainerDetection",
    "ContainerModel",
    "filter_scan",
    "filter_segments",
    "find_container",
    "jump_distance_labels",
    "scan_points",
    "segment_midrange",
    "segment_scan",
]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.intp]


def _positive(name: str, value: float, *, allow_zero: bool = False) -> None:
    if not (value >= 0 if allow_zero else value > 0) or not math.isfinite(value):
        bound = ">= 0" if allow_zero else "> 0"
        raise ParameterError(f"{name} must be finite and {bound}, got {value!r}", parameter=name)


def _as_ranges(ranges: npt.ArrayLike, angles: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    r = np.asarray(ranges, dtype=np.float64)
    a = np.asarray(angles, dtype=np.float64)
    if r.ndim != 1 or a.shape != r.shape:
        raise ParameterError(
            f"ranges and angles must be 1-D arrays of the same length, got shapes "
            f"{r.shape} and {a.shape}",
            parameter="angles",
        )
    return r, a


def scan_points(ranges: npt.ArrayLike, angles: npt.ArrayLike) -> FloatArray:
    """Cartesian points (N, 2) of a scan in the scanner frame; rays without return are nan.

    Examples
    --------
    >>> scan_points([1.0, np.inf], [0.0, np.pi / 2]).round(6).tolist()
    [[1.0, 0.0], [nan, nan]]
    """
    r, a = _as_ranges(ranges, angles)
    r = np.where(np.isfinite(r) & (r > 0), r, np.nan)
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)


def jump_distance_labels(values: npt.ArrayLike, threshold: float) -> IntArray:
    """Segment label of every ray by jump-distance segmentation (sections 4.3.5, 6.6.1).

    Two neighbouring measurements belong to the same segment when their distance is below
    ``threshold``: the range difference ``|r_k - r_{k+1}|`` for ranges (N,), the euclidean
    distance for points (N, 2).  Rays without a return (nan, inf, ranges <= 0) get -1 and end
    the segment they interrupt.  Labels count 0, 1, ... in scan order.

    Examples
    --------
    >>> jump_distance_labels([1.0, 1.05, 2.0, 2.02, np.nan, 2.03], threshold=0.1).tolist()
    [0, 0, 1, 1, -1, 2]
    """
    _positive("threshold", threshold)
    v = np.asarray(values, dtype=np.float64)
    if v.ndim == 1:
        valid = np.asarray(np.isfinite(v) & (v > 0), dtype=np.bool_)
        step = np.abs(np.diff(v))
    elif v.ndim == 2 and v.shape[1] == 2:
        valid = np.asarray(np.isfinite(v).all(axis=1), dtype=np.bool_)
        step = np.linalg.norm(np.diff(v, axis=0), axis=1)
    else:
        raise ParameterError(
            f"values must be ranges (N,) or points (N, 2), got shape {v.shape}",
            parameter="values",
        )
    labels = np.full(v.shape[0], -1, dtype=np.intp)
    if v.shape[0] == 0:
        return labels
    # A segment starts at a valid ray whose predecessor is invalid or too far away.
    joined = np.zeros(v.shape[0], dtype=bool)
    joined[1:] = valid[1:] & valid[:-1] & (np.nan_to_num(step, nan=np.inf) < threshold)
    starts = valid & ~joined
    ids = np.cumsum(starts) - 1
    labels[valid] = ids[valid]
    return labels


def segment_scan(points: npt.ArrayLike, threshold: float) -> tuple[FloatArray, ...]:
    """Split scan points (N, 2) at euclidean jumps of at least ``threshold``.

    Returns the segments in scan order, each an (n, 2) array; rays without return are
    dropped.

    Examples
    --------
    >>> pts = np.array([[1.0, 0.0], [1.0, 0.05], [3.0, 0.1], [3.0, 0.15]])
    >>> [s.shape[0] for s in segment_scan(pts, threshold=0.15)]
    [2, 2]
    """
    p = np.asarray(points, dtype=np.float64)
    labels = jump_distance_labels(p, threshold)
    if labels.size == 0 or labels.max() < 0:
        return ()
    valid = labels >= 0
    cuts = np.flatnonzero(np.diff(labels[valid])) + 1
    return tuple(np.split(p[valid], cuts))


def segment_midrange(segment: npt.ArrayLike) -> FloatArray:
    """The mid-range of a segment, the centre of its bounding box (equation 6.11).

    The dissertation prints ``(max - min) / 2``, the half extent; the mid-range it names
    and uses as the wheel centroid is ``(max + min) / 2``.

    Examples
    --------
    >>> segment_midrange([[1.0, 0.0], [2.0, 1.0], [1.5, 3.0]]).tolist()
    [1.5, 1.5]
    """
    s = np.asarray(segment, dtype=np.float64)
    if s.ndim != 2 or s.shape[1] != 2 or s.shape[0] == 0:
        raise ParameterError(
            f"a segment must be a non-empty (n, 2) array, got shape {s.shape}",
            parameter="segment",
        )
    return np.asarray(0.5 * (s.max(axis=0) + s.min(axis=0)), dtype=np.float64)


def filter_segments(
    segments: tuple[FloatArray, ...] | list[FloatArray],
    *,
    min_length: float = 0.0,
    max_length: float = math.inf,
    max_range: float = math.inf,
) -> tuple[FloatArray, ...]:
    """Keep the segments whose length and distance lie within the bounds.

    The length of a segment is the euclidean distance of its first and last point (section
    4.3.5); its distance is the norm of its mid-range.  Section 6.6.1 removes segments that
    are too large or too far away to be a wheel, section 4.3.5 those shorter than
    ``S_min`` (other robots).

    Examples
    --------
    >>> segs = (np.array([[1.0, 0.0], [1.0, 0.1]]), np.array([[2.0, 0.0], [2.0, 1.0]]))
    >>> len(filter_segments(segs, max_length=0.5))
    1
    """
    _positive("min_length", min_length, allow_zero=True)
    if not max_length > 0 or not max_range > 0:
        raise ParameterError(
            f"max_length and max_range must be > 0, got {max_length!r} and {max_range!r}",
            parameter="max_length" if not max_length > 0 else "max_range",
        )
    kept = []
    for s in segments:
        length = float(np.linalg.norm(s[-1] - s[0]))
        distance = float(np.linalg.norm(segment_midrange(s)))
        if min_length <= length <= max_length and distance <= max_range:
            kept.append(s)
    return tuple(kept)


def filter_scan(
    ranges: npt.ArrayLike,
    angles: npt.ArrayLike,
    *,
    threshold: float = 0.1,
    min_length: float = 1.2,
) -> FloatArray:
    """The scan with short segments removed, the SLAM pre-filter of section 4.3.5.

    The scan is split where neighbouring ranges differ by more than ``threshold`` (``T``)
    and a segment whose first and last point are closer than ``min_length`` (``S_min``) is
    removed, so that robots standing in the arena do not enter the map.  Removed rays
    become nan.  The defaults are the values of section 4.4.4.

    Examples
    --------
    >>> ranges = np.r_[np.full(60, 3.0), np.full(5, 1.0), np.full(60, 3.0)]
    >>> angles = np.linspace(-1.0, 1.0, ranges.size)
    >>> out = filter_scan(ranges, angles)
    >>> int(np.isnan(out).sum()), float(out[0])
    (5, 3.0)
    """
    _positive("min_length", min_length, allow_zero=True)
    r, a = _as_ranges(ranges, angles)
    labels = jump_distance_labels(r, threshold)
    points = scan_points(r, a)
    out = np.where(np.isfinite(r), r, np.nan)
    if labels.size == 0 or labels.max() < 0:
        return out
    valid = labels >= 0
    idx = np.flatnonzero(valid)
    lab = labels[valid]
    count = int(lab.max()) + 1
    first = np.full(count, idx.size, dtype=np.intp)
    last = np.zeros(count, dtype=np.intp)
    np.minimum.at(first, lab, idx)
    np.maximum.at(last, lab, idx)
    length = np.linalg.norm(points[last] - points[first], axis=1)
    short = length < min_length
    out[valid & short[np.maximum(labels, 0)]] = np.nan
    return out


@dataclass(frozen=True, slots=True)
class ContainerModel:
    """The box model of a payload container (figure 6.13b) and the detection thresholds.

    ``width`` ``w`` and ``length`` ``l`` are the outer dimensions of the footprint,
    ``wheel_width`` ``w_w`` and ``wheel_length`` ``w_l`` those of one wheel box; the four
    wheel boxes sit in the corners of the footprint.  ``width_tolerance`` is ``delta_w``,
    ``min_inliers`` and ``max_outliers`` are ``d_I,2d`` and ``d_O,2d`` (the dissertation
    gives no values: the defaults suit a 0.5 degree scanner within a few metres).
    ``margin`` widens the wheel boxes for the inlier test, because the mid-range of the
    visible half of a wheel lies in front of the wheel's centre; ``error_resolution`` is
    the precision of the wheel distance, see :func:`find_container`.

    Examples
    --------
    >>> ContainerModel(width=0.6, length=0.8, wheel_width=0.05, wheel_length=0.1).width
    0.6
    """

    width: float
    length: float
    wheel_width: float
    wheel_length: float
    width_tolerance: float = 0.15
    margin: float = 0.05
    min_inliers: int = 6
    max_outliers: int = 3
    error_resolution: float = 0.02

    def __post_init__(self) -> None:
        for name in ("width", "length", "wheel_width", "wheel_length", "width_tolerance"):
            _positive(name, getattr(self, name))
        _positive("margin", self.margin, allow_zero=True)
        _positive("error_resolution", self.error_resolution, allow_zero=True)
        if self.wheel_width >= self.width or self.wheel_length >= self.length:
            raise ParameterError(
                f"the wheels ({self.wheel_width} x {self.wheel_length}) must be smaller than "
                f"the container ({self.width} x {self.length})",
                parameter="wheel_width",
            )
        if self.min_inliers < 0 or self.max_outliers < 1:
            raise ParameterError(
                f"min_inliers must be >= 0 and max_outliers >= 1, got {self.min_inliers} "
                f"and {self.max_outliers}",
                parameter="max_outliers",
            )


@dataclass(frozen=True, slots=True)
class ContainerDetection:
    """A container pose ``(x, y, theta)`` in the scanner frame, as equation 6.16.

    ``theta`` points along the container from the two wheels the hypothesis was built on
    towards the other two.  ``error`` is equation 6.18; ``inliers`` and ``outliers`` count
    the consensus sets.  ``confidence`` in [0, 1] is the inlier ratio
    ``|I| / (|I| + |O|)`` times ``1 - sqrt(error) / width_tolerance`` (the dissertation
    ranks hypotheses by ``error`` and reports none).
    """

    x: float
    y: float
    theta: float
    confidence: float
    error: float
    inliers: int
    outliers: int


def find_container(
    points: npt.ArrayLike,
    segments: tuple[FloatArray, ...] | list[FloatArray],
    model: ContainerModel,
) -> ContainerDetection | None:
    """The best container hypothesis from pairs of wheel segments, or ``None``.

    Every ordered pair ``(a, b)`` of segments is taken as the two wheels facing the scanner
    (section 6.6.1): pairs whose mid-range distance plus a wheel width differs from the
    container width by more than ``width_tolerance`` are rejected; the others give a pose
    (equations 6.12-6.16), and the scan ``points`` (N, 2) are transformed into the object
    frame (6.17) to count inliers (inside a wheel box) and outliers (inside the footprint,
    not in a wheel).  Among the hypotheses with ``|I| >= min_inliers`` and
    ``|O| < max_outliers`` the one with the smallest error (6.18) wins, as in the
    dissertation, except that errors whose root differs from the smallest by less than
    ``error_resolution`` count as equal: the far pair of a container fits the width as
    well as the near pair, up to the noise of the mid-ranges, and its hypothesis (a
    container beyond the real one) explains only two wheels.  Among equals the larger
    consensus set wins, then the smaller error, then the pair nearer the scanner.  All
    pairs are evaluated at once.

    Examples
    --------
    >>> m = ContainerModel(width=0.6, length=0.8, wheel_width=0.04, wheel_length=0.04,
    ...                    min_inliers=2)
    >>> wheel = lambda x, y: np.array([[x, y - 0.01], [x, y + 0.01]])
    >>> segs = [wheel(1.0, -0.28), wheel(1.0, 0.28), wheel(1.76, -0.28), wheel(1.76, 0.28)]
    >>> d = find_container(np.concatenate(segs), segs, m)
    >>> round(d.x, 2), round(d.y, 2), round(d.theta, 2), d.inliers
    (1.38, 0.0, 0.0, 8)
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ParameterError(f"points must be (N, 2), got shape {p.shape}", parameter="points")
    p = p[np.isfinite(p).all(axis=1)]
    if len(segments) < 2:
        return None
    centres = np.stack([segment_midrange(s) for s in segments])
    a_idx, b_idx = np.nonzero(~np.eye(len(segments), dtype=bool))
    ca, cb = centres[a_idx], centres[b_idx]
    u = cb - ca  # (6.13)
    base = np.linalg.norm(u, axis=1)
    keep = np.abs(base + model.wheel_width - model.width) <= model.width_tolerance
    if not keep.any():
        return None
    ca, u, base = ca[keep], u[keep], base[keep]
    v = (
        np.stack([-u[:, 1], u[:, 0]], axis=1)
        * ((model.length - model.wheel_length) / base)[:, None]
    )  # (6.14)
    theta = np.arctan2(v[:, 1], v[:, 0])  # (6.12)
    centre = ca + 0.5 * u + 0.5 * v  # (6.15)
    # Object frame coordinates of every point under every hypothesis, (K, N) each (6.17).
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    dx = p[None, :, 0] - centre[:, 0:1]
    dy = p[None, :, 1] - centre[:, 1:2]
    ox = np.abs(c * dx + s * dy)
    oy = np.abs(-s * dx + c * dy)
    half_l, half_w = 0.5 * model.length, 0.5 * model.width
    in_wheel = (
        np.abs(ox - (half_l - 0.5 * model.wheel_length)) <= 0.5 * model.wheel_length + model.margin
    ) & (np.abs(oy - (half_w - 0.5 * model.wheel_width)) <= 0.5 * model.wheel_width + model.margin)
    in_footprint = (ox <= half_l) & (oy <= half_w)
    inliers = in_wheel.sum(axis=1)
    outliers = (in_footprint & ~in_wheel).sum(axis=1)
    error = (abs(model.width - model.wheel_width) - base) ** 2  # (6.18)
    accepted = (inliers >= model.min_inliers) & (outliers < model.max_outliers)
    if not accepted.any():
        return None
    candidates = np.flatnonzero(accepted)
    nearness = np.linalg.norm(ca + 0.5 * u, axis=1)
    root = np.sqrt(error[candidates])
    candidates = candidates[root <= root.min() + model.error_resolution]
    order = np.lexsort((nearness[candidates], error[candidates], -inliers[candidates]))
    best = candidates[order[0]]
    n_in, n_out, err = int(inliers[best]), int(outliers[best]), float(error[best])
    ratio = n_in / (n_in + n_out) if n_in + n_out else 0.0
    confidence = ratio * max(0.0, 1.0 - math.sqrt(err) / model.width_tolerance)
    return ContainerDetection(
        x=float(centre[best, 0]),
        y=float(centre[best, 1]),
        theta=float(theta[best]),
        confidence=confidence,
        error=err,
        inliers=n_in,
        outliers=n_out,
    )
