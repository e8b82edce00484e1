"""Splitting a labelled roadmap path for the global planner's recursion.

When no optimal path between the ends of a roadmap piece is valid, the
recursion of :mod:`visiwalk.planner.global_planner` cuts the piece in two:
at its arc-length middle if all its legs carry one landmark, else at the
landmark change closest to the middle, so that both sides of the switch can
be accepted. Each half is again a :class:`visiwalk.planner.roadmap_query.LabelledPath`
(the shortest roadmap path between its ends, so it is never re-queried).
"""

from __future__ import annotations

import math

import numpy as np

from visiwalk.planner.roadmap_query import LabelledPath


def split_piece(piece: LabelledPath):
    """Split point, its landmarks, travel direction there, and the two halves.

    Args:
        piece: The roadmap piece (points and the landmark of each leg).

    Returns:
        ``(point, landmarks, tangent, left, right)``: the split point, the
        landmark(s) of the legs meeting there (two at a landmark change), the
        direction of travel at it (rad, world frame) and the two halves.
    """
    points, labels = piece.points, piece.labels
    legs = np.hypot(*np.diff(points, axis=0).T)
    cumulative = np.concatenate([[0.0], np.cumsum(legs)])
    total = cumulative[-1]
    changes = np.flatnonzero(labels[1:] != labels[:-1]) + 1
    if len(changes):
        vertex = int(changes[np.argmin(np.abs(cumulative[changes] - total / 2.0))])
        point = points[vertex].copy()
        before, after = points[vertex] - points[vertex - 1], points[vertex + 1] - points[vertex]
        tangent = math.atan2(*(after if np.hypot(*after) > 0 else before)[::-1])
        left = _piece(points[: vertex + 1], labels[:vertex])
        right = _piece(points[vertex:], labels[vertex:])
        return point, [int(labels[vertex - 1]), int(labels[vertex])], tangent, left, right
    leg = int(min(np.searchsorted(cumulative, total / 2.0, "right") - 1, len(legs) - 1))
    fraction = (total / 2.0 - cumulative[leg]) / legs[leg] if legs[leg] > 0 else 0.0
    point = points[leg] + fraction * (points[leg + 1] - points[leg])
    direction = points[leg + 1] - points[leg]
    tangent = math.atan2(direction[1], direction[0])
    left = _piece(np.vstack([points[: leg + 1], point]), labels[: leg + 1])
    right = _piece(np.vstack([point, points[leg + 1 :]]), labels[leg:])
    return point, [int(labels[leg])], tangent, left, right


def _piece(points: np.ndarray, labels: np.ndarray) -> LabelledPath:
    length = float(np.hypot(*np.diff(points, axis=0).T).sum())
    return LabelledPath(points, labels, length)
