"""pg/parameters.WalkingParameters: derived quantities and validation, hand-computed."""

from __future__ import annotations

import math

import pytest

from visiwalk.maps.model import RobotSpec
from visiwalk.pg.parameters import WalkingParameters


def test_sample_counts_of_the_defaults_and_of_inexact_ratios():
    default = WalkingParameters()
    assert (default.step_samples, default.initial_double_support_samples,
            default.final_double_support_samples, default.interpolation_steps) == (8, 8, 16, 20)
    # 0.7 / 0.1 = 6.999999999999999 in floating point: rounded, not truncated
    odd = WalkingParameters(step_period=0.7, horizon=14, initial_double_support=0.3,
                            final_double_support=1.2, control_period=0.01)
    assert (odd.step_samples, odd.initial_double_support_samples, odd.final_double_support_samples,
            odd.interpolation_steps) == (7, 3, 12, 10)


def test_feet_opening_is_the_smallest_of_the_swing_budget_and_both_hip_sides():
    # default: 0.4 rad/s x 0.8 s = 0.32 < 30 deg < 45 deg
    assert WalkingParameters().feet_opening_max == pytest.approx(0.32, abs=1e-15)
    # a fast hip: the narrower side of the asymmetric range (-30 deg) bounds it
    assert WalkingParameters(hip_yaw_rate_max=2.0).feet_opening_max == pytest.approx(math.radians(30.0))
    # the other side narrower (+20 deg)
    narrow = WalkingParameters(hip_yaw_rate_max=2.0, hip_yaw_min=math.radians(-60.0),
                               hip_yaw_max=math.radians(20.0))
    assert narrow.feet_opening_max == pytest.approx(math.radians(20.0))


def test_feet_yaw_limits_per_side_and_their_largest_step():
    parameters = WalkingParameters()
    assert parameters.feet_yaw_bounds("left") == pytest.approx((-0.09, 0.32))
    assert parameters.feet_yaw_bounds("right") == pytest.approx((-0.32, 0.09))
    assert parameters.feet_yaw_step_max == pytest.approx(0.32)
    slow = WalkingParameters(hip_yaw_rate_max=0.05)  # opening 0.04 < crossing 0.09
    assert slow.feet_yaw_bounds("left") == pytest.approx((-0.09, 0.04))
    assert slow.feet_yaw_bounds("right") == pytest.approx((-0.04, 0.09))
    assert slow.feet_yaw_step_max == pytest.approx(0.09)


def test_cop_half_extents_use_each_axis_margin():
    parameters = WalkingParameters(foot_length=0.25, foot_width=0.14, cop_margin_x=0.03, cop_margin_y=0.05)
    assert parameters.cop_half_length == pytest.approx(0.125 - 0.03)
    assert parameters.cop_half_width == pytest.approx(0.07 - 0.05)


@pytest.mark.parametrize(("changes", "valid"), [
    ({"horizon": 16}, True), ({"horizon": 17}, False),  # at most two previewed steps: N <= 2 S
    ({"foot_length": 0.25, "cop_margin_x": 0.124}, True),
    ({"foot_length": 0.25, "cop_margin_x": 0.125}, False),
    ({"foot_width": 0.14, "cop_margin_y": 0.0699}, True), ({"foot_width": 0.14, "cop_margin_y": 0.07}, False),
    ({"freeze_samples": 8}, True), ({"freeze_samples": 9}, False), ({"freeze_samples": 0}, True),
    ({"freeze_samples": -1}, False),
    ({"initial_double_support": 0.1}, True), ({"initial_double_support": 0.0}, False),
    ({"final_double_support": 0.0}, False), ({"step_period": 0.85}, False),
    ({"control_period": 0.03}, False), ({"horizon": 1, "step_period": 0.1}, False),
    ({"reachability_x": (0.0, 0.1, 0.2), "reachability_y": (0.0, -0.1, 0.0)}, True),
    ({"reachability_x": (0.0, 0.1), "reachability_y": (0.0, -0.1)}, False),
    ({"reachability_x": (0.0, 0.1, 0.2), "reachability_y": (0.0, -0.1)}, False),
    ({"hip_yaw_min": 0.0}, False), ({"hip_yaw_max": 0.0}, False), ({"cop_weight": 0.0}, False),
])
def test_validation_accepts_the_limits_and_refuses_past_them(changes, valid):
    if valid:
        WalkingParameters(**changes)
    else:
        with pytest.raises(ValueError):
            WalkingParameters(**changes)


def test_from_robot_takes_the_shared_fields_and_the_overrides_last():
    robot = RobotSpec(foot_length=0.25, foot_separation=0.18, step_period=0.6, com_height=0.9)
    parameters = WalkingParameters.from_robot(robot, horizon=10, foot_separation=0.22)
    assert (parameters.foot_length, parameters.step_period, parameters.com_height) == (0.25, 0.6, 0.9)
    assert parameters.foot_separation == 0.22  # the override wins over the robot
    assert parameters.horizon == 10
    assert parameters.sampling_period == WalkingParameters().sampling_period  # not a robot field
    assert parameters.with_changes(horizon=12).horizon == 12
