"""planner.plan_result: the sub-segments and sub-goals of a hand-made plan."""

from __future__ import annotations

import math

import numpy as np

from visiwalk.maps.types import FOV, Pose2D
from visiwalk.planner.optimal_path import optimal_path
from visiwalk.planner.plan_result import GlobalPlan, PlanStats, SubSegment

LANDMARK = (5.0, 4.0)


def hand_made_plan(poses) -> GlobalPlan:
    subsegments = tuple(
        SubSegment(a, b, "L", optimal_path(a.xy, b.xy, FOV(math.radians(45.0)), LANDMARK))
        for a, b in zip(poses[:-1], poses[1:], strict=False))
    stats = PlanStats(planning_time=0.0, roadmap_time=0.0, roadmap_size=0, roadmap_edges=0,
                      roadmap_path_length=0.0, recursion_depth=0, subproblems=1, optimal_paths=1, seed=0,
                      start_heading_sees_landmark=True, goal_heading_sees_landmark=True, blind_switches=0)
    return GlobalPlan(start=poses[0], goal=poses[-1], subsegments=subsegments,
                      length=sum(segment.length for segment in subsegments), path=np.zeros((0, 3)),
                      path_segment=np.zeros(0, dtype=np.int64), footprints=(), stats=stats)


POSES = [Pose2D(0.0, 0.0, 0.3), Pose2D(2.0, 1.0, 0.9), Pose2D(3.0, -1.0, -0.4), Pose2D(1.0, -2.5, 2.0)]


def test_the_sub_goals_are_the_intermediate_goals_in_order():
    result = hand_made_plan(POSES)
    assert result.subgoals == (POSES[1], POSES[2])
    assert hand_made_plan(POSES[:2]).subgoals == ()


def test_a_sub_segment_reports_its_path_length_and_word():
    result = hand_made_plan(POSES)
    for segment, (a, b) in zip(result.subsegments, zip(POSES[:-1], POSES[1:], strict=False), strict=True):
        path = optimal_path(a.xy, b.xy, FOV(math.radians(45.0)), LANDMARK)
        assert segment.length == path.length and segment.word == path.word
        # at least the distance (the last one, (3, -1) -> (1, -2.5), goes back in x: not an x extent)
        assert segment.length >= math.dist(a.xy, b.xy) - 1e-12
