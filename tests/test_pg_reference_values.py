"""pg/reference.py value by value on small asymmetric examples (x != y, negative angles and speeds,
both sides of each threshold), against the formulas of the module docstring worked by hand."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from visiwalk.pg.feet import SupportRegion
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.reference import (
    MAX_LINEAR_CORRECTION,
    ApproachReference,
    ConstantReference,
    FieldGuidance,
    FieldLookup,
    FieldReference,
    StopReference,
    constant_velocity_reference,
    guidance_at_node,
    linearized_heading,
    linearized_velocity,
    speed_factor,
    turning_guidance,
    write_velocity,
)

PARAMETERS = WalkingParameters()
N = PARAMETERS.horizon


def test_constant_reference_rotates_the_robot_frame_velocity():
    reference = constant_velocity_reference(0.1, 0.2, np.array([0.5, -2.0]))
    np.testing.assert_allclose(reference.reference_x, [0.1 * math.cos(0.5) - 0.2 * math.sin(0.5),
                                                       0.1 * math.cos(-2.0) - 0.2 * math.sin(-2.0)])
    np.testing.assert_allclose(reference.reference_y, [0.1 * math.sin(0.5) + 0.2 * math.cos(0.5),
                                                       0.1 * math.sin(-2.0) + 0.2 * math.cos(-2.0)])


def test_constant_reference_ramps_the_yaw_from_the_first_predicted_sample():
    reference = ConstantReference(0.1, 0.0, -0.5, PARAMETERS)
    expected = 1.0 - 0.5 * PARAMETERS.sampling_period * np.arange(1, N + 1)
    np.testing.assert_allclose(reference.orientation(np.zeros((N, 2)), 1.0), expected)


def test_linearized_velocity_and_its_write_into_the_qp_blocks():
    direction, gradient, speed, node = 0.3, (0.7, -1.1), -0.2, (0.5, -0.4)
    c, s = math.cos(direction), math.sin(direction)
    a_x, b_x, a_y, b_y = speed * s * 0.7, speed * s * -1.1, -speed * c * 0.7, -speed * c * -1.1
    expected = (a_x, b_x, a_y, b_y, speed * c + a_x * 0.5 + b_x * -0.4, speed * s + a_y * 0.5 + b_y * -0.4)
    values = linearized_velocity(direction, gradient, speed, node)
    assert values == pytest.approx(expected, abs=1e-15)
    linearization, reference_x, reference_y = np.zeros(4), np.zeros(3), np.zeros(3)
    write_velocity((1.0, 2.0, 3.0, 4.0, 5.0, 6.0), linearization, reference_x, reference_y)
    assert linearization.tolist() == [1.0, 2.0, 3.0, 4.0]
    assert reference_x.tolist() == [5.0] * 3 and reference_y.tolist() == [6.0] * 3


def test_linearized_heading_uses_each_axis_clips_both_ways_and_unwraps_near_the_trunk():
    positions = np.array([[0.4, 0.9], [10.0, 0.7], [-10.0, 0.7]])
    heading = linearized_heading(1.0, (0.5, -0.3), (0.2, 0.7), positions, 1.0)
    np.testing.assert_allclose(heading, [1.0 + 0.5 * 0.2 - 0.3 * 0.2, 1.0 + MAX_LINEAR_CORRECTION,
                                         1.0 - MAX_LINEAR_CORRECTION])
    # heading 3.0 near a trunk at -3.0: the same direction 6 - 2 pi away
    unwrapped = linearized_heading(3.0, (0.0, 0.0), (0.0, 0.0), positions[:1], -3.0)
    np.testing.assert_allclose(unwrapped, [3.0 - 2 * math.pi])


def test_guidance_at_a_lateral_node_with_a_zero_sign_turns_counter_clockwise_and_faces_the_landmark():
    guidance = guidance_at_node(1.0, 2.0, 0.0, 0.0, 0.0, 1.0, True, 0.0, (0.5, 1.0), 0.25)
    polar = math.atan2(1.0, 0.5)
    assert guidance.direction == pytest.approx(polar + math.pi / 2)
    assert guidance.heading == pytest.approx(polar + math.pi)
    negative = guidance_at_node(1.0, 2.0, 0.0, 0.0, 0.0, 1.0, True, -1.0, (0.5, 1.0), 0.25)
    assert negative.direction == pytest.approx(polar - math.pi / 2)


def test_guidance_of_non_finite_field_values_is_zero():
    guidance = guidance_at_node(1.0, 2.0, math.nan, math.inf, -math.inf, math.nan, False, 0.0, (0, 0), 0.2)
    assert (guidance.direction, guidance.direction_gradient, guidance.speed, guidance.mode) == (
        0.0, (0.0, 0.0), 0.0, "rotation")


def _grid_field():
    x = np.array([0.0, 0.5, 1.0])
    y = np.array([-1.0, -0.5, 0.0, 0.5])
    shape = (4, 3)
    theta = np.arange(12.0).reshape(shape) / 10
    return SimpleNamespace(x=x, y=y, resolution=0.5, theta=theta, dtheta_dx=theta + 1.0, dtheta_dy=-theta,
                           v=np.ones(shape), lateral=np.zeros(shape, dtype=bool),
                           lateral_sign=np.zeros(shape),
                           landmark=(3.0, 3.0))


@pytest.mark.parametrize(("x", "y", "ix", "iy"), [(0.6, -0.4, 1, 1), (9.0, -9.0, 2, 0), (-9.0, 9.0, 0, 3),
                                                  (0.9, 0.4, 2, 3)])
def test_field_lookup_reads_the_nearest_node_clipped_to_a_non_square_grid(x, y, ix, iy):
    guidance = FieldLookup(_grid_field()).guidance(x, y, 0.2)
    theta = (3 * iy + ix) / 10
    assert guidance.node == (0.5 * ix, -1.0 + 0.5 * iy)
    assert guidance.direction == pytest.approx(theta)
    assert guidance.direction_gradient == pytest.approx((theta + 1.0, -theta))


def _guidance(node=(1.0, -2.0), heading=0.4, gradient=(0.0, 0.0)):
    return FieldGuidance("nonholonomic", node, heading, gradient, 0.2, heading, gradient)


def test_field_reference_moves_the_node_and_the_heading_into_the_true_frame():
    reference = FieldReference(_guidance(), np.array([0.1, -0.2, 0.15]), N)
    assert reference.node_true == pytest.approx((0.9, -1.8))
    # the estimated trunk yaw is trunk + 0.15; the target, in the true frame, is 0.4 − 0.15
    np.testing.assert_allclose(reference.orientation(np.zeros((N, 2)), 0.3), np.full(N, 0.25))
    velocity = reference.velocity()
    assert velocity.reference_x[0] == pytest.approx(0.2 * math.cos(0.4))


def test_the_approach_moves_the_goal_into_the_true_frame_and_heads_to_it_returned_and_written():
    """What orientation / velocity return and what write_orientation / write_velocity write."""
    offset = (0.1, -0.2, 0.05)
    approach = ApproachReference((1.0, 2.0), (0.0, 0.0), 0.4, None, offset, N)
    np.testing.assert_allclose(approach.goal_true, [0.9, 2.2])
    assert approach.heading == pytest.approx(math.atan2(2.0, 1.0))
    returned = approach.orientation(np.zeros((N, 2)), 1.0)
    written = np.zeros(N)
    approach.write_orientation(written, np.zeros((N, 2)), 1.0, np.zeros(N))
    for orientation in (returned, written):
        np.testing.assert_allclose(orientation, np.full(N, math.atan2(2.0, 1.0) - 0.05))
    velocity = approach.velocity()
    blocks = np.zeros(4), np.zeros(N), np.zeros(N)
    approach.write_velocity(*blocks)
    for linearization, reference_x, reference_y in (
            (velocity.linearization, velocity.reference_x, velocity.reference_y), blocks):
        assert linearization.tolist() == [0.4, 0.0, 0.0, 0.4]
        np.testing.assert_allclose(reference_x, np.full(N, 0.4 * 0.9))
        np.testing.assert_allclose(reference_y, np.full(N, 0.4 * 2.2))


def test_the_stop_settles_on_the_target_clipped_to_the_stance_core_in_its_own_frame():
    yaw, center = 0.5, np.array([1.0, 2.0])
    rotate = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    wanted = center + rotate @ np.array([1.0, -1.0])  # far ahead and to the right of the stance
    hold = StopReference(0.2, PARAMETERS, wanted, gain=2.0)
    zero = hold.velocity(np.zeros(N))
    assert not zero.reference_x.any() and not zero.linearization.any()
    hold.settle_inside(SupportRegion(tuple(center), yaw, 0.1, 0.2))  # core: 0.05 along, 0.1 across
    target = center + rotate @ np.array([0.05, -0.1])
    velocity = hold.velocity(np.zeros(N))
    assert velocity.linearization.tolist() == [2.0, 0.0, 0.0, 2.0]
    np.testing.assert_allclose(velocity.reference_x, np.full(N, 2.0 * target[0]))
    np.testing.assert_allclose(velocity.reference_y, np.full(N, 2.0 * target[1]))
    hold.settle_inside(SupportRegion((5.0, 5.0), 0.0, 1.0, 1.0))  # settled once: kept
    np.testing.assert_allclose(hold.velocity(np.zeros(N)).reference_x, np.full(N, 2.0 * target[0]))
    assert hold.orientation(np.zeros((N, 2)), 1.0).tolist() == [0.2] * N


@pytest.mark.parametrize("yaw", [0.2, -0.0, -3.1])
def test_the_stop_writes_what_its_orientation_and_velocity_give_bit_for_bit(yaw):
    """write_orientation / write_velocity (the generator's path) against orientation / velocity, before
    and after settling; a -0.0 yaw is written as the sum with zeros gives it (+0.0)."""
    hold = StopReference(yaw, PARAMETERS, (0.3, -0.2), gain=1.5)
    blocks = [np.full(4, np.nan), np.full(N, np.nan), np.full(N, np.nan)]
    for settle in (False, True):
        if settle:
            hold.settle_inside(SupportRegion((0.25, -0.1), 0.4, 0.1, 0.2))
        assert hold.settled == settle
        hold.write_velocity(*blocks)
        velocity = hold.velocity(np.zeros(N))
        for written, expected in zip(blocks, (velocity.linearization, velocity.reference_x,
                                              velocity.reference_y), strict=True):
            assert written.tobytes() == np.asarray(expected, dtype=float).tobytes()
        out = np.full(N, np.nan)
        hold.write_orientation(out, np.zeros((N, 2)), 1.0, np.empty(N))
        assert out.tobytes() == hold.orientation(np.zeros((N, 2)), 1.0).tobytes()


@pytest.mark.parametrize(("error", "factor"), [(-0.4, (0.6 - 0.4) / 0.35), (-0.2, 1.0), (-0.7, 0.0)])
def test_negative_heading_errors_slow_down_like_positive_ones(error, factor):
    assert speed_factor(error, 0.25, 0.6) == pytest.approx(factor)


def test_turning_guidance_keeps_the_mode_while_slowed_and_rotates_when_stopped():
    guidance = _guidance()
    assert turning_guidance(guidance, 0.1, 0.25, 0.6) is guidance
    slowed = turning_guidance(guidance, -0.4, 0.25, 0.6)
    assert slowed.mode == "nonholonomic" and slowed.speed == pytest.approx(0.2 * 0.2 / 0.35)
    stopped = turning_guidance(guidance, 0.6, 0.25, 0.6)
    assert stopped.mode == "rotation" and stopped.speed == 0.0


def test_the_packed_heading_terms_and_velocity_writes_of_a_field_reference():
    reference = FieldReference(_guidance(heading=3.0, gradient=(0.7, -0.2)), np.array([0.1, -0.2, 0.15]), N)
    # node in the true frame, gradient, node heading unwrapped near the estimated trunk yaw, yaw error
    terms = reference.heading_terms(-3.0)
    assert terms == pytest.approx((0.9, -1.8, 0.7, -0.2, 3.0 - 2 * math.pi, 0.15))
    # a heading 0.05 rad short of pi from a true trunk at 0: the estimated trunk at +0.1 reaches it
    # turning left (3.09 rad), where the mirrored estimate (-0.1) would turn right (3.19 > pi)
    near_pi = FieldReference(_guidance(heading=math.pi - 0.05), np.array([0.0, 0.0, 0.1]), N)
    assert near_pi.heading_terms(0.0)[4] == pytest.approx(math.pi - 0.05)
    linearization, reference_x, reference_y = np.zeros(4), np.zeros(N), np.zeros(N)
    reference.write_velocity(linearization, reference_x, reference_y)
    velocity = reference.velocity()
    np.testing.assert_array_equal(linearization, velocity.linearization)
    np.testing.assert_array_equal(reference_x, velocity.reference_x)
    np.testing.assert_array_equal(reference_y, velocity.reference_y)
    expected = linearized_velocity(3.0, (0.7, -0.2), 0.2, (0.9, -1.8))
    assert reference_y[0] == pytest.approx(expected[5]) and linearization[0] == pytest.approx(expected[0])


def test_the_goal_turn_holds_the_goal_position_and_heads_to_the_goal_yaw():
    from visiwalk.maps.types import Pose2D
    from visiwalk.pg.reference import GoalTurnReference

    turn = GoalTurnReference(Pose2D(1.0, -2.0, -2.5), 0.4, (0.1, 0.2, 0.05), N)
    assert turn.mode == "turn" and turn.heading == -2.5
    np.testing.assert_allclose(turn.goal_true, [0.9, -2.2])
    np.testing.assert_allclose(turn.orientation(np.zeros((N, 2)), -2.0), np.full(N, -2.5 - 0.05))


def test_the_stop_defaults_settle_with_gain_one_on_half_the_stance():
    hold = StopReference(0.0, PARAMETERS, (5.0, -7.0))
    hold.settle_inside(SupportRegion((1.0, 2.0), 0.0, 0.2, 0.4))  # core: 0.1 along, 0.2 across
    velocity = hold.velocity(np.zeros(N))
    assert velocity.linearization.tolist() == [1.0, 0.0, 0.0, 1.0]
    np.testing.assert_allclose([velocity.reference_x[0], velocity.reference_y[0]], [1.1, 1.8])


def test_a_field_lookup_may_turn_around_another_landmark():
    assert FieldLookup(_grid_field()).landmark == (3.0, 3.0)
    assert FieldLookup(_grid_field(), landmark_xy=(1.0, -2.0)).landmark == (1.0, -2.0)
