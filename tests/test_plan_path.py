"""planner.plan_path: the sampled DDR path of a plan, with its in-place rotations.

The sub-segments are real optimal paths (a landmark off every axis) chained
with hand-chosen sub-goal yaws, some given 2 pi away from the arrival heading
or wrapped the other way; the checks are written from the definition: the
first row is the start pose, headings are continuous (no step above the 5 deg
rotation spacing or the path's own sampling), rotations turn the short way,
every row belongs to the sub-segment it samples, and no row is repeated.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from visiwalk.maps.types import FOV, Pose2D
from visiwalk.planner.optimal_path import optimal_path
from visiwalk.planner.plan_path import PATH_ANGLE_STEP, PATH_STEP, heading_offset, sample_plan
from visiwalk.planner.plan_result import SubSegment

LANDMARK = (5.0, 4.0)
FOV45 = FOV(math.radians(45.0))


def chain(points, yaws):
    """Sub-segments through ``points`` with the poses' yaws ``yaws`` (start and goal included)."""
    poses = [Pose2D(x, y, yaw) for (x, y), yaw in zip(points, yaws, strict=True)]
    return poses[0], [SubSegment(a, b, "L", optimal_path(a.xy, b.xy, FOV45, LANDMARK))
                      for a, b in zip(poses[:-1], poses[1:], strict=False)]


@pytest.mark.parametrize(("reference", "heading", "offset"), [
    (0.0, 7.0, -2.0 * math.pi),      # 7 - 2 pi = 0.72
    (10.0, 0.0, 4.0 * math.pi),      # 4 pi = 12.57 is within pi of 10
    (-4.0, 3.0, -2.0 * math.pi),     # 3 - 2 pi = -3.28
    (1.0, 1.5, 0.0),
    (-1.0, 2.5, -2.0 * math.pi),     # 2.5 is 3.5 rad from -1: the offset brings it to -3.78
])
def test_heading_offset_is_the_nearest_multiple_of_two_pi(reference, heading, offset):
    assert heading_offset(reference, heading) == pytest.approx(offset, abs=1e-12)


def assert_continuous(rows: np.ndarray) -> None:
    steps = np.abs(np.diff(rows[:, 2]))
    moves = np.hypot(*np.diff(rows[:, :2], axis=0).T)
    rotating = moves < 1e-12
    assert np.all(steps[rotating] <= PATH_ANGLE_STEP + 1e-12), "a rotation sampled coarser than 5 deg"
    assert np.all(steps <= PATH_ANGLE_STEP + 1e-9), "a heading jump"
    assert np.all(moves <= PATH_STEP + 1e-9)


CASES = [
    # points, yaws (start, sub-goals, goal)
    ([(0.0, 0.0), (2.0, 1.0), (3.0, -1.0)], [0.3, 0.9, -0.4]),
    ([(0.0, 0.0), (2.0, 1.0), (3.0, -1.0)], [0.3 + 2 * math.pi, 0.9 - 2 * math.pi, -0.4 + 4 * math.pi]),
    ([(1.0, -2.0), (-1.0, 0.5), (2.5, 2.0), (4.0, 1.0)], [-2.8, 2.9, -3.0, 3.1]),
]


