"""Vectorised ray casting against the few primitive shapes a world is made of.

A world compiles to a :class:`Scene` of four primitive kinds, all bounded in height:

* vertical faces (walls, the sides of boxes, the inner walls of holes): a segment in the
  plane swept over ``z0 <= z <= z1``;
* upright cylinders (poles, wheels, legs, torsos, robots) with their caps;
* horizontal rectangles (tops and undersides of boxes);
* the floor ``z = 0`` with holes cut out, and the holes' bottoms.

Every primitive is intersected with every ray at once (numpy broadcasting over rays x
primitives); the nearest hit wins.  A planar laser is the special case of horizontal rays,
for which the horizontal primitives are skipped.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from petriflow.sim._geometry import FloatArray, points_in_polygon

__all__ = ["Scene", "cast", "cull", "overlaps", "overlaps_at"]

# Hits closer than this are the surface the ray starts on, not an obstacle.
_EPS = 1e-9
# Rays are cast in blocks so that the rays x primitives temporaries stay a few MB.
_BLOCK = 4096


@dataclass(frozen=True, slots=True, eq=False)
class Scene:
    """A world as arrays of primitives (see the module docstring)."""

    faces: FloatArray  # (F, 6): ax, ay, bx, by, z0, z1
    cylinders: FloatArray  # (C, 5): cx, cy, r, z0, z1
    rects: FloatArray  # (R, 7): cx, cy, cos yaw, sin yaw, half length, half width, z
    footprints: FloatArray  # (B, 7): as rects, one per box, with the box's base as z
    holes: tuple[tuple[FloatArray, float], ...]  # (polygon (E, 2), depth)

    @classmethod
    def build(
        cls,
        *,
        walls: Sequence[tuple[tuple[float, float], tuple[float, float], float, float]],
        boxes: Sequence[tuple[tuple[float, float], tuple[float, float], float, float, float]],
        cylinders: Sequence[tuple[tuple[float, float], float, float, float]],
        holes: Sequence[tuple[FloatArray, float]],
    ) -> Scene:
        """Compile walls ``(a, b, z0, z1)``, boxes ``(center, size, yaw, base, height)``,
        cylinders ``(center, radius, z0, z1)`` and holes ``(polygon, depth)``."""
        faces: list[tuple[float, ...]] = [(*a, *b, z0, z1) for a, b, z0, z1 in walls]
        rects: list[tuple[float, ...]] = []
        footprints: list[tuple[float, ...]] = []
        for (cx, cy), (length, width), yaw, base, height in boxes:
            c, s = np.cos(yaw), np.sin(yaw)
            hl, hw = length / 2, width / 2
            local = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
            corners = np.column_stack(
                [cx + c * local[:, 0] - s * local[:, 1], cy + s * local[:, 0] + c * local[:, 1]]
            )
            for i in range(4):
                a, b = corners[i], corners[(i + 1) % 4]
                faces.append((a[0], a[1], b[0], b[1], base, height))
            rects.append((cx, cy, c, s, hl, hw, height))
            footprints.append((cx, cy, c, s, hl, hw, base))
            if base > 0:
                rects.append((cx, cy, c, s, hl, hw, base))
        for polygon, depth in holes:
            for i in range(len(polygon)):
                a, b = polygon[i], polygon[(i + 1) % len(polygon)]
                faces.append((a[0], a[1], b[0], b[1], -depth, 0.0))
        cyl = [(cx, cy, r, z0, z1) for (cx, cy), r, z0, z1 in cylinders]
        return cls(
            faces=np.array(faces, dtype=np.float64).reshape(-1, 6),
            cylinders=np.array(cyl, dtype=np.float64).reshape(-1, 5),
            rects=np.array(rects, dtype=np.float64).reshape(-1, 7),
            footprints=np.array(footprints, dtype=np.float64).reshape(-1, 7),
            holes=tuple((np.asarray(p, dtype=np.float64), float(d)) for p, d in holes),
        )


def cull(scene: Scene, origin: FloatArray, dirs: FloatArray, max_range: float) -> Scene:
    """The part of ``scene`` that rays from ``origin`` along ``dirs`` can hit within
    ``max_range``: casting against it gives the same answers up to ``max_range``.

    A primitive is dropped when its footprint is farther than ``max_range`` in the plane,
    or when it lies wholly outside one of the two half-planes whose intersection is the
    wedge of the rays' azimuths (a sufficient test for missing the wedge).  Holes are
    kept: they also cut the floor.
    """
    ox, oy = float(origin[0]), float(origin[1])
    keep_faces = _segment_distance(scene.faces, ox, oy) <= max_range
    keep_cyl = np.hypot(scene.cylinders[:, 0] - ox, scene.cylinders[:, 1] - oy)
    keep_cyl = keep_cyl - scene.cylinders[:, 2] <= max_range
    keep_rects = np.hypot(scene.rects[:, 0] - ox, scene.rects[:, 1] - oy)
    keep_rects = keep_rects - np.hypot(scene.rects[:, 4], scene.rects[:, 5]) <= max_range

    horizontal = np.hypot(dirs[:, 0], dirs[:, 1])
    heading = np.arctan2(np.mean(dirs[:, 1]), np.mean(dirs[:, 0]))
    c, s = np.cos(heading), np.sin(heading)
    fwd = c * dirs[:, 0] + s * dirs[:, 1]
    if np.all(fwd > 1e-9 * horizontal) and np.all(horizontal > 0):
        half = float(np.max(np.abs(np.arctan2(-s * dirs[:, 0] + c * dirs[:, 1], fwd))))
        if half < np.pi / 2 - 1e-6:
            # outward normals of the wedge's two half-planes, in the world frame
            normals = [
                (np.cos(heading + half + np.pi / 2), np.sin(heading + half + np.pi / 2)),
                (np.cos(heading - half - np.pi / 2), np.sin(heading - half - np.pi / 2)),
            ]
            for nx, ny in normals:
                f, cyl, r = scene.faces, scene.cylinders, scene.rects
                out_a = _beyond(f[:, 0], f[:, 1], ox, oy, nx, ny) > 0
                out_b = _beyond(f[:, 2], f[:, 3], ox, oy, nx, ny) > 0
                keep_faces &= ~(out_a & out_b)
                keep_cyl &= _beyond(cyl[:, 0], cyl[:, 1], ox, oy, nx, ny) <= cyl[:, 2]
                keep_rects &= _beyond(r[:, 0], r[:, 1], ox, oy, nx, ny) <= np.hypot(
                    r[:, 4], r[:, 5]
                )
    return Scene(
        faces=scene.faces[keep_faces],
        cylinders=scene.cylinders[keep_cyl],
        rects=scene.rects[keep_rects],
        footprints=scene.footprints,
        holes=scene.holes,
    )


def _beyond(x: FloatArray, y: FloatArray, ox: float, oy: float, nx: float, ny: float) -> FloatArray:
    """Signed distance of points past the line through ``(ox, oy)`` with normal ``n``."""
    return np.asarray((x - ox) * nx + (y - oy) * ny)


def _segment_distance(faces: FloatArray, x: float | FloatArray,
                      y: float | FloatArray) -> FloatArray:
    """The distance in the plane from ``(x, y)`` to each face's segment (points as (N, 1)
    columns give (N, F))."""
    ax, ay, bx, by = faces[:, 0], faces[:, 1], faces[:, 2], faces[:, 3]
    ex, ey = bx - ax, by - ay
    f = np.clip(((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey), 0.0, 1.0)
    return np.asarray(np.hypot(ax + f * ex - x, ay + f * ey - y))


def cast(scene: Scene, origin: FloatArray, dirs: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Cast rays from ``origin`` (3,) along unit ``dirs`` (N, 3).

    Returns the distance to the nearest hit (N,) (``inf`` where nothing is hit) and the
    unit surface normal there (N, 3) (zero where nothing is hit).
    """
    n = len(dirs)
    dist = np.full(n, np.inf)
    normal = np.zeros((n, 3))
    for lo in range(0, n, _BLOCK):
        d, nrm = _cast_block(scene, origin, dirs[lo : lo + _BLOCK])
        dist[lo : lo + _BLOCK] = d
        normal[lo : lo + _BLOCK] = nrm
    return dist, normal


