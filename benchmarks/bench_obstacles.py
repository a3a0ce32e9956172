"""Frames per second of the vectorised obstacle detection against a per-point Python loop.

Run ``python benchmarks/bench_obstacles.py``.  Both implementations classify the same
synthetic frames (a tilted depth camera over a floor with a box, a hole, a strip of other
material and a few sensor artifacts) at 160x120 and 640x480; the script asserts that they
label every pixel alike and prints frames per second and the speed-up.

The loop version is the algorithm of section 6.5 as one would first write it: breadth-first
flood fills for the recursive removals, and for every pixel a walk up and down its column.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable

import numpy as np

from petriflow.nodes.obstacles import ObstacleParams, PointClass, classify_points


def synthetic_frame(rows: int, cols: int) -> tuple[np.ndarray, np.ndarray]:
    """Cloud (rows, cols, 3) and intensity (rows, cols) of the benchmark scene."""
    height, pitch = 0.6, math.radians(30)
    f = (cols / 2) / math.tan(math.radians(30))
    r, c = np.mgrid[0:rows, 0:cols].astype(float)
    dc = np.stack([np.ones_like(r), -(c - (cols - 1) / 2) / f, -(r - (rows - 1) / 2) / f], -1)
    cp, sp = math.cos(pitch), math.sin(pitch)
    d = np.stack(
        [cp * dc[..., 0] + sp * dc[..., 2], dc[..., 1], -sp * dc[..., 0] + cp * dc[..., 2]], -1
    )
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    o = np.array([0.0, 0.0, height])

    def slab(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            t1, t2 = (lo - o) / d, (hi - o) / d
        return np.minimum(t1, t2).max(-1), np.maximum(t1, t2).min(-1)

    with np.errstate(divide="ignore"):
        t = np.where(d[..., 2] < 0, -height / d[..., 2], np.inf)
    p = o + np.where(np.isfinite(t), t, 0.0)[..., None] * d
    hole_lo, hole_hi = np.array([1.5, 0.4, -0.4]), np.array([2.1, 0.9, 0.0])
    in_hole = (
        np.isfinite(t)
        & (p[..., 0] > 1.5)
        & (p[..., 0] < 2.1)
        & (p[..., 1] > 0.4)
        & (p[..., 1] < 0.9)
    )
    t = np.where(in_hole, slab(hole_lo, hole_hi)[1], t)
    t_in, t_out = slab(np.array([1.6, -0.25, 0.0]), np.array([1.9, 0.15, 0.3]))
    on_box = (t_in <= t_out) & (t_in > 0) & (t_in < t)
    t = np.where(on_box, t_in, t)
    cloud = o + t[..., None] * d
    cloud[~np.isfinite(t) | (t > 6.0)] = np.nan
    rng = np.random.default_rng(1)
    cloud += rng.normal(0.0, 0.002, cloud.shape)
    x, y = cloud[..., 0], cloud[..., 1]
    intensity = np.where((x > 1.1) & (x < 1.3) & (np.abs(y) < 0.4), 650.0, 300.0)
    intensity += rng.normal(0.0, 5.0, intensity.shape)
    # Artifacts: a wrapping patch at the sensor, a spike, a retro-reflective spot on the box.
    cloud[rows // 10 : rows // 10 + 3, cols // 10 : cols // 10 + 3] = [0.05, 0.0, 0.6]
    cloud[rows // 3, cols // 4, 2] = 0.6
    box_px = np.argwhere(on_box & (cloud[..., 2] > 0.2))
    intensity[tuple(box_px[len(box_px) // 2])] = 1024.0
    return cloud, intensity


CAMERA = (0.0, 0.0, 0.6)


def loop_classify(cloud: np.ndarray, intensity: np.ndarray, prm: ObstacleParams) -> np.ndarray:
    """Section 6.5 point by point, with the same rules as ``classify_points``."""
    h, w = cloud.shape[:2]
    pts = [[tuple(float(v) for v in cloud[i, j]) for j in range(w)] for i in range(h)]
    inten = intensity.tolist()
    valid = [[all(math.isfinite(v) for v in pts[i][j]) for j in range(w)] for i in range(h)]

    def dist(a: tuple[float, ...], b: tuple[float, ...]) -> float:
        return math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2)

    def neighbours(i: int, j: int) -> list[tuple[int, int]]:
        return [
            (a, b)
            for a, b in ((i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1))
            if 0 <= a < h and 0 <= b < w
        ]

    def flood(seeds: list[tuple[int, int]], member: list[list[bool]]) -> None:
        queue = deque(seeds)
        seen = set(seeds)
        while queue:
            i, j = queue.popleft()
            for a, b in neighbours(i, j):
                if (
                    (a, b) not in seen
                    and member[a][b]
                    and dist(pts[i][j], pts[a][b]) < prm.edge_distance
                ):
                    seen.add((a, b))
                    queue.append((a, b))
        for i, j in seen:
            valid[i][j] = False

    close = [
        (i, j)
        for i in range(h)
        for j in range(w)
        if valid[i][j] and dist(pts[i][j], CAMERA) < prm.min_range
    ]
    flood(close, [row[:] for row in valid])

    z = [[pts[i][j][2] if valid[i][j] else math.nan for j in range(w)] for i in range(h)]
    if prm.smooth and h > 2:
        smoothed = [row[:] for row in z]
        for i in range(h):
            for j in range(w):
                if not valid[i][j]:
                    continue
                total, weight = 2.0 * z[i][j], 2.0
                for a in (i - 1, i + 1):
                    if (
                        0 <= a < h
                        and valid[a][j]
                        and dist(pts[i][j], pts[a][j]) < prm.edge_distance
                    ):
                        total += z[a][j]
                        weight += 1.0
                smoothed[i][j] = total / weight
        z = smoothed
        pts = [[(pts[i][j][0], pts[i][j][1], z[i][j]) for j in range(w)] for i in range(h)]

    over = [[valid[i][j] and z[i][j] > prm.overhang_height for j in range(w)] for i in range(h)]
    isolated = [
        (i, j)
        for i in range(h)
        for j in range(w)
        if over[i][j]
        and all(
            not valid[a][b] or dist(pts[i][j], pts[a][b]) > prm.edge_distance
            for a, b in neighbours(i, j)
        )
    ]
    for i, j in isolated:
        valid[i][j] = over[i][j] = False
    bright = [
        (i, j) for i in range(h) for j in range(w) if over[i][j] and inten[i][j] > prm.max_intensity
    ]
    flood(bright, over)

    labels = np.full((h, w), int(PointClass.UNKNOWN), dtype=np.int8)
    for j in range(w):
        for i in range(h):
            if not valid[i][j]:
                continue
            p = pts[i][j]
            if p[2] > prm.overhang_height:
                labels[i, j] = PointClass.OBSTACLE
                continue
            if p[2] < -prm.negative_depth:
                labels[i, j] = PointClass.NEGATIVE
                continue
            found = []
            for step in (-1, 1):
                hit = None
                for k in range(1, prm.max_search + 1):
                    a = i + step * k
                    if not 0 <= a < h:
                        break
                    if valid[a][j] and abs(pts[a][j][0] - p[0]) > prm.step_x:
                        hit = a
                        break
                found.append(hit)
            if found[0] is None or found[1] is None:
                continue
            pm, pp = pts[found[0]][j], pts[found[1]][j]
            dzm, dzp = abs(pm[2] - p[2]), abs(pp[2] - p[2])
            am = math.atan2(dzm, abs(pm[0] - p[0]))
            ap = math.atan2(dzp, abs(pp[0] - p[0]))
            if dzm + dzp < prm.min_height_step:
                g = 0.0
            elif p[2] >= 0.5 * (pm[2] + pp[2]):
                g = abs(am - ap)
            else:
                g = min(abs(am), abs(ap))
            hd = min(1.0, g / prm.max_curvature)
            ip, im = inten[found[1]][j], inten[found[0]][j]
            if inten[i][j] > prm.intensity_scale:
                hi = 1.0
            else:
                hi = min(
                    1.0, max(abs(ip - inten[i][j]), abs(inten[i][j] - im)) / prm.intensity_scale
                )
            prob = min(1.0, prm.depth_weight * hd + prm.intensity_weight * hi)
            labels[i, j] = PointClass.OBSTACLE if prob >= prm.threshold else PointClass.FLOOR
    return labels


def _fps(fn: Callable[[], object], seconds: float) -> float:
    frames, start = 0, time.perf_counter()
    while True:
        fn()
        frames += 1
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return frames / elapsed


def main() -> None:
    prm = ObstacleParams()
    print(f"{'size':>9} {'vectorised fps':>15} {'loop fps':>10} {'speed-up':>9}  labels")
    for rows, cols in ((120, 160), (480, 640)):
        cloud, intensity = synthetic_frame(rows, cols)
        fast = classify_points(cloud, intensity, prm, origin=CAMERA).labels
        # One loop frame takes seconds: it is timed once, on the frame it is checked on.
        start = time.perf_counter()
        slow = loop_classify(cloud, intensity, prm)
        loop = 1.0 / (time.perf_counter() - start)
        mismatch = int((fast != slow).sum())
        if mismatch:
            raise AssertionError(f"{mismatch} pixels labelled differently at {cols}x{rows}")
        vec = _fps(lambda c=cloud, i=intensity: classify_points(c, i, prm, origin=CAMERA), 2.0)
        counts = {c.name.lower(): int((fast == c).sum()) for c in PointClass}
        print(f"{cols:>4}x{rows:<4} {vec:>15.1f} {loop:>10.3f} {vec / loop:>8.0f}x  {counts}")


if __name__ == "__main__":
    main()
