"""planner.roadmap: the milestone sampler and the graph's numbering, against written-out rules.

``sample_free_points`` on disjoint free spaces in a long thin box (x != y
extents); the roadmap's vertex numbering against the rule OMPL's planner
data follows (first appearance over the kept edges: milestone by milestone in
sampling order, each one's neighbours by increasing distance, older end
first), replayed here in plain Python from the sampled milestones.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from conftest import EXAMPLES

from visiwalk.maps import load_map
from visiwalk.planner import roadmap as roadmaps

BOUNDS = (0.0, 0.0, 10.0, 1.0)
LEFT, RIGHT = shapely.box(0.0, 0.0, 2.0, 1.0), shapely.box(7.0, 0.0, 10.0, 1.0)


def test_samples_are_uniform_in_the_union_of_the_free_spaces_and_exactly_as_many_as_asked():
    points = roadmaps.sample_free_points([LEFT, RIGHT], BOUNDS, 300, np.random.default_rng(5))
    assert points.shape == (300, 2)
    in_left = shapely.contains_xy(LEFT, points[:, 0], points[:, 1])
    in_right = shapely.contains_xy(RIGHT, points[:, 0], points[:, 1])
    assert np.all(in_left | in_right)
    # Areas 2 and 3: about 40 % and 60 % of the samples (binomial, 300 draws: +-3 sigma is +-8.5 %).
    assert 0.3 < in_left.mean() < 0.5
    assert points[:, 0].max() > 9.5 and points[:, 1].max() > 0.9 and points[:, 1].min() < 0.1
    few = roadmaps.sample_free_points([LEFT], BOUNDS, 7, np.random.default_rng(5))
    assert few.shape == (7, 2)


def test_the_validity_predicate_filters_the_samples():
    points = roadmaps.sample_free_points([LEFT, RIGHT], BOUNDS, 200, np.random.default_rng(1),
                                         validity=lambda xy: xy[:, 1] < 0.25)
    assert points.shape == (200, 2)
    assert np.all(points[:, 1] < 0.25)
    assert np.all(shapely.contains_xy(LEFT, points[:, 0], points[:, 1])
                  | shapely.contains_xy(RIGHT, points[:, 0], points[:, 1]))


@pytest.fixture(scope="module")
def office():
    """The office example and its landmarks' free spaces."""
    world = load_map(EXAMPLES / "office.yaml").build_geometry()
    return world, [world.free_space(index) for index in range(len(world.landmarks))]


def test_vertices_and_edges_are_numbered_as_ompl_lists_them(office):
    world, spaces = office
    built = roadmaps.build_roadmap(spaces, world.bounds, 150, seed=11, neighbors=5)
    assert built.landmark_count == len(spaces) == 2 and built.size > 100
    for space in spaces:
        shapely.prepare(space)
    points = roadmaps.sample_free_points(spaces, world.bounds, 150 + roadmaps.SPARE_SAMPLES,
                                         np.random.default_rng(11))[:built.milestones]
    order: list[int] = []
    for index in range(1, len(points)):
        distance = np.hypot(*(points[:index] - points[index]).T)
        for other in np.argsort(distance, kind="stable")[:5]:
            segment = shapely.LineString([points[other], points[index]])
            if any(space.covers(segment) for space in spaces):
                for vertex in (int(other), index):
                    if vertex not in order:
                        order.append(vertex)
    assert np.array_equal(built.vertices, points[order])
    assert np.all(built.edges[:, 0] < built.edges[:, 1])
    keys = built.edges[:, 0] * built.size + built.edges[:, 1]
    assert np.all(np.diff(keys) > 0), "edges in lexicographic order, each once"
    assert np.allclose(built.edge_lengths, np.hypot(*(built.vertices[built.edges[:, 1]]
                                                      - built.vertices[built.edges[:, 0]]).T), rtol=0,
                       atol=1e-15)


def test_vertex_and_edge_landmark_masks_are_the_exact_memberships(office):
    world, spaces = office
    built = roadmaps.build_roadmap(spaces, world.bounds, 120, seed=3, neighbors=6)
    segments = [shapely.LineString([built.vertices[i], built.vertices[j]]) for i, j in built.edges]
    for landmark, space in enumerate(spaces):
        inside = [space.contains(shapely.Point(*vertex)) for vertex in built.vertices]
        assert built.vertex_landmarks[:, landmark].tolist() == inside
        assert built.edge_landmarks[:, landmark].tolist() == [space.covers(item) for item in segments]
    assert built.vertex_landmarks.any(axis=1).all() and not built.vertex_landmarks.all()
    assert not built.edge_landmarks.all()
