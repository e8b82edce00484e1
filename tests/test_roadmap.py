"""OMPL roadmap: exact edges, landmark masks, reproducibility, Dijkstra against an oracle."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest
import shapely
from conftest import EXAMPLES
from hypothesis import given, settings
from hypothesis import strategies as st

from visiwalk.maps import load_map
from visiwalk.planner import roadmap as roadmaps
from visiwalk.planner import roadmap_query


@pytest.fixture(scope="module")
def office():
    return load_map(EXAMPLES / "office.yaml").build_geometry()


def free_spaces(world):
    return [world.free_space(index) for index in range(len(world.landmarks))]


def test_milestone_count_is_fixed_and_the_roadmap_reproducible(office):
    first = roadmaps.build_roadmap(free_spaces(office), office.bounds, 600, seed=7)
    second = roadmaps.build_roadmap(free_spaces(office), office.bounds, 600, seed=7)
    other = roadmaps.build_roadmap(free_spaces(office), office.bounds, 600, seed=8)
    assert first.milestones == 600 and first.size <= 600
    assert first.size >= 590  # only edge-less milestones are missing from PlannerData
    for name in ("vertices", "edges", "edge_lengths", "edge_landmarks", "components"):
        assert np.array_equal(getattr(first, name), getattr(second, name)), name
    assert not np.array_equal(first.vertices, other.vertices)


def assert_edges_exact(world, built) -> None:
    """Every edge is valid for some landmark, and flagged edges are free, visible, in range."""
    assert built.edge_landmarks.any(axis=1).all(), "an edge valid for no landmark"
    legs = built.vertices[built.edges[:, 1]] - built.vertices[built.edges[:, 0]]
    assert np.allclose(built.edge_lengths, np.hypot(*legs.T))
    obstacles = shapely.union_all([obstacle.polygon for obstacle in world.obstacles])
    radius = world.robot.radius
    fractions = np.linspace(0.0, 1.0, 41)
    starts, ends = built.vertices[built.edges[:, 0]], built.vertices[built.edges[:, 1]]
    points = starts[:, None, :] + fractions[None, :, None] * (ends - starts)[:, None, :]
    flat = points.reshape(-1, 2)
    assert shapely.distance(obstacles, shapely.points(flat)).min() >= radius - 1e-9
    for landmark, spec in enumerate(world.landmarks):
        flagged = points[built.edge_landmarks[:, landmark]].reshape(-1, 2)
        sight = shapely.linestrings(
            np.stack([np.broadcast_to(spec.position, flagged.shape), flagged], axis=1))
        assert not shapely.intersects(obstacles, sight).any(), "edge point hidden from its landmark"
        distance = np.hypot(*(flagged - spec.position).T)
        assert distance.max() <= spec.range_max + 1e-9
        assert distance.min() >= max(spec.range_min, radius) - 1e-9


@pytest.mark.parametrize(("name", "milestones", "seed"), [("office", 400, 2), ("garcia2013", 250, 5)])
def test_graph_equals_prm_with_an_exact_per_edge_check(name, milestones, seed):
    """Oracle: PRM's rule written out (each milestone, in sampling order, tries its k nearest
    earlier milestones; an edge exists iff the segment lies in some F_l), brute force."""
    world = load_map(EXAMPLES / f"{name}.yaml").build_geometry()
    spaces = free_spaces(world)
    built = roadmaps.build_roadmap(spaces, world.bounds, milestones, seed=seed, neighbors=6)
    for space in spaces:
        shapely.prepare(space)
    points = roadmaps.sample_free_points(spaces, world.bounds, milestones + roadmaps.SPARE_SAMPLES,
                                         np.random.default_rng(seed))[:built.milestones]
    expected = set()
    tried = 0
    for index in range(1, len(points)):
        distance = np.hypot(*(points[:index] - points[index]).T)
        for other in np.argsort(distance, kind="stable")[:6]:
            tried += 1
            segment = shapely.LineString([points[other], points[index]])
            if any(space.covers(segment) for space in spaces):
                expected.add(frozenset({tuple(points[other]), tuple(points[index])}))
    found = {frozenset({tuple(built.vertices[i]), tuple(built.vertices[j])}) for i, j in built.edges}
    assert found == expected
    assert built.checked_motions == tried
    assert len(expected) > 3 * milestones  # the oracle is not vacuous
    # Vertices without edges are not kept; the components are the graph's.
    assert {tuple(point) for pair in expected for point in pair} == {tuple(v) for v in built.vertices}
    parent = list(range(built.size))

    def root(vertex):
        while parent[vertex] != vertex:
            vertex = parent[vertex]
        return vertex

    for i, j in built.edges:
        parent[root(i)] = root(j)
    roots = np.array([root(vertex) for vertex in range(built.size)])
    pairs = {(int(a), int(b)) for a, b in zip(roots, built.components, strict=True)}
    assert len(pairs) == len(set(roots.tolist())) == len(set(built.components.tolist()))


def test_every_edge_lies_in_the_free_space_of_its_landmarks(office):
    built = roadmaps.build_roadmap(free_spaces(office), office.bounds, 300, seed=1)
    assert len(built.edges) > 300
    assert_edges_exact(office, built)


def test_edges_across_a_thin_shadow_are_not_flagged_for_its_landmark():
    from visiwalk.maps import Map

    world = Map.from_dict({
        "schema_version": 1, "name": "pillar", "bounds": [0, 0, 8, 4],
        "robot": {"radius": 0.2}, "sensor": {"fov_half_angle_deg": 45},
        "landmarks": [{"name": "behind", "position": [0.5, 2.0]},
                      {"name": "above", "position": [6.0, 3.9]}],
        "obstacles": [{"type": "circle", "center": [2.0, 2.0], "radius": 0.05}], "queries": [],
    }).build_geometry()
    built = roadmaps.build_roadmap(free_spaces(world), world.bounds, 300, seed=4)
    both = built.vertex_landmarks[built.edges[:, 0], 0] & built.vertex_landmarks[built.edges[:, 1], 0]
    crossing = both & ~built.edge_landmarks[:, 0]
    assert crossing.sum() > 0, "the scene must have edges with free ends that cross the shadow"
    assert_edges_exact(world, built)


def test_no_edge_crosses_a_wall():
    from visiwalk.maps import Map

    world = Map.from_dict({
        "schema_version": 1, "name": "rooms", "bounds": [0, 0, 8, 4],
        "robot": {"radius": 0.25}, "sensor": {"fov_half_angle_deg": 45},
        "landmarks": [{"name": "a", "position": [1.0, 3.8]}, {"name": "b", "position": [7.0, 3.8]}],
        "obstacles": [{"type": "rectangle", "rect": [4.0, 2.0, 0.05, 2.0]}], "queries": [],
    }).build_geometry()
    built = roadmaps.build_roadmap(free_spaces(world), world.bounds, 400, seed=3)
    sides = built.vertices[:, 0] > 4.0
    assert sides.any() and (~sides).any()
    assert not np.any(sides[built.edges[:, 0]] != sides[built.edges[:, 1]])
    assert len(set(built.components[sides]) & set(built.components[~sides])) == 0


def test_an_empty_free_space_gives_an_empty_roadmap():
    built = roadmaps.build_roadmap([shapely.Polygon()], (0, 0, 1, 1), 50, seed=0)
    assert built.size == 0 and len(built.edges) == 0


def test_attachments_are_free_segments_to_nearby_vertices(office):
    spaces = free_spaces(office)
    built = roadmaps.build_roadmap(spaces, office.bounds, 400, seed=2)
    point = np.array([1.5, 4.0])
    links = roadmap_query.attach(built, point, spaces, [0, 1])
    assert len(links) > 0
    for vertex, landmark in zip(links.vertices, links.landmarks, strict=True):
        assert office.segment_free(int(landmark), point, built.vertices[vertex])
    distances = np.hypot(*(built.vertices - point).T)
    assert links.lengths == pytest.approx(distances[links.vertices])
    assert links.lengths.min() <= np.sort(distances)[15] + 1e-12


def oracle_shortest(built, start_links, goal_links, switches):
    """Textbook Dijkstra with a heap on the (vertex, landmark) graph, written independently."""
    adjacency: dict = {}

    def link(u, v, w):
        adjacency.setdefault(u, []).append((v, w))
        adjacency.setdefault(v, []).append((u, w))

    for (i, j), length, mask in zip(built.edges, built.edge_lengths, built.edge_landmarks, strict=True):
        for landmark in np.flatnonzero(mask):
            link((int(i), int(landmark)), (int(j), int(landmark)), float(length))
    for vertex, a, b in switches:
        link((int(vertex), int(a)), (int(vertex), int(b)), roadmap_query.SWITCH_COST)
    for vertex, landmark, length in zip(start_links.vertices, start_links.landmarks, start_links.lengths,
                                        strict=True):
        link("start", (int(vertex), int(landmark)), float(length))
    for vertex, landmark, length in zip(goal_links.vertices, goal_links.landmarks, goal_links.lengths,
                                        strict=True):
        link((int(vertex), int(landmark)), "goal", float(length))
    best = {"start": 0.0}
    heap = [(0.0, 0, "start")]
    counter = 1
    while heap:
        distance, _, node = heapq.heappop(heap)
        if node == "goal":
            return distance
        if distance > best.get(node, math.inf):
            continue
        for other, weight in adjacency.get(node, []):
            if distance + weight < best.get(other, math.inf):
                best[other] = distance + weight
                heapq.heappush(heap, (distance + weight, counter, other))
                counter += 1
    return math.inf


@pytest.fixture(scope="module")
def corridor():
    return load_map(EXAMPLES / "corridor.yaml").build_geometry()


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 10_000), start=st.integers(0, 10_000), goal=st.integers(0, 10_000),
       which=st.sampled_from(["office", "corridor"]), forced=st.booleans())
def test_dijkstra_matches_an_independent_oracle(office, corridor, seed, start, goal, which, forced):
    world = office if which == "office" else corridor
    spaces = free_spaces(world)
    built = roadmaps.build_roadmap(spaces, world.bounds, 250, seed=seed)
    start_xy = built.vertices[start % built.size]
    goal_xy = built.vertices[goal % built.size]
    # forced: leave with landmark 0 and arrive with landmark 1, so the path must switch.
    start_links = roadmap_query.attach(built, start_xy, spaces, [0] if forced else [0, 1])
    goal_links = roadmap_query.attach(built, goal_xy, spaces, [1] if forced else [0, 1])
    switches = np.array([(v, 0, 1) for v in range(built.size) if built.vertex_landmarks[v].all()],
                        dtype=np.int64).reshape(-1, 3)
    found = roadmap_query.shortest_labelled_path(built, start_xy, goal_xy, start_links, goal_links,
                                            switches=switches)
    expected = oracle_shortest(built, start_links, goal_links, switches)
    if found is None:
        assert expected == math.inf
        return
    switch_count = int(np.count_nonzero(found.labels[1:] != found.labels[:-1]))
    cost = found.length + switch_count * roadmap_query.SWITCH_COST
    # The oracle is a lower bound; the search is optimal up to the SWITCH_COST floor it puts on the
    # start and goal links (csgraph drops zero weights: a start or goal on a vertex costs 1e-6 m),
    # e.g. seed 257, office, vertices 0 -> 105: a path 5.4e-8 m longer that avoids a zero link.
    assert cost >= expected - 1e-9 * (1.0 + expected)
    assert cost <= expected + 2.0 * roadmap_query.SWITCH_COST + 1e-9 * (1.0 + expected)
    assert np.allclose(found.points[0], start_xy) and np.allclose(found.points[-1], goal_xy)
    if forced:
        assert found.labels[0] == 0 and found.labels[-1] == 1
    for (a, b), label in zip(zip(found.points[:-1], found.points[1:], strict=True), found.labels,
                             strict=True):
        if np.any(a != b):
            assert world.segment_free(int(label), a, b), "a leg outside its landmark's free space"


def test_attach_falls_back_to_every_vertex_when_the_nearest_are_hidden():
    """Sixteen vertices just behind a wall are nearest; only farther ones are reachable."""
    free = shapely.box(-5.0, -5.0, 5.0, 5.0).difference(shapely.box(0.4, -3.0, 0.6, 3.0))
    behind = np.column_stack([np.full(16, 0.9), np.linspace(-0.75, 0.75, 16)])
    visible = np.array([[-3.0, 1.0], [-3.0, -1.0], [-3.5, 0.0], [0.0, -4.0]])
    vertices = np.vstack([behind, visible])
    count = len(vertices)
    roadmap = roadmaps.Roadmap(
        vertices=vertices, edges=np.zeros((0, 2), dtype=np.int64), edge_lengths=np.zeros(0),
        edge_landmarks=np.zeros((0, 1), dtype=bool), vertex_landmarks=np.ones((count, 1), dtype=bool),
        components=np.arange(count), seed=0, build_time=0.0, checked_motions=0, milestones=count)
    links = roadmap_query.attach(roadmap, (0.0, 0.0), [free], [0], nearest=15)
    assert sorted(links.vertices.tolist()) == [16, 17, 18, 19]
    assert np.allclose(links.lengths, np.hypot(*vertices[links.vertices].T))
    assert roadmap_query.attach(roadmap, (0.0, 0.0), [free], [], nearest=15).vertices.size == 0