@pytest.mark.parametrize(("points", "yaws"), CASES)
def test_the_sampled_path_starts_at_the_start_pose_and_stays_continuous(points, yaws):
    start, subsegments = chain(points, yaws)
    rows, owners = sample_plan(start, subsegments)
    assert rows[0].tolist() == [start.x, start.y, start.yaw]
    assert_continuous(rows)
    assert rows[-1, :2].tolist() == pytest.approx(list(points[-1]), abs=1e-12)
    assert math.remainder(rows[-1, 2] - yaws[-1], 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    assert not np.any(np.all(np.diff(rows, axis=0) == 0.0, axis=1)), "a repeated row"


@pytest.mark.parametrize(("points", "yaws"), CASES)
def test_each_row_belongs_to_the_sub_segment_it_samples(points, yaws):
    start, subsegments = chain(points, yaws)
    rows, owners = sample_plan(start, subsegments)
    assert owners.tolist() == sorted(owners.tolist())
    assert owners[0] == 0 and owners[-1] == len(subsegments) - 1
    assert set(owners.tolist()) == set(range(len(subsegments)))
    for index, segment in enumerate(subsegments):
        own = rows[owners == index]
        samples = segment.path.sample(PATH_STEP, PATH_ANGLE_STEP)
        # Its samples appear in order (headings shifted by a multiple of 2 pi), between the
        # rotations in place at its start and at its goal.
        first = int(np.flatnonzero(np.all(np.abs(own[:, :2] - samples[0, :2]) < 1e-12, axis=1)
                                   & (np.abs(np.remainder(own[:, 2] - samples[0, 2] + math.pi, 2 * math.pi)
                                             - math.pi) < 1e-9))[-1])
        piece = own[first:first + len(samples)]
        shift = piece[0, 2] - samples[0, 2]
        assert math.remainder(shift, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
        assert np.allclose(piece[:, :2], samples[:, :2], atol=1e-12)
        assert np.allclose(piece[:, 2], samples[:, 2] + shift, atol=1e-9)
        rotation = own[first + len(samples):]
        assert np.allclose(rotation[:, :2], segment.goal.xy, atol=1e-12)
        before = own[:first]
        assert np.allclose(before[:, :2], segment.start.xy, atol=1e-12)


def test_rotations_turn_the_short_way_round():
    """Start yaw 3.0 rad, the path leaves at about -3: the turn is +0.28 rad through pi, not -6 rad;
    the sub-goal yaw -3.1 after arriving near 3 turns by less than pi too."""
    start, subsegments = chain([(0.0, 0.0), (-2.0, 0.3), (-3.0, 1.5)], [3.0, -3.1, 2.0])
    rows, owners = sample_plan(start, subsegments)
    assert_continuous(rows)
    at_start = rows[np.all(rows[:, :2] == [0.0, 0.0], axis=1)]
    leave = subsegments[0].path.sample(PATH_STEP, PATH_ANGLE_STEP)[0, 2]
    turn = at_start[-1, 2] - at_start[0, 2]
    assert abs(turn) <= math.pi
    assert math.remainder(turn - (leave - 3.0), 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    at_goal = rows[(owners == 0) & np.all(np.abs(rows[:, :2] - [-2.0, 0.3]) < 1e-12, axis=1)]
    arrival = subsegments[0].path.goal_heading
    assert len(at_goal) >= 2
    assert abs(at_goal[-1, 2] - at_goal[0, 2]) <= math.pi
    assert math.remainder(at_goal[-1, 2] - at_goal[0, 2] - (-3.1 - arrival), 2 * math.pi) == pytest.approx(
        0.0, abs=1e-9)
    leave_again = rows[(owners == 1) & np.all(np.abs(rows[:, :2] - [-2.0, 0.3]) < 1e-12, axis=1)]
    assert leave_again[0, 2] == at_goal[-1, 2] or abs(leave_again[0, 2] - at_goal[-1, 2]) <= PATH_ANGLE_STEP
    assert abs(leave_again[-1, 2] - at_goal[-1, 2]) <= math.pi


@pytest.mark.parametrize(("heading_from", "heading_to", "end"), [
    (3.0, -3.0, 2.0 * math.pi - 3.0),
    (-2.9, 2.9, -2.9 - (2.0 * math.pi - 5.8)),
    (0.5, -0.25, -0.25),
    (10.0, 10.0 + 2.0 * math.pi - 0.1, 9.9),
])
def test_a_rotation_in_place_ends_at_the_target_direction_the_short_way(heading_from, heading_to, end):
    """(3 -> -3: +0.283 rad to 3.283; -2.9 -> 2.9: -0.483 rad; 10 -> 16.18: -0.1 rad.)"""
    from visiwalk.planner.plan_path import _rotation_rows

    rows = _rotation_rows((1.5, -0.5), heading_from, heading_to)
    assert rows[0, 2] == heading_from and rows[-1, 2] == pytest.approx(end, abs=1e-12)
    assert np.all(rows[:, :2] == [1.5, -0.5])
    steps = np.diff(rows[:, 2])
    assert np.all(np.abs(steps) <= PATH_ANGLE_STEP + 1e-12)
    assert len(rows) == max(2, math.ceil(abs(end - heading_from) / PATH_ANGLE_STEP - 1e-9) + 1)
