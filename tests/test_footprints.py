"""Baseline footprints along a sampled path (planner/footprints.py), against direct recomputation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from visiwalk.planner.footprints import footprint_reach, footsteps_along, step_centres


def arc(radius: float, turn: float, count: int = 400) -> np.ndarray:
    """Rows [x, y, theta] of a circular arc turning by ``turn`` rad (negative: to the right)."""
    angles = np.linspace(0.0, turn, count)
    sign = math.copysign(1.0, turn)
    x = radius * np.sin(np.abs(angles))
    y = sign * radius * (1.0 - np.cos(angles))
    return np.column_stack([x, y, angles])


@pytest.mark.parametrize("turn", [2.0, -2.0])
@pytest.mark.parametrize(("length_max", "yaw_max"), [(0.3, 0.2), (0.1, 0.5), (1.0, 0.1)])
def test_every_step_respects_both_limits_turning_left_or_right(turn, length_max, yaw_max):
    path = arc(1.0, turn)
    centres = step_centres(path, length_max, yaw_max)
    assert centres[0] == 0 and centres[-1] == len(path) - 1
    assert np.all(np.diff(centres) > 0)
    travelled = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path[:, :2], axis=0).T))])
    for first, second in zip(centres[:-1], centres[1:], strict=True):
        if second == first + 1:
            continue  # a single sample step is always allowed
        assert travelled[second] - travelled[first] <= length_max + 1e-12
        assert abs(path[second, 2] - path[first, 2]) <= yaw_max + 1e-12
    # Greedy: each step is the longest allowed, so the count is the brute-force minimum.
    per_step = min(length_max, yaw_max * 1.0)  # unit radius: 1 rad of turn is 1 m of path
    assert len(centres) - 1 == pytest.approx(math.ceil(2.0 / per_step), abs=1)


def test_footsteps_alternate_and_sit_half_the_separation_beside_the_path():
    path = arc(2.0, -1.5)
    steps = footsteps_along(path, 0.2, 0.25, 0.8)
    sides = [step.side for step in steps]
    assert sides[:2] == ["right", "left"]
    assert all(a != b for a, b in zip(sides[1:], sides[2:], strict=False))
    for step in steps:
        # The foot is 0.1 m to the left (left foot) or right of the path sample with its yaw.
        sign = 1.0 if step.side == "left" else -1.0
        centre = np.array([step.pose.x + sign * 0.1 * math.sin(step.pose.yaw),
                           step.pose.y - sign * 0.1 * math.cos(step.pose.yaw)])
        assert np.min(np.hypot(*(path[:, :2] - centre).T)) < 1e-9
    final = steps[-2:]
    assert math.isclose(math.dist(final[0].pose.xy, final[1].pose.xy), 0.2)
    assert [step.t_start for step in steps[2:]] == pytest.approx([0.8 * k for k in range(1, len(steps) - 1)])
    # Each foot lifts off when the next placement lands, except the final two: they stand to the end.
    end = 0.8 * (len(steps) - 1)
    assert [step.t_end for step in steps[:-2]] == pytest.approx([step.t_start for step in steps[1:-1]])
    assert final[0].t_end == final[1].t_end == pytest.approx(end)
    assert final[0].t_start < end and final[1].t_start < end


def test_footprint_reach_is_half_the_separation_plus_half_the_sole_diagonal():
    assert footprint_reach(0.2, 0.1, 0.3) == pytest.approx(0.15 + 0.5 * math.hypot(0.2, 0.1))


def straight(count: int = 5, spacing: float = 0.25, y: float = 0.0) -> np.ndarray:
    """Rows [x, y, 0] every ``spacing`` m along x (0.25 m: the distances are exact in binary)."""
    return np.column_stack([np.arange(count) * spacing, np.full(count, y), np.zeros(count)])


def test_a_step_of_exactly_the_length_limit_is_allowed():
    assert step_centres(straight(9), 0.5, 1.0).tolist() == [0, 2, 4, 6, 8]
    assert step_centres(straight(9), 0.49, 1.0).tolist() == list(range(9))
    assert step_centres(straight(9), 0.75, 1.0).tolist() == [0, 3, 6, 8]


def test_heading_changes_count_in_absolute_value_when_they_zigzag():
    """Heading +0.1, -0.1, +0.1, ... along x: 0.2 rad of turning per sample, 0.25 rad per step
    allowed: one sample per step (the signed sum would stay within 0.2 rad and allow any length)."""
    path = straight(7)
    path[:, 2] = 0.1 * (-1.0) ** np.arange(7)
    assert step_centres(path, 10.0, 0.25).tolist() == [0, 1, 2, 3, 4, 5, 6]
    assert step_centres(path, 10.0, 0.45).tolist() == [0, 2, 4, 6]


def test_footsteps_along_a_straight_line_by_hand():
    """0 to 1 m along y = 0.3, steps of 0.5 m, feet 0.2 m apart, period 0.8 s."""
    steps = footsteps_along(straight(5, y=0.3), 0.2, 0.5, 0.8)
    rows = [(step.index, step.side, step.pose.x, step.pose.y, step.pose.yaw, step.t_start, step.t_end)
            for step in steps]
    expected = [(0, "right", 0.0, 0.2, 0.0, 0.0, 0.0), (1, "left", 0.0, 0.4, 0.0, 0.0, 0.8),
                (2, "right", 0.5, 0.2, 0.0, 0.8, 1.6), (3, "left", 1.0, 0.4, 0.0, 1.6, 3.2),
                (4, "right", 1.0, 0.2, 0.0, 2.4, 3.2)]
    assert [row[:2] for row in rows] == [row[:2] for row in expected]
    assert np.allclose([row[2:] for row in rows], [row[2:] for row in expected], atol=1e-12)


def test_the_initial_feet_take_the_start_yaw():
    """Start yaw 1.0 rad on a path heading 0: both initial feet turned to 1.0 rad, 0.1 m either side
    of (0, 0.3) across that yaw; the later ones follow the path heading."""
    steps = footsteps_along(straight(5, y=0.3), 0.2, 0.5, 0.8, start_yaw=1.0)
    right, left = steps[0], steps[1]
    assert right.pose.yaw == left.pose.yaw == 1.0
    assert right.pose.xy == pytest.approx((0.1 * math.sin(1.0), 0.3 - 0.1 * math.cos(1.0)), abs=1e-12)
    assert left.pose.xy == pytest.approx((-0.1 * math.sin(1.0), 0.3 + 0.1 * math.cos(1.0)), abs=1e-12)
    assert [step.pose.yaw for step in steps[2:]] == [0.0, 0.0, 0.0]
    default = footsteps_along(straight(5, y=0.3), 0.2, 0.5, 0.8)
    assert default[0].pose.yaw == default[1].pose.yaw == 0.0
