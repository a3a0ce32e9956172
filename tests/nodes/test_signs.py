"""Tests of petriflow.nodes.signs: the von Mises mean and the sign map."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.errors import ParameterError
from petriflow.nodes.signs import (
    SignMap,
    add_sign,
    circular_spread,
    lookup_sign,
    von_mises_mean,
)


def _close(a, b, tol=1e-9):
    return abs(math.remainder(a - b, 2 * math.pi)) < tol


def test_von_mises_mean_of_known_angles():
    assert _close(von_mises_mean([0.1, 0.2, 0.3]), 0.2)
    # Around the discontinuity at +-pi, where the arithmetic mean (0) is wrong.
    assert _close(von_mises_mean([math.pi - 0.2, -math.pi + 0.2, math.pi]), math.pi)
    assert _close(von_mises_mean([0.0, math.pi / 2]), math.pi / 4)
    assert _close(von_mises_mean([0.0, 1.0], weights=[3.0, 0.0]), 0.0)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-math.pi, math.pi),
    st.lists(st.floats(-1.0, 1.0), min_size=1, max_size=20),
    st.integers(-3, 3),
)
def test_von_mises_mean_is_rotation_equivariant_and_ignores_turns(centre, offsets, turns):
    # Symmetric offsets around a centre have the centre as their mean, in any winding.
    offs = np.array(offsets)
    angles = np.concatenate([centre + offs, centre - offs]) + 2 * math.pi * turns
    assert _close(von_mises_mean(angles), centre, 1e-6)


def test_von_mises_mean_of_cancelling_angles_raises():
    with pytest.raises(ParameterError, match="cancel out"):
        von_mises_mean([0.0, math.pi])
    with pytest.raises(ParameterError, match="non-empty"):
        von_mises_mean([])
    with pytest.raises(ParameterError, match="weights"):
        von_mises_mean([0.0, 1.0], weights=[1.0])


def test_circular_spread():
    assert circular_spread([1.0, 1.0]) < 1e-12
    assert abs(circular_spread([0.0, math.pi]) - 1.0) < 1e-12


def test_sign_map_tracks_hypotheses_and_ignores_far_false_detections():
    rng = np.random.default_rng(7)
    m = SignMap(gate=0.5)
    true = (2.0, 3.0, math.pi - 0.05)
    for _ in range(30):
        theta = true[2] + rng.normal(0, 0.08)
        m = add_sign(m, "4", (true[0] + rng.normal(0, 0.03), true[1] + rng.normal(0, 0.03), theta))
    m = add_sign(m, "4", (8.0, 1.0, 0.0))  # a false detection elsewhere
    m = add_sign(m, "5", (2.0, 3.0, 0.0))  # another sign at the same place
    assert len(m.hypotheses) == 3
    x, y, theta = lookup_sign(m, "4")
    assert math.hypot(x - true[0], y - true[1]) < 0.03
    assert _close(theta, true[2], 0.05)
    assert lookup_sign(m, "9") is None
    best = max(m.hypotheses, key=lambda h: h.count)
    cov = best.covariance
    assert cov.shape == (2, 2) and (np.linalg.eigvalsh(cov) > 0).all()


def test_sign_map_rejects_bad_input():
    with pytest.raises(ParameterError, match="gate"):
        SignMap(gate=0.0)
    with pytest.raises(ParameterError, match="finite"):
        add_sign(SignMap(), "1", (math.nan, 0.0, 0.0))
