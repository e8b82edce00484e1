"""planner.roadmap_query on hand-made roadmaps: exact attachments and exact labelled paths.

Every roadmap here is written out by hand (a few vertices at asymmetric
positions, edges valid for chosen landmarks), so the expected polyline, the
landmark of every leg and the length are computed by hand from the picture in
each docstring; no OMPL. The graph search of the shipped maps is checked
against a textbook Dijkstra in ``tests/test_roadmap.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from visiwalk.planner.roadmap import Roadmap
from visiwalk.planner.roadmap_query import (
    SWITCH_COST,
    Attachment,
    _switches_transitive,
    attach,
    shortest_labelled_path,
)

#: v0 .. v4, asymmetric (no two at the same x or y distance from the start (0, 0)).
VERTICES = np.array([[1.0, 0.0], [3.0, 1.0], [5.0, 0.0], [3.0, -2.0], [6.5, 2.5]])


def roadmap(vertices, edges, edge_landmarks, vertex_landmarks) -> Roadmap:
    vertices = np.asarray(vertices, dtype=float)
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    return Roadmap(
        vertices=vertices, edges=edges,
        edge_lengths=np.hypot(*(vertices[edges[:, 1]] - vertices[edges[:, 0]]).T),
        edge_landmarks=np.asarray(edge_landmarks, dtype=bool).reshape(len(edges), len(vertex_landmarks[0])),
        vertex_landmarks=np.asarray(vertex_landmarks, dtype=bool),
        components=np.zeros(len(vertices), dtype=np.int64), seed=0, build_time=0.0,
        checked_motions=0, milestones=len(vertices))


def links(vertices, landmarks, point) -> Attachment:
    """Links from ``point`` to the given vertices of VERTICES, with their true lengths."""
    vertices = np.asarray(vertices, dtype=np.int64)
    return Attachment(vertices, np.asarray(landmarks, dtype=np.int64),
                      np.hypot(*(VERTICES[vertices] - np.asarray(point, dtype=float)).T))


def three_landmark_map() -> Roadmap:
    """Edges v0-v1 (landmark 0), v1-v2 (1), v3-v2 (1), v2-v4 (2); every vertex in every F_l."""
    return roadmap(VERTICES, [[0, 1], [1, 2], [2, 3], [2, 4]],
                   [[1, 0, 0], [0, 1, 0], [0, 1, 0], [0, 0, 1]], np.ones((5, 3), dtype=bool))


START, GOAL = (0.0, 0.0), (6.0, 0.0)


def test_a_switch_at_a_vertex_relabels_the_following_legs():
    """start -(0)- v0 -(0)- v1, switch 0 -> 1 at v1, v1 -(1)- v2 -(1)- goal: 1 + 2 sqrt 5 + 1 m."""
    built = three_landmark_map()
    found = shortest_labelled_path(built, START, GOAL, links([0], [0], START), links([2], [1], GOAL),
                                   switches=np.array([[1, 0, 1]]))
    assert found.points.tolist() == [[0.0, 0.0], [1.0, 0.0], [3.0, 1.0], [5.0, 0.0], [6.0, 0.0]]
    assert found.labels.tolist() == [0, 0, 1, 1]
    assert found.length == pytest.approx(2.0 + 2.0 * math.sqrt(5.0), abs=1e-12)


def test_start_links_are_weighed_by_their_length():
    """A second start link to v3 (sqrt 13 m) then v3-v2 (sqrt 8 m): 7.43 m, longer than 6.47 m
    through v0 and v1; with the link lengths ignored it would be the shorter one."""
    built = three_landmark_map()
    start_links = links([0, 3], [0, 1], START)
    found = shortest_labelled_path(built, START, GOAL, start_links, links([2], [1], GOAL),
                                   switches=np.array([[1, 0, 1]]))
    assert found.points[1].tolist() == [1.0, 0.0]
    assert found.length == pytest.approx(2.0 + 2.0 * math.sqrt(5.0), abs=1e-12)
    # Without the switch at v1 the only way is through v3.
    detour = shortest_labelled_path(built, START, GOAL, start_links, links([2], [1], GOAL))
    assert detour.points.tolist() == [[0.0, 0.0], [3.0, -2.0], [5.0, 0.0], [6.0, 0.0]]
    assert detour.labels.tolist() == [1, 1, 1]
    assert detour.length == pytest.approx(math.sqrt(13.0) + math.sqrt(8.0) + 1.0, abs=1e-12)


NON_TRANSITIVE = np.array([[1, 0, 1], [1, 1, 2]])  # at v1: 0 <-> 1 and 1 <-> 2, not 0 <-> 2


def test_the_goal_is_reached_right_after_a_switch_in_the_layered_graph():
    """Non-transitive switches (layered graph): the goal linked to v1 with landmark 1 only is reached
    by arriving at v1 with landmark 0 and switching there."""
    built = three_landmark_map()
    goal = (3.5, 3.0)
    found = shortest_labelled_path(built, START, goal, links([0], [0], START),
                                   links([1], [1], goal), switches=NON_TRANSITIVE)
    assert found.points.tolist() == [[0.0, 0.0], [1.0, 0.0], [3.0, 1.0], [3.5, 3.0]]
    assert found.labels.tolist() == [0, 0, 1]


def test_two_switches_never_chain_at_one_vertex():
    """0 -> 1 -> 2 at v1 would hand the robot from landmark 0 to 2 where only 1 was checked against
    each: with the goal linked to v1 for landmark 2 only, there is no path; a path that leaves v1
    after the first switch (v1 -(1)- v2, switch 1 -> 2 at v2, v2 -(2)- v4) is found."""
    goal = (3.5, 3.0)
    stub = roadmap(VERTICES, [[0, 1]], [[1, 0, 0]], np.ones((5, 3), dtype=bool))  # only v0 -(0)- v1
    assert shortest_labelled_path(stub, START, goal, links([0], [0], START), links([1], [2], goal),
                                  switches=NON_TRANSITIVE) is None
    # The same, with a transitive (single-pair) vertex elsewhere: still no chain at v1.
    mixed = np.vstack([NON_TRANSITIVE, [[3, 0, 1]]])
    assert shortest_labelled_path(stub, START, goal, links([0], [0], START), links([1], [2], goal),
                                  switches=mixed) is None
    # Allowed directly (0 <-> 2 at v1), the switch is taken.
    direct = shortest_labelled_path(stub, START, goal, links([0], [0], START), links([1], [2], goal),
                                    switches=np.array([[1, 0, 2]]))
    assert direct.labels.tolist() == [0, 0, 2]
    built = three_landmark_map()
    far = (7.0, 3.0)
    found = shortest_labelled_path(built, START, far, links([0], [0], START), links([4], [2], far),
                                   switches=np.vstack([NON_TRANSITIVE, [[2, 1, 2]]]))
    assert found.points.tolist() == [[0.0, 0.0], [1.0, 0.0], [3.0, 1.0], [5.0, 0.0], [6.5, 2.5],
                                     [7.0, 3.0]]
    assert found.labels.tolist() == [0, 0, 1, 2, 2]
    expected = 1.0 + 2.0 * math.sqrt(5.0) + math.hypot(1.5, 2.5) + math.hypot(0.5, 0.5)
    assert found.length == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize(("rows", "transitive"), [
    ([], True),
    ([[1, 0, 1]], True),
    ([[1, 0, 1], [1, 1, 2]], False),
    ([[1, 0, 1], [1, 1, 2], [1, 2, 0]], True),
    ([[1, 0, 1], [1, 1, 2], [3, 0, 1]], False),  # v3 complete, v1 not: not transitive
    ([[3, 0, 1], [1, 1, 0], [1, 2, 1], [1, 0, 2]], True),
])
def test_switches_are_transitive_only_when_every_vertex_is_complete(rows, transitive):
    assert _switches_transitive(np.array(rows, dtype=np.int64).reshape(-1, 3)) is transitive


def test_a_direct_segment_carries_the_first_allowed_landmark():
    built = three_landmark_map()
    found = shortest_labelled_path(built, START, GOAL, links([0], [0], START), links([2], [1], GOAL),
                                   direct_landmarks=[2, 1], switches=np.array([[1, 0, 1]]))
    assert found.points.tolist() == [[0.0, 0.0], [6.0, 0.0]]
    assert found.labels.tolist() == [2]
    assert found.length == 6.0


def test_no_path_without_a_connection():
    built = three_landmark_map()
    # The goal is linked with landmark 2 to v2, the start leaves with landmark 0: no switch allowed.
    assert shortest_labelled_path(built, START, GOAL, links([0], [0], START),
                                  links([2], [2], GOAL)) is None


# ----------------------------------------------------------------------- attach
def line_of_vertices():
    """Five vertices at 1.2, 2.3, 3.4, 4.5, 5.6 m from (0, 0) along (3, 4)/5, all in F_0 and F_1."""
    distances = np.array([1.2, 2.3, 3.4, 4.5, 5.6])
    vertices = distances[:, None] * np.array([0.6, 0.8])
    return roadmap(vertices[[3, 0, 4, 2, 1]], [], np.zeros((0, 2)), np.ones((5, 2), dtype=bool))


OPEN = shapely.box(-10.0, -10.0, 10.0, 10.0)


def test_attach_links_only_the_nearest_vertices_when_they_are_reachable():
    built = line_of_vertices()
    found = attach(built, (0.0, 0.0), [OPEN, OPEN], [0], nearest=2)
    # vertices were shuffled: index 1 is at 1.2 m, index 4 at 2.3 m
    assert sorted(found.vertices.tolist()) == [1, 4]
    order = np.argsort(found.vertices)
    assert found.lengths[order] == pytest.approx([1.2, 2.3], abs=1e-12)
    assert found.landmarks.tolist() == [0, 0]


def test_attach_tries_every_allowed_landmark_and_labels_each_link():
    """v0 (2, 1) only in F_0, v1 (-1, 3) only in F_1; F_0 is empty of vertices for the second call."""
    vertices = [[2.0, 1.0], [-1.0, 3.0]]
    built = roadmap(vertices, [], np.zeros((0, 2)), [[True, False], [False, True]])
    found = attach(built, (0.5, -1.0), [OPEN, OPEN], [0, 1])
    assert found.vertices.tolist() == [0, 1] and found.landmarks.tolist() == [0, 1]
    assert found.lengths == pytest.approx([2.5, math.hypot(1.5, 4.0)], abs=1e-12)
    only_second = roadmap(vertices, [], np.zeros((0, 2)), [[False, False], [False, True]])
    found = attach(only_second, (0.5, -1.0), [OPEN, OPEN], [0, 1])
    assert found.vertices.tolist() == [1] and found.landmarks.tolist() == [1]
    assert found.lengths == pytest.approx([math.hypot(1.5, 4.0)], abs=1e-12)


def test_switch_cost_is_tiny_and_positive():
    assert 0.0 < SWITCH_COST <= 1e-6
