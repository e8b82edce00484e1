"""pg.orientation: hip windows, the FOV window and landmark directions, by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from visiwalk.maps.types import wrap_angles
from visiwalk.pg.orientation import fov_bounds, hip_bounds


def test_landmark_directions_stay_within_pi_of_the_reference():
    from visiwalk.pg.orientation import landmark_directions

    generator = np.random.default_rng(3)
    positions = generator.uniform(-3.0, 3.0, size=(200, 2))
    for reference in (-40.0, -math.pi, 0.0, 2.5, math.pi, 17.0):
        directions = landmark_directions(positions, (0.5, 0.5), reference)
        assert np.all(np.abs(directions - reference) <= math.pi)
        expected = np.arctan2(0.5 - positions[:, 1], 0.5 - positions[:, 0])
        assert np.abs(wrap_angles(directions - expected)).max() < 1e-12


def test_the_right_leg_window_mirrors_the_left_one():
    assert hip_bounds("left", -0.5, 0.8) == (-0.5, 0.8)
    assert hip_bounds("right", -0.5, 0.8) == (-0.8, 0.5)
    # Double support: both legs' windows hold, the intersection of the two.
    assert hip_bounds(None, -0.5, 0.8) == (-0.5, 0.5)
    assert hip_bounds(None, -0.2, 0.8) == (-0.2, 0.2)


@given(st.floats(-1.0, -0.01), st.floats(0.01, 1.0))
def test_every_window_contains_zero_and_mirrors(hip_min, hip_max):
    for side in ("left", "right", None):
        low, high = hip_bounds(side, hip_min, hip_max)
        assert low <= 0.0 <= high
    left, right = hip_bounds("left", hip_min, hip_max), hip_bounds("right", hip_min, hip_max)
    assert right == (-left[1], -left[0])


@given(st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=1, max_size=8),
       st.floats(0.1, 1.5), st.floats(0.0, 0.09), st.floats(-10.0, 10.0))
def test_fov_window_keeps_the_landmark_at_most_phi_minus_margin_off_axis(points, phi, margin, reference):
    positions = np.array(points)
    landmark = (0.3, -0.2)
    distance = np.hypot(positions[:, 0] - landmark[0], positions[:, 1] - landmark[1])
    positions = positions[distance > 1e-3]
    if not len(positions):
        return
    low, high = fov_bounds(positions, landmark, phi, margin, reference)
    direction = np.arctan2(landmark[1] - positions[:, 1], landmark[0] - positions[:, 0])
    width = phi - margin
    assert np.allclose(high - low, 2.0 * width)
    # At both ends of the window the landmark is exactly phi - margin off the trunk axis.
    assert np.allclose(np.abs(wrap_angles(direction - low)), width, atol=1e-9)
    assert np.allclose(np.abs(wrap_angles(direction - high)), width, atol=1e-9)
    # The window is centred within pi of the reference yaw (no 2 pi jump).
    assert np.all(np.abs(0.5 * (low + high) - reference) <= math.pi + 1e-9)


def test_a_margin_larger_than_the_fov_closes_the_window():
    low, high = fov_bounds(np.array([[1.0, 0.0]]), (0.0, 0.0), 0.05, 0.1, math.pi)
    assert low == pytest.approx(high)


@given(st.lists(st.floats(-1.0, 1.0), min_size=5, max_size=5), st.integers(0, 7), st.integers(4, 12),
       st.floats(0.05, 0.4))
def test_hip_blend_interpolates_the_footstep_yaws_through_the_landings(yaws, elapsed, double, delta):
    """Oracle: np.interp of the yaws through (landing of j, (y_{j-1} + y_j)/2), (mid-step, y_j),
    (next landing, (y_j + y_{j+1})/2); double support keeps y_j. Half of y_j and of y_{j+1} come
    from the slot yaws (coefficients), the rest from the known part q."""
    from visiwalk.pg.orientation import hip_blend_matrices

    S = 8
    elapsed = min(elapsed, S - 1)
    previous, support, following, slot0, slot1 = yaws
    single = S - elapsed  # samples left in the current single support
    horizon = single + double
    # y_j = q_j + slot0; d_p = y_{j-1} - y_j = q_p - slot0; d_n = y_{j+1} - y_j = q_n - slot0 + slot1
    q = np.array([support - slot0, previous - support + slot0, following - support + slot0 - slot1,
                  following, 0.0, 0.0])
    segments = ((0, single, elapsed, (1.0, 0.0), (-1.0, 0.0), (-1.0, 1.0)),
                (single, horizon, None, (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)))
    coefficients, select, shrink = hip_blend_matrices(segments, horizon, S, delta)
    blend = coefficients @ q + select.reshape(2, horizon).T @ np.array([slot0, slot1])
    phase = (elapsed + np.arange(single)) / S
    expected = np.interp(phase, [0.0, 0.5, 1.0],
                         [(previous + support) / 2, support, (support + following) / 2])
    np.testing.assert_allclose(blend[:single], expected, atol=1e-12)
    np.testing.assert_allclose(blend[single:], following, atol=1e-12)
    np.testing.assert_array_equal(shrink, np.where(np.arange(horizon) < single, delta / 2.0, 0.0))