def _cast_block(
    scene: Scene, origin: FloatArray, dirs: FloatArray
) -> tuple[FloatArray, FloatArray]:
    n = len(dirs)
    best = np.full(n, np.inf)
    normal = np.zeros((n, 3))
    rows = np.arange(n)
    ox, oy, oz = (float(v) for v in origin)
    dx, dy, dz = dirs[:, 0, None], dirs[:, 1, None], dirs[:, 2, None]

    def take(t: FloatArray, nx: FloatArray, ny: FloatArray, nz: FloatArray) -> None:
        """Keep, per ray, the nearest of the candidate hits ``t`` (N, M) and its normal."""
        if t.shape[1] == 0:
            return
        k = np.argmin(t, axis=1)
        tk = t[rows, k]
        better = tk < best
        best[better] = tk[better]
        for axis, comp in enumerate((nx, ny, nz)):
            values = np.broadcast_to(comp, t.shape)[rows, k]
            normal[better, axis] = values[better]

    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if len(scene.faces):
            ax, ay, bx, by, z0, z1 = scene.faces.T
            ex, ey = bx - ax, by - ay
            wx, wy = ax - ox, ay - oy
            denom = dx * ey - dy * ex
            t = (wx * ey - wy * ex) / denom
            s = (wx * dy - wy * dx) / denom
            z = oz + t * dz
            ok = (t > _EPS) & (s >= 0) & (s <= 1) & (z >= z0) & (z <= z1)
            length = np.hypot(ex, ey)
            take(np.where(ok, t, np.inf), -ey / length, ex / length, np.zeros_like(ex))

        if len(scene.cylinders):
            cx, cy, r, z0, z1 = scene.cylinders.T
            fx, fy = ox - cx, oy - cy
            a = dx * dx + dy * dy
            b = 2 * (fx * dx + fy * dy)
            c = fx * fx + fy * fy - r * r
            disc = b * b - 4 * a * c
            t = (-b - np.sqrt(disc)) / (2 * a)
            z = oz + t * dz
            ok = (disc >= 0) & (a > 0) & (t > _EPS) & (z >= z0) & (z <= z1)
            take(
                np.where(ok, t, np.inf),
                (ox + t * dx - cx) / r,
                (oy + t * dy - cy) / r,
                np.zeros_like(t),
            )
            if np.any(dz):
                for cap in (z1, np.where(z0 > 0, z0, np.nan)):
                    t = (cap - oz) / dz
                    px, py = ox + t * dx - cx, oy + t * dy - cy
                    ok = (t > _EPS) & (px * px + py * py <= r * r)
                    zero = np.zeros_like(cx)
                    take(np.where(ok, t, np.inf), zero, zero, np.ones_like(cx))

        if not np.any(dz):
            return best, normal

        if len(scene.rects):
            cx, cy, cos, sin, hl, hw, zr = scene.rects.T
            t = (zr - oz) / dz
            px, py = ox + t * dx - cx, oy + t * dy - cy
            u = cos * px + sin * py
            v = -sin * px + cos * py
            ok = (t > _EPS) & (np.abs(u) <= hl) & (np.abs(v) <= hw)
            zero = np.zeros_like(cx)
            take(np.where(ok, t, np.inf), zero, zero, np.ones_like(cx))

        flat = dz[:, 0]
        t_floor = -oz / flat
        floor_xy = np.column_stack([ox + t_floor * dirs[:, 0], oy + t_floor * dirs[:, 1]])
        ok = t_floor > _EPS
        for polygon, depth in scene.holes:
            ok &= ~points_in_polygon(floor_xy, polygon)
            if np.isfinite(depth):
                t = (-depth - oz) / flat
                xy = np.column_stack([ox + t * dirs[:, 0], oy + t * dirs[:, 1]])
                inside = (t > _EPS) & points_in_polygon(xy, polygon)
                t = np.where(inside, t, np.inf)[:, None]
                zero = np.zeros((1, 1))
                take(t, zero, zero, np.ones((1, 1)))
        zero = np.zeros((1, 1))
        take(np.where(ok, t_floor, np.inf)[:, None], zero, zero, np.ones((1, 1)))
    return best, normal


