"""The plan's turns and the goal pose: turning on the spot, crossing-only feet limit, goal yaw.

Oracles are independent of the generator: bearings, final errors and support polygons are
computed here from the walk's footsteps and trajectories (see ``pg_oracles``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pg_oracles import (
    CROSSING_MAX,
    OPENING_MAX,
    assert_at_rest_in_final_stance,
    assert_cop_in_support,
    assert_feet_yaw_within_limit,
    assert_hip_window_at_contact,
    assert_reachable,
)

from visiwalk.maps.types import FOV, Pose2D
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.reference import speed_factor
from visiwalk.pg.walk import simulate, simulate_constant
from visiwalk.planner.field import HeadingField


@pytest.mark.parametrize("rate", [-1.5, 1.5])
def test_the_trunk_never_turns_faster_than_its_rate_limit_either_way(rate):
    """A reference three times the limit, clockwise and counter-clockwise."""
    limit = WalkingParameters().trunk_yaw_rate_max
    result = simulate_constant((0.0, 0.0, rate), 3.0, start=Pose2D(0.0, 0.0, 0.0))
    yaw = np.unwrap(result.trunk_yaw[:, 1])
    rates = np.diff(yaw) / np.diff(result.trunk_yaw[:, 0])
    # jerk-piecewise yaw between samples may exceed the sampled bound by a hair
    assert np.max(np.abs(rates)) <= 1.02 * limit
    assert np.max(np.abs(rates)) >= 0.95 * limit  # and the limit is what holds it back


def final_errors(result, goal: Pose2D) -> tuple[float, float, float]:
    """Position error (midpoint of the last two feet), yaw error (their mean yaw), feet yaw gap."""
    a, b = result.footsteps[-2:]
    middle = ((a.pose.x + b.pose.x) / 2, (a.pose.y + b.pose.y) / 2)
    mean_yaw = math.atan2(math.sin(a.pose.yaw) + math.sin(b.pose.yaw),
                          math.cos(a.pose.yaw) + math.cos(b.pose.yaw))
    return (math.dist(middle, goal.xy), abs(math.remainder(mean_yaw - goal.yaw, 2 * math.pi)),
            abs(math.remainder(a.pose.yaw - b.pose.yaw, 2 * math.pi)))


@pytest.mark.parametrize("goal_yaw", [0.0, 2.0, -2.8])
def test_the_walk_stops_at_the_goal_position_and_yaw(goal_yaw):
    goal = Pose2D(-3.0, 0.0, goal_yaw)
    field = HeadingField.compute(goal=goal, fov=FOV.symmetric(math.radians(45.0)), landmark=(0.0, 0.0),
                                 extent=(-4.5, 2.0, -2.0, 4.0), resolution=0.04)
    result = simulate([field], Pose2D(0.5, 2.5, -1.7))
    assert result.stats.reached
    position, yaw, gap = final_errors(result, goal)
    assert position <= 0.05 and yaw <= 0.1 and gap <= 1e-9  # feet parallel at the goal yaw
    assert abs(math.remainder(result.trunk_yaw[-1, 1] - goal_yaw, 2 * math.pi)) <= 0.1
    assert_cop_in_support(result)
    assert_reachable(result)
    assert_feet_yaw_within_limit(result)
    assert_hip_window_at_contact(result)
    assert_at_rest_in_final_stance(result)


def test_around_the_landmark_the_plan_keeps_it_in_view():
    """Issue 10's "around.yaml": 65 % in view with the symmetric 5° feet limit; the plan never loses it."""
    from visiwalk.maps.model import Map
    from visiwalk.pipeline import walk

    world = Map.from_dict({
        "schema_version": 1, "bounds": [-5, -4, 5, 4], "robot": {"radius": 0.3},
        "sensor": {"fov_half_angle_deg": 45},
        "landmarks": [{"name": "L", "position": [0, 0], "range_min": 0.5, "range_max": 9}],
        "obstacles": []})
    goal = Pose2D(-0.5, -2.3, 1.4)
    outcome = walk(world, Pose2D(0.2, 2.7, -1.6), goal)
    result = outcome.result
    assert promised_view_fraction(outcome, math.radians(45.0)) >= 0.98
    position, yaw, _ = final_errors(result, goal)
    assert position <= 0.05 and yaw <= 0.1
    assert_cop_in_support(result)


