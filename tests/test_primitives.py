"""Line, Spiral and Rotation: exact poses, lengths, bearings and curvature."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from visiwalk.maps.types import Pose2D, bearing
from visiwalk.planner.primitives import Line, Rotation, Spiral


@pytest.mark.parametrize("turns", [-1e-9, 1e-9, 2 * math.pi - 1e-9, -2 * math.pi + 1e-9, -4 * math.pi - 1e-9])
def test_spiral_headings_continue_from_the_given_start_yaw_on_any_branch(turns):
    """The start yaw may be any representative of psi + pi - alpha (mod 2 pi), off by a rounding
    error: sampled headings start at psi0 + pi - alpha plus that error (the representative nearest
    the polar angle's branch, whichever side of it the error lies) and turn by -tan(alpha) ln(rho / rho0)."""
    landmark, rho0, psi0, alpha = (0.4, -0.9), 2.0, -2.5, -0.6
    heading = psi0 + math.pi - alpha + turns
    start = Pose2D(landmark[0] + rho0 * math.cos(psi0), landmark[1] + rho0 * math.sin(psi0), heading)
    spiral = Spiral(start, 1.0, 1, alpha, landmark)
    rows = spiral.at(np.array([0.0, 1.0]))
    assert rows[0, 2] == pytest.approx(psi0 + math.pi - alpha + math.remainder(turns, 2 * math.pi), abs=1e-12)
    rho1 = rho0 - math.cos(alpha)
    assert rows[1, 2] - rows[0, 2] == pytest.approx(-math.tan(alpha) * math.log(rho1 / rho0), abs=1e-12)
    # Position from the class docstring: rho = rho0 - v s cos(alpha), psi = psi0 - tan(alpha) ln(rho / rho0).
    psi1 = psi0 - math.tan(alpha) * math.log(rho1 / rho0)
    assert rows[1, :2].tolist() == pytest.approx(
        [landmark[0] + rho1 * math.cos(psi1), landmark[1] + rho1 * math.sin(psi1)], abs=1e-12)
    assert (spiral.start_radius, spiral.start_polar_angle) == pytest.approx((rho0, psi0), abs=1e-12)
    assert spiral.curvature == pytest.approx(math.sin(alpha) / rho0, abs=1e-15)


def test_spiral_end_uses_its_exact_end_position():
    start = Pose2D(2.0, 0.0, math.pi - 0.5)
    spiral = Spiral(start, 0.8, 1, 0.5, (0.0, 0.0), end_xy=(1.25, 0.75))
    end = spiral.end
    assert (end.x, end.y) == (1.25, 0.75)
    assert end.yaw == pytest.approx(spiral.at(np.array([0.8]))[0, 2])
    assert spiral.sample(0.3)[-1, :2].tolist() == [1.25, 0.75]


def test_rotation_curvature_is_infinite_with_the_sign_of_the_turn():
    assert Rotation(Pose2D(0.0, 0.0, 0.0), 0.7).curvature == math.inf
    assert Rotation(Pose2D(0.0, 0.0, 0.0), -0.7).curvature == -math.inf
    assert Line(Pose2D(0.0, 0.0, 0.0), 1.0, -1).curvature == 0.0


def test_line_end_uses_its_exact_end_position_and_a_zero_length_samples_both_ends():
    line = Line(Pose2D(1.0, -2.0, 0.25), 1.5, -1, end_xy=(-0.45, -2.37))
    assert (line.end.x, line.end.y, line.end.yaw) == (-0.45, -2.37, 0.25)
    assert line.sample(0.4)[-1, :2].tolist() == [-0.45, -2.37]
    assert line.sample(0.4).shape == (5, 3)  # ceil(1.5 / 0.4) = 4 intervals
    still = Line(Pose2D(1.0, -2.0, 0.25), 0.0, 1).sample(0.1)
    assert still.tolist() == [[1.0, -2.0, 0.25], [1.0, -2.0, 0.25]]


def test_line_moves_along_its_heading_forward_and_backward():
    forward = Line(Pose2D(1.0, 2.0, math.pi / 6), 2.0, 1)
    backward = Line(Pose2D(1.0, 2.0, math.pi / 6), 2.0, -1)
    assert (forward.end.x, forward.end.y) == pytest.approx((1.0 + math.sqrt(3), 3.0))
    assert (backward.end.x, backward.end.y) == pytest.approx((1.0 - math.sqrt(3), 1.0))
    assert backward.end.yaw == pytest.approx(math.pi / 6)
    rows = backward.sample(0.3)
    assert rows.shape == (8, 3)
    assert np.allclose(rows[:, 2], math.pi / 6)
    assert np.hypot(*np.diff(rows[:, :2], axis=0).T).sum() == pytest.approx(2.0)
    assert tuple(rows[-1, :2]) == pytest.approx((backward.end.x, backward.end.y))
    assert backward.velocity_heading == pytest.approx(math.pi / 6 + math.pi)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(0.3, 6.0), st.floats(-math.pi, math.pi), st.floats(0.05, 1.5),
    st.sampled_from([1, -1]), st.sampled_from([1, -1]), st.floats(0.0, 1.0),
)
def test_spiral_keeps_a_constant_bearing_and_matches_its_kinematics(rho0, psi0, phi, sign,
                                                                     direction, fraction):
    landmark = (0.7, -1.2)
    alpha = sign * phi
    heading = psi0 + math.pi - alpha
    start = Pose2D(landmark[0] + rho0 * math.cos(psi0), landmark[1] + rho0 * math.sin(psi0), heading)
    # A forward spiral reaches the landmark after rho0 / cos(alpha): stay short of it.
    limit = rho0 / math.cos(alpha) if direction > 0 else 3.0 * rho0
    length = 0.9 * fraction * limit
    spiral = Spiral(start, length, direction, alpha, landmark)
    s = np.linspace(0.0, length, 400)
    rows = spiral.at(s)
    assert np.abs(bearing(rows[:, :2], rows[:, 2], landmark) - alpha).max() < 1e-9
    rho = np.hypot(rows[:, 0] - landmark[0], rows[:, 1] - landmark[1])
    assert rho == pytest.approx(rho0 - direction * math.cos(alpha) * s, abs=1e-9)
    if length > 1e-3:
        fine = spiral.at(np.linspace(0.0, length, 4001))
        polyline = np.hypot(*np.diff(fine[:, :2], axis=0).T).sum()
        # Chords of an arc of curvature kappa are shorter by (kappa ds)^2 / 24.
        rho_end = np.hypot(fine[-1, 0] - landmark[0], fine[-1, 1] - landmark[1])
        chord_error = (math.sin(phi) / min(rho0, rho_end) * length / 4000) ** 2 / 12
        assert polyline <= length * (1 + 1e-12)
        assert polyline == pytest.approx(length, rel=1e-6 + chord_error)
        # Motion is direction * (cos theta, sin theta); yaw rate per metre v sin(alpha) / rho.
        motion = np.diff(fine[:, :2], axis=0)
        cosine = np.sum(motion * np.stack([np.cos(fine[:-1, 2]), np.sin(fine[:-1, 2])], 1), 1)
        assert (direction * cosine > 0).all()
        # Heading change = integral of v sin(alpha) / rho ds = -tan(alpha) ln(rho / rho0).
        rho_fine = np.hypot(fine[:, 0] - landmark[0], fine[:, 1] - landmark[1])
        turned = fine[:, 2] - fine[0, 2]
        assert turned == pytest.approx(-math.tan(alpha) * np.log(rho_fine / rho0), abs=1e-8)
        midpoint = 0.5 * (rho_fine[1:] + rho_fine[:-1])
        rate = np.diff(fine[:, 2]) / (length / 4000)
        assert rate == pytest.approx(direction * math.sin(alpha) / midpoint, rel=1e-3, abs=1e-6)
    assert spiral.curvature == pytest.approx(direction * math.sin(alpha) / rho0)
    end = spiral.end
    assert (end.x, end.y) == pytest.approx(tuple(rows[-1, :2]), abs=1e-9)
    sampled = spiral.sample(0.05)
    assert tuple(sampled[0, :2]) == pytest.approx((start.x, start.y))
    assert tuple(sampled[-1, :2]) == pytest.approx((end.x, end.y), abs=1e-12)


