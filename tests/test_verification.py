"""visiwalk.verification: the independent verdict on a walk, checked against oracles of its own."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np
import pytest
import shapely
from conftest import EXAMPLES
from hypothesis import given, settings
from hypothesis import strategies as st

from visiwalk.cli.main import main
from visiwalk.maps.types import Footstep, Pose2D
from visiwalk.pipeline import WalkSettings, walk
from visiwalk.verification import (
    GOAL_POSITION_TOLERANCE_M,
    GOAL_YAW_TOLERANCE_RAD,
    VIEW_TOLERANCE,
    position_tolerance,
    verify,
    yaw_tolerance,
)


@dataclass(frozen=True)
class Stats:
    reached: bool = True


@dataclass(frozen=True)
class Walked:
    """The parts of a WalkResult the verification reads."""

    footsteps: tuple
    com: np.ndarray
    stats: Stats = field(default_factory=Stats)


def stance(x: float, y: float, yaw: float, separation: float = 0.2) -> tuple:
    c, s = math.cos(yaw), math.sin(yaw)
    half = separation / 2
    return (Footstep(0, "left", Pose2D(x - s * half, y + c * half, yaw), 0.0, 1.0),
            Footstep(1, "right", Pose2D(x + s * half, y - c * half, yaw), 0.0, 1.0))


def metrics(position=0.0, yaw=0.0, in_view=1.0, com_error=0.0) -> dict:
    return {"final_position_error_m": position, "final_yaw_error_rad": yaw,
            "landmark_in_fov_fraction": in_view, "final_com_error_m": com_error}


def line_of_com(start, end, count=50) -> np.ndarray:
    t = np.linspace(0.0, 0.1 * (count - 1), count)
    points = np.linspace(start, end, count)
    return np.column_stack([t, points])


def check(room, room_plan, walked, values, **options):
    return verify(room, room_plan, walked, values, fov_half_angle=math.radians(45), **options)


def test_a_clean_walk_is_reached(room, room_plan):
    walked = Walked(stance(8.0, 3.0, 0.0), line_of_com((2.0, 3.0), (8.0, 3.0)))
    verdict = check(room, room_plan, walked, metrics(0.02, 0.05))
    assert verdict.outcome == "reached" and verdict.reasons == ()
    assert verdict.soles_on_obstacles == 0
    # the CoM line y = 3 passes 1.5 m above the obstacle's top edge (y = 1.5)
    assert verdict.com_clearance_m == pytest.approx(1.5)
    assert verdict.plan_view_fraction == pytest.approx(1.0)


def test_a_sole_on_the_obstacle_is_a_collision(room, room_plan):
    steps = stance(5.0, 1.6, 0.0)  # the right sole (y = 1.5) straddles the obstacle's top edge
    walked = Walked(steps, line_of_com((2.0, 3.0), (8.0, 3.0)))
    verdict = check(room, room_plan, walked, metrics(0.02))
    assert verdict.outcome == "collided" and verdict.soles_on_obstacles == 1
    assert "footstep 1" in verdict.reasons[0]


def test_a_com_inside_the_robot_radius_is_a_collision(room, room_plan):
    walked = Walked(stance(8.0, 3.0, 0.0), line_of_com((2.0, 1.75), (8.0, 1.75)))  # 0.25 m < 0.3 m
    verdict = check(room, room_plan, walked, metrics(0.02))
    assert verdict.outcome == "collided"
    assert verdict.com_clearance_m == pytest.approx(0.25)
    assert "0.050 m inside the robot radius" in verdict.reasons[0]


def test_goal_errors_and_not_reaching_are_a_miss_and_every_reason_is_listed(room, room_plan):
    com = line_of_com((2.0, 3.0), (8.0, 3.0))
    assert check(room, room_plan, Walked(stance(8, 3, 0), com), metrics(0.2)).outcome == "missed"
    assert check(room, room_plan, Walked(stance(8, 3, 0), com), metrics(0.0, 0.3)).outcome == "missed"
    stopped = check(room, room_plan, Walked(stance(8, 3, 0), com, Stats(reached=False)),
                    metrics(0.2, 0.3, 0.5, com_error=1.0))
    assert stopped.outcome == "missed" and len(stopped.reasons) == 4  # not reached, position, yaw, view
    assert "lost_view" not in stopped.outcome
    assert any("view" in reason for reason in stopped.reasons)


def test_tolerances_grow_with_the_noise(room, room_plan):
    assert position_tolerance() == GOAL_POSITION_TOLERANCE_M and yaw_tolerance() == GOAL_YAW_TOLERANCE_RAD
    com = line_of_com((2.0, 3.0), (8.0, 3.0))
    values = metrics(0.3, 0.3)
    assert check(room, room_plan, Walked(stance(8, 3, 0), com), values).outcome == "missed"
    noisy = check(room, room_plan, Walked(stance(8, 3, 0), com), values, noise_xy=0.2,
                  noise_yaw=math.radians(10))
    assert noisy.outcome == "reached"
    assert noisy.position_tolerance_m == pytest.approx(0.5)


def test_view_below_the_plans_promise_is_lost_view(room, room_plan):
    com = line_of_com((2.0, 3.0), (8.0, 3.0))
    promise = check(room, room_plan, Walked(stance(8, 3, 0), com), metrics()).plan_view_fraction
    just = check(room, room_plan, Walked(stance(8, 3, 0), com), metrics(in_view=promise - VIEW_TOLERANCE / 2))
    lost = check(room, room_plan, Walked(stance(8, 3, 0), com), metrics(in_view=promise - 2 * VIEW_TOLERANCE))
    assert just.outcome == "reached" and lost.outcome == "lost_view"


def oracle_sole_hits(world, poses) -> int:
    """Soles as shapely boxes rotated about their centre (independent of Map.foot_polygons)."""
    obstacles = shapely.union_all([obstacle.polygon for obstacle in world.obstacles])
    inside = shapely.box(*world.bounds)
    hits = 0
    for x, y, yaw in poses:
        sole = shapely.box(x - world.robot.foot_length / 2, y - world.robot.foot_width / 2,
                           x + world.robot.foot_length / 2, y + world.robot.foot_width / 2)
        sole = shapely.affinity.rotate(sole, yaw, origin=(x, y), use_radians=True)
        hits += bool(sole.intersects(obstacles) or not inside.contains(sole))
    return hits


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.floats(3.5, 6.5), st.floats(-0.2, 2.2), st.floats(-math.pi, math.pi)),
                min_size=2, max_size=8))
def test_sole_count_matches_an_independent_oracle(room, room_plan, poses):
    steps = tuple(Footstep(i, "left" if i % 2 == 0 else "right", Pose2D(*pose), 0.0, 1.0)
                  for i, pose in enumerate(poses))
    walked = Walked(steps, line_of_com((2.0, 3.0), (8.0, 3.0)))
    verdict = check(room, room_plan, walked, metrics())
    expected = oracle_sole_hits(room, [(s.pose.x, s.pose.y, s.pose.yaw) for s in steps])
    assert verdict.soles_on_obstacles == expected
    assert (verdict.outcome == "collided") == (expected > 0)


def test_a_real_walk_records_its_verdict(tmp_path):
    walked = walk(EXAMPLES / "kitchen.yaml", (1.5, 4.0, 2.25), (7.0, 1.0, 2.55))
    assert walked.verification is not None and walked.outcome == walked.verification.outcome
    document = walked.to_json()
    assert document["outcome"] == walked.outcome
    assert document["outcome_reasons"] == list(walked.outcome_reasons)
    assert document["verification"]["plan_view_fraction"] == pytest.approx(1.0)
    assert walked.summary().startswith(f"{walked.outcome}: ")
    assert " rad, " in walked.summary() and "landmark in FOV" in walked.summary()


def test_a_missed_walk_still_writes_its_outputs_and_exits_5(tmp_path, capsys):
    """A walk that cannot reach its goal in time: the JSON and figures are what the user needs."""
    output, plot = tmp_path / "walk.json", tmp_path / "walk.png"
    code = main(["walk", str(EXAMPLES / "garcia2013.yaml"), "--query", "paper", "--quiet",
                 "-o", str(output), "--plot", str(plot), "--max-duration", "5"])
    err = capsys.readouterr().err
    assert code == 5, err
    document = json.loads(output.read_text())
    assert document["outcome"] == "missed" and document["metrics"]["reached"] is False
    assert "missed:" in err.strip().splitlines()[-1] and "without reaching it" in err
    assert plot.read_bytes()[:4] == b"\x89PNG"


def test_settings_tolerances_use_the_walks_noise():
    settings_ = WalkSettings(noise_xy=0.2, noise_yaw=math.radians(10))
    assert position_tolerance(settings_.noise_xy) == pytest.approx(GOAL_POSITION_TOLERANCE_M + 0.4)
