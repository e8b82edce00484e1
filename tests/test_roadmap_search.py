"""planner.roadmap_search: the roadmap query of the global planner, on small roadmaps.

Small maps and roadmaps (a few dozen milestones, well under a second each):
the path must leave with a landmark the start allows and arrive with one the
goal allows, the direct segment start-goal is offered only when it is free for
a landmark both ends allow, and every leg lies in its landmark's free space
(checked with the map's own ``segment_free``, an exact segment test).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from lens_scene import lens_map

from visiwalk.errors import NoPathError
from visiwalk.maps.types import Pose2D
from visiwalk.planner import roadmap as roadmaps
from visiwalk.planner.coviewability import LandmarkViews
from visiwalk.planner.roadmap_search import build_map_roadmap, shortest_roadmap_path


def world_and_views(obstacles=(), fov_deg: float = 80.0, switch: str = "rotate"):
    world = lens_map(fov_deg, obstacles=obstacles).build_geometry()
    return world, LandmarkViews(world, [world.free_space(index) for index in range(2)], switch)


def assert_legs_free(world, found) -> None:
    for a, b, label in zip(found.points[:-1], found.points[1:], found.labels, strict=True):
        if np.any(a != b):
            assert world.segment_free(int(label), a, b), "a leg outside its landmark's free space"
    assert found.length == pytest.approx(float(np.hypot(*np.diff(found.points, axis=0).T).sum()))


def test_the_path_leaves_and_arrives_with_the_landmarks_each_end_allows():
    """Start and goal 1 m apart, both in F_A and F_B, the segment free for both: allowed to leave
    with A only and arrive with B only, the path cannot be the direct segment (one label)."""
    world, views = world_and_views()
    start, goal = Pose2D(-0.5, 0.5, 0.0), Pose2D(0.5, 0.5, 0.0)
    assert world.segment_free(0, start.xy, goal.xy) and world.segment_free(1, start.xy, goal.xy)
    built, found = shortest_roadmap_path(world, views, start, [0], goal, [1], size=60, seed=4, neighbors=8)
    assert found.labels[0] == 0 and found.labels[-1] == 1
    assert len(found.points) > 2
    assert found.points[0].tolist() == [-0.5, 0.5] and found.points[-1].tolist() == [0.5, 0.5]
    assert_legs_free(world, found)
    both = shortest_roadmap_path(world, views, start, [0, 1], goal, [1], size=60, seed=4, neighbors=8)[1]
    assert both.points.tolist() == [[-0.5, 0.5], [0.5, 0.5]] and both.labels.tolist() == [1]
    assert built.milestones == 60 and built.size <= 60


def test_the_direct_segment_is_not_offered_across_a_wall():
    """A wall x in [-0.05, 0.05], y in [-1.5, 0.6] between (-0.8, 0.3) and (0.8, 0.3), A and B above it:
    both ends see A, the straight segment crosses the wall, so the path goes over the top."""
    wall = {"type": "rectangle", "rect": [0.0, -0.45, 0.05, 1.05]}
    world, views = world_and_views([wall])
    start, goal = Pose2D(-0.8, 0.3, 0.0), Pose2D(0.8, 0.3, 0.0)
    assert world.is_free(0, start.xy) and world.is_free(0, goal.xy)
    assert not world.segment_free(0, start.xy, goal.xy)
    _, found = shortest_roadmap_path(world, views, start, [0, 1], goal, [0, 1], size=120, seed=2,
                                     neighbors=10)
    assert len(found.points) > 2
    assert max(point[1] for point in found.points) > 0.6 + 0.2
    assert_legs_free(world, found)


def test_an_end_that_reaches_no_vertex_is_named_in_the_error():
    world, views = world_and_views()
    start, goal = Pose2D(-0.5, 0.5, 0.0), Pose2D(0.5, 0.5, 0.0)
    for start_allowed, goal_allowed, name, pose in (([], [0], "start", start), ([0], [], "goal", goal)):
        with pytest.raises(NoPathError) as raised:
            shortest_roadmap_path(world, views, start, start_allowed, goal, goal_allowed, size=40,
                                  seed=1, neighbors=8)
        assert raised.value.reason == "no roadmap connection"
        assert raised.value.detail == (
            f"no roadmap vertex (40 milestones) is reachable from the {name}"
            f" ({pose.x:.3f}, {pose.y:.3f}) by a free straight segment")


def test_the_drawn_roadmap_is_the_planners_roadmap_of_every_landmark():
    world, views = world_and_views()
    drawn = build_map_roadmap(world, 80, seed=3, neighbors=4)
    same = roadmaps.build_roadmap(views.free_spaces, world.bounds, 80, seed=3, neighbors=4)
    assert drawn.landmark_count == 2
    for name in ("vertices", "edges", "edge_landmarks", "vertex_landmarks"):
        assert np.array_equal(getattr(drawn, name), getattr(same, name)), name
    assert drawn.checked_motions == same.checked_motions
    default = build_map_roadmap(world, 80, seed=3)
    assert default.checked_motions > drawn.checked_motions  # 10 neighbours tried instead of 4
    assert math.isclose(drawn.vertices[:, 0].min(), same.vertices[:, 0].min())
