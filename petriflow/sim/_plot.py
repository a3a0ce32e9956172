"""A top-down picture of a simulation as a PNG or an SVG, drawn without a plotting library.

matplotlib is not a dependency of petriflow (the simulator may import numpy only, see
DESIGN.md), and a map of lines, polygons, discs and a few words needs little: the picture
is a list of shapes in pixel coordinates, written out as SVG elements, or rasterised by
testing pixel centres (text in a 5x7 bitmap font) and written as a PNG with ``zlib`` and
``struct``.

The picture explains itself: a title, axes in metres with ticks, a scale bar, a legend, a
distinct marker for the start, the goal and the other named places (each labelled), time
marks along each robot's track, and every track visible (people's dashed paths drawn over
the robots' wider tracks).
"""

from __future__ import annotations

import itertools
import math
import os
import struct
import zlib
from dataclasses import dataclass
from html import escape
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from petriflow.errors import SimError
from petriflow.sim._geometry import REAL, FloatArray, points_in_polygon
from petriflow.sim._simulation import Simulation

__all__ = ["plot_trajectory", "write_png"]

Color = tuple[int, int, int]

_BACKGROUND: Color = (255, 255, 255)
_WALL: Color = (0, 0, 0)
_HOLE: Color = (70, 70, 70)
_OBJECT: Color = (150, 165, 205)
_OVERHANG: Color = (205, 215, 240)
_POLE: Color = (110, 120, 150)
_CONTAINER: Color = (150, 95, 40)
_PERSON: Color = (200, 0, 160)
_LOCATION: Color = (0, 150, 0)
_GOAL: Color = (0, 110, 0)
_INK: Color = (40, 40, 40)
_GRID: Color = (225, 225, 225)
# one colour per robot, cycled
_ROBOTS: tuple[Color, ...] = ((220, 30, 30), (30, 90, 230), (240, 150, 0), (0, 160, 160))


def write_png(path: str | os.PathLike[str], image: NDArray[np.uint8]) -> Path:
    """Write an ``(H, W, 3)`` uint8 RGB image as a PNG file; return its path.

    Examples
    --------
    >>> import tempfile
    >>> out = write_png(Path(tempfile.mkdtemp()) / "dot.png", np.zeros((2, 3, 3), np.uint8))
    >>> out.read_bytes()[:8]
    b'\\x89PNG\\r\\n\\x1a\\n'
    """
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8 or 0 in image.shape:
        raise SimError(
            f"write_png needs a non-empty (H, W, 3) uint8 image, got shape {image.shape} "
            f"dtype {image.dtype}",
            element="write_png",
        )
    height, width = image.shape[:2]
    raw = b"".join(b"\x00" + image[row].tobytes() for row in range(height))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        )

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    out = Path(path)
    out.write_bytes(
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw, 9))
        + chunk(b"IEND", b"")
    )
    return out


#: A 5x7 bitmap font (rows top to bottom, 5 bits each, the high bit left) for PNG text;
#: lower case is drawn in capitals, an unknown character as ``?``.
_FONT: dict[str, tuple[int, ...]] = {
    "A": (0x0E, 0x11, 0x11, 0x11, 0x1F, 0x11, 0x11),
    "B": (0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E),
    "C": (0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E),
    "D": (0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C),
    "E": (0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F),
    "F": (0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10),
    "G": (0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F),
    "H": (0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11),
    "I": (0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E),
    "J": (0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C),
    "K": (0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11),
    "L": (0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F),
    "M": (0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11),
    "N": (0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11),
    "O": (0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E),
    "P": (0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10),
    "Q": (0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D),
    "R": (0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11),
    "S": (0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E),
    "T": (0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04),
    "U": (0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E),
    "V": (0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04),
    "W": (0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A),
    "X": (0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11),
    "Y": (0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04),
    "Z": (0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F),
    "0": (0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E),
    "1": (0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E),
    "2": (0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F),
    "3": (0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E),
    "4": (0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02),
    "5": (0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E),
    "6": (0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E),
    "7": (0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08),
    "8": (0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E),
    "9": (0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C), ".": (0, 0, 0, 0, 0, 0x0C, 0x0C),
    "-": (0, 0, 0, 0x1F, 0, 0, 0), "_": (0, 0, 0, 0, 0, 0, 0x1F),
    ":": (0, 0x0C, 0x0C, 0, 0x0C, 0x0C, 0), "=": (0, 0, 0x1F, 0, 0x1F, 0, 0),
    "(": (0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02),
    ")": (0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08),
    "[": (0x0E, 0x08, 0x08, 0x08, 0x08, 0x08, 0x0E),
    "]": (0x0E, 0x02, 0x02, 0x02, 0x02, 0x02, 0x0E), "/": (0, 0x01, 0x02, 0x04, 0x08, 0x10, 0),
    ",": (0, 0, 0, 0, 0x0C, 0x04, 0x08), "+": (0, 0x04, 0x04, 0x1F, 0x04, 0x04, 0),
    " ": (0, 0, 0, 0, 0, 0, 0), "?": (0x0E, 0x11, 0x01, 0x02, 0x04, 0, 0x04),
}
#: Pixels of one font cell (5 wide and a gap, 7 high) at text size 1.
_CELL_W, _CELL_H = 6, 7
#: Room around the map (pixels): the title above, tick labels left and below, the legend right.
_TOP, _LEFT, _BOTTOM, _GAP = 30, 44, 40, 14


