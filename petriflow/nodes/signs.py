"""The sign map: detected signs tracked as a mixture of pose hypotheses (section 4.3.2).

Each hypothesis models one sign by a 2D Gaussian for its x-y position and a von Mises
distribution for its orientation, whose maximum-likelihood mean direction is equation 4.1
(Bishop 2006, section 2.3.8).  Detections are assigned to the nearest hypothesis of the same
label within a gate, or start a new one; the map is a value, updates return a new map.  The
map lookup of section 8.1.1 answers the best hypothesis of a label, or ``None`` (the ``⊥``
of the MapLookup node).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from petriflow.errors import ParameterError

__all__ = [
    "SignHypothesis",
    "SignMap",
    "add_sign",
    "circular_spread",
    "lookup_sign",
    "von_mises_mean",
]


def von_mises_mean(angles: npt.ArrayLike, weights: npt.ArrayLike | None = None) -> float:
    """The maximum-likelihood mean direction of angles (radians), equation 4.1.

    ``atan2(mean(sin theta_i), mean(cos theta_i))``, optionally weighted.  The mean is
    undefined when the angles cancel out (their resultant is zero): that raises.

    Examples
    --------
    >>> round(von_mises_mean([np.pi - 0.1, -np.pi + 0.1]), 6)  # wraps around +-pi
    3.141593
    >>> round(von_mises_mean([0.0, np.pi / 2]), 6)
    0.785398
    """
    a = np.asarray(angles, dtype=np.float64).ravel()
    if a.size == 0 or not np.isfinite(a).all():
        raise ParameterError(
            f"angles must be a non-empty array of finite numbers, got {a!r}", parameter="angles"
        )
    w = np.ones_like(a) if weights is None else np.asarray(weights, dtype=np.float64).ravel()
    if w.shape != a.shape or (w < 0).any() or not w.sum() > 0:
        raise ParameterError(
            f"weights must be {a.size} non-negative numbers with a positive sum, got {w!r}",
            parameter="weights",
        )
    s = float(np.dot(w, np.sin(a)) / w.sum())
    c = float(np.dot(w, np.cos(a)) / w.sum())
    if math.hypot(s, c) < 1e-12:
        raise ParameterError(
            "the angles cancel out (zero mean resultant): their mean direction is undefined",
            parameter="angles",
        )
    return math.atan2(s, c)


def circular_spread(angles: npt.ArrayLike) -> float:
    """One minus the mean resultant length of angles: 0 when all agree, up to 1.

    Examples
    --------
    >>> circular_spread([0.3, 0.3, 0.3]) < 1e-12
    True
    """
    a = np.asarray(angles, dtype=np.float64).ravel()
    if a.size == 0:
        raise ParameterError("angles must not be empty", parameter="angles")
    return float(1.0 - math.hypot(np.sin(a).mean(), np.cos(a).mean()))


@dataclass(frozen=True, slots=True)
class SignHypothesis:
    """One sign: its label and the sufficient statistics of its measurements.

    ``count`` measurements with position sums ``sum_x``, ``sum_y``, second moments
    ``sum_xx``, ``sum_xy``, ``sum_yy`` and orientation sums ``sum_sin``, ``sum_cos``.
    """

    label: str
    count: int
    sum_x: float
    sum_y: float
    sum_xx: float
    sum_xy: float
    sum_yy: float
    sum_sin: float
    sum_cos: float

    @property
    def position(self) -> tuple[float, float]:
        """The mean position (x, y)."""
        return (self.sum_x / self.count, self.sum_y / self.count)

    @property
    def orientation(self) -> float:
        """The von Mises mean direction of the orientations (equation 4.1)."""
        return math.atan2(self.sum_sin / self.count, self.sum_cos / self.count)

    @property
    def pose(self) -> tuple[float, float, float]:
        """(x, y, theta) of the sign."""
        x, y = self.position
        return (x, y, self.orientation)

    @property
    def covariance(self) -> npt.NDArray[np.float64]:
        """The maximum-likelihood 2x2 covariance of the positions."""
        x, y = self.position
        n = self.count
        return np.array(
            [
                [self.sum_xx / n - x * x, self.sum_xy / n - x * y],
                [self.sum_xy / n - x * y, self.sum_yy / n - y * y],
            ]
        )


@dataclass(frozen=True, slots=True)
class SignMap:
    """The mapped signs: ``hypotheses`` and the association ``gate`` in metres.

    Examples
    --------
    >>> m = add_sign(add_sign(SignMap(), "3", (1.0, 2.0, 0.0)), "3", (1.1, 2.0, 0.2))
    >>> len(m.hypotheses), m.hypotheses[0].count
    (1, 2)
    """

    hypotheses: tuple[SignHypothesis, ...] = ()
    gate: float = 0.5

    def __post_init__(self) -> None:
        if not self.gate > 0:
            raise ParameterError(f"gate must be > 0, got {self.gate!r}", parameter="gate")


def add_sign(m: SignMap, label: str, pose: tuple[float, float, float]) -> SignMap:
    """The map with one detection (a sign ``label`` seen at ``pose`` (x, y, theta)) added.

    The detection joins the nearest hypothesis of the same label whose mean lies within
    ``gate``, or starts a new hypothesis, so a false detection elsewhere does not move a
    mapped sign.

    Examples
    --------
    >>> m = add_sign(add_sign(SignMap(gate=0.5), "3", (1.0, 2.0, 0.0)), "3", (5.0, 2.0, 0.0))
    >>> len(m.hypotheses)
    2
    """
    x, y, theta = (float(v) for v in pose)
    if not all(math.isfinite(v) for v in (x, y, theta)):
        raise ParameterError(f"pose must be finite (x, y, theta), got {pose!r}", parameter="pose")
    best, best_d = -1, m.gate
    for i, h in enumerate(m.hypotheses):
        if h.label != label:
            continue
        hx, hy = h.position
        d = math.hypot(hx - x, hy - y)
        if d <= best_d:
            best, best_d = i, d
    measurement = SignHypothesis(
        label, 1, x, y, x * x, x * y, y * y, math.sin(theta), math.cos(theta)
    )
    if best < 0:
        return replace(m, hypotheses=(*m.hypotheses, measurement))
    h = m.hypotheses[best]
    merged = SignHypothesis(
        label,
        h.count + 1,
        h.sum_x + x,
        h.sum_y + y,
        h.sum_xx + x * x,
        h.sum_xy + x * y,
        h.sum_yy + y * y,
        h.sum_sin + measurement.sum_sin,
        h.sum_cos + measurement.sum_cos,
    )
    return replace(m, hypotheses=(*m.hypotheses[:best], merged, *m.hypotheses[best + 1 :]))


def lookup_sign(m: SignMap, label: str) -> tuple[float, float, float] | None:
    """The pose of the best hypothesis of ``label`` (the most measurements), or ``None``.

    Examples
    --------
    >>> m = add_sign(SignMap(), "7", (1.0, 2.0, 0.5))
    >>> lookup_sign(m, "7"), lookup_sign(m, "8")
    ((1.0, 2.0, 0.5), None)
    """
    best: SignHypothesis | None = None
    for h in m.hypotheses:
        if h.label == label and (best is None or h.count > best.count):
            best = h
    return None if best is None else best.pose
