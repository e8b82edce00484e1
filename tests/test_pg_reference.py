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
