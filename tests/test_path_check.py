"""planner.path_check on hand-made paths: axis-aligned lines, paths without segments.

Companion of ``tests/test_global_planner_validity.py`` (spirals, rotations,
oblique lines, range): here the lines are parallel to an axis (their samples
differ in one coordinate only) and the degenerate path of a start equal to its
goal is checked at its one point, each next to a twin on the other side of
the condition.
"""

from __future__ import annotations

import math

import pytest
from test_global_planner_validity import PHI, hand_made, open_map

from visiwalk.maps.types import FOV, Pose2D
from visiwalk.planner.optimal_path import OptimalPath, optimal_path
from visiwalk.planner.path_check import PathChecker, path_is_valid
from visiwalk.planner.primitives import Line


def line_path(start: Pose2D, end_xy, direction: int) -> OptimalPath:
    return hand_made("S", [Line(start, math.dist(start.xy, end_xy), direction, end_xy=tuple(end_xy))])


@pytest.mark.parametrize(("start", "end", "box"), [
    (Pose2D(3.5, -0.5, math.pi), (5.5, -0.5), [4.5, -0.75, 0.1, 0.1]),         # along +x, backward
    (Pose2D(-0.4, -2.0, math.pi / 2), (-0.4, -5.0), [-0.65, -3.7, 0.1, 0.1]),  # along -y, backward
])
def test_an_axis_aligned_line_is_checked_between_its_ends(start, end, box):
    """A small box 0.25 m beside the line, clear of the sight lines to it: the robot disk
    (radius 0.2 m) on the middle of the line touches it, both ends are free."""
    path = line_path(start, end, -1)
    assert path_is_valid(open_map(), 0, path)
    blocked = open_map(obstacles=[{"type": "rectangle", "rect": box}])
    assert blocked.is_free(0, start.xy) and blocked.is_free(0, end)
    assert not path_is_valid(blocked, 0, path)


def test_a_path_without_segments_is_valid_exactly_where_its_point_is_free():
    world = open_map(obstacles=[{"type": "rectangle", "rect": [2.0, 2.0, 0.3, 0.3]}])
    checker = PathChecker(world)
    fov = FOV(PHI)
    for xy, free in (((3.0, -1.0), True), ((2.0, 2.05), False), ((0.2, 0.1), False), ((7.5, 0.0), False)):
        path = optimal_path(xy, xy, fov, (0.0, 0.0))
        assert not path.segments
        assert checker.valid(0, path) is free, xy
        assert path_is_valid(world, 0, path) is free


def test_a_path_with_spirals_is_valid_in_open_space_and_not_through_a_post_on_a_spiral():
    """S T*T S from (3, 1) to (-1, 2.5) around the landmark at the origin (phi = 45 deg): in an
    open map every sample is free and in view, so the path is valid; a post of radius 0.05 m at
    the middle sample of its first spiral (the robot disk of radius 0.2 m covers it) invalidates it."""
    path = optimal_path((3.0, 1.0), (-1.0, 2.5), FOV(PHI), (0.0, 0.0))
    kinds = [type(segment).__name__ for segment in path.segments]
    assert kinds == ["Line", "Spiral", "Rotation", "Spiral", "Line"]
    assert path_is_valid(open_map(), 0, path)
    assert PathChecker(open_map()).valid(0, path)
    spiral = path.segments[1].sample(0.01)
    x, y = spiral[len(spiral) // 2, :2]
    post = open_map(obstacles=[{"type": "circle", "center": [float(x), float(y)], "radius": 0.05}])
    assert not path_is_valid(post, 0, path)