def _text_width(text: str, size: int) -> int:
    return len(text) * _CELL_W * size


@dataclass(frozen=True)
class _Shape:
    """One drawn thing, in pixel coordinates (y down)."""

    kind: str  # "polygon", "disc", "line", "text"
    points: FloatArray  # polygon corners, line vertices, a disc's or a text's anchor
    color: Color
    width: float = 1.0  # line width, disc radius, text size
    text: str = ""
    dashed: bool = False
    anchor: str = "start"  # text: "start", "middle", "end"
    fill: bool = True  # discs: filled or a ring of ``width`` / 4 pixels


class _Picture:
    """World coordinates (metres, y up) onto pixels (y down) of a map inside a frame."""

    def __init__(self, bounds: tuple[float, float, float, float], size: int,
                 legend_width: int, legend_height: int) -> None:
        xmin, ymin, xmax, ymax = bounds
        self.scale = size / max(xmax - xmin, ymax - ymin)
        self.xmin, self.ymin, self.xmax, self.ymax = xmin, ymin, xmax, ymax
        self.map_w = max(1, math.ceil((xmax - xmin) * self.scale))
        self.map_h = max(1, math.ceil((ymax - ymin) * self.scale))
        self.width = _LEFT + self.map_w + _GAP + legend_width
        self.height = max(_TOP + self.map_h + _BOTTOM, _TOP + legend_height)
        self.shapes: list[_Shape] = []

    def px(self, points: FloatArray) -> FloatArray:
        points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        return np.column_stack([_LEFT + (points[:, 0] - self.xmin) * self.scale,
                                _TOP + (self.ymax - points[:, 1]) * self.scale])

    def add(self, kind: str, pixels: FloatArray, color: Color, **extra: object) -> None:
        self.shapes.append(_Shape(kind, np.asarray(pixels, dtype=np.float64).reshape(-1, 2),
                                  color, **extra))  # type: ignore[arg-type]

    def polygon(self, points: FloatArray, color: Color) -> None:
        self.add("polygon", self.px(points), color)

    def disc(self, center: FloatArray, radius: float, color: Color, *, min_px: float = 1.5,
             fill: bool = True) -> None:
        self.add("disc", self.px(center), color, width=max(radius * self.scale, min_px),
                 fill=fill)

    def polyline(self, points: FloatArray, color: Color, *, width: float = 2.0,
                 dashed: bool = False) -> None:
        self.add("line", self.px(points), color, width=width, dashed=dashed)

    def text(self, at: tuple[float, float], text: str, color: Color = _INK, *, size: int = 1,
             anchor: str = "start") -> None:
        """Text whose baseline starts (ends, is centred) at pixel ``at``."""
        self.add("text", np.array(at), color, width=size, text=text, anchor=anchor)


def _nice_step(span: float, ticks: int = 6) -> float:
    """A step of 1, 2 or 5 times a power of ten giving about ``ticks`` ticks over ``span``.

    >>> _nice_step(21.0), _nice_step(3.0), _nice_step(120.0, ticks=8)
    (5.0, 0.5, 20.0)
    """
    raw = span / ticks
    power = 10.0 ** math.floor(math.log10(raw))
    return next(m * power for m in (1.0, 2.0, 5.0, 10.0) if m * power >= raw)


