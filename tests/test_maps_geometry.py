"""Map geometry against independent brute-force checks."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon

from visiwalk.maps import Map
from visiwalk.maps.geometry import conservative_buffer, outer_disk

BOUNDS = [-5.0, -5.0, 5.0, 5.0]


@st.composite
def random_obstacle(draw):
    """A convex polygon, or a non-convex star polygon, or one with a hole."""
    kind = draw(st.sampled_from(["convex", "star", "holed"]))
    cx = draw(st.floats(-3.5, 3.5))
    cy = draw(st.floats(-3.5, 3.5))
    size = draw(st.floats(0.2, 1.2))
    count = draw(st.integers(5, 9))
    angles = np.sort(np.array(draw(st.lists(st.floats(0, 2 * math.pi), min_size=count, max_size=count,
                                                unique=True))))
    if kind == "convex":
        points = np.column_stack([cx + size * np.cos(angles), cy + size * np.sin(angles)])
        polygon = shapely.convex_hull(shapely.multipoints(points))
    else:
        radii = np.array(draw(st.lists(st.floats(0.3, 1.0), min_size=count, max_size=count))) * size
        points = np.column_stack([cx + radii * np.cos(angles), cy + radii * np.sin(angles)])
        polygon = Polygon(points)
        if not polygon.is_valid:
            polygon = shapely.convex_hull(polygon)
        if kind == "holed":
            hole = Point(cx, cy).buffer(0.2 * size, quad_segs=3)
            if polygon.contains(hole.buffer(0.01)):
                polygon = polygon.difference(hole)
    return polygon


def build(obstacles, landmark, radius=0.25, range_max=20.0):
    document = {
        "schema_version": 1,
        "bounds": BOUNDS,
        "robot": {"radius": radius},
        "landmarks": [{"name": "L", "position": list(landmark), "range_min": 0.3, "range_max": range_max}],
        "obstacles": [
            {
                "type": "polygon",
                "points": [list(p) for p in polygon.exterior.coords[:-1]],
                "holes": [[list(p) for p in ring.coords[:-1]] for ring in polygon.interiors],
            }
            for polygon in obstacles
        ],
    }
    return Map.from_dict(document)


def disjoint_obstacles(obstacles, landmark):
    kept = []
    for polygon in obstacles:
        if polygon.area < 1e-3 or polygon.distance(Point(landmark)) < 0.05:
            continue
        if polygon.geom_type != "Polygon" or not polygon.is_valid:
            continue
        kept.append(polygon)
    return kept


# Hand cases first: a mutation run (pytest -x) stops at the first failure.
def test_inner_disk_has_its_vertices_on_the_circle_and_a_vanishing_buffer_keeps_the_shape():
    """Hand cases: the 16-gon of inner_disk has every vertex at exactly r; a box buffered by 1e-18 m
    (which GEOS turns into an empty polygon) is kept whole."""
    from visiwalk.maps.geometry import inner_disk

    vertices = np.asarray(inner_disk((0.5, -1.0), 0.3, 4).exterior.coords)[:-1]
    assert len(vertices) == 16
    np.testing.assert_allclose(np.hypot(vertices[:, 0] - 0.5, vertices[:, 1] + 1.0), 0.3, rtol=1e-12)
    block = shapely.box(-0.5, -0.25, 1.0, 0.5)
    kept = conservative_buffer(block, 1e-18)
    assert kept.covers(block) and kept.area == pytest.approx(block.area, rel=1e-12)


def test_outward_radius_is_the_hand_computed_vertex_radius():
    """R = r / cos(pi / (4 q)): the edge midpoints of the 4q-gon at distance exactly r."""
    from visiwalk.maps.geometry import outward_radius

    assert outward_radius(1.0, 4) == pytest.approx(1.0 / math.cos(math.pi / 16), rel=1e-15)
    assert outward_radius(0.3) == pytest.approx(0.3 / math.cos(math.pi / 64), rel=1e-15)
    disk = outer_disk((0.5, -1.0), 0.3, 4)
    vertices = np.asarray(disk.exterior.coords)[:-1]
    assert len(vertices) == 16
    midpoints = 0.5 * (vertices + np.roll(vertices, -1, axis=0))
    np.testing.assert_allclose(np.hypot(midpoints[:, 0] - 0.5, midpoints[:, 1] + 1.0), 0.3, rtol=1e-9)


@pytest.mark.parametrize("point", [(1.0, 0.5), (5.0, 2.5), (0.5, 2.9), (5.9, 0.1), (3.0, 1.5)])
def test_farthest_corner_distance_is_the_largest_of_the_four(point):
    """Bounds [0, 6] x [0, 3]; the oracle is the largest of the four corner distances, each written out."""
    from visiwalk.maps.geometry import farthest_corner_distance

    x, y = point
    expected = max(math.hypot(x - 0, y - 0), math.hypot(x - 6, y - 0), math.hypot(x - 0, y - 3),
                   math.hypot(x - 6, y - 3))
    assert farthest_corner_distance(point, (0.0, 0.0, 6.0, 3.0)) == pytest.approx(expected, rel=1e-15)


def test_sees_and_shadow_agree_with_line_of_sight_on_a_fixed_scene():
    """A fast deterministic twin of the random test below: a grid of points around two boxes."""
    boxes = [Polygon([(1, -1), (2, -1), (2, 1), (1, 1)]), Polygon([(-3, 2), (-2, 2), (-2, 3), (-3, 3)])]
    world = build(boxes, (0.0, 0.0), range_max=6.0)
    union = shapely.union_all(boxes)
    axis = np.linspace(-4.9, 4.9, 23)
    points = np.array([(x, y) for x in axis for y in axis])
    lines = shapely.linestrings(np.stack([np.zeros_like(points), points], axis=1))
    hidden = shapely.intersects(union, lines)
    distance = np.hypot(points[:, 0], points[:, 1])
    expected = ~hidden & (distance >= 0.3) & (distance <= 6.0)
    assert hidden.sum() > 20 and expected.sum() > 100
    assert np.array_equal(world.sees("L", points), expected)
    shadow = world.shadow("L")
    near = shapely.distance(shadow.boundary, shapely.points(points)) < 1e-6
    assert np.array_equal(shapely.contains_xy(shadow, points[:, 0], points[:, 1])[~near], hidden[~near])


def test_is_free_any_is_free_for_at_least_one_landmark():
    """Two landmarks on either side of a wall: each side is free for one of them only."""
    document = {
        "schema_version": 1, "bounds": BOUNDS, "robot": {"radius": 0.2},
        "landmarks": [{"name": "west", "position": [-4.0, 0.0]}, {"name": "east", "position": [4.0, 0.0]}],
        "obstacles": [{"type": "rectangle", "rect": [0.0, 0.0, 0.1, 5.0]}],
    }
    world = Map.from_dict(document)
    points = np.array([[-2.0, 1.0], [2.0, -1.0], [0.0, 0.0], [-2.0, -3.0]])
    west, east = world.is_free("west", points), world.is_free("east", points)
    assert west.tolist() == [True, False, False, True] and east.tolist() == [False, True, False, False]
    assert world.is_free_any(points).tolist() == [True, True, False, True]
    assert world.is_free_any(np.array([2.0, -1.0])) is True


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    obstacles=st.lists(random_obstacle(), min_size=1, max_size=5),
    landmark=st.tuples(st.floats(-4.5, 4.5), st.floats(-4.5, 4.5)),
    seed=st.integers(0, 2**31),
)
def test_shadow_matches_brute_force_line_of_sight(obstacles, landmark, seed):
    obstacles = disjoint_obstacles(obstacles, landmark)
    if not obstacles:
        return
    world = build(obstacles, landmark)
    union = shapely.union_all(obstacles)
    shadow = world.shadow("L")
    rng = np.random.default_rng(seed)
    points = rng.uniform(BOUNDS[:2], BOUNDS[2:], size=(300, 2))
    boundary_distance = shapely.distance(shadow.boundary, shapely.points(points))
    for point, distance in zip(points, boundary_distance, strict=True):
        if distance < 1e-6:
            continue  # on the shadow border: either answer is right
        hidden = LineString([landmark, point]).intersects(union)
        assert hidden == shadow.contains(Point(point)), (landmark, point)
        assert world.sees("L", point) == (not hidden and 0.3 <= math.dist(landmark, point) <= 20.0)


@settings(max_examples=30, deadline=None)
@given(
    obstacles=st.lists(random_obstacle(), min_size=1, max_size=4),
    radius=st.floats(0.05, 0.6),
    seed=st.integers(0, 2**31),
)
def test_inflation_is_conservative(obstacles, radius, seed):
    landmark = (4.8, 4.8)
    obstacles = disjoint_obstacles(obstacles, landmark)
    if not obstacles:
        return
    world = build(obstacles, landmark, radius=radius)
    union = shapely.union_all(obstacles)
    rng = np.random.default_rng(seed)
    # Points sampled in a band of width `radius` around the obstacles.
    band = union.buffer(radius * 1.05).difference(union)
    xmin, ymin, xmax, ymax = band.bounds
    points = rng.uniform([xmin, ymin], [xmax, ymax], size=(4000, 2))
    distance = shapely.distance(union, shapely.points(points))
    close = points[distance < radius]
    assert len(close) > 0
    wrongly_free = close[world.is_free("L", close)]
    assert len(wrongly_free) == 0, (union.wkt, radius, wrongly_free[:3].tolist())
    assert not np.any(world.is_free_any(close))


def test_free_space_excludes_shadow_range_and_keep_out():
    world = build([Polygon([(1, -1), (2, -1), (2, 1), (1, 1)])], (0.0, 0.0), radius=0.2, range_max=4.0)
    assert world.is_free("L", (-1.0, 0.5))
    assert not world.is_free("L", (3.0, 0.0))  # behind the box
    assert not world.is_free("L", (-4.5, 0.0))  # out of range
    assert not world.is_free("L", (0.1, 0.1))  # keep-out disk max(range_min=0.3, r=0.2)
    assert not world.is_free("L", (0.0, 4.95))  # robot disk would leave the bounds
    points = np.array([[-1.0, 0.5], [3.0, 0.0]])
    assert world.is_free(0, points).tolist() == [True, False]


def test_conservative_buffer_contains_true_disk_sum():
    square = Polygon([(0, 0), (1, 0), (1, 1), (0, 1)])
    inflated = conservative_buffer(square, 0.25)
    angles = np.linspace(0, 2 * math.pi, 2000)
    ring = np.column_stack([1 + 0.25 * np.cos(angles), 1 + 0.25 * np.sin(angles)])
    assert inflated.covers(shapely.multipoints(ring))
    assert square.buffer(0.25).covers(shapely.multipoints(ring)) is False  # shapely's own falls short
    disk = outer_disk((0, 0), 1.0)
    assert disk.covers(shapely.multipoints(np.column_stack([np.cos(angles), np.sin(angles)])))


def test_segment_free_is_exact_not_sampled():
    # A thin wall crossed by the segment between two samples 1 m apart.
    wall = Polygon([(0.0, -2.0), (0.001, -2.0), (0.001, 2.0), (0.0, 2.0)])
    world = build([wall], (-4.0, 4.5), radius=0.01)
    assert not world.segment_free("L", (-1.0, 0.0), (1.0, 0.0))
    assert world.segment_free("L", (-3.0, 3.0), (-1.0, 3.0))


def test_feet_collide_backends_agree_and_detect_inside():
    box = Polygon([(0, 0), (2, 0), (2, 2), (0, 2)])
    world = build([box], (-4.0, -4.0))
    rng = np.random.default_rng(3)
    poses = np.column_stack([rng.uniform(-1, 3, 800), rng.uniform(-1, 3, 800), rng.uniform(-3, 3, 800)])
    shapely_result = world.feet_collide(poses)
    fcl_result = world.feet_collide(poses, backend="fcl")
    assert np.array_equal(shapely_result, fcl_result)
    inside = world.feet_collide([[1.0, 1.0, 0.3]], backend="fcl")
    assert inside.tolist() == [True]  # solid prisms: a foot fully inside collides
    # Independent check: sole corners against the box with a margin.
    # Sole 0.2172 x 0.138 m: at yaw pi/2 its length is along y.
    near = world.feet_collide([[-0.5, 1.0, 0.0], [1.0, 2.1, math.pi / 2], [1.0, 2.05, 0.0],
                               [1.0, 2.08, 0.0]])
    assert near.tolist() == [False, True, True, False]


def test_buffer_boundary_never_closer_than_radius_on_many_star_polygons():
    # GEOS simplifies buffer input by 1 % of the distance; shallow concavities
    # of star polygons exposed a 0.15 % shortfall before we compensated it.
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(600):
        count = rng.integers(5, 10)
        angles = np.sort(rng.uniform(0, 2 * math.pi, count))
        radii = rng.uniform(0.3, 1.0, count) * rng.uniform(0.2, 1.2)
        polygon = Polygon(np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]))
        if not polygon.is_valid:
            continue
        radius = rng.uniform(0.05, 0.6)
        inflated = conservative_buffer(polygon, radius)
        assert shapely.distance(polygon, inflated.exterior) >= radius
        checked += 1
    assert checked > 300


def test_shadow_of_an_edge_seen_from_very_close():
    # The landmark is 6 cm from a long edge that it sees under 111 degrees: split by
    # length, one piece spanned 62 degrees and its far chord missed hidden points.
    obstacle = Polygon([(1.0625, 0.0), (-0.4421560138313388, 0.9661285160022868),
                        (0.0751582767719343, 1.0598384232668079), (0.517107771933336, 0.928173368615013),
                        (0.5740711999848985, 0.89406292135839)])
    landmark = (0.5, 1.0)
    world = build([obstacle], landmark)
    rng = np.random.default_rng(5)
    points = np.vstack([rng.uniform(BOUNDS[:2], BOUNDS[2:], size=(3000, 2)), [[-4.59026476, -4.83472364]]])
    shadow = world.shadow("L")
    for point in points:
        if shapely.distance(shadow.boundary, Point(point)) < 1e-6:
            continue
        assert LineString([landmark, point]).intersects(obstacle) == shadow.contains(Point(point)), point


# ------------------------------------------------------- far corners of the map
def one_box_scene(rng):
    """A landmark and one rotated box on the way to the map corner farthest from it."""
    bounds = (0.0, 0.0, rng.uniform(6.0, 14.0), rng.uniform(4.0, 10.0))
    landmark = rng.uniform([0.5, 0.5], [bounds[2] - 0.5, bounds[3] - 0.5])
    corners = np.array([[bounds[0], bounds[1]], [bounds[0], bounds[3]], [bounds[2], bounds[1]],
                        [bounds[2], bounds[3]]])
    corner = corners[np.argmax(np.hypot(*(corners - landmark).T))]
    centre = landmark + rng.uniform(0.25, 0.6) * (corner - landmark)
    half = rng.uniform(0.2, 1.0, size=2)
    yaw = rng.uniform(0.0, math.pi)
    local = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * half
    rotation = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    box = Polygon(centre + local @ rotation.T)
    box = box.intersection(shapely.box(*bounds).buffer(-0.05))
    return bounds, landmark, corner, box


def test_shadow_is_exact_near_the_far_corner_of_the_map():
    """Brute-force line of sight at points within 0.4 m of the corner farthest from the landmark.

    There the shadow's far chords are longest; a far point placed at the
    reach without the correction for the chord's sag between two rays leaves
    hidden points outside the shadow.
    """
    rng = np.random.default_rng(20150)
    hidden_checked = 0
    for _ in range(120):
        bounds, landmark, corner, box = one_box_scene(rng)
        if box.is_empty or box.geom_type != "Polygon" or box.distance(Point(landmark)) < 0.1:
            continue
        document = {"schema_version": 1, "bounds": list(bounds), "robot": {"radius": 0.1},
                    "landmarks": [{"name": "L", "position": landmark.tolist()}],
                    "obstacles": [{"type": "polygon", "points": [list(p) for p in box.exterior.coords[:-1]]}]}
        world = Map.from_dict(document)
        shadow = world.shadow("L")
        inward = np.sign(np.array([bounds[2] / 2, bounds[3] / 2]) - corner)
        points = corner + inward * rng.uniform(0.0, 0.4, size=(60, 2))
        hidden = shapely.intersects(box, shapely.linestrings(
            np.stack([np.broadcast_to(landmark, points.shape), points], axis=1)))
        contained = shapely.contains_xy(shadow, points[:, 0], points[:, 1])
        near_border = shapely.distance(shadow.boundary, shapely.points(points)) < 1e-6
        assert np.array_equal(hidden[~near_border], contained[~near_border]), (bounds, landmark.tolist())
        hidden_checked += int(np.count_nonzero(hidden & ~near_border))
    assert hidden_checked > 500  # the scenes do hide the corner


# ------------------------------------------------- soles against every obstacle type
def sole_polygon(x, y, yaw, length, width):
    """The sole rectangle, from its own formula (not maps.types.sole_corners)."""
    ux, uy = math.cos(yaw), math.sin(yaw)
    corners = [(x + sx * length / 2 * ux - sy * width / 2 * uy,
                y + sx * length / 2 * uy + sy * width / 2 * ux)
               for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
    return Polygon(corners)


def test_feet_collide_with_every_obstacle_type_on_both_backends():
    """Sole rectangles near a polygon, a rotated rectangle, a circle and the map border.

    Oracle: exact distances between an independently built sole and the true
    obstacle shapes (the circle as a true disk); poses within 3 mm of contact
    are skipped, every other one must agree with both backends.
    """
    document = {
        "schema_version": 1, "bounds": [0.0, 0.0, 6.0, 3.0], "robot": {"radius": 0.2},
        "landmarks": [{"name": "L", "position": [5.8, 2.8]}],
        "obstacles": [
            {"type": "polygon", "points": [[0.8, 0.8], [1.8, 1.0], [1.1, 2.0]]},
            {"type": "rectangle", "rect": [3.0, 1.5, 0.5, 0.2], "yaw_deg": 30},
            {"type": "circle", "center": [4.7, 1.5], "radius": 0.35},
        ],
    }
    world = Map.from_dict(document)
    length, width = world.robot.foot_length, world.robot.foot_width
    triangle = Polygon([(0.8, 0.8), (1.8, 1.0), (1.1, 2.0)])
    yaw = math.radians(30)
    rotation = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    rectangle = Polygon(np.array([3.0, 1.5]) + np.array([[0.5, 0.2], [-0.5, 0.2], [-0.5, -0.2], [0.5, -0.2]])
                        @ rotation.T)
    circle_centre, circle_radius = Point(4.7, 1.5), 0.35
    inner_bounds = shapely.box(0.0, 0.0, 6.0, 3.0)
    rng = np.random.default_rng(11)
    poses = np.column_stack([rng.uniform(-0.1, 6.1, 3000), rng.uniform(-0.1, 3.1, 3000),
                             rng.uniform(-math.pi, math.pi, 3000)])
    margin = 0.003
    obstacles = {"polygon": triangle, "rectangle": rectangle}
    expected, decided = [], []
    touched = {"polygon": 0, "rectangle": 0, "circle": 0, "border": 0}
    for x, y, heading in poses:
        sole = sole_polygon(x, y, heading, length, width)
        shrunk, grown = sole.buffer(-margin), sole.buffer(margin)
        circle_gap = sole.distance(circle_centre) - circle_radius
        hits = {kind: shrunk.intersects(shape) for kind, shape in obstacles.items()}
        hits["circle"] = circle_gap < -margin
        hits["border"] = not inner_bounds.contains(shrunk)
        clear = (all(sole.distance(shape) > margin for shape in obstacles.values())
                 and circle_gap > margin and inner_bounds.contains(grown))
        for kind, hit in hits.items():
            touched[kind] += int(hit)
        expected.append(any(hits.values()))
        decided.append(any(hits.values()) or clear)
    decided = np.array(decided)
    expected = np.array(expected)
    assert all(count >= 20 for count in touched.values()), touched
    assert np.count_nonzero(decided & ~expected) > 500
    for backend in ("shapely", "fcl"):
        result = world.feet_collide(poses, backend=backend)
        wrong = np.flatnonzero(decided & (result != expected))
        assert len(wrong) == 0, (backend, poses[wrong[:3]].tolist())


def test_feet_collide_with_a_mesh_obstacle_on_both_backends():
    world = Map.from_dict(
        {"schema_version": 1, "bounds": [0.0, 0.0, 8.0, 6.0], "robot": {"radius": 0.3},
         "landmarks": [{"name": "L", "position": [0.3, 5.5]}],
         "obstacles": [{"type": "mesh", "file": "kitchen.obj", "height": 0.5}]},
        base_dir=Path(__file__).parents[1] / "maps" / "examples")
    furniture = world.obstacle_geometry
    rng = np.random.default_rng(5)
    minx, miny, maxx, maxy = furniture.bounds
    poses = np.column_stack([rng.uniform(minx - 0.3, maxx + 0.3, 600),
                             rng.uniform(miny - 0.3, maxy + 0.3, 600), rng.uniform(-math.pi, math.pi, 600)])
    soles = [sole_polygon(x, y, yaw, world.robot.foot_length, world.robot.foot_width) for x, y, yaw in poses]
    inside = np.array([sole.buffer(-0.003).intersects(furniture) for sole in soles])
    apart = np.array([sole.distance(furniture) > 0.003 for sole in soles])
    assert inside.sum() > 100 and apart.sum() > 100
    for backend in ("shapely", "fcl"):
        result = world.feet_collide(poses, backend=backend)
        assert result[inside].all() and not result[apart].any(), backend


def test_segment_free_checks_the_middle_of_the_segment_not_only_its_ends():
    """Both ends free for the landmark, the middle crosses an obstacle's inflation or its shadow."""
    box = Polygon([(-0.2, -0.2), (0.2, -0.2), (0.2, 0.2), (-0.2, 0.2)])
    world = build([box], (-4.0, 0.0), radius=0.2)
    assert world.is_free("L", (0.0, 1.0)) and world.is_free("L", (0.0, -1.0))
    assert not world.segment_free("L", (0.0, 1.0), (0.0, -1.0))  # through the box
    assert world.is_free("L", (1.5, 0.9)) and world.is_free("L", (1.5, -0.9))
    assert not world.segment_free("L", (1.5, 0.9), (1.5, -0.9))  # through the shadow behind it
    assert world.segment_free("L", (-2.0, 1.0), (-2.0, -1.0))


