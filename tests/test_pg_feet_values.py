"""pg/feet.py value by value: sides, rotations, half-planes and support rectangles by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from visiwalk.pg.feet import (
    SupportRegion,
    double_support_region,
    halfplanes,
    other_side,
    rotation,
    single_support_region,
)
from visiwalk.pg.parameters import WalkingParameters

PARAMETERS = WalkingParameters()


def test_other_side_and_misspelt_sides():
    assert other_side("left") == "right" and other_side("right") == "left"
    with pytest.raises(ValueError, match="side"):
        other_side("Left")


def test_rotation_turns_counter_clockwise():
    np.testing.assert_allclose(rotation(0.5) @ [1.0, 0.0], [math.cos(0.5), math.sin(0.5)])
    np.testing.assert_allclose(rotation(-1.0) @ [0.0, 2.0], [2 * math.sin(1.0), 2 * math.cos(1.0)])


def test_halfplanes_of_a_triangle_have_unit_outward_normals():
    normals, offsets = halfplanes(np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 1.0]]))
    root5 = math.sqrt(5.0)
    np.testing.assert_allclose(normals, [[0.0, -1.0], [1 / root5, 2 / root5], [-1.0, 0.0]], atol=1e-15)
    np.testing.assert_allclose(offsets, [0.0, 2 / root5, 0.0], atol=1e-15)


def test_halfplanes_reject_a_reflex_vertex():
    with pytest.raises(ValueError, match="convex"):
        halfplanes(np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [2.0, 1.0], [0.0, 1.0]]))


def test_support_region_extents_along_and_across_and_the_tolerance():
    region = SupportRegion((1.0, 2.0), 0.3, 0.1, 0.05)
    along, across = np.array([math.cos(0.3), math.sin(0.3)]), np.array([-math.sin(0.3), math.cos(0.3)])
    center = np.array([1.0, 2.0])
    assert region.contains(center + 0.09 * along) and not region.contains(center + 0.11 * along)
    assert region.contains(center - 0.04 * across) and not region.contains(center - 0.08 * across)
    assert region.contains(center + 0.12 * along, tolerance=0.03)
    assert region.contains(center + 0.07 * across, tolerance=0.03)
    assert not region.contains(center + 0.12 * along, tolerance=0.01)


def test_support_region_corners_are_the_full_rectangle():
    corners = SupportRegion((1.0, -2.0), 0.0, 0.1, 0.05).corners()
    assert sorted(map(tuple, np.round(corners, 12))) == [(0.9, -2.05), (0.9, -1.95), (1.1, -2.05),
                                                         (1.1, -1.95)]


def test_single_support_is_the_shrunk_sole_along_the_foot():
    assert PARAMETERS.cop_half_length != PARAMETERS.cop_half_width
    region = single_support_region(PARAMETERS, (1.0, 2.0), -0.4)
    assert (region.center, region.yaw) == ((1.0, 2.0), -0.4)
    assert (region.half_length, region.half_width) == (PARAMETERS.cop_half_length, PARAMETERS.cop_half_width)


def test_double_support_needs_the_feet_side_by_side():
    region = double_support_region(PARAMETERS, (0.0, 0.1), (0.0, -0.1), 0.0)
    assert region.center == (0.0, 0.0)
    assert region.half_width == pytest.approx(PARAMETERS.cop_half_width + 0.1)
    with pytest.raises(ValueError, match="side by side"):
        double_support_region(PARAMETERS, (0.1, 0.0), (-0.1, 0.0), 0.0)


def test_double_support_of_turned_feet_measures_their_offset_in_the_feet_frame():
    yaw = 0.7
    lateral = rotation(yaw) @ np.array([0.0, 0.1])
    region = double_support_region(PARAMETERS, lateral, -lateral, yaw)
    assert region.center == pytest.approx((0.0, 0.0)) and region.yaw == yaw
    assert region.half_width == pytest.approx(PARAMETERS.cop_half_width + 0.1)
