"""maps.model.Map: landmark keys (names or integers, nothing else)."""

from __future__ import annotations

import numpy as np
import pytest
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
