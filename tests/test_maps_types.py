"""maps.types: angle wrapping, Pose2D, the one bearing()."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import NEAR_PI, same_direction

from visiwalk.maps.types import Pose2D, bearing, wrap_angle, wrap_angles


def test_wrap_angles_stays_in_half_open_interval_near_every_multiple_of_pi():
    multiples = np.arange(-200, 201) * math.pi
    angles = np.concatenate([np.nextafter(multiples, -np.inf), multiples,
                             np.nextafter(multiples, np.inf)])
    wrapped = wrap_angles(angles)
    assert wrapped.min() >= -math.pi and wrapped.max() < math.pi
    assert np.all(same_direction(wrapped, angles, 1e-9))
    scalar = np.array([wrap_angle(float(angle)) for angle in angles])
    assert scalar.min() >= -math.pi and scalar.max() < math.pi


@pytest.mark.parametrize("angle", NEAR_PI)
def test_wrap_angles_of_an_angle_next_to_pi(angle):
    wrapped = float(wrap_angles(np.array([angle]))[0])
    assert -math.pi <= wrapped < math.pi
    assert same_direction(wrapped, angle)


@pytest.mark.parametrize("values", [(math.nan, 0.0, 0.0), (0.0, math.inf, 0.0), (0.0, 0.0, -math.inf),
                                    (0.0, 0.0, math.nan)])
def test_pose2d_refuses_non_finite_numbers(values):
    with pytest.raises(ValueError, match="finite"):
        Pose2D(*values)


def _body_frame_bearing(points_xy, heading, landmark_xy):
    """Independent oracle: the landmark's direction in the body frame (rotate by -heading)."""
    dx = landmark_xy[0] - points_xy[..., 0]
    dy = landmark_xy[1] - points_xy[..., 1]
    cosine, sine = np.cos(heading), np.sin(heading)
    return np.arctan2(-sine * dx + cosine * dy, cosine * dx + sine * dy)


def test_bearing_matches_the_body_frame_oracle():

    generator = np.random.default_rng(7)
    points = generator.uniform(-5.0, 5.0, size=(40, 25, 2))
    headings = generator.uniform(-20.0, 20.0, size=(40, 25))
    landmark = (0.3, -1.2)
    alpha = bearing(points, headings, landmark)
    assert alpha.shape == (40, 25)
    assert alpha.min() >= -math.pi and alpha.max() < math.pi
    difference = wrap_angles(alpha - _body_frame_bearing(points, headings, landmark))
    assert np.abs(difference).max() < 1e-9
    # counter-clockwise positive: a landmark straight to the left is at +pi/2
    assert bearing(np.array([0.0, 0.0]), 0.0, (0.0, 1.0)) == pytest.approx(math.pi / 2)
    assert bearing(np.array([0.0, 0.0]), 0.5, (1.0, 0.0)) == pytest.approx(-0.5)
    # one heading broadcast over many points; the landmark dead astern is -pi, never +pi
    behind = bearing(np.array([[1.0, 0.0], [2.0, 0.0]]), 0.0, (0.0, 0.0))
    assert np.all(behind == -math.pi)


def test_bearing_takes_one_landmark_per_point():

    generator = np.random.default_rng(11)
    points = generator.uniform(-4.0, 4.0, size=(60, 2))
    headings = generator.uniform(-math.pi, math.pi, size=60)
    landmarks = generator.uniform(-4.0, 4.0, size=(60, 2))
    alpha = bearing(points, headings, landmarks)
    expected = [bearing(point, heading, landmark)
                for point, heading, landmark in zip(points, headings, landmarks, strict=True)]
    assert alpha.shape == (60,) and np.array_equal(alpha, np.array(expected))
    assert np.abs(wrap_angles(alpha - _body_frame_bearing(points, headings, landmarks.T))).max() < 1e-9
