"""Map geometry against independent brute-force checks."""

from __future__ import annotations

import math

import numpy as np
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
