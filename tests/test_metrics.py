"""Walk metrics on synthetic trajectories whose answers are known by construction."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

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
