"""planner.partition: special points and the locus of in-place rotations, from the closed forms.

Landmark off the origin (1, -2), goal (4, 2) (rho_P = 5, the goal direction
atan2(4, 3)): the special points are written out here from the formulas of
``docs/synthesis.md`` (tau = -2 tan(phi) ln sin(phi)), the locus is checked to
join the landmark to the goal through C*, continuously, and the exact
distance to it against a brute-force distance to the densely sampled locus,
on both sides of the line landmark-goal.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from visiwalk.maps.types import FOV, Pose2D
from visiwalk.planner.partition import locus_distance, rotation_locus, special_points

LANDMARK = (1.0, -2.0)
GOAL = (4.0, 2.0)
B = 5.0
PSI = math.atan2(4.0, 3.0)


def tau_of(phi: float) -> float:
    return -2.0 * math.tan(phi) * math.log(math.sin(phi))


def polar(radius: float, angle: float) -> list[float]:
    return [LANDMARK[0] + radius * math.cos(PSI + angle), LANDMARK[1] + radius * math.sin(PSI + angle)]


@pytest.mark.parametrize("degrees", [30.0, 50.0, 70.0])
def test_special_points_by_hand(degrees):
    phi = math.radians(degrees)
    tau, s2 = tau_of(phi), math.sin(phi) ** 2
    points = special_points(GOAL, FOV(phi), LANDMARK)
    expected = {"C*": (B * s2, tau), "P2": (B, 2.0 * tau), "P3": (B / s2, tau)}
    for name, (radius, angle) in expected.items():
        # Row 0: sigma = +1, clockwise of the goal direction; row 1 its mirror image.
        assert points[name][0].tolist() == pytest.approx(polar(radius, -angle), abs=1e-12), name
        assert points[name][1].tolist() == pytest.approx(polar(radius, angle), abs=1e-12), name


def distance_to_polyline(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    t = np.clip(np.einsum("pkd,kd->pk", points[:, None, :] - a[None], ab) / np.einsum("kd,kd->k", ab, ab),
                0.0, 1.0)
    nearest = a[None] + t[..., None] * ab[None]
    return np.hypot(*(points[:, None, :] - nearest).transpose(2, 0, 1)).min(axis=1)


@pytest.mark.parametrize("degrees", [30.0, 50.0, 70.0])
def test_the_locus_joins_the_landmark_to_the_goal_through_c_star_continuously(degrees):
    phi = math.radians(degrees)
    spacing = 0.01
    sides = rotation_locus(GOAL, FOV(phi), LANDMARK, spacing=spacing)
    stars = special_points(GOAL, FOV(phi), LANDMARK)["C*"]
    for side, star in zip(sides, stars, strict=True):
        assert side[0].tolist() == pytest.approx(list(LANDMARK), abs=1e-12)
        assert side[-1].tolist() == pytest.approx(list(GOAL), abs=1e-12)
        assert np.hypot(*(side - star).T).min() < 1e-12
        assert np.hypot(*np.diff(side, axis=0).T).max() <= spacing + 1e-12
    # Row 0 turns clockwise from the goal direction (sigma = +1): negative cross products.
    relative = sides[0][1:-1] - LANDMARK
    assert np.all(3.0 * relative[:, 1] - 4.0 * relative[:, 0] < 0.0)


@pytest.mark.parametrize("degrees", [100.0, 135.0])
def test_a_wide_fov_locus_is_the_circle_of_diameter_landmark_goal(degrees):
    sides = rotation_locus(GOAL, FOV(math.radians(degrees)), LANDMARK, spacing=0.02)
    centre = np.array([2.5, 0.0])
    for side in sides:
        assert np.allclose(np.hypot(*(side - centre).T), 2.5, atol=1e-12)
        assert side[0].tolist() == pytest.approx(list(LANDMARK), abs=1e-12)
        assert side[-1].tolist() == pytest.approx(list(GOAL), abs=1e-12)
    assert np.all(3.0 * (sides[0][1:-1, 1] + 2.0) - 4.0 * (sides[0][1:-1, 0] - 1.0) < 0.0)
    points = np.array([[2.5, 0.0], [3.0, 0.5], [-1.0, 1.0], [6.0, -3.0]])
    exact = locus_distance(points[:, 0], points[:, 1], Pose2D(*GOAL, 0.3), FOV(math.radians(degrees)),
                           LANDMARK)
    assert exact == pytest.approx(np.abs(np.hypot(*(points - centre).T) - 2.5), abs=1e-12)


@pytest.mark.parametrize("degrees", [30.0, 50.0, 70.0])
def test_the_exact_locus_distance_matches_a_dense_polyline_on_both_sides(degrees):
    phi = math.radians(degrees)
    rng = np.random.default_rng(int(degrees))
    points = rng.uniform([-4.0, -6.0], [8.0, 6.0], size=(200, 2))
    sides = rotation_locus(GOAL, FOV(phi), LANDMARK, spacing=0.002)
    brute = np.minimum(*(distance_to_polyline(points, side) for side in sides))
    exact = locus_distance(points[:, 0], points[:, 1], Pose2D(*GOAL, -1.0), FOV(phi), LANDMARK)
    assert exact == pytest.approx(brute, abs=2e-5)
    # Both sides of the line landmark-goal are represented.
    cross = 3.0 * (points[:, 1] + 2.0) - 4.0 * (points[:, 0] - 1.0)
    assert (cross > 0.5).sum() > 50 and (cross < -0.5).sum() > 50
