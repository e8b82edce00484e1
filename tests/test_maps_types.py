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


def test_sole_corners_are_the_rotated_half_extents_in_order():
    """Oracle: centre + (l/2) (cos, sin) +- (w/2) (-sin, cos), counter-clockwise from the front left."""
    from visiwalk.maps.types import sole_corners

    rng = np.random.default_rng(6)
    poses = np.column_stack([rng.uniform(-5, 5, 50), rng.uniform(-5, 5, 50), rng.uniform(-4, 4, 50)])
    corners = sole_corners(poses, 0.25, 0.1)
    assert corners.shape == (50, 4, 2)
    for (x, y, yaw), four in zip(poses, corners, strict=True):
        ahead, left = np.array([math.cos(yaw), math.sin(yaw)]), np.array([-math.sin(yaw), math.cos(yaw)])
        expected = [np.array([x, y]) + sa * 0.125 * ahead + sl * 0.05 * left
                    for sa, sl in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
        np.testing.assert_allclose(four, expected, atol=1e-12)
    single = sole_corners(Pose2D(1.0, 2.0, 0.5), 0.25, 0.1)
    np.testing.assert_allclose(single, sole_corners(np.array([1.0, 2.0, 0.5]), 0.25, 0.1))
    assert single.shape == (4, 2)


@pytest.mark.parametrize("bearing_value", [0.0, 0.5, -0.5, 0.7, -0.7, 0.71, -0.71, 3.0, -3.0,
                                           2 * math.pi + 0.5, -2 * math.pi - 0.5])
def test_fov_contains_a_bearing_on_both_sides_of_the_axis_alike(bearing_value):
    from visiwalk.maps.types import FOV

    fov = FOV(0.7)
    folded = abs(math.remainder(bearing_value, 2 * math.pi))
    assert fov.contains(bearing_value) is (folded <= 0.7 + 1e-12)
    assert fov.contains(bearing_value) == fov.contains(-bearing_value)


@pytest.mark.parametrize(("phi", "tau"), [
    (math.pi / 4, math.log(2.0)),                                 # tan 1, sin 1/sqrt 2
    (math.pi / 6, 2.0 / math.sqrt(3.0) * math.log(2.0)),          # tan 1/sqrt 3, sin 1/2
    (math.pi / 3, math.sqrt(3.0) * math.log(4.0 / 3.0)),          # tan sqrt 3, sin sqrt 3 / 2
])
def test_fov_spiral_sweep_and_max_sweep_are_the_hand_computed_values(phi, tau):
    """tau = -2 tan(phi) ln(sin(phi)) worked out by hand; Psi_max = 2 phi + 2 tau."""
    from visiwalk.maps.types import FOV

    fov = FOV(phi)
    assert fov.spiral_sweep == pytest.approx(tau, rel=1e-12)
    assert fov.max_sweep == pytest.approx(2.0 * phi + 2.0 * tau, rel=1e-12)


def test_fov_sweeps_at_and_beyond_a_right_angle():
    """From phi = pi/2 on, no spiral (tau = 0) and Psi_max = pi; just below, both tend to that."""
    from visiwalk.maps.types import FOV

    for phi in (math.pi / 2, 2.0, 3.0):
        assert FOV(phi).spiral_sweep == 0.0 and FOV(phi).max_sweep == math.pi
    almost = FOV(math.pi / 2 - 1e-6)
    assert 0.0 < almost.spiral_sweep < 2e-6
    assert almost.max_sweep == pytest.approx(math.pi, abs=1e-5)
    assert FOV(0.4).spiral_sweep > FOV(0.8).spiral_sweep  # narrower FOVs sweep more per arm


def test_pose2d_wraps_its_yaw_and_gives_x_before_y():
    pose = Pose2D(1.5, -2.0, 4.0)
    assert pose.yaw == pytest.approx(4.0 - 2.0 * math.pi, abs=1e-15)
    assert Pose2D(0.0, 0.0, -3.5).yaw == pytest.approx(2.0 * math.pi - 3.5, abs=1e-15)
    assert Pose2D(0.0, 0.0, 0.25).yaw == 0.25
    assert pose.xy == (1.5, -2.0)
    assert pose.as_array().tolist() == [1.5, -2.0, pytest.approx(4.0 - 2.0 * math.pi)]


def test_pose2d_from_sequence_takes_two_or_three_numbers():
    assert Pose2D.from_sequence([1.0, -2.0]) == Pose2D(1.0, -2.0, 0.0)
    assert Pose2D.from_sequence((1.0, -2.0, 0.5)) == Pose2D(1.0, -2.0, 0.5)
    for values in ([1.0], [1.0, 2.0, 3.0, 4.0], []):
        with pytest.raises(ValueError, match="2 or 3 numbers"):
            Pose2D.from_sequence(values)


@pytest.mark.parametrize("half_angle", [0.0, -0.1, math.pi, 3.5])
def test_fov_refuses_half_angles_outside_the_open_interval(half_angle):
    from visiwalk.maps.types import FOV

    with pytest.raises(ValueError, match=r"\(0, pi\)"):
        FOV(half_angle)


def test_fov_from_limits_takes_minus_phi_plus_phi_only():
    from visiwalk.maps.types import FOV

    assert FOV.from_limits(-0.5, 0.5).half_angle == 0.5
    assert FOV.symmetric(0.3) == FOV(0.3)
    for lower, upper in ((0.5, 0.5), (-0.3, 0.5), (-0.5, 0.3)):
        with pytest.raises(ValueError, match="asymmetric"):
            FOV.from_limits(lower, upper)


@pytest.mark.parametrize("side", ["up", "Left", "", "both"])
def test_footstep_side_is_left_or_right(side):
    from visiwalk.maps.types import Footstep

    with pytest.raises(ValueError, match="side"):
        Footstep(2, side, Pose2D(0.0, 0.0), 0.0, 0.8)
    assert Footstep(2, "right", Pose2D(0.0, 0.0), 0.0, 0.8).side == "right"


def test_sole_corners_keep_the_leading_axis_of_a_single_row():
    from visiwalk.maps.types import sole_corners

    one_row = sole_corners(np.array([[0.5, -1.0, -0.4]]), 0.3, 0.1)
    assert one_row.shape == (1, 4, 2)
    # hand values for yaw -0.4 (a right turn): front-left corner = p + 0.15 (cos, sin) + 0.05 (-sin, cos)
    c, s = math.cos(-0.4), math.sin(-0.4)
    np.testing.assert_allclose(one_row[0, 0], [0.5 + 0.15 * c - 0.05 * s, -1.0 + 0.15 * s + 0.05 * c],
                               atol=1e-15)