def _round_below(limit: float) -> float:
    """The longest of 1, 2 or 5 times a power of ten not above ``limit`` (> 0).

    >>> _round_below(7.3), _round_below(0.12), _round_below(20.0)
    (5.0, 0.1, 20.0)
    """
    power = 10.0 ** math.floor(math.log10(limit))
    return max(m * power for m in (1.0, 2.0, 5.0) if m * power <= limit * (1 + 1e-9))


def _number(value: float, step: float) -> str:
    digits = max(0, -math.floor(math.log10(step) + 1e-9))
    return f"{value:.{digits}f}"


def _raster(picture: _Picture) -> NDArray[np.uint8]:
    image = np.full((picture.height, picture.width, 3), _BACKGROUND, dtype=np.uint8)

    def window(lo: FloatArray, hi: FloatArray) -> tuple[slice, slice, FloatArray] | None:
        c0, r0 = max(0, math.floor(lo[0])), max(0, math.floor(lo[1]))
        c1 = min(picture.width, math.ceil(hi[0]) + 1)
        r1 = min(picture.height, math.ceil(hi[1]) + 1)
        if c0 >= c1 or r0 >= r1:
            return None
        cols, rows = np.meshgrid(np.arange(c0, c1) + 0.5, np.arange(r0, r1) + 0.5)
        return slice(r0, r1), slice(c0, c1), np.stack([cols, rows], axis=-1)

    def segment(a: FloatArray, b: FloatArray, color: Color, half: float) -> None:
        found = window(np.minimum(a, b) - half, np.maximum(a, b) + half)
        if found is None:
            return
        rows, cols, centres = found
        seg = b - a
        length2 = float(seg @ seg)
        f = np.zeros(centres.shape[:2]) if length2 == 0 else (centres - a) @ seg / length2
        nearest = a + np.clip(f, 0.0, 1.0)[..., None] * seg
        image[rows, cols][np.sum((centres - nearest) ** 2, axis=-1) <= half * half] = color

    for shape in picture.shapes:
        pts = shape.points
        if shape.kind == "polygon":
            found = window(pts.min(axis=0), pts.max(axis=0))
            if found is not None:
                rows, cols, centres = found
                image[rows, cols][points_in_polygon(centres, pts)] = shape.color
        elif shape.kind == "disc":
            (c,) = pts
            r = shape.width
            found = window(c - r, c + r)
            if found is not None:
                rows, cols, centres = found
                d2 = np.sum((centres - c) ** 2, axis=-1)
                inside = d2 <= r * r
                if not shape.fill:
                    inside &= d2 >= (r - max(1.5, r / 4)) ** 2
                image[rows, cols][inside] = shape.color
        elif shape.kind == "line":
            dash = 6.0
            for a, b in itertools.pairwise(pts):
                if not shape.dashed:
                    segment(a, b, shape.color, shape.width / 2)
                    continue
                length = float(np.hypot(*(b - a)))
                for k in range(math.ceil(length / (2 * dash))):
                    t0, t1 = 2 * k * dash / length, min(1.0, (2 * k + 1) * dash / length)
                    segment(a + t0 * (b - a), a + t1 * (b - a), shape.color, shape.width / 2)
        else:  # text, in the bitmap font, baseline at the anchor
            size = int(shape.width)
            x, y = pts[0]
            x -= {"start": 0, "middle": _text_width(shape.text, size) / 2,
                  "end": _text_width(shape.text, size)}[shape.anchor]
            top = round(y) - _CELL_H * size
            for i, char in enumerate(shape.text.upper()):
                glyph = _FONT.get(char, _FONT["?"])
                left = round(x) + i * _CELL_W * size
                for row, bits in enumerate(glyph):
                    for col in range(5):
                        if bits >> (4 - col) & 1:
                            r0, c0 = top + row * size, left + col * size
                            if r0 >= 0 and c0 >= 0 and r0 + size <= picture.height \
                                    and c0 + size <= picture.width:
                                image[r0:r0 + size, c0:c0 + size] = shape.color
    return image


