"""maps.model.Map: landmark keys (names or integers, nothing else)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from conftest import EXAMPLES


@pytest.fixture(scope="module")
def two_landmark_map():
    from visiwalk.maps import load_map

    world = load_map(EXAMPLES / "office.yaml").build_geometry()
    assert len(world.landmarks) >= 2
    return world


@pytest.mark.parametrize("key", [True, False, np.True_, 1.0, 0.0, 1.5, None, (1,)],
                         ids=repr)
def test_landmark_keys_must_be_names_or_integers(two_landmark_map, key):
    world = two_landmark_map
    point = world.landmarks[1].position
    with pytest.raises(TypeError, match="landmark key"):
        world.landmark_index(key)
    with pytest.raises(TypeError, match="landmark key"):
        world.is_free(key, (point[0] + 1.0, point[1]))
    with pytest.raises(TypeError, match="landmark key"):
        world.is_free(key, np.array([[point[0] + 1.0, point[1]]]))


def test_integer_and_name_keys_still_agree(two_landmark_map):
    world = two_landmark_map
    points = np.array([[x, y] for x in np.linspace(world.bounds[0], world.bounds[2], 9)
                       for y in np.linspace(world.bounds[1], world.bounds[3], 9)])
    for index, landmark in enumerate(world.landmarks):
        assert world.landmark_index(np.int64(index)) == index == world.landmark_index(landmark.name)
        by_name = world.is_free(landmark.name, points)
        assert np.array_equal(world.is_free(index, points), by_name)
        assert np.array_equal(world.is_free(np.int64(index), points), by_name)
        assert [world.is_free(index, (float(x), float(y))) for x, y in points] == by_name.tolist()
    with pytest.raises(KeyError):
        world.is_free(len(world.landmarks), (0.0, 0.0))
    with pytest.raises(KeyError):
        world.is_free(-1, (0.0, 0.0))


def test_clearance_is_the_distance_to_the_obstacles_themselves():
    from visiwalk.maps import Map

    world = Map.from_dict({"schema_version": 1, "bounds": [-5, -5, 5, 5], "robot": {"radius": 0.3},
                           "landmarks": [{"name": "L", "position": [-4, -4]}],
                           "obstacles": [{"type": "rectangle", "rect": [1.0, 0.0, 0.5, 0.5]}]})
    points = np.array([[-1.0, 0.0], [1.0, 2.0], [3.0, 3.5], [1.0, 0.0]])
    expected = [1.5, 1.5, np.hypot(1.5, 3.0), 0.0]
    assert np.allclose(world.clearance(points), expected, atol=1e-12)
    assert world.clearance(np.array([-1.0, 0.0])) == pytest.approx(1.5)
    empty = Map.from_dict({"schema_version": 1, "bounds": [-5, -5, 5, 5],
                           "landmarks": [{"name": "L", "position": [-4, -4]}]})
    assert np.isinf(empty.clearance(points)).all()


def test_an_index_one_past_the_last_landmark_is_a_key_error_everywhere(two_landmark_map):
    world = two_landmark_map
    count = len(world.landmarks)
    for key in (count, count + 3, -1):
        with pytest.raises(KeyError, match="no landmark with index"):
            world.landmark_index(key)
        with pytest.raises(KeyError):
            world.landmark(key)
        with pytest.raises(KeyError):
            world.free_space(key)
    assert world.landmark(count - 1) is world.landmarks[-1]


def test_a_zero_length_segment_is_free_exactly_where_its_point_is():
    from visiwalk.maps import Map

    world = Map.from_dict({"schema_version": 1, "bounds": [-5, -5, 5, 5], "robot": {"radius": 0.3},
                           "landmarks": [{"name": "L", "position": [-4, -4]}],
                           "obstacles": [{"type": "rectangle", "rect": [1.0, 0.0, 0.5, 0.5]}]})
    for point in ((1.0, 0.0), (1.6, 0.0), (4.9, 4.9), (-4.1, -4.1)):  # obstacle, inflated, border, keep-out
        assert not world.segment_free(0, point, point)
        assert not world.is_free(0, point)
    assert world.segment_free(0, (-2.0, 0.0), (-2.0, 0.0)) and world.is_free(0, (-2.0, 0.0))


def test_free_space_keeps_out_of_the_whole_keep_out_disk_and_the_border_band():
    """Oracle: distances. Points just inside the keep-out circle (every direction, between polygon
    vertices too) and just inside the robot-radius band along the border are never free; points
    just outside both (visible, far from obstacles) are."""
    from visiwalk.maps import Map

    world = Map.from_dict({"schema_version": 1, "bounds": [-5, -4, 6, 5], "robot": {"radius": 0.4},
                           "landmarks": [{"name": "L", "position": [0.5, 0.25], "range_min": 0.9}]})
    angles = np.linspace(0.0, 2.0 * np.pi, 1441)
    ring = np.column_stack([np.cos(angles), np.sin(angles)])
    centre = np.array([0.5, 0.25])
    assert not world.is_free(0, centre + 0.9 * (1.0 - 1e-5) * ring).any()
    assert world.is_free(0, centre + 0.9 * 1.01 * ring).all()
    rng = np.random.default_rng(3)
    along = rng.uniform(-3.0, 4.0, 400)
    for inset, expected in ((0.4 * (1.0 - 1e-4), False), (0.4 * 1.02, True)):
        points = np.concatenate([np.column_stack([np.full(400, -5 + inset), along]),
                                 np.column_stack([np.full(400, 6 - inset), along]),
                                 np.column_stack([along, np.full(400, -4 + inset)]),
                                 np.column_stack([along, np.full(400, 5 - inset)])])
        assert (world.is_free(0, points) == expected).all(), inset


# ------------------------------------------- range, visibility and free space vs brute force
RANGE_SCENES = [
    # (landmark position, range_min, range_max, obstacle rectangle [cx, cy, hx, hy], yaw_deg)
    ((0.0, 0.0), 0.5, 3.0, (1.5, 0.5, 0.4, 0.3), 20.0),
    ((-3.0, 2.0), 0.8, 4.5, (-1.0, 0.0, 0.6, 0.2), -50.0),
    ((2.0, -2.0), 0.4, 20.0, (0.0, 0.0, 0.5, 0.5), 10.0),  # range beyond the map: changes nothing
    ((4.0, 4.0), 0.3, 12.0, (1.0, 1.5, 0.3, 0.9), 0.0),  # range cuts off only the far corner
]


def _brute_force_sets(position, range_min, range_max, rect, yaw_deg, radius, bounds, points):
    """(visible, free, decided) from raw geometry written here, away from every border.

    visibility ignores range_min; sees does not (the caller adds it).
    """
    cx, cy, hx, hy = rect
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    obstacle = shapely.Polygon([(cx + c * u - s * v, cy + s * u + c * v)
                                for u, v in [(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)]])
    band = 0.02
    distance = np.hypot(points[:, 0] - position[0], points[:, 1] - position[1])
    sight = shapely.linestrings(np.stack([np.broadcast_to(position, points.shape), points], axis=1))
    gap = shapely.distance(obstacle, sight)
    blocked = shapely.intersects(obstacle, sight)
    clearance = shapely.distance(obstacle, shapely.points(points))
    xmin, ymin, xmax, ymax = bounds
    to_border = np.minimum.reduce([points[:, 0] - xmin, xmax - points[:, 0], points[:, 1] - ymin,
                                   ymax - points[:, 1]])
    # the shadow edges: rays through the obstacle's corners (a point on one is undecided)
    corners = np.asarray(obstacle.exterior.coords)[:4]
    relative = points - np.asarray(position)
    along = [np.abs((corner[0] - position[0]) * relative[:, 1] - (corner[1] - position[1]) * relative[:, 0])
             / np.maximum(np.hypot(*(corner - np.asarray(position))), 1e-12) for corner in corners]
    near_ray = np.min(along, axis=0) < band
    visible = ~blocked & (distance <= range_max)
    keep_out = max(range_min, radius)
    free = visible & (distance >= keep_out) & (clearance >= radius) & (to_border >= radius)
    decided = ((np.abs(distance - range_max) > band) & (np.abs(distance - keep_out) > band)
               & (np.abs(clearance - radius) > band) & (np.abs(to_border - radius) > band)
               & (blocked | (gap > band)) & ~near_ray & (to_border > band))
    decided &= np.abs(distance - range_min) > band
    return visible, free, decided


@pytest.mark.parametrize("scene", range(len(RANGE_SCENES)))
def test_range_max_visibility_and_free_space_against_brute_force(scene):
    from visiwalk.maps import Map

    position, range_min, range_max, rect, yaw_deg = RANGE_SCENES[scene]
    bounds = (-5.0, -5.0, 5.0, 5.0)
    radius = 0.25
    world = Map.from_dict({
        "schema_version": 1, "bounds": list(bounds), "robot": {"radius": radius},
        "landmarks": [{"name": "L", "position": list(position), "range_min": range_min,
                       "range_max": range_max}],
        "obstacles": [{"type": "rectangle", "rect": list(rect), "yaw_deg": yaw_deg}]})
    grid = np.linspace(-5.0, 5.0, 61)
    points = np.array([[x, y] for x in grid for y in grid])
    visible, free, decided = _brute_force_sets(position, range_min, range_max, rect, yaw_deg, radius,
                                               bounds, points)
    assert decided.mean() > 0.6 and free[decided].any() and (~visible[decided]).any()
    if range_max < 14.2:  # the range cuts part of the map: points beyond it must be decided out
        far = decided & (np.hypot(*(points - position).T) > range_max) & ~visible
        assert far.any()
    in_range = np.hypot(*(points - position).T) >= range_min
    got_visible = shapely.contains_xy(world.visibility("L"), points[:, 0], points[:, 1])
    got_sees = world.sees("L", points)
    got_free = world.is_free("L", points)
    for name, got, expected in [("visibility", got_visible, visible), ("sees", got_sees, visible & in_range),
                                ("free", got_free, free)]:
        wrong = np.flatnonzero(decided & (got != expected))
        assert wrong.size == 0, (name, points[wrong[:5]].tolist())


# ------------------------------------------------ queries, points, segments and soles (hand cases)
def _box_world(**robot):
    """Bounds [-5, 6] x [-4, 5] (not square), one box [0.5, 1.5] x [-0.5, 0.5], landmark at (-4, 3)."""
    from visiwalk.maps import Map

    return Map.from_dict({
        "schema_version": 1, "bounds": [-5, -4, 6, 5], "robot": {"radius": 0.3, **robot},
        "landmarks": [{"name": "L", "position": [-4.0, 3.0]}, {"name": "M", "position": [5.0, -3.0]}],
        "obstacles": [{"type": "rectangle", "rect": [1.0, 0.0, 0.5, 0.5]}],
        "queries": [{"name": "first", "start": [-3, 0, 0], "goal": [3, 0, 0]},
                    {"name": "second", "start": [-2, 2, 1.0], "goal": [4, -2, -1.0]}]})


def test_every_query_is_found_by_its_name():
    world = _box_world()
    assert world.query("second").goal == world.queries[1].goal
    assert world.query("first").start.x == -3.0
    with pytest.raises(KeyError, match="first, second"):
        world.query("third")


def test_one_point_as_an_array_is_tested_at_x_y_not_y_x():
    """(-2.0, 3.5) is free for L; its mirror (3.5, -2.0) lies behind the box seen from L."""
    world = _box_world()
    point = np.array([-2.0, 3.5])
    mirrored = (3.5, -2.0)  # behind the box seen from L: in its shadow
    assert world.is_free("L", (-2.0, 3.5)) is True
    assert world.is_free("L", mirrored) is False
    assert world.is_free("L", point) is True
    assert world.is_free("L", np.array(mirrored)) is False


def test_a_segment_is_free_only_when_all_of_it_is():
    world = _box_world()
    assert world.segment_free("L", (-3.0, 1.5), (-1.0, 2.5))
    # both ends free, the middle on the box (and its inflation)
    assert world.is_free("M", (1.0, 1.2)) and world.is_free("M", (1.0, -1.2))
    assert not world.segment_free("M", (1.0, 1.2), (1.0, -1.2))
    # one end free, the other in the inflated band
    assert not world.segment_free("L", (-2.0, 0.0), (0.3, 0.0))


def test_is_free_any_takes_every_landmark_not_only_the_last():
    world = _box_world()
    points = np.array([[-3.0, 2.0], [4.5, -2.0], [1.0, 0.0]])
    assert world.is_free("L", points).tolist() == [True, False, False]  # (4.5, -2) hidden from L
    assert world.is_free("M", points).tolist() == [False, True, False]  # (-3, 2) hidden from M
    assert world.is_free_any(points).tolist() == [True, True, False]
    assert world.is_free_any(np.array([-3.0, 2.0])) is True


@pytest.mark.parametrize("backend", ["shapely", "fcl"])
def test_soles_collide_on_the_box_or_across_the_border_and_nowhere_else(backend):
    """Sole 0.3 x 0.1 m. Hand cases: clear of everything; its tip 1 mm into the box; 1 mm short;
    entirely inside the box; its side 1 mm across the top border (y = 5), turned to the left."""
    world = _box_world(foot_length=0.3, foot_width=0.1)
    poses = np.array([[-2.0, 2.0, 0.3],
                      [0.5 - 0.15 + 1e-3, 0.2, 0.0],
                      [0.5 - 0.15 - 1e-3, 0.2, 0.0],
                      [1.0, 0.1, 0.7],
                      [3.0, 5.0 - 0.15 + 1e-3, math.pi / 2],
                      [3.0, 5.0 - 0.15 - 1e-3, math.pi / 2],
                      [-5.0 + 0.05 - 1e-3, 0.0, math.pi / 2]])
    expected = [False, True, False, True, True, False, True]
    assert world.feet_collide(poses, backend=backend).tolist() == expected


def test_a_map_without_obstacles_sees_every_point_in_range():
    from visiwalk.maps import Map

    world = Map.from_dict({"schema_version": 1, "bounds": [-5, -4, 6, 5],
                           "landmarks": [{"name": "L", "position": [1.0, -2.0], "range_min": 0.5,
                                          "range_max": 4.0}]})
    points = np.array([[1.0, -1.0], [4.0, 0.0], [1.2, -2.1], [5.5, 4.5], [-2.9, -2.0]])
    # distances 1, sqrt 13, 0.22, 7.9, 3.9
    assert world.sees("L", points).tolist() == [True, True, False, False, True]
    assert world.sees("L", np.array([4.0, 0.0])) is True