def test_rotation_turns_in_place():
    rotation = Rotation(Pose2D(1.0, -1.0, 3.0), 1.0)
    assert rotation.length == 0.0
    assert rotation.end.yaw == pytest.approx(4.0 - 2 * math.pi)
    rows = rotation.sample(0.1, angle_step=0.25)
    assert rows.shape == (5, 3)
    assert np.allclose(rows[:, :2], (1.0, -1.0))
    assert rows[-1, 2] - rows[0, 2] == pytest.approx(1.0)


def test_bad_sampling_step_is_rejected():
    with pytest.raises(ValueError, match="positive"):
        Line(Pose2D(0.0, 0.0, 0.0), 1.0, 1).sample(0.0)


@pytest.mark.parametrize("angle", [2.0, -2.0, 0.05, -0.05, -math.pi])
def test_rotation_samples_every_angle_step_in_both_directions(angle):
    step = math.radians(5.0)
    rows = Rotation(Pose2D(1.0, 2.0, 0.3), angle).sample(0.1, step)
    assert len(rows) == max(1, math.ceil(abs(angle) / step - 1e-12)) + 1
    assert np.all(np.abs(np.diff(rows[:, 2])) <= step + 1e-12)
    assert math.isclose(rows[0, 2], 0.3) and math.isclose(rows[-1, 2], 0.3 + angle)
    assert np.all(rows[:, :2] == [1.0, 2.0])
