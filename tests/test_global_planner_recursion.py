"""The global planner's recursion step by step (planner.global_planner._Recursion), on hand-made pieces.

Each test drives one step of the recursion on a small map and records the
sub-problems it hands on (``solve`` replaced by a recorder), so the split
pose, the landmarks allowed there and the halves are checked against values
computed here by hand: bearings from ``atan2`` of the landmark positions,
nothing from the planner's helpers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from lens_scene import A, B, lens_map

from visiwalk.errors import NoPathError
from visiwalk.maps.types import Pose2D
from visiwalk.planner import global_planner
from visiwalk.planner.roadmap_query import LabelledPath


def piece(points, labels) -> LabelledPath:
    points = np.asarray(points, dtype=float)
    return LabelledPath(points, np.asarray(labels), float(np.hypot(*np.diff(points, axis=0).T).sum()))


def bearing_of(xy, pose: Pose2D) -> float:
    return math.remainder(math.atan2(xy[1] - pose.y, xy[0] - pose.x) - pose.yaw, 2.0 * math.pi)


def recorded(solver):
    calls = []

    def solve(p, p_allowed, q, q_allowed, part, depth):
        calls.append((p, list(p_allowed), q, list(q_allowed), part, depth))
        return [len(calls)]

    solver.solve = solve
    return calls


def test_a_blind_switch_point_looks_ahead_at_the_new_landmark():
    """FOV 2 x 35 deg; the piece switches from A to B at (0, 1), where A is at 146.3 deg and B at
    33.7 deg (112.6 deg apart: no heading sees both, a blind "rotate" switch). The split heading must
    see B, the landmark of the sub-path that follows: the travel direction 0 does (bearing 33.7 deg),
    so it is kept; looking back at A would turn it to pi."""
    world = lens_map(35.0)
    solver = global_planner._Recursion(world, 0, 100, 10, "rotate")
    calls = recorded(solver)
    p, q = Pose2D(-1.5, 1.0, 0.0), Pose2D(1.5, 1.0, 0.0)
    whole = piece([[-1.5, 1.0], [0.0, 1.0], [1.5, 1.0]], [0, 1])
    assert solver.split_and_solve(p, [0], q, [1], whole, 3) == [1, 2]
    (p1, p1_allowed, middle, middle_allowed, left, depth1), second = calls
    middle2, middle2_allowed, q2, q2_allowed, right, depth2 = second[:6]
    assert (p1, p1_allowed, q2, q2_allowed) == (p, [0], q, [1])
    assert middle2 == middle and middle2_allowed == middle_allowed
    assert (middle.x, middle.y) == (0.0, 1.0)
    assert middle.yaw == pytest.approx(0.0, abs=1e-12)
    assert abs(bearing_of(B, middle)) <= math.radians(35.0)
    # B is seen there, A (the previous leg's landmark) is still allowed: the robot turns to it.
    assert middle_allowed == [1, 0]
    assert depth1 == depth2 == 3
    assert left.points.tolist() == [[-1.5, 1.0], [0.0, 1.0]] and left.labels.tolist() == [0]
    assert right.points.tolist() == [[0.0, 1.0], [1.5, 1.0]] and right.labels.tolist() == [1]


def test_a_blind_switch_looking_ahead_walks_backward_when_the_new_landmark_is_behind():
    """The same switch travelled the other way (B then A, direction pi): A (the new landmark) is
    at 146.3 deg, 33.7 deg left of the travel direction: heading pi is kept. Looking back at B
    (33.7 deg) would turn the robot to 0."""
    world = lens_map(35.0)
    solver = global_planner._Recursion(world, 0, 100, 10, "rotate")
    calls = recorded(solver)
    whole = piece([[1.5, 1.0], [0.0, 1.0], [-1.5, 1.0]], [1, 0])
    solver.split_and_solve(Pose2D(1.5, 1.0, math.pi), [1], Pose2D(-1.5, 1.0, math.pi), [0], whole, 1)
    middle, middle_allowed = calls[0][2], calls[0][3]
    assert abs(math.remainder(middle.yaw - math.pi, 2 * math.pi)) < 1e-12
    assert abs(bearing_of(A, middle)) <= math.radians(35.0)
    assert middle_allowed == [0, 1]


def test_a_split_on_one_landmark_allows_every_landmark_its_heading_sees():
    """One label (A) on a piece along y = 1.5 from x = -2 to x = 1 (3 m): the middle is (-0.5, 1.5),
    travel direction 0. A is at atan2(1.5, -2.5) = 149.0 deg: 149 deg off the travel direction, but
    31 deg off its reverse, inside the FOV, so the heading is pi (walking backward). C at (-4, 0.5),
    range 8 m, is at atan2(-1, -3.5) = -164.1 deg, bearing 15.9 deg from pi: seen and allowed;
    B at 23.2 deg is behind (bearing -156.8 deg): not allowed."""
    world = lens_map(35.0, [("C", (-4.0, 0.5), 8.0)])
    solver = global_planner._Recursion(world, 0, 100, 10, "rotate")
    calls = recorded(solver)
    whole = piece([[-2.0, 1.5], [1.0, 1.5]], [0])
    solver.split_and_solve(Pose2D(-2.0, 1.5, 0.0), [0], Pose2D(1.0, 1.5, 0.0), [0], whole, 1)
    middle, middle_allowed = calls[0][2], calls[0][3]
    assert (middle.x, middle.y) == (-0.5, 1.5)
    assert abs(math.remainder(middle.yaw - math.pi, 2 * math.pi)) < 1e-12
    assert middle_allowed == [0, 2]


def test_a_sub_segment_tracks_only_a_landmark_both_ends_may_use():
    """Both landmarks see the short open segment (-0.5, 0.5) -> (0.5, 0.5) (FOV 2 x 80 deg): the
    direct step accepts one only if both ends allow it."""
    world = lens_map(80.0)
    solver = global_planner._Recursion(world, 0, 100, 10, "rotate")
    p, q = Pose2D(-0.5, 0.5, 0.0), Pose2D(0.5, 0.5, 0.0)
    assert solver.try_direct(p, [0], q, [0])[0] == 0
    assert solver.try_direct(p, [1], q, [1])[0] == 1
    assert solver.try_direct(p, [0], q, [1]) is None
    assert solver.try_direct(p, [1], q, [0, 1])[0] == 1


def test_the_depth_and_subproblem_limits_are_inclusive(monkeypatch):
    """``solve`` splits further below MAX_DEPTH and reports "recursion limit" at it; the
    sub-problem count may reach MAX_SUBPROBLEMS, not exceed it."""
    world = lens_map(35.0)
    solver = global_planner._Recursion(world, 0, 100, 10, "rotate")
    monkeypatch.setattr(solver, "try_direct", lambda *args: None)
    splits = []
    monkeypatch.setattr(solver, "split_and_solve", lambda *args: splits.append(args[-1]) or ["split"])
    p, q = Pose2D(-1.5, 1.0, 0.0), Pose2D(1.5, 1.0, 0.0)
    whole = piece([[-1.5, 1.0], [1.5, 1.0]], [0])
    monkeypatch.setattr(global_planner, "MAX_DEPTH", 4)
    assert solver.solve(p, [0], q, [0], whole, 3) == ["split"] and splits == [4]
    assert solver.max_depth == 3
    with pytest.raises(NoPathError, match="after 4 splits") as raised:
        solver.solve(p, [0], q, [0], whole, 4)
    assert raised.value.reason == "recursion limit"
    monkeypatch.setattr(global_planner, "MAX_SUBPROBLEMS", 10)
    solver.subproblems = 9
    assert solver.solve(p, [0], q, [0], whole, 1) == ["split"]
    assert solver.subproblems == 10
    with pytest.raises(NoPathError, match="more than 10 sub-problems"):
        solver.solve(p, [0], q, [0], whole, 1)
    tiny = piece([[0.0, 1.0], [0.0, 1.0 + 1e-7]], [0])
    solver.subproblems = 0
    with pytest.raises(NoPathError, match="recursion limit"):
        solver.solve(p, [0], q, [0], tiny, 1)


def test_the_end_headings_are_checked_against_the_first_and_last_landmark():
    """Lens map, FOV 2 x 45 deg, "fov" switches: A then B. The start yaw 90 deg at (-4.5, 1) sees A
    (bearing -36.9 deg) but not B (-75.1 deg); the goal yaw 90 deg at (4.5, 1) sees B (36.9 deg)
    but not A (75.1 deg)."""
    world = lens_map(45.0)
    start, goal = Pose2D(-4.5, 1.0, math.pi / 2), Pose2D(4.5, 1.0, math.pi / 2)
    assert abs(bearing_of(B, start)) > math.radians(45.0) and abs(bearing_of(A, goal)) > math.radians(45.0)
    result = global_planner.plan(world, start, goal, landmark_switch="fov", roadmap_size=300)
    assert result.subsegments[0].landmark == "A" and result.subsegments[-1].landmark == "B"
    assert result.stats.start_heading_sees_landmark and result.stats.goal_heading_sees_landmark
    turned = global_planner.plan(world, start, Pose2D(4.5, 1.0, -math.pi / 2), landmark_switch="fov",
                                 roadmap_size=300)
    assert turned.subsegments[-1].landmark == "B"
    assert turned.stats.start_heading_sees_landmark and not turned.stats.goal_heading_sees_landmark