@settings(max_examples=12, deadline=None)
@given(st.floats(-0.8, 0.8), st.floats(-3.1, 3.1))
def test_turning_on_the_spot_keeps_balance_and_the_feet_limits(rate, yaw):
    result = simulate_constant((0.0, 0.0, rate), 4.0, start=Pose2D(0.5, -1.0, yaw))
    assert_cop_in_support(result)
    assert_reachable(result)
    assert_feet_yaw_within_limit(result)
    assert_hip_window_at_contact(result)
    assert_at_rest_in_final_stance(result)


def test_the_feet_limits_are_the_hrp2_numbers_and_bound_each_direction():
    parameters = WalkingParameters()
    assert parameters.feet_crossing_max == CROSSING_MAX
    assert parameters.feet_opening_max == pytest.approx(OPENING_MAX)
    assert parameters.feet_yaw_bounds("left") == pytest.approx((-CROSSING_MAX, OPENING_MAX))
    assert parameters.feet_yaw_bounds("right") == pytest.approx((-OPENING_MAX, CROSSING_MAX))
    # the hip range caps the opening when the hip could turn faster
    fast = WalkingParameters(hip_yaw_rate_max=5.0)
    assert fast.feet_opening_max == pytest.approx(math.radians(30.0))


@given(st.floats(-4.0, 4.0), st.floats(-4.0, 4.0), st.floats(0.0, 1.0), st.floats(0.01, 1.5))
def test_speed_factor_is_one_then_falls_to_zero(first, second, full, width):
    stop = full + width
    a, b = sorted((abs(first), abs(second)))
    assert speed_factor(a, full, stop) >= speed_factor(b, full, stop)  # non-increasing in |error|
    assert speed_factor(min(a, full), full, stop) == 1.0
    assert speed_factor(max(b, stop), full, stop) == 0.0
    assert speed_factor(-first, full, stop) == speed_factor(first, full, stop)


def promised_view_fraction(outcome, half_angle: float) -> float:
    """Share of CoM samples with the active landmark in view, where the plan promises it.

    Left out: the turn from the start pose until the landmark is first seen, the same after
    every change of landmark (the plan's handover), and the final turn to the goal yaw.
    """
    result = outcome.result
    landmarks = np.array([field.landmark for field in outcome.fields])[outcome.active_segment]
    delta = landmarks - result.com[:, 1:]
    alpha = np.arctan2(delta[:, 1], delta[:, 0]) - result.trunk_yaw[:, 1]
    visible = np.abs((alpha + np.pi) % (2 * np.pi) - np.pi) <= half_angle + 1e-9
    promised = np.ones(len(visible), dtype=bool)
    if result.stats.goal_turn_start_s is not None:
        promised[np.searchsorted(result.com[:, 0], result.stats.goal_turn_start_s):] = False
    changes = [0] + [k for k in range(1, len(landmarks)) if np.any(landmarks[k] != landmarks[k - 1])]
    for k in changes:
        while k < len(visible) and not visible[k]:
            promised[k] = False
            k += 1
    return float(visible[promised].mean())


@pytest.mark.parametrize("seed", [12, 19, 29])
def test_random_maps_keep_the_promised_view_and_the_goal_pose(seed):
    from random_maps import random_scene

    from visiwalk.maps.model import Map
    from visiwalk.pipeline import WalkSettings, walk

    scene = random_scene(seed)
    world = Map.from_dict(scene.document)
    goal = Pose2D(*scene.goal)
    outcome = walk(world, Pose2D(*scene.start), goal, WalkSettings(seed=seed))
    assert outcome.result.stats.reached
    assert promised_view_fraction(outcome, world.sensor.fov_half_angle) >= 0.98
    position, yaw, gap = final_errors(outcome.result, goal)
    assert position <= 0.05 and yaw <= 0.1 and gap <= 1e-9
    assert_cop_in_support(outcome.result)
    assert_feet_yaw_within_limit(outcome.result)
