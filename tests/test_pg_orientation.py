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
