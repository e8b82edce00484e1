"""planner.path_split.split_piece on hand-made labelled paths (hand-computed split points)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from visiwalk.planner.path_split import split_piece
from visiwalk.planner.roadmap_query import LabelledPath


def piece(points, labels) -> LabelledPath:
    points = np.asarray(points, dtype=float)
    return LabelledPath(points, np.asarray(labels), float(np.hypot(*np.diff(points, axis=0).T).sum()))


@pytest.mark.parametrize(("labels", "vertex"), [
    ([0, 1, 1, 2, 2, 2], 3),  # changes at vertices 1 (s = 1) and 3 (s = 3): the middle is s = 3
    ([0, 0, 0, 0, 0, 1], 5),  # one change, at s = 5
    ([0, 1, 1, 1, 1, 2], 1),  # changes at s = 1 and s = 5, equally far: the first one
    ([0, 0, 1, 1, 1, 1], 2),
])
def test_a_labelled_piece_is_split_at_the_label_change_nearest_its_middle(labels, vertex):
    points = [[float(i), 0.0] for i in range(7)]  # 6 unit legs along x, total 6 m
    point, landmarks, tangent, left, right = split_piece(piece(points, labels))
    assert point.tolist() == [float(vertex), 0.0]
    assert landmarks == [labels[vertex - 1], labels[vertex]]
    assert tangent == pytest.approx(0.0)
    assert left.length == pytest.approx(vertex) and right.length == pytest.approx(6 - vertex)
    assert left.labels.tolist() == labels[:vertex] and right.labels.tolist() == labels[vertex:]


def test_a_piece_with_one_label_is_split_at_its_arc_length_middle():
    # an L: 3 m along x then 1 m up along y; the middle (s = 2) lies on the first leg
    points = [[0.0, 0.0], [3.0, 0.0], [3.0, 1.0]]
    point, landmarks, tangent, left, right = split_piece(piece(points, [4, 4]))
    assert point.tolist() == pytest.approx([2.0, 0.0])
    assert landmarks == [4] and tangent == pytest.approx(0.0)
    assert left.length == pytest.approx(2.0) and right.length == pytest.approx(2.0)
    # middle on the second leg: 1 m along x then 3 m up
    point, _, tangent, left, right = split_piece(piece([[0.0, 0.0], [1.0, 0.0], [1.0, 3.0]], [4, 4]))
    assert point.tolist() == pytest.approx([1.0, 1.0]) and tangent == pytest.approx(math.pi / 2)
    assert left.points.tolist() == [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]


def _check_halves(whole, left, right, point):
    """Each half is a labelled path (one label per leg) and they join at the split point."""
    for half in (left, right):
        assert len(half.labels) == len(half.points) - 1
        assert half.length == pytest.approx(float(np.hypot(*np.diff(half.points, axis=0).T).sum()))
    assert left.points[-1].tolist() == point.tolist() == right.points[0].tolist()
    assert left.length + right.length == pytest.approx(whole.length)


def test_the_tangent_at_a_landmark_change_is_the_outgoing_leg_unless_it_is_empty():
    # 2 m along +x (landmark 0), then 3 m along +y (landmark 1): the change at (2, 0) is the middle
    whole = piece([[0.0, 0.0], [2.0, 0.0], [2.0, 1.5], [2.0, 3.0]], [0, 1, 1])
    point, landmarks, tangent, left, right = split_piece(whole)
    assert point.tolist() == [2.0, 0.0] and landmarks == [0, 1]
    assert tangent == pytest.approx(math.pi / 2)  # along the leg leaving the change
    assert left.labels.tolist() == [0] and right.labels.tolist() == [1, 1]
    _check_halves(whole, left, right, point)
    # an empty leg after the change: the incoming leg's direction (-y here)
    whole = piece([[1.0, 3.0], [1.0, 1.0], [1.0, 1.0], [0.0, 1.0]], [0, 2, 2])
    point, landmarks, tangent, left, right = split_piece(whole)
    assert point.tolist() == [1.0, 1.0] and landmarks == [0, 2]
    assert tangent == pytest.approx(-math.pi / 2)


def test_a_middle_exactly_on_a_vertex_splits_at_the_start_of_the_next_leg():
    # legs 2 m along +x then 2 m along +y: the middle s = 2 is the corner; the split leg is the second
    whole = piece([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]], [3, 3])
    point, landmarks, tangent, left, right = split_piece(whole)
    assert point.tolist() == [2.0, 0.0] and landmarks == [3]
    assert tangent == pytest.approx(math.pi / 2)
    assert left.points.tolist() == [[0.0, 0.0], [2.0, 0.0], [2.0, 0.0]]
    assert right.points.tolist() == [[2.0, 0.0], [2.0, 2.0]]
    _check_halves(whole, left, right, point)


def test_both_halves_keep_one_label_per_leg():
    # middle s = 2.5 on the second of three legs (1 m, 3 m, 1 m)
    whole = piece([[0.0, 0.0], [0.0, -1.0], [-3.0, -1.0], [-3.0, 0.0]], [7, 7, 7])
    point, landmarks, tangent, left, right = split_piece(whole)
    assert point.tolist() == pytest.approx([-1.5, -1.0]) and landmarks == [7]
    assert tangent == pytest.approx(math.pi)
    assert left.labels.tolist() == [7, 7] and right.labels.tolist() == [7, 7]
    assert np.allclose(right.points, [[-1.5, -1.0], [-3.0, -1.0], [-3.0, 0.0]])
    _check_halves(whole, left, right, point)