def overlaps(scene: Scene, x: float, y: float, radius: float, height: float) -> bool:
    """Whether an upright cylinder (a robot's footprint, ``0 <= z <= height``) at ``x, y``
    touches anything of ``scene``, or stands with its centre over a hole.

    Faces and cylinders count where their height range meets the footprint's; a body
    above ``height`` (a container an AGV drives under) does not.  The inner walls of holes
    are below the floor and never touch; standing over a hole is what counts there.
    """
    return bool(overlaps_at(scene, np.array([[x, y]], dtype=np.float64), radius, height)[0])


def overlaps_at(scene: Scene, points: FloatArray, radius: float, height: float,
                ) -> NDArray[np.bool_]:
    """:func:`overlaps` for many footprint centres ``points`` (N, 2) at once: (N,)."""
    faces = scene.faces[(scene.faces[:, 4] < height) & (scene.faces[:, 5] > 0)]
    boxes = scene.footprints[scene.footprints[:, 6] < height]
    cyl = scene.cylinders[scene.cylinders[:, 3] < height]
    out = np.zeros(len(points), dtype=np.bool_)
    for lo in range(0, len(points), _BLOCK):
        x, y = points[lo:lo + _BLOCK, 0, None], points[lo:lo + _BLOCK, 1, None]
        hit = np.zeros(len(x), dtype=np.bool_)
        if len(faces):
            hit |= np.any(_segment_distance(faces, x, y) < radius, axis=1)
        if len(boxes):
            cx, cy, cos, sin, hl, hw = boxes[:, :6].T
            u, v = cos * (x - cx) + sin * (y - cy), -sin * (x - cx) + cos * (y - cy)
            du, dv = np.maximum(np.abs(u) - hl, 0.0), np.maximum(np.abs(v) - hw, 0.0)
            hit |= np.any(np.hypot(du, dv) < radius, axis=1)
        if len(cyl):
            hit |= np.any(np.hypot(cyl[:, 0] - x, cyl[:, 1] - y) < cyl[:, 2] + radius,
                          axis=1)
        for polygon, _ in scene.holes:
            hit |= points_in_polygon(points[lo:lo + _BLOCK], polygon)
        out[lo:lo + _BLOCK] = hit
    return out