@pytest.mark.parametrize("distance", [0.29, 0.31, 3.99, 4.01])
def test_sees_tests_both_ends_of_the_range(distance):
    world = build([Polygon([(3, 3), (4, 3), (4, 4), (3, 4)])], (0.0, 0.0), range_max=4.0)
    assert world.sees("L", (-distance, 0.0)) == (0.3 <= distance <= 4.0)
    assert world.is_free("L", (-distance, 0.0)) == (0.3 < distance < 4.0 and distance > 0.3)


def test_free_space_excludes_the_range_boundary_and_keep_out_disk_exactly():
    world = build([], (0.0, 0.0), radius=0.2, range_max=4.0)
    angles = np.linspace(0, 2 * math.pi, 64, endpoint=False)
    for radius, free in ((0.29, False), (0.33, True), (3.95, True), (4.02, False)):
        points = np.column_stack([radius * np.cos(angles), radius * np.sin(angles)])
        inside = (np.abs(points) <= 5.0 - 0.2).all(axis=1)
        assert (world.is_free("L", points[inside]) == free).all(), radius


@given(st.floats(-5.0, 5.0), st.floats(-5.0, 5.0), st.floats(0.01, 3.0), st.integers(2, 16))
def test_inner_disk_lies_inside_the_circle_and_outer_disk_around_it(cx, cy, radius, segments):
    """Oracle: vertex and edge distances to the centre. Inner: vertices on the circle (so inside
    it); outer: every edge at least r away (so it holds the whole disk)."""
    from visiwalk.maps.geometry import inner_disk

    inner = inner_disk((cx, cy), radius, segments)
    vertices = np.asarray(inner.exterior.coords)
    np.testing.assert_allclose(np.hypot(vertices[:, 0] - cx, vertices[:, 1] - cy), radius, rtol=1e-9)
    assert inner.area < math.pi * radius**2
    outer = outer_disk((cx, cy), radius, segments)
    assert outer.exterior.distance(Point(cx, cy)) >= radius * (1 - 1e-9)
    assert outer.area > math.pi * radius**2


@pytest.mark.parametrize("radius", [1e-30, 1.175494351e-38, 1e-20, 1e-17, 1e-12, 0.3])
def test_conservative_buffer_never_loses_the_geometry_even_for_a_vanishing_radius(radius):
    """GEOS buffers a box by <= 1e-17 to an empty polygon; the inflated set must still hold it."""
    shapes = [shapely.box(-0.5, -0.25, 0.5, 0.25), Point(1.0, 2.0).buffer(0.5, quad_segs=4),
              Polygon([(0, 0), (2, 0), (2, 0.6), (0.6, 0.6), (0.6, 2), (0, 2)])]
    for shape in shapes:
        inflated = conservative_buffer(shape, radius)
        assert inflated.covers(shape)
        assert inflated.area >= shape.area
    from visiwalk.maps.regions import RegionBuilder

    builder = RegionBuilder([shapes[0]], (-4.0, -3.0, 4.0, 3.0), radius)
    assert builder.clearance((0.0, 1.0)) <= 0.75 - radius + 1e-9
