"""planner.endpoints: the landmarks a plan may use at its start and goal, or why it cannot start.

One map, landmarks A (-3, 3) and B (3, 3) (range 5 m; A's range_min 0.1 m
is below the robot radius 0.3 m, so its keep-out disk is the robot's), a disk
obstacle at (2, 6.5); every expected message number is computed here by hand.
"""

from __future__ import annotations

import math

import pytest

from visiwalk.errors import InputError, NoPathError, PlanningError
from visiwalk.maps import Map
from visiwalk.maps.types import Pose2D
from visiwalk.planner.coviewability import LandmarkViews
from visiwalk.planner.endpoints import allowed_at_endpoint


@pytest.fixture(scope="module")
def scene():
    world = Map.from_dict({
        "schema_version": 1, "bounds": [-6.0, -2.0, 6.0, 8.0], "robot": {"radius": 0.3},
        "sensor": {"fov_half_angle_deg": 45},
        "landmarks": [{"name": "A", "position": [-3.0, 3.0], "range_min": 0.1, "range_max": 5.0},
                      {"name": "B", "position": [3.0, 3.0], "range_min": 0.5, "range_max": 5.0}],
        "obstacles": [{"type": "circle", "center": [2.0, 6.5], "radius": 0.5}],
    }).build_geometry()
    views = LandmarkViews(world, [world.free_space(index) for index in range(2)], "rotate")
    return world, views


@pytest.mark.parametrize(("yaw_deg", "strict", "allowed"), [
    (150.0, False, [0, 1]), (-90.0, False, [0, 1]),
    (150.0, True, [0]),     # A at 147.5 deg: bearing -2.5; B at 37.9: bearing -112
    (40.0, True, [1]),      # B: bearing -2.1; A: 107.5
])
def test_strict_keeps_the_landmarks_the_yaw_sees(scene, yaw_deg, strict, allowed):
    world, views = scene
    pose = Pose2D(0.3, 0.9, math.radians(yaw_deg))
    expected = [index for index, xy in enumerate([(-3.0, 3.0), (3.0, 3.0)])
                if not strict or abs(math.remainder(math.atan2(xy[1] - 0.9, xy[0] - 0.3) - pose.yaw,
                                                    2 * math.pi)) <= math.radians(45.0)]
    assert expected == allowed
    assert allowed_at_endpoint(world, views, pose, "start", strict) == allowed


def test_strict_with_no_landmark_in_view_is_an_invalid_endpoint(scene):
    world, views = scene
    with pytest.raises(NoPathError) as raised:
        allowed_at_endpoint(world, views, Pose2D(0.3, 0.9, -math.pi / 2), "goal", True)
    assert raised.value.reason == "goal invalid"
    bearing_a = math.remainder(math.atan2(2.1, -3.3) + math.pi / 2, 2 * math.pi)
    bearing_b = math.remainder(math.atan2(2.1, 2.7) + math.pi / 2, 2 * math.pi)
    assert raised.value.detail == (
        f"goal yaw {-math.pi / 2:.3f} rad keeps no landmark within the FOV ±{math.pi / 4:.3f} rad"
        f" (A at bearing {bearing_a:+.3f} rad, B at bearing {bearing_b:+.3f} rad)")


@pytest.mark.parametrize(("xy", "message"), [
    ((0.0, 9.0), r"bad start pose: start \(0, 9\) is outside the map bounds"),     # y only
    ((-7.0, 3.0), r"bad start pose: start \(-7, 3\) is outside the map bounds"),   # x only
    ((2.0, 5.8), r"bad start pose: start \(2.000, 5.800\) is 0.(19|20)\d m from an obstacle"),
    ((1.0, 7.85), r"bad start pose: start \(1.000, 7.850\) is 0.150 m from the map border"),  # top
    ((5.9, 3.0), r"bad start pose: start \(5.900, 3.000\) is 0.100 m from the map border"),   # right
    ((-1.0, -1.8), r"bad start pose: start \(-1.000, -1.800\) is 0.200 m from the map border"),
])
def test_a_pose_where_the_robot_does_not_fit_is_bad_input(scene, xy, message):
    world, views = scene
    with pytest.raises(InputError, match=message) as raised:
        allowed_at_endpoint(world, views, Pose2D(*xy, 0.0), "start", False)
    assert not isinstance(raised.value, PlanningError)


def test_a_pose_in_no_free_space_says_why_for_every_landmark(scene):
    """(-3, 3.2): 0.2 m from A, in its range (>= 0.1 m) but inside its keep-out disk (the robot
    radius 0.3 m); 6.003 m from B, out of its range."""
    world, views = scene
    with pytest.raises(NoPathError) as raised:
        allowed_at_endpoint(world, views, Pose2D(-3.0, 3.2, 0.0), "start", False)
    assert raised.value.reason == "start invalid"
    assert raised.value.detail == (
        "(-3.000, 3.200) is in no landmark's free space: A closer than its keep-out radius 0.30 m"
        " (0.20 m); B hidden or out of range (6.00 m)")
    with pytest.raises(NoPathError) as raised:
        allowed_at_endpoint(world, views, Pose2D(-5.5, 7.5, 0.0), "goal", True)
    assert raised.value.reason == "goal invalid"
    assert raised.value.detail == (
        f"(-5.500, 7.500) is in no landmark's free space: A hidden or out of range"
        f" ({math.hypot(2.5, 4.5):.2f} m); B hidden or out of range ({math.hypot(8.5, 4.5):.2f} m)")