def _svg(picture: _Picture, title: str) -> str:
    def rgb(color: Color) -> str:
        return "#{:02x}{:02x}{:02x}".format(*color)

    def pts(points: FloatArray) -> str:
        return " ".join(f"{x:.1f},{y:.1f}" for x, y in points)

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{picture.width}" '
           f'height="{picture.height}" viewBox="0 0 {picture.width} {picture.height}" '
           f'font-family="Helvetica, Arial, sans-serif">',
           f"<title>{escape(title)}</title>",
           f'<rect width="{picture.width}" height="{picture.height}" fill="white"/>']
    for shape in picture.shapes:
        color = rgb(shape.color)
        if shape.kind == "polygon":
            out.append(f'<polygon points="{pts(shape.points)}" fill="{color}"/>')
        elif shape.kind == "disc":
            (x, y), r = shape.points[0], shape.width
            paint = (f'fill="{color}"' if shape.fill else
                     f'fill="none" stroke="{color}" stroke-width="{max(1.5, r / 4):.1f}"')
            out.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="{r:.1f}" {paint}/>')
        elif shape.kind == "line":
            dash = ' stroke-dasharray="6 6"' if shape.dashed else ""
            out.append(f'<polyline points="{pts(shape.points)}" fill="none" stroke="{color}" '
                       f'stroke-width="{shape.width:.1f}" stroke-linecap="round" '
                       f'stroke-linejoin="round"{dash}/>')
        else:
            (x, y) = shape.points[0]
            out.append(f'<text x="{x:.1f}" y="{y:.1f}" font-size="{9 * shape.width:.0f}" '
                       f'text-anchor="{shape.anchor}" fill="{color}">'
                       f"{escape(shape.text)}</text>")
    out.append("</svg>")
    return "\n".join(out) + "\n"


def _marker(picture: _Picture, kind: str, at: FloatArray, color: Color) -> None:
    """The marker of a named place, in pixels around world point ``at``: a square for the
    start, a flag for the goal, a diamond for any other place."""
    (c,) = picture.px(at)
    r = 6.0
    if kind == "start":
        square = c + np.array([[-r, -r], [r, -r], [r, r], [-r, r], [-r, -r]])
        picture.add("line", square, color, width=2.5)
    elif kind == "goal":
        picture.add("line", np.array([c, c - [0, 3 * r]]), color, width=2.0)
        picture.add("polygon", np.array([c - [0, 3 * r], c - [-2.2 * r, 2.3 * r],
                                         c - [0, 1.6 * r]]), color)
        picture.add("disc", np.array(c), color, width=2.5)
    else:
        diamond = c + np.array([[0, -r], [r, 0], [0, r], [-r, 0]])
        picture.add("polygon", diamond, color)


def _place_kind(name: str, names: list[str]) -> str:
    """``start``, ``goal`` or ``waypoint``: a place named start, goal or end (or the last
    named place when none is called goal or end) is the goal."""
    lowered = name.lower()
    if lowered == "start":
        return "start"
    goals = [n for n in names if n.lower() in ("goal", "end")]
    if lowered in ("goal", "end") or (not goals and name == names[-1] and len(names) > 1):
        return "goal"
    return "waypoint"


