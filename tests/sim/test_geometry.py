"""Tests of petriflow.sim._geometry: poses, angle wrapping, point-in-polygon."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.errors import GeometryError
from petriflow.sim import Pose, wrap_angle
from petriflow.sim._geometry import points_in_polygon

coords = st.floats(-50, 50, allow_nan=False)
angles = st.floats(-20, 20, allow_nan=False)
poses = st.builds(Pose, coords, coords, angles)


@given(angles)
def test_wrap_angle_is_in_range_and_same_direction(a):
    w = wrap_angle(a)
    assert -math.pi <= w < math.pi
    assert math.cos(w) == pytest.approx(math.cos(a), abs=1e-9)
    assert math.sin(w) == pytest.approx(math.sin(a), abs=1e-9)


@settings(max_examples=50, deadline=None)
@given(poses, poses)
def test_compose_matches_apply_and_inverse_undoes_it(a, b):
    c = a.compose(b)
    ((x, y),) = a.apply(np.array([[b.x, b.y]]))
    assert (c.x, c.y) == pytest.approx((x, y), abs=1e-9)
    back = a.inverse().compose(c)
    assert back.distance(b) == pytest.approx(0.0, abs=1e-9)
    assert math.cos(back.theta - b.theta) == pytest.approx(1.0, abs=1e-9)


def test_pose_rejects_non_finite_values_naming_the_field():
    with pytest.raises(GeometryError, match=r"Pose\.theta must be a finite number"):
        Pose(0.0, 0.0, math.nan)
    with pytest.raises(GeometryError, match=r"Pose\.x"):
        Pose("1", 0.0)  # type: ignore[arg-type]


def test_points_in_a_concave_polygon():
    ell = np.array([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], dtype=float)
    pts = np.array([(0.5, 0.5), (1.5, 0.5), (0.5, 1.5), (1.5, 1.5), (-0.1, 0.5), (2.5, 0.5)])
    assert points_in_polygon(pts, ell).tolist() == [True, True, True, False, False, False]
