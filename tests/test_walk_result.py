"""visiwalk.walk_result.Walk: outcome, sub-segments, poses, title and the summary line, by hand."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from visiwalk.maps.types import Pose2D
from visiwalk.walk_result import Walk
from visiwalk.walk_settings import WalkSettings

METRICS = {"steps": 12, "walking_time_s": 20.04, "path_length_m": 3.456, "final_position_error_m": 0.0123,
           "final_yaw_error_rad": 0.0456, "min_clearance_m": 0.1234, "landmark_in_fov_fraction": 0.9876,
           "in_place_rotations": 1, "peak_foot_yaw_rate_rad_s": 0.2}


def segment(name):
    return SimpleNamespace(landmark=name)


def made(settings=None, verification=None, replans=(), metrics=None):
    plan = SimpleNamespace(start=Pose2D(1.0, 2.0, 0.5), goal=Pose2D(7.0, 3.0, -1.0),
                           subsegments=(segment("A"), segment("B")), length=3.2)
    return Walk(map=SimpleNamespace(name="room"), settings=settings or WalkSettings(), plan=plan, fields=(),
                result=None, metrics=METRICS if metrics is None else metrics, active_segment=np.zeros(3, int),
                stage_times={}, verification=verification, replans=replans)


def verdict(outcome="missed"):
    return SimpleNamespace(outcome=outcome, reasons=("a reason",), com_clearance_m=0.25, robot_radius_m=0.3,
                           landmark_in_fov_promised_fraction=0.991, view_promised_fraction=0.8)


def test_start_goal_and_outcome():
    walked = made()
    assert walked.start == Pose2D(1.0, 2.0, 0.5) and walked.goal == Pose2D(7.0, 3.0, -1.0)
    assert walked.outcome == "reached" and walked.outcome_reasons == ()
    checked = made(verification=verdict("lost_view"))
    assert checked.outcome == "lost_view" and checked.outcome_reasons == ("a reason",)


def test_the_subsegments_follow_the_plan_then_every_successful_replanning_in_order():
    replans = (SimpleNamespace(plan=SimpleNamespace(subsegments=(segment("C"),))), SimpleNamespace(plan=None),
               SimpleNamespace(plan=SimpleNamespace(subsegments=(segment("D"), segment("E")))))
    walked = made(replans=replans)
    assert [s.landmark for s in walked.subsegments()] == ["A", "B", "C", "D", "E"]


@pytest.mark.parametrize(("settings", "title"), [
    (WalkSettings(lateral=True), "room: lateral field"),
    (WalkSettings(lateral=False), "room: non-holonomic field"),
    (WalkSettings(lateral=False, noise_xy=0.2), "room: non-holonomic field, noise tick 0.2 m"),
    (WalkSettings(noise_yaw=math.radians(10)), "room: lateral field, noise tick 0 m / 10°"),
])
def test_the_title_names_the_field_kind_and_the_noise_only_for_a_noisy_walk(settings, title):
    assert made(settings).title() == title


def test_the_summary_line_by_hand():
    line = made(verification=verdict()).summary()
    assert line == ("missed: 12 steps, 20.0 s, CoM path 3.46 m (plan 3.20 m, 2 sub-segments), final error "
                    "0.012 m / 0.046 rad, clearance soles 0.123 m, CoM -0.050 m beyond the radius, "
                    "landmark in FOV 98.8 % of 20.0 s (99.1 % where the plan keeps it in view, 80 % of the "
                    "walk), in-place rotations 1, peak foot yaw rate 11.5 °/s")  # 0.2 rad/s = 11.459 °/s
    plain = made(metrics=dict(METRICS, min_clearance_m=None)).summary()
    assert plain == ("reached: 12 steps, 20.0 s, CoM path 3.46 m (plan 3.20 m, 2 sub-segments), final error "
                     "0.012 m / 0.046 rad, no obstacles, landmark in FOV 98.8 % of 20.0 s, in-place "
                     "rotations 1, peak foot yaw rate 11.5 °/s")

