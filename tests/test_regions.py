"""Convex free regions (maps/regions.py): never on an inflated obstacle, contain the seed, not tiny.

The oracle builds the region polygon itself, with shapely, as the intersection
of one large square per half-plane row, and measures distances to the raw
(non-inflated) obstacles: nothing of the module's geometry is reused.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from random_maps import random_scene
from shapely import affinity
from shapely.geometry import Point, Polygon, box

from visiwalk.maps import Map
from visiwalk.maps.regions import PADDING_OFFSET, RegionBuilder

BOUNDS = (-4.0, -3.0, 4.0, 3.0)


def halfplane_polygon(normals: np.ndarray, offsets: np.ndarray, far: float = 1e3) -> Polygon:
    """``{p : normals @ p <= offsets}`` intersected with a big square, built with shapely."""
    region = box(-far, -far, far, far)
    for (a, b), c in zip(normals, offsets, strict=True):
        norm = math.hypot(a, b)
        if norm == 0.0:
            assert c >= 0.0  # a padding row must be harmless
            continue
        # square of side 4 far, its near edge on the line a x + b y = c, on the side <= c
        ux, uy = a / norm, b / norm
        foot = np.array([ux, uy]) * (c / norm)
        half = box(-4.0 * far, -2.0 * far, 0.0, 2.0 * far)  # x <= 0 side of the y axis
        half = affinity.rotate(half, math.atan2(uy, ux), origin=(0.0, 0.0), use_radians=True)
        region = region.intersection(affinity.translate(half, *foot))
    return region


def obstacle(kind: int, cx: float, cy: float, size: float, yaw: float) -> Polygon:
    if kind == 0:
        shape = box(cx - size, cy - size / 2.0, cx + size, cy + size / 2.0)
    elif kind == 1:  # an L (non-convex)
        shape = Polygon([(0, 0), (2, 0), (2, 0.6), (0.6, 0.6), (0.6, 2), (0, 2)])
        shape = affinity.translate(affinity.scale(shape, size, size, origin=(0, 0)), cx, cy)
    else:
        shape = Point(cx, cy).buffer(size / 2.0, quad_segs=4)
    return affinity.rotate(shape, yaw, origin=(cx, cy), use_radians=True)


obstacles_strategy = st.lists(
    st.tuples(st.integers(0, 2), st.floats(-3.5, 3.5), st.floats(-2.5, 2.5), st.floats(0.1, 0.8),
              st.floats(-math.pi, math.pi)),
    min_size=0, max_size=7)


def check_region(builder, obstacles, seed, inflation, reach):
    raw = shapely.union_all(obstacles) if obstacles else Polygon()
    region = builder.region(seed)
    assert region.normals.shape == (builder.rows, 2) and region.offsets.shape == (builder.rows,)
    assert np.all(region.offsets[region.used:] == PADDING_OFFSET)
    polygon = halfplane_polygon(region.normals, region.offsets)
    assert not polygon.is_empty
    if not raw.is_empty:
        assert polygon.distance(raw) >= inflation - 1e-9
    xmin, ymin, xmax, ymax = BOUNDS
    inner = box(xmin + inflation, ymin + inflation, xmax - inflation, ymax - inflation)
    assert inner.buffer(1e-9).contains(polygon)
    clearance = min(raw.distance(Point(seed)) - inflation if not raw.is_empty else math.inf,
                    seed[0] - xmin - inflation, xmax - seed[0] - inflation,
                    seed[1] - ymin - inflation, ymax - seed[1] - inflation, reach)
    return polygon, clearance


# ---------------------------------------------------------------------------
# Hand cases off the axes of symmetry (batch-10 hardening).
# ---------------------------------------------------------------------------


def test_open_region_around_an_off_centre_seed_is_the_reach_box_clipped_to_the_bounds():
    """Seed (1.0, -0.5), reach 1.0, inflation 0.2 in [-4, 4] x [-3, 3]: [0, 2] x [-1.5, 0.5];
    seed (3.5, 2.6): clipped to the eroded bounds [2.5, 3.8] x [1.6, 2.8]."""
    builder = RegionBuilder([], BOUNDS, 0.2, rows=6, reach=1.0)
    assert builder.region((1.0, -0.5)).polygon().equals(box(0.0, -1.5, 2.0, 0.5))
    near_corner = builder.region((3.5, 2.6)).polygon()
    np.testing.assert_allclose(near_corner.bounds, [2.5, 1.6, 3.8, 2.8], atol=1e-12)


def test_a_map_narrower_than_the_inflation_gives_an_empty_region():
    """Bounds 1 m wide, inflation 0.6: the eroded bounds are empty along x only."""
    builder = RegionBuilder([], (0.0, 0.0, 1.0, 5.0), 0.6, rows=5, reach=1.0)
    region = builder.region((0.5, 2.5))
    assert region.polygon().is_empty
    assert not region.contains(np.array([0.5, 2.5]))


def test_regions_keep_the_strict_separation_from_the_inflated_obstacles():
    """Every obstacle row sits SEPARATION short of the inflated set, so the region never touches it."""
    from visiwalk.maps.regions import SEPARATION

    obstacles = [box(1.0, -0.6, 1.3, 0.9), Point(-0.8, 1.1).buffer(0.25), box(-1.5, -2.0, 0.5, -1.6)]
    builder = RegionBuilder(obstacles, BOUNDS, 0.2, rows=10, reach=2.5)
    for seed in ((0.1, 0.2), (-0.5, -0.3), (2.0, 0.5)):
        region = builder.region(seed)
        assert region.used > 4
        gap = builder.inflated.distance(region.polygon())
        assert SEPARATION * (1 - 1e-3) <= gap, (seed, gap)


def test_the_row_budget_is_used_in_full_before_the_box_shrinks():
    """Twelve disks around the seed need more rows than 5 - 4 = 1: one obstacle row is added, then
    the box shrinks to half-size d / sqrt 2 (d the distance to the next nearest inflated disk)."""
    ring = [Point(1.0 * math.cos(a), 1.0 * math.sin(a)).buffer(0.1)
            for a in np.linspace(0, 2 * math.pi, 12, endpoint=False)]
    builder = RegionBuilder(ring, BOUNDS, 0.1, rows=5, reach=2.0)
    region = builder.region((0.0, 0.0))
    assert region.used == 5
    np.testing.assert_allclose(np.linalg.norm(region.normals[4]), 1.0)
    half = region.offsets[1]  # the box's -x row: -x <= half
    assert half == pytest.approx(region.offsets[0]) and half == pytest.approx(region.offsets[2])
    assert 0.75 / math.sqrt(2.0) < half < 0.8 / math.sqrt(2.0)


def test_free_seed_moves_to_the_nearest_free_point():
    """A seed inside the wall [1, 1.2] x [-3, 3], 0.05 m from its left face: the nearest point at
    SEED_PUSH = 1 mm from the wall is (1 - 1e-3, y)."""
    builder = RegionBuilder([box(1.0, -3.0, 1.2, 3.0)], BOUNDS, 0.0)
    np.testing.assert_allclose(builder.free_seed((1.05, 0.3)), [1.0 - 1e-3, 0.3], atol=1e-6)
    np.testing.assert_allclose(builder.free_seed((1.17, -0.4)), [1.2 + 1e-3, -0.4], atol=1e-6)


@pytest.mark.parametrize(("offset", "expected"), [(0.3, box(0.0, 0.0, 0.3, 1.0)),
                                                  (0.8, box(0.0, 0.0, 0.8, 1.0))])
def test_clip_convex_cuts_where_the_line_is_not_at_the_middle(offset, expected):
    from visiwalk.maps.regions import clip_convex

    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    clipped = clip_convex(square, np.array([1.0, 0.0]), offset)
    assert Polygon(clipped).symmetric_difference(expected).area < 1e-12
    # the other direction: -x <= -offset keeps [offset, 1]
    other = clip_convex(square, np.array([-1.0, 0.0]), -offset)
    assert Polygon(other).symmetric_difference(box(offset, 0.0, 1.0, 1.0)).area < 1e-12


def test_free_seed_clips_each_coordinate_to_its_own_range():
    """Eroded bounds [-3.8, 3.8] x [-2.8, 2.8] (inflation 0.2, no obstacle): x and y clipped apart."""
    builder = RegionBuilder([], BOUNDS, 0.2)
    np.testing.assert_allclose(builder.free_seed((9.0, 0.5)), [3.8, 0.5])
    np.testing.assert_allclose(builder.free_seed((0.5, 9.0)), [0.5, 2.8])
    np.testing.assert_allclose(builder.free_seed((-9.0, -9.0)), [-3.8, -2.8])


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(obstacles_strategy, st.floats(-3.6, 3.6), st.floats(-2.6, 2.6), st.floats(0.0, 0.4),
       st.sampled_from([5, 6, 8, 10]))
def test_region_is_free_contains_the_seed_and_its_free_disk(specs, sx, sy, inflation, rows):
    obstacles = [obstacle(*spec) for spec in specs]
    reach = 1.5
    builder = RegionBuilder(obstacles, BOUNDS, inflation, rows=rows, reach=reach)
    seed = (sx, sy)
    raw = shapely.union_all(obstacles) if obstacles else Polygon()
    polygon, clearance = check_region(builder, obstacles, seed, inflation, reach)
    if clearance >= 0.05:  # a free seed (with room for the conservative buffer)
        assert polygon.contains(Point(seed))
        assert polygon.buffer(1e-9).contains(Point(seed).buffer(clearance / 2.0))
    elif raw.is_empty or raw.distance(Point(seed)) < inflation:
        # a seed in collision: the region is a free neighbourhood of a nearby free point
        assert polygon.area > 0.0


def test_region_grows_to_the_box_in_the_open():
    builder = RegionBuilder([], BOUNDS, 0.2, rows=6, reach=1.0)
    region = builder.region((0.0, 0.0))
    assert region.used == 4
    assert halfplane_polygon(region.normals, region.offsets).equals(box(-1, -1, 1, 1))


def test_a_wall_cuts_the_region_at_its_inflated_face():
    wall = box(1.0, -3.0, 1.2, 3.0)
    builder = RegionBuilder([wall], BOUNDS, 0.3, rows=6, reach=2.0)
    polygon = halfplane_polygon(*(lambda r: (r.normals, r.offsets))(builder.region((0.0, 0.0))))
    assert polygon.bounds[2] == pytest.approx(0.7, abs=0.01)  # 1.0 - 0.3, minus the buffer's slack
    assert polygon.bounds[2] <= 0.7


def test_the_row_budget_shrinks_the_box_and_stays_free():
    ring = [Point(1.0 * math.cos(a), 1.0 * math.sin(a)).buffer(0.1) for a in np.linspace(0, 2 * math.pi, 12,
                                                                                      endpoint=False)]
    builder = RegionBuilder(ring, BOUNDS, 0.1, rows=5, reach=2.0)
    polygon, clearance = check_region(builder, ring, (0.0, 0.0), 0.1, 2.0)
    assert polygon.contains(Point(0.0, 0.0).buffer(clearance / 2.0))


@pytest.mark.parametrize("seed", range(10))
def test_regions_on_random_maps_for_feet_and_com(seed):
    scene = random_scene(2000 + seed)
    assert scene is not None  # all ten seeds draw a scene (measured); a skip here checked nothing
    world = Map.from_dict(scene.document)
    obstacles = scene.obstacles()
    rng = np.random.default_rng(seed)
    foot = math.hypot(world.robot.foot_length, world.robot.foot_width) / 2.0
    for inflation in (foot, world.robot.radius):
        builder = RegionBuilder.for_map(world, inflation)
        raw = shapely.union_all(obstacles)
        for _ in range(10):
            x0, y0, x1, y1 = scene.document["bounds"]
            point = (rng.uniform(x0, x1), rng.uniform(y0, y1))
            region = builder.region(point)
            polygon = halfplane_polygon(region.normals, region.offsets)
            assert polygon.distance(raw) >= inflation - 1e-9
            if raw.distance(Point(point)) > inflation + 0.05 and box(x0, y0, x1, y1).buffer(
                    -inflation - 0.05).contains(Point(point)):
                assert polygon.contains(Point(point))


def test_region_polygon_and_translation_match_the_oracle():
    obstacles = [box(1.0, -0.5, 1.5, 0.5), Point(-1.0, 1.0).buffer(0.3)]
    builder = RegionBuilder(obstacles, BOUNDS, 0.2, rows=8)
    region = builder.region((0.0, 0.0))
    oracle = halfplane_polygon(region.normals, region.offsets)
    assert region.polygon().symmetric_difference(oracle).area < 1e-9
    moved = region.translated((0.3, -0.2))
    assert moved.polygon().symmetric_difference(affinity.translate(oracle, 0.3, -0.2)).area < 1e-9
    assert moved.contains(np.array([0.3, -0.2])) and not moved.contains(np.array([5.0, 5.0]))


@pytest.mark.parametrize(("offset", "area"), [(1.0, 1.0), (0.5, 0.5), (0.0, 0.0), (2.0, 1.0)])
def test_clip_convex_keeps_the_vertices_on_the_cutting_line(offset, area):
    """The unit square cut by x <= offset: at offset 1 two vertices lie on the line and stay."""
    from visiwalk.maps.regions import clip_convex

    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    clipped = clip_convex(square, np.array([1.0, 0.0]), offset)
    expected = box(0.0, 0.0, 1.0, 1.0).intersection(box(-1.0, -1.0, offset, 2.0))
    got = Polygon(clipped) if len(clipped) >= 3 else Polygon()
    assert math.isclose(got.area, area, abs_tol=1e-12) and math.isclose(expected.area, area, abs_tol=1e-12)
    if area > 0:
        assert got.symmetric_difference(expected).area < 1e-12


# ---------------------------------------------------------------------------
# Each public method on its own, against shapely (issue 15).
# ---------------------------------------------------------------------------


def test_contains_counts_the_boundary_and_honours_the_tolerance():
    builder = RegionBuilder([], BOUNDS, 0.0, rows=5, reach=1.0)
    region = builder.region((0.0, 0.0))  # the box [-1, 1]^2
    assert region.contains(np.array([1.0, 0.0]))  # on a row: inside
    assert region.contains(np.array([0.0, 0.0]))
    assert not region.contains(np.array([1.05, 0.0]))
    assert region.contains(np.array([1.05, 0.0]), tolerance=0.1)
    assert not region.contains(np.array([1.2, 0.0]), tolerance=0.1)
    assert region.contains(np.zeros((3, 4, 2))).shape == (3, 4)


def test_translated_moves_the_seed_with_the_rows():
    builder = RegionBuilder([box(1.0, -0.5, 1.5, 0.5)], BOUNDS, 0.1, rows=6)
    region = builder.region((0.0, 0.0))
    moved = region.translated((0.5, -0.25))
    np.testing.assert_allclose(moved.seed, region.seed + np.array([0.5, -0.25]))
    assert moved.contains(moved.seed) and moved.used == region.used


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"inflation": 0.1, "rows": 4}, "5 rows"), ({"inflation": -0.1}, ">= 0"),
    ({"inflation": 0.1, "margin": -0.05}, ">= 0"), ({"inflation": 0.1, "reach": 0.0}, ">= 0"),
])
def test_builder_rejects_bad_arguments(kwargs, message):
    inflation = kwargs.pop("inflation")
    with pytest.raises(ValueError, match=message):
        RegionBuilder([], BOUNDS, inflation, **kwargs)


def test_margin_adds_to_the_inflation():
    wall = box(1.0, -3.0, 1.2, 3.0)
    builder = RegionBuilder([wall], BOUNDS, 0.2, margin=0.15, rows=6, reach=3.0)
    assert builder.radius == pytest.approx(0.35)
    polygon = builder.region((0.0, 0.0)).polygon()
    assert polygon.distance(wall) >= 0.35 - 1e-9
    assert polygon.bounds[2] == pytest.approx(0.65, abs=0.01)
    assert polygon.bounds[0] == pytest.approx(-3.0, abs=1e-9)  # the reach box
    assert polygon.bounds[1] == pytest.approx(-2.65, abs=1e-9)  # the bounds eroded by 0.35


@settings(max_examples=60, deadline=None)
@given(obstacles_strategy, st.floats(-3.9, 3.9), st.floats(-2.9, 2.9), st.floats(0.0, 0.4))
def test_clearance_is_the_signed_distance_to_obstacles_and_eroded_border(specs, x, y, inflation):
    obstacles = [obstacle(*spec) for spec in specs]
    builder = RegionBuilder(obstacles, BOUNDS, inflation)
    xmin, ymin, xmax, ymax = BOUNDS
    border = min(x - xmin, xmax - x, y - ymin, ymax - y) - inflation
    raw = shapely.union_all(obstacles) if obstacles else Polygon()
    value = builder.clearance((x, y))
    if raw.is_empty:
        assert value == pytest.approx(border, abs=1e-12)
        return
    # The inflated set is a conservative buffer of the raw obstacles: compare with a slack.
    slack = 0.02 * inflation + 1e-9
    distance = raw.distance(Point(x, y)) - inflation
    if distance > slack:  # outside the inflated obstacles
        assert min(border, distance - slack) - 1e-9 <= value <= min(border, distance + slack) + 1e-9
    elif distance < -slack:  # inside: negative
        assert value < 0.0


def test_clearance_signs_and_border_on_hand_cases():
    builder = RegionBuilder([box(1.0, -0.5, 2.0, 0.5)], BOUNDS, 0.0)
    assert builder.clearance((1.5, 0.0)) == pytest.approx(-0.5)  # inside: minus the depth
    assert builder.clearance((0.0, 0.0)) == pytest.approx(1.0)
    assert builder.clearance((0.0, 2.8)) == pytest.approx(0.2)  # the top border is nearer
    assert builder.clearance((0.0, -2.7)) == pytest.approx(0.3)
    assert builder.clearance((-3.9, 0.0)) == pytest.approx(0.1)


def test_free_seed_leaves_free_points_alone_and_pushes_near_ones_out():
    wall = box(1.0, -3.0, 1.2, 3.0)
    builder = RegionBuilder([wall], BOUNDS, 0.0)
    np.testing.assert_array_equal(builder.free_seed((0.0, 0.5)), [0.0, 0.5])
    for start in ((1.0 - 2e-4, 0.0), (1.1, 0.0), (0.9995, 0.3)):
        seed = builder.free_seed(start)
        assert wall.distance(Point(*seed)) >= 1e-3 * (1 - 1e-6)
        assert math.hypot(seed[0] - start[0], seed[1] - start[1]) < 0.2
    # outside the bounds: clipped into them
    np.testing.assert_allclose(builder.free_seed((-9.0, 0.0)), [-4.0, 0.0])
