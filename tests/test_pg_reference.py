"""Velocity and heading references of the position QP (pg/reference.py), against direct formulas.

The linearised field reference is checked against the exact velocity
``v (cos θ(c), sin θ(c))`` with ``θ(c) = θ0 + ∇θ · (c − c0)``: the affine
reference must agree with it to second order in ``|c − c0|``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from visiwalk.pg.reference import (
    constant_velocity_reference,
    linearized_heading,
    linearized_velocity_reference,
)


@given(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.lists(st.floats(-7.0, 7.0), min_size=1, max_size=6))
def test_constant_reference_is_the_robot_frame_velocity_rotated_by_the_trunk_yaw(vx, vy, yaws):
    yaws = np.array(yaws)
    reference = constant_velocity_reference(vx, vy, yaws)
    for yaw, x, y in zip(yaws, reference.reference_x, reference.reference_y, strict=True):
        rotation = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
        assert np.allclose([x, y], rotation @ [vx, vy], atol=1e-12)
    assert not reference.linearization.any()


@pytest.mark.parametrize("speed", [0.2, -0.2])
@given(direction=st.floats(-math.pi, math.pi), gx=st.floats(-2.0, 2.0), gy=st.floats(-2.0, 2.0),
       x0=st.floats(-5.0, 5.0), y0=st.floats(-5.0, 5.0))
def test_field_reference_is_the_first_order_expansion_of_the_field_velocity(speed, direction, gx, gy, x0, y0):
    reference = linearized_velocity_reference(direction, (gx, gy), speed, (x0, y0), horizon=4)
    a_x, b_x, a_y, b_y = reference.linearization
    for dx, dy in ((1e-3, 0.0), (0.0, 1e-3), (-7e-4, 5e-4)):
        x, y = x0 + dx, y0 + dy
        target = np.array([reference.reference_x[0] - a_x * x - b_x * y,
                           reference.reference_y[0] - a_y * x - b_y * y])
        theta = direction + gx * dx + gy * dy
        exact = speed * np.array([math.cos(theta), math.sin(theta)])
        assert np.linalg.norm(target - exact) <= abs(speed) * (gx * gx + gy * gy) * 1e-6 + 1e-12
    assert np.all(reference.reference_x == reference.reference_x[0]) and len(reference.reference_y) == 4


def test_linearised_heading_follows_the_gradient_and_clips_the_correction():
    positions = np.array([[1.1, 2.0], [1.0, 2.2], [3.0, 2.0]])
    heading = linearized_heading(0.5, (0.4, -0.5), (1.0, 2.0), positions, reference_yaw=0.5 + 4 * math.pi)
    base = 0.5 + 4 * math.pi
    assert heading[0] == pytest.approx(base + 0.04) and heading[1] == pytest.approx(base - 0.1)
    assert heading[2] == pytest.approx(base + math.pi / 4)  # 0.8 rad clipped to pi/4


@pytest.mark.parametrize("compiled", [True, False])
def test_compiled_heading_and_fov_functions_give_the_numpy_formulas_bits(compiled):
    """pg/packing.angle_functions against linearized_heading and orientation.fov_bounds, bit for bit.

    Random predicted positions, nodes, gradients (corrections beyond the ±π/4
    clip included), yaws many turns away, estimate offsets, and landmark
    directions exactly at ±π from the reference (the wrap edges).
    """
    from visiwalk.maps.types import wrap_angle
    from visiwalk.pg.orientation import fov_bounds
    from visiwalk.pg.packing import angle_functions

    horizon = 16
    heading, window = angle_functions(horizon, compiled, wait=True)
    rng = np.random.default_rng(7)
    for trial in range(300):
        positions = rng.uniform(-5.0, 5.0, (horizon, 2))
        node = rng.uniform(-5.0, 5.0, 2)
        gradient = rng.normal(0.0, 2.0, 2)
        node_heading, trunk_yaw = rng.uniform(-20.0, 20.0, 2)
        offset = rng.normal(0.0, 0.2, 3) if trial % 3 else np.zeros(3)
        reference_yaw = trunk_yaw + offset[2]
        expected = linearized_heading(node_heading, gradient, node, positions, reference_yaw) - offset[2]
        base = reference_yaw + wrap_angle(node_heading - reference_yaw)
        actual = np.array(heading(positions.ravel(), [*node, *gradient, base, offset[2]])).ravel()
        assert np.array_equal(actual, expected), trial
        landmark = rng.uniform(-5.0, 5.0, 2)
        if trial % 10 == 0:  # a landmark straight behind the estimated trunk: the ±π edge
            direction = reference_yaw + math.pi
            landmark = positions[0] + offset[:2] + 2.0 * np.array([math.cos(direction), math.sin(direction)])
        half_angle, margin = rng.uniform(0.1, 1.5), math.radians(3.0)
        low, high = fov_bounds(positions + offset[:2], landmark, half_angle, margin, reference_yaw)
        points = landmark - (positions + offset[:2])
        directions = np.arctan2(points[:, 1], points[:, 0])
        terms = [reference_yaw, max(half_angle - margin, 0.0), offset[2]]
        bounds = np.array(window(directions, terms)).ravel()
        assert np.array_equal(bounds, np.concatenate([low - offset[2], high - offset[2]])), trial


@pytest.mark.parametrize("compiled", [True, False])
def test_compiled_fov_window_wraps_like_wrap_angles_at_the_edges(compiled):
    """Directions just below −π from the reference round to +π in the remainder: mapped to −π."""
    from visiwalk.maps.types import wrap_angles
    from visiwalk.pg.packing import angle_functions

    _, window = angle_functions(16, compiled, wait=True)
    rng = np.random.default_rng(3)
    wrapped_up = 0
    for _ in range(200):
        reference_yaw = rng.uniform(-30.0, 30.0)
        edge = reference_yaw - math.pi
        directions = np.array([np.nextafter(edge, -np.inf), edge, np.nextafter(edge, np.inf),
                               reference_yaw + math.pi, reference_yaw, *rng.uniform(-40.0, 40.0, 11)])
        directions[5] = reference_yaw - math.pi - 1e-16
        width, offset_yaw = rng.uniform(0.0, 1.0), rng.normal(0.0, 0.1)
        raw = (directions - reference_yaw + np.pi) % (2.0 * np.pi) - np.pi
        wrapped_up += int(np.count_nonzero(raw >= np.pi))
        angle = reference_yaw + wrap_angles(directions - reference_yaw)
        expected = np.concatenate([(angle - width) - offset_yaw, (angle + width) - offset_yaw])
        actual = np.array(window(directions, [reference_yaw, width, offset_yaw])).ravel()
        assert np.array_equal(actual, expected)
    assert wrapped_up > 0  # the rounding edge was exercised


@pytest.mark.parametrize("compiled", [True, False])
def test_compiled_support_function_gives_the_numpy_formulas_bits(compiled):
    """pg/packing.support_function against numpy: known centres masked, cos and sin of the support yaw."""
    from visiwalk.pg.packing import support_function

    horizon = 16
    function = support_function(horizon, compiled, wait=True)
    rng = np.random.default_rng(11)
    for trial in range(300):
        mask = (rng.random(horizon) < 0.5).astype(float)
        select = np.zeros((horizon, 2))
        free = np.flatnonzero(mask == 0.0)
        select[free, rng.integers(0, 2, free.size)] = 1.0
        slot_yaw = rng.uniform(-20.0, 20.0, 2)
        fixed_yaw = rng.uniform(-20.0, 20.0, horizon) * mask
        center = rng.uniform(-10.0, 10.0, (horizon, 2))
        support_yaw = fixed_yaw + select @ slot_yaw
        expected = np.concatenate([center[:, 0] * mask, center[:, 1] * mask, np.cos(support_yaw),
                                   np.sin(support_yaw)])
        structure = np.concatenate([select.T.ravel(), mask])
        actual = np.array(function(fixed_yaw, structure, slot_yaw, center.ravel())).ravel()
        assert np.array_equal(actual, expected), trial


@pytest.mark.parametrize("compiled", [True, False])
def test_compiled_direction_function_gives_the_numpy_formula_bits(compiled):
    """pg/packing.direction_function against numpy's ``landmark - (positions + offset)``, bit for bit.

    Random positions and landmarks, offsets zero or not, and signed zeros (-0.0
    landmark coordinates and positions: ``-0 - (-0 + 0)`` is -0, ``-0 - -0`` is +0).
    """
    from visiwalk.pg.packing import direction_function

    horizon = 16
    function = direction_function(horizon, compiled, wait=True)
    rng = np.random.default_rng(13)
    for trial in range(300):
        positions = rng.uniform(-5.0, 5.0, (horizon, 2))
        landmark = rng.uniform(-5.0, 5.0, 2)
        offset = rng.normal(0.0, 0.2, 2) if trial % 3 else np.zeros(2)
        if trial % 5 == 0:
            landmark[trial % 2] = -0.0
            positions[: horizon // 2, trial % 2] = -0.0
        points = landmark - (positions + offset)
        actual = np.array(function(positions.ravel(), [*landmark, *offset])).ravel()
        expected = np.concatenate([points[:, 0], points[:, 1]])
        assert np.array_equal(actual.view(np.uint64), expected.view(np.uint64)), trial


@given(st.floats(-4.0, 4.0), st.floats(-4.0, 4.0), st.sampled_from([1.0, -1.0]))
def test_lateral_guidance_moves_along_the_circle_about_the_landmark_and_faces_it(x0, y0, sign):
    """Oracle (field docs): velocity direction eps (-sin psi, cos psi), heading psi + pi (facing)."""
    from visiwalk.pg.reference import guidance_at_node

    landmark = (0.3, -0.2)
    if math.hypot(x0 - landmark[0], y0 - landmark[1]) < 0.05:
        return
    guidance = guidance_at_node(x0, y0, 0.0, 0.0, 0.0, 0.0, True, sign, landmark, 0.25)
    psi = math.atan2(y0 - landmark[1], x0 - landmark[0])
    assert guidance.mode == "lateral" and guidance.speed == 0.25
    assert (math.cos(guidance.direction), math.sin(guidance.direction)) == pytest.approx(
        (-sign * math.sin(psi), sign * math.cos(psi)), abs=1e-12)
    facing = math.atan2(landmark[1] - y0, landmark[0] - x0)
    assert math.remainder(guidance.heading - facing, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)


def test_nonholonomic_guidance_carries_the_sign_of_v_in_its_speed():
    from visiwalk.pg.reference import guidance_at_node

    cases = ((1.0, "nonholonomic", 0.2), (-1.0, "nonholonomic", -0.2), (0.0, "rotation", 0.0))
    for v, mode, speed in cases:
        guidance = guidance_at_node(1.0, 2.0, 0.7, 0.1, -0.3, v, False, 0.0, (0.0, 0.0), 0.2)
        assert (guidance.mode, guidance.speed) == (mode, speed)
        assert guidance.direction == guidance.heading == 0.7
        assert guidance.direction_gradient == guidance.heading_gradient == (0.1, -0.3)


@pytest.mark.parametrize(("error", "factor"), [(0.0, 1.0), (0.2, 1.0), (-0.2, 1.0), (0.3, 0.75), (-0.3, 0.75),
                                               (0.5, 0.25), (0.6, 0.0), (2.0, 0.0)])
def test_speed_factor_falls_linearly_from_full_to_turning_in_place(error, factor):
    from visiwalk.pg.reference import speed_factor

    assert speed_factor(error, 0.2, 0.6) == pytest.approx(factor)


@pytest.mark.parametrize(("landmark", "heading"), [((3.0, 0.5), 0.0), ((-2.0, 0.3), math.pi),
                                                   ((0.5, 3.0), 0.0), (None, 0.0)])
def test_the_approach_walks_backward_only_when_the_landmark_is_behind(landmark, heading):
    """Goal straight ahead along +x: forward if the landmark is within 90 degrees of +x, else backward."""
    from visiwalk.pg.reference import ApproachReference

    approach = ApproachReference((1.0, 0.0), (0.0, 0.0), 1.0, landmark, (0.0, 0.0, 0.0), 4)
    assert math.remainder(approach.heading - heading, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    assert approach.orientation(np.zeros((4, 2)), 0.1) == pytest.approx(
        np.full(4, heading if heading < 3 else math.pi))


def test_field_lookup_reads_the_same_node_as_the_field_linearization():
    """Oracle: HeadingField.linearization (nearest node, clipped) turned into guidance; the grid is
    taller than wide and the points reach outside it on every side."""
    from visiwalk.maps.types import FOV
    from visiwalk.pg.reference import FieldLookup, field_guidance
    from visiwalk.planner.field import HeadingField

    field = HeadingField.compute(goal=(-1.0, -2.0, 0.0), fov=FOV(math.radians(40.0)), landmark=(0.5, 1.0),
                                 extent=(-2.0, 1.5, -4.0, 4.0), resolution=0.1, lateral_width=0.4)
    assert field.y.size > 2 * field.x.size and field.lateral.any()
    lookup = FieldLookup(field)
    rng = np.random.default_rng(8)
    modes = set()
    for x, y in zip(rng.uniform(-3.0, 2.5, 400), rng.uniform(-5.0, 5.0, 400), strict=True):
        expected = field_guidance(field.linearization(x, y), field.landmark, 0.2)
        assert lookup.guidance(x, y, 0.2) == expected, (x, y)
        modes.add(expected.mode)
    assert {"lateral", "nonholonomic"} <= modes
