"""Walk metrics on synthetic trajectories whose answers are known by construction."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest

from visiwalk import metrics as metrics_module
from visiwalk.maps.types import Pose2D
from visiwalk.metrics import in_place_rotation_episodes, peak_foot_yaw_rate, walk_metrics
from visiwalk.pg.result import WalkStats

T = 0.1


@dataclass(frozen=True)
class Step:
    side: str
    pose: Pose2D
    t_start: float
    t_end: float


def stats(**changes) -> WalkStats:
    values = {"reached": None, "subsegments_completed": 0, "samples_outside_field": 0, "softened_solves": 0,
              "iteration_median_s": 0.0, "iteration_p90_s": 0.0}
    return WalkStats(**(values | changes))


@dataclass(frozen=True)
class Walked:
    """The parts of a ``WalkResult`` the metrics read."""

    footsteps: list
    com: np.ndarray
    trunk_yaw: np.ndarray
    stats: WalkStats = field(default_factory=stats)


def trajectory(segments):
    """CoM rows and trunk yaw rows from (duration, speed, yaw_rate) pieces, heading along yaw."""
    times, xs, ys, yaws = [0.0], [0.0], [0.0], [0.0]
    for duration, speed, yaw_rate in segments:
        for _ in range(round(duration / T)):
            yaw = yaws[-1] + yaw_rate * T
            xs.append(xs[-1] + speed * T * math.cos(yaw))
            ys.append(ys[-1] + speed * T * math.sin(yaw))
            yaws.append(yaw)
            times.append(times[-1] + T)
    times = np.array(times)
    return np.column_stack([times, xs, ys]), np.column_stack([times, yaws])


def test_rotation_episodes_are_turns_on_the_spot_long_enough():
    com, yaw = trajectory([(2.0, 0.2, 0.0), (1.5, 0.0, 0.5), (2.0, 0.2, 0.0),  # one turn on the spot
                           (0.2, 0.0, 0.5),  # too short to count
                           (2.0, 0.2, 0.0), (2.0, 0.2, 0.3),  # arc of radius 0.67 m: not in place
                           (1.0, 0.0, -0.4), (1.0, 0.2, 0.0)])  # second turn, other way
    episodes = in_place_rotation_episodes(com, yaw)
    assert len(episodes) == 2
    assert abs(episodes[0][0] - 2.0) <= 0.2 and abs(episodes[0][1] - 3.5) <= 0.2


def test_peak_foot_yaw_rate_uses_same_foot_swings():
    steps = [Step("left", Pose2D(0, 0.1, 0.0), 0.0, 0.8), Step("right", Pose2D(0, -0.1, 0.0), 0.0, 1.6),
             Step("left", Pose2D(0.1, 0.1, 0.2), 1.6, 2.4), Step("right", Pose2D(0.2, -0.1, 0.3), 2.4, 3.2)]
    # left: 0.2 rad in 0.8 s of swing; right: 0.3 rad in 0.8 s.
    assert math.isclose(peak_foot_yaw_rate(steps), 0.3 / 0.8)


def test_walk_metrics_fov_and_final_errors():
    com, yaw = trajectory([(3.0, 0.2, 0.0)])
    steps = [Step("left", Pose2D(0, 0.1, 0), 0, 0.8), Step("right", Pose2D(0, -0.1, 0), 0, 1.6),
             Step("left", Pose2D(0.6, 0.1, 0), 1.6, 3.0), Step("right", Pose2D(0.6, -0.1, 0), 2.4, 3.0)]
    walked = Walked(steps, com, yaw, stats(reached=True, softened_solves=2))
    metrics = walk_metrics(walked, goal=Pose2D(0.6, 0.0, 0.1), landmark_xy=(5.0, 0.0),
                           fov_half_angle=math.radians(30))
    assert metrics["steps"] == 2
    assert math.isclose(metrics["final_position_error_m"], 0.0, abs_tol=1e-12)
    assert math.isclose(metrics["final_yaw_error_rad"], 0.1)
    assert metrics["landmark_in_fov_fraction"] == 1.0
    assert math.isclose(metrics["path_length_m"], 0.6, rel_tol=1e-9)
    assert metrics["reached"] is True and metrics["softened_solves"] == 2  # the generator's facts
    behind = walk_metrics(walked, goal=Pose2D(0.6, 0.0, 0.0), landmark_xy=(-5.0, 0.0),
                          fov_half_angle=math.radians(30))
    assert behind["landmark_in_fov_fraction"] == 0.0
    assert behind["in_place_rotations"] == 0 and behind["min_clearance_m"] is None


def test_metrics_without_goal_landmark_or_map_are_none():
    com, yaw = trajectory([(1.0, 0.2, 0.0)])
    steps = [Step("left", Pose2D(0, 0.1, 0), 0, 0.8), Step("right", Pose2D(0, -0.1, 0), 0, 1.0)]
    metrics = walk_metrics(Walked(steps, com, yaw))
    undefined = ("final_position_error_m", "final_com_error_m", "final_yaw_error_rad",
                 "landmark_in_fov_fraction", "min_clearance_m")
    assert all(metrics[key] is None for key in undefined)
    assert metrics["steps"] == 0 and metrics["reached"] is None


def turn_in_place(rate, duration, speed=0.0):
    """Walk 2 s straight, turn at ``rate`` rad/s with ``speed`` m/s for ``duration`` s, walk 2 s."""
    return trajectory([(2.0, 0.2, 0.0), (duration, speed, rate), (2.0, 0.2, 0.0)])


@pytest.mark.parametrize(("rate", "count"), [(0.08, 0), (0.12, 1), (-0.12, 1), (-0.08, 0)])
def test_rotation_rate_threshold_on_both_sides(rate, count):
    assert metrics_module.ROTATION_RATE_MIN == 0.1
    assert len(in_place_rotation_episodes(*turn_in_place(rate, 2.0))) == count


@pytest.mark.parametrize(("radius", "count"), [(0.2, 1), (0.23, 1), (0.27, 0), (0.35, 0)])
def test_rotation_radius_threshold_on_both_sides(radius, count):
    """Arcs of radius 0.2 and 0.23 m are turns on the spot, 0.27 and 0.35 m are not (limit 0.25 m)."""
    assert metrics_module.ROTATION_RADIUS_MAX == 0.25
    rate = 0.5
    assert len(in_place_rotation_episodes(*turn_in_place(rate, 2.0, speed=radius * rate))) == count


@pytest.mark.parametrize(("duration", "count"), [(0.1, 0), (0.2, 0), (0.5, 1), (0.8, 1)])
def test_rotation_duration_threshold_on_both_sides(duration, count):
    assert metrics_module.ROTATION_DURATION_MIN == 0.3
    assert len(in_place_rotation_episodes(*turn_in_place(0.5, duration))) == count


def test_rotations_en_route_exclude_the_alignment_turns_at_both_ends():
    com, yaw = trajectory([(1.0, 0.0, 0.5), (2.0, 0.2, 0.0), (1.0, 0.0, 0.5), (2.0, 0.2, 0.0),
                           (1.0, 0.0, -0.5)])
    steps = [Step("left", Pose2D(0, 0.1, 0), 0.0, 1.2), Step("right", Pose2D(0, -0.1, 0), 0.0, 2.0),
             Step("left", Pose2D(0.4, 0.1, 0), 2.0, 5.9), Step("right", Pose2D(0.4, -0.1, 0), 5.9, 7.0)]
    metrics = walk_metrics(Walked(steps, com, yaw), goal=Pose2D(0.4, 0.0, 0.0), landmark_xy=(5.0, 0.0),
                           fov_half_angle=math.pi)
    assert metrics["in_place_rotations"] == 3
    assert metrics["in_place_rotations_en_route"] == 1


def test_foot_yaw_rates_wrap_across_pi_and_pair_the_same_foot():
    steps = [Step("left", Pose2D(0, 0.1, 3.1), 0.0, 0.8), Step("right", Pose2D(0, -0.1, 3.1), 0.0, 1.6),
             Step("left", Pose2D(-0.1, 0.1, -3.1), 1.6, 2.4),
             Step("right", Pose2D(-0.2, -0.1, 2.9), 2.4, 3.2)]
    # left: 2 pi - 6.2 = 0.0832 rad in 0.8 s; right: 0.2 rad in 0.8 s (never paired with the left foot).
    assert math.isclose(peak_foot_yaw_rate(steps), 0.2 / 0.8)
    com, yaw = trajectory([(3.2, 0.0, 0.0)])
    metrics = walk_metrics(Walked(steps, com, yaw), goal=Pose2D(-0.15, 0.0, -3.1), landmark_xy=(-5.0, 0.0),
                           fov_half_angle=math.pi)
    assert math.isclose(metrics["foot_yaw_travel_rad"], (2 * math.pi - 6.2) + 0.2, rel_tol=1e-9)
    assert math.isclose(metrics["mean_foot_yaw_rate_rad_s"], ((2 * math.pi - 6.2) + 0.2) / 2 / 0.8,
                        rel_tol=1e-9)
    # The mean of the last yaws -3.1 and 2.9 (across pi) is 3.0416 rad, the goal -3.1 is 3.1832 rad.
    assert math.isclose(metrics["final_yaw_error_rad"], math.pi - 3.0, rel_tol=1e-9)
    assert metrics["steps"] == 2


@pytest.mark.parametrize(("half_angle_deg", "fraction"), [(44.0, 0.0), (46.0, 1.0), (44.9999, 0.0),
                                                        (45.0001, 1.0), (45.0, 1.0)])
def test_landmark_in_fov_on_both_sides_of_the_half_angle(half_angle_deg, fraction):
    """The landmark stays at a bearing of exactly 45 degrees from the trunk."""
    com, yaw = trajectory([(2.0, 0.0, 0.0)])
    steps = [Step("left", Pose2D(0, 0.1, 0), 0, 0.8), Step("right", Pose2D(0, -0.1, 0), 0, 1.6)]
    metrics = walk_metrics(Walked(steps, com, yaw), goal=Pose2D(0.0, 0.0, 0.0), landmark_xy=(3.0, 3.0),
                           fov_half_angle=math.radians(half_angle_deg))
    assert metrics["landmark_in_fov_fraction"] == fraction


def test_walking_time_path_length_and_final_errors_against_hand_computed_values():
    com, yaw = trajectory([(1.0, 0.3, 0.0), (1.0, 0.3, math.pi / 2)])
    steps = [Step("left", Pose2D(0, 0.1, 0), 0, 0.8), Step("right", Pose2D(0, -0.1, 0), 0, 1.6),
             Step("left", Pose2D(0.5, 0.3, 1.0), 1.6, 2.0), Step("right", Pose2D(0.7, 0.1, 1.2), 1.6, 2.0)]
    metrics = walk_metrics(Walked(steps, com, yaw), goal=Pose2D(0.0, 0.0, 0.0), landmark_xy=(0.0, 5.0),
                           fov_half_angle=math.pi)
    assert math.isclose(metrics["walking_time_s"], 2.0)
    assert math.isclose(metrics["path_length_m"], 0.6, rel_tol=1e-9)
    assert math.isclose(metrics["final_position_error_m"], math.hypot(0.6, 0.2))
    assert math.isclose(metrics["final_com_error_m"], math.hypot(*com[-1, 1:]))
    assert math.isclose(metrics["final_yaw_error_rad"], 1.1, rel_tol=1e-9)


def test_min_clearance_is_the_sole_to_obstacle_distance():
    from visiwalk.maps import Map

    world = Map.from_dict({"schema_version": 1, "bounds": [-2, -2, 2, 2],
                           "landmarks": [{"name": "L", "position": [1.5, 1.5]}],
                           "obstacles": [{"type": "rectangle", "rect": [1.0, 0.0, 0.1, 0.5]}]})
    length = world.robot.foot_length
    com, yaw = trajectory([(1.0, 0.0, 0.0)])
    steps = [Step("left", Pose2D(0.0, 0.1, 0), 0, 0.8), Step("right", Pose2D(0.0, -0.1, 0), 0, 1.0),
             Step("left", Pose2D(0.5, 0.1, 0), 0.8, 1.0)]
    metrics = walk_metrics(Walked(steps, com, yaw), goal=Pose2D(0, 0, 0), landmark_xy=(1.5, 1.5),
                           fov_half_angle=math.pi, world=world)
    assert math.isclose(metrics["min_clearance_m"], 0.9 - 0.5 - length / 2, rel_tol=1e-9)


def test_a_turn_during_the_first_step_is_en_route():
    """The first lift-off is the earlier of the two initial feet's."""
    com, yaw = trajectory([(1.3, 0.2, 0.0), (0.6, 0.0, 0.8), (2.0, 0.2, 0.0)])
    steps = [Step("left", Pose2D(0, 0.1, 0), 0.0, 1.2), Step("right", Pose2D(0, -0.1, 0), 0.0, 2.4),
             Step("left", Pose2D(0.4, 0.1, 0), 2.4, 3.9), Step("right", Pose2D(0.4, -0.1, 0), 3.6, 3.9)]
    metrics = walk_metrics(Walked(steps, com, yaw), goal=Pose2D(0.4, 0.0, 0.0), landmark_xy=(5.0, 0.0),
                           fov_half_angle=math.pi)
    assert metrics["in_place_rotations"] == 1 and metrics["in_place_rotations_en_route"] == 1