def plot_trajectory(
    sim: Simulation, path: str | os.PathLike[str], *, size: int = 800, margin: float = 0.5,
    title: str | None = None,
) -> Path:
    """Draw the world and every robot's trajectory top-down into ``path``: a PNG file, or an
    SVG file when ``path`` ends in ``.svg``.

    Walls are black, holes dark grey, obstacles blue (lighter when overhanging),
    containers brown with their wheels, people magenta (their path dashed, drawn over the
    robots' tracks, and where they are now), and each robot's trajectory in its own colour
    from a ring at its start to its footprint and heading at the end, with a dot every few
    seconds labelled with its time.  Named places are labelled: a square marks ``start``,
    a flag the goal (``goal`` or ``end``, else the last named place), a diamond every other
    place.  Axes in metres with ticks frame the map, the title (default: the simulated
    time) is above it and the legend, ending in a scale bar, to its right.
    ``size`` is the map's longer side in pixels; ``margin`` (metres) is added around the
    world's bounds.

    Examples
    --------
    >>> import tempfile
    >>> from petriflow.sim import OmniRobot, person_corridor
    >>> sim = Simulation(person_corridor())
    >>> sim.add_robot("robot", OmniRobot(pose=sim.world.location("start")))
    >>> sim.command("robot", (0.8, 0.0, 0.0))
    >>> for _ in range(20):
    ...     _ = sim.step(0.1)
    >>> folder = Path(tempfile.mkdtemp())
    >>> plot_trajectory(sim, folder / "run.png", size=200).suffix
    '.png'
    >>> svg = plot_trajectory(sim, folder / "run.svg", size=200).read_text()
    >>> "x [m]" in svg and ">robot</text>" in svg
    True
    """
    if not isinstance(sim, Simulation):
        raise SimError(
            f"plot_trajectory needs a Simulation, got {sim!r}", element="plot_trajectory"
        )
    if not isinstance(size, int) or isinstance(size, bool) or not 16 <= size <= 8192:
        raise SimError(
            f"plot_trajectory size must be an int in 16..8192 pixels, got {size!r}",
            element="plot_trajectory",
        )
    if not isinstance(margin, REAL) or not 0 <= margin < math.inf:
        raise SimError(
            f"plot_trajectory margin must be a finite number >= 0, got {margin!r}",
            element="plot_trajectory",
        )
    if title is not None and not isinstance(title, str):
        raise SimError(f"plot_trajectory title must be a str, got {title!r}",
                       element="plot_trajectory")
    out = Path(path)
    world = sim.world
    trajectories = {name: sim.trajectory(name) for name in sim.robots}
    xmin, ymin, xmax, ymax = world.bounds()
    for name, traj in trajectories.items():
        r = sim.robot(name).radius
        xmin, ymin = min(xmin, traj[:, 1].min() - r), min(ymin, traj[:, 2].min() - r)
        xmax, ymax = max(xmax, traj[:, 1].max() + r), max(ymax, traj[:, 2].max() + r)

    legend: list[tuple[str, str, Color]] = [
        (name, "track", _ROBOTS[i % len(_ROBOTS)]) for i, name in enumerate(trajectories)]
    if world.people:
        legend.append(("person", "dashed", _PERSON))
    names = [name for name, _ in world.locations]
    kinds = {name: _place_kind(name, names) for name in names}
    legend += [(label, kind, _GOAL if kind == "goal" else _LOCATION)
               for kind, label in (("start", "start"), ("goal", "goal"),
                                   ("waypoint", "named place")) if kind in kinds.values()]
    if trajectories:
        legend.append(("time mark (s)", "dot", _INK))
    if world.walls:
        legend.append(("wall", "wall", _WALL))
    if world.boxes or world.cylinders:
        legend.append(("obstacle", "box", _OBJECT))
    if world.containers:
        legend.append(("container", "box", _CONTAINER))
    legend_width = 28 + max([_text_width(label, 1) for label, _, _ in legend] + [40])
    pic = _Picture((xmin - margin, ymin - margin, xmax + margin, ymax + margin), size,
                   legend_width, 18 * len(legend) + 60)

    # the frame, a light grid and the ticks in metres
    x0, y0, x1, y1 = _LEFT, _TOP, _LEFT + pic.map_w, _TOP + pic.map_h
    step = _nice_step(max(pic.xmax - pic.xmin, pic.ymax - pic.ymin))
    for axis in (0, 1):
        lo, hi = (pic.xmin, pic.xmax) if axis == 0 else (pic.ymin, pic.ymax)
        value = math.ceil(lo / step) * step
        while value <= hi + 1e-9:
            if axis == 0:
                (px, _), = pic.px(np.array([value, pic.ymin]))
                pic.add("line", np.array([[px, y0], [px, y1]]), _GRID, width=1.0)
                pic.add("line", np.array([[px, y1], [px, y1 + 4]]), _INK, width=1.0)
                pic.text((px, y1 + 15), _number(value, step), anchor="middle")
            else:
                (_, py), = pic.px(np.array([pic.xmin, value]))
                pic.add("line", np.array([[x0, py], [x1, py]]), _GRID, width=1.0)
                pic.add("line", np.array([[x0 - 4, py], [x0, py]]), _INK, width=1.0)
                pic.text((x0 - 6, py + 4), _number(value, step), anchor="end")
            value += step
    pic.text(((x0 + x1) / 2, y1 + 31), "x [m]", anchor="middle")
    pic.text((x0 - 6, y0 - 6), "y [m]", anchor="end")

    for hole in world.holes:
        pic.polygon(np.array(hole.polygon), _HOLE)
    for box in world.boxes:
        pic.polygon(box.corners(), _OVERHANG if box.base > 0 else _OBJECT)
    for cylinder in world.cylinders:
        pic.disc(np.array(cylinder.center), cylinder.radius, _POLE)
    for container in world.containers:
        corners = container.body().corners()
        pic.polyline(np.vstack([corners, corners[:1]]), _CONTAINER)
        for wheel in container.wheel_positions():
            pic.disc(wheel, container.wheel_radius, _CONTAINER, min_px=2.5)
    for wall in world.walls:
        pic.polyline(np.array([wall.start, wall.end]), _WALL, width=3.0)

    # the robots' tracks first, wide; the people's paths over them, dashed: both stay seen
    for i, (name, traj) in enumerate(trajectories.items()):
        color = _ROBOTS[i % len(_ROBOTS)]
        pic.polyline(traj[:, 1:3], color, width=3.0)
        pic.disc(traj[0, 1:3], 0.0, color, min_px=5.0, fill=False)
        robot = sim.robot(name)
        pose = robot.pose
        ring = np.linspace(0.0, 2 * math.pi, 33)
        circle = np.column_stack(
            [pose.x + robot.radius * np.cos(ring), pose.y + robot.radius * np.sin(ring)]
        )
        pic.polyline(circle, color, width=2.0)
        tip = [pose.x + robot.radius * math.cos(pose.theta),
               pose.y + robot.radius * math.sin(pose.theta)]
        pic.polyline(np.array([[pose.x, pose.y], tip]), color, width=2.0)
        span = float(traj[-1, 0] - traj[0, 0])
        if span > 0:
            every = _nice_step(span, ticks=8)
            mark = math.ceil(traj[0, 0] / every) * every
            while mark <= traj[-1, 0] + 1e-9:
                k = min(int(np.searchsorted(traj[:, 0], mark)), len(traj) - 1)
                pic.disc(traj[k, 1:3], 0.0, _INK, min_px=2.5)
                (px, py), = pic.px(traj[k, 1:3])
                pic.text((px + 5, py - 5), _number(mark, every), _INK)
                mark += every
    for person in world.people:
        if len(person.path) > 1:
            pic.polyline(np.array(person.path), _PERSON, width=2.0, dashed=True)
        where = person.pose(world.time)
        pic.disc(np.array([where.x, where.y]), person.torso_radius, _PERSON)
    for name, pose in world.locations:
        kind = kinds[name]
        color = _GOAL if kind == "goal" else _LOCATION
        _marker(pic, kind, np.array([pose.x, pose.y]), color)
        (px, py), = pic.px(np.array([pose.x, pose.y]))
        pic.text((px + 9, py + 14), name, color)

    frame = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]], dtype=np.float64)
    pic.add("line", frame, _INK, width=1.0)

    heading = title if title is not None else f"trajectories, t = {world.time:.1f} s"
    pic.text(((x0 + x1) / 2, 20), heading, _INK, size=2 if len(heading) * 12 < pic.map_w
             else 1, anchor="middle")
    lx, ly = x1 + _GAP, y0 + 12
    pic.text((lx, ly), "legend", _INK)
    for label, kind, color in legend:
        ly += 18
        sample = np.array([[lx, ly - 4], [lx + 18, ly - 4]])
        if kind in ("track", "wall"):
            pic.add("line", sample, color, width=3.0)
        elif kind == "dashed":
            pic.add("line", sample, color, width=2.0, dashed=True)
        elif kind == "dot":
            pic.add("disc", np.array([lx + 9, ly - 4]), color, width=2.5)
        elif kind == "box":
            pic.add("polygon", np.array([[lx + 3, ly - 9], [lx + 15, ly - 9], [lx + 15, ly + 1],
                                         [lx + 3, ly + 1]]), color)
        else:
            (cx, cy) = pic.px(np.array([pic.xmin, pic.ymax]))[0]
            shift = np.array([lx + 9 - cx, ly - 4 - cy])
            before = len(pic.shapes)
            _marker(pic, kind, np.array([pic.xmin, pic.ymax]), color)
            pic.shapes[before:] = [_Shape(s.kind, s.points + shift, s.color, s.width, s.text,
                                          s.dashed, s.anchor, s.fill)
                                   for s in pic.shapes[before:]]
        pic.text((lx + 26, ly), label, _INK)
    # the scale bar, the longest round length that fits the legend's width
    metres = _round_below((legend_width - 8) / pic.scale)
    bar, by = metres * pic.scale, ly + 30
    pic.add("line", np.array([[lx, by], [lx + bar, by]]), _INK, width=3.0)
    for end in (lx, lx + bar):
        pic.add("line", np.array([[end, by - 4], [end, by + 4]]), _INK, width=1.5)
    pic.text((lx, by - 8), f"scale: {_number(metres, metres)} m", _INK)

    if out.suffix.lower() == ".svg":
        out.write_text(_svg(pic, heading), encoding="utf-8")
        return out
    return write_png(out, _raster(pic))