def test_a_trunk_yaw_wrapped_across_pi_is_no_turn():
    """Walking west, the wrapped yaw flips between -pi and pi; only the real turn counts."""
    com, yaw = trajectory([(2.0, 0.2, 0.0), (2.0, 0.0, 0.5), (2.0, 0.2, 0.0)])
    com[:, 1:] *= -1.0  # mirror through the origin: heading pi + the same turn
    # Estimate noise around the heading pi, flipping sign every two samples (so that central
    # differences of the wrapped samples do not cancel).
    sample = np.arange(len(yaw))
    jitter = np.where(sample < 15, 1e-3 * np.where(sample // 2 % 2 == 0, 1.0, -1.0), 0.0)
    yaw[:, 1] = (yaw[:, 1] + math.pi + jitter + math.pi) % (2 * math.pi) - math.pi
    assert np.count_nonzero(np.abs(np.diff(yaw[:, 1])) > math.pi) >= 6  # the samples do jump
    assert len(in_place_rotation_episodes(com, yaw)) == 1


def test_each_swing_is_measured_from_the_previous_placement_of_that_foot():
    steps = [Step("left", Pose2D(0, 0.1, 0.0), 0.0, 0.8), Step("right", Pose2D(0, -0.1, 0.0), 0.0, 1.6),
             Step("left", Pose2D(0.1, 0.1, 0.1), 1.6, 2.4), Step("right", Pose2D(0.2, -0.1, 0.1), 2.4, 3.2),
             Step("left", Pose2D(0.3, 0.1, 0.3), 3.2, 4.0), Step("right", Pose2D(0.3, -0.1, 0.3), 4.0, 4.8)]
    com, yaw = trajectory([(4.8, 0.06, 0.0)])
    metrics = walk_metrics(Walked(steps, com, yaw))
    # left: 0.1 then 0.2 rad; right: 0.1 then 0.2 rad; each swing lasts 0.8 s.
    assert math.isclose(metrics["foot_yaw_travel_rad"], 0.6, rel_tol=1e-9)
    assert math.isclose(metrics["peak_foot_yaw_rate_rad_s"], 0.2 / 0.8, rel_tol=1e-9)


def test_the_view_fraction_needs_both_a_landmark_and_a_half_angle():
    com, yaw = trajectory([(1.0, 0.2, 0.0)])
    steps = [Step("left", Pose2D(0, 0.1, 0), 0, 0.8), Step("right", Pose2D(0, -0.1, 0), 0, 1.0)]
    walked = Walked(steps, com, yaw)
    assert walk_metrics(walked, landmark_xy=(5.0, 0.0))["landmark_in_fov_fraction"] is None
    assert walk_metrics(walked, fov_half_angle=math.radians(30))["landmark_in_fov_fraction"] is None


@pytest.mark.parametrize(("landmark", "fraction"), [((3.0, -2.0), 1.0), ((3.0, -3.5), 0.0),
                                                   ((3.0, 2.0), 1.0), ((3.0, 3.5), 0.0)])
def test_landmark_in_fov_on_the_right_counts_by_the_size_of_its_bearing(landmark, fraction):
    """Standing at the origin facing +x: the landmark at atan2(∓2, 3) = ∓33.7° is inside a 40° half-angle,
    at atan2(∓3.5, 3) = ∓49.4° outside, on either side."""
    com, yaw = trajectory([(1.0, 0.0, 0.0)])
    steps = [Step("left", Pose2D(0, 0.1, 0), 0, 0.8), Step("right", Pose2D(0, -0.1, 0), 0, 1.0)]
    metrics = walk_metrics(Walked(steps, com, yaw), landmark_xy=landmark, fov_half_angle=math.radians(40))
    assert metrics["landmark_in_fov_fraction"] == fraction


@pytest.mark.parametrize(("rate", "limit", "fraction"),
                         [(0.45, None, 0.0), (0.495, None, 0.5), (0.45, 0.45, 0.5)])
def test_the_rate_limit_is_the_trunk_yaw_rate_limit_of_the_walks_parameters(rate, limit, fraction):
    """Half of the 40 intervals turn at ``rate``; a result without parameters has the defaults' 0.5 rad/s
    (not the hip's 0.4 rad/s); within 0.01 rad/s of the limit is at it."""
    from types import SimpleNamespace

    from visiwalk.pg.parameters import WalkingParameters

    com, yaw = trajectory([(1.0, 0.2, 0.0), (2.0, 0.2, rate), (1.0, 0.2, 0.0)])
    steps = [Step("left", Pose2D(0, 0.1, 0), 0, 0.0), Step("right", Pose2D(0, -0.1, 0), 0, 0.0),
             Step("left", Pose2D(0.8, 0.1, 0), 4.0, 4.0), Step("right", Pose2D(0.8, -0.1, 0), 4.0, 4.0)]
    walked = Walked(steps, com, yaw)
    if limit is not None:
        walked = SimpleNamespace(footsteps=steps, com=com, trunk_yaw=yaw, stats=stats(),
                                 parameters=WalkingParameters(trunk_yaw_rate_max=limit))
    assert walk_metrics(walked)["fraction_at_yaw_rate_limit"] == pytest.approx(fraction)
