"""The global planner's public checks against hand-made paths and counted scenes (fast).

``path_is_valid`` is fed primitives built by hand, each violating exactly one
condition (a spiral or a rotation outside the FOV, a straight line through an
obstacle or a shadow between free end points, a path beyond the sensing
range), next to a twin that satisfies it, so each check is tested on both
sides. Blind landmark switches are counted by the independent oracle of
``test_landmark_switch.py`` on a scene that forces one.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import yaml
from conftest import EXAMPLES
from hypothesis import given
from hypothesis import strategies as st
from lens_scene import lens_map
from random_maps import random_scene
from test_landmark_switch import switch_report

from visiwalk.errors import NoPathError
from visiwalk.maps import Map
from visiwalk.maps.types import FOV, Pose2D
from visiwalk.planner.global_planner import heading_offset, path_is_valid, plan
from visiwalk.planner.optimal_path import OptimalPath, optimal_path
from visiwalk.planner.primitives import Line, Rotation, Spiral

PHI = math.radians(45.0)


def open_map(range_max: float = 8.0, obstacles=()) -> Map:
    return Map.from_dict({
        "schema_version": 1, "bounds": [-6.0, -6.0, 6.0, 6.0], "robot": {"radius": 0.2},
        "sensor": {"fov_half_angle_deg": 45},
        "landmarks": [{"name": "L", "position": [0.0, 0.0], "range_min": 0.5, "range_max": range_max}],
        "obstacles": list(obstacles),
    })


def hand_made(word: str, segments, landmark=(0.0, 0.0)) -> OptimalPath:
    start, end = segments[0].start, segments[-1].end
    return OptimalPath(word=word, segments=tuple(segments), length=sum(item.length for item in segments),
                       start=start.xy, goal=end.xy, landmark=landmark, fov=FOV(PHI))


def spiral_from(radius: float, polar: float, alpha: float, length: float, direction: int = 1) -> Spiral:
    """A spiral about the origin whose start heading keeps the landmark at bearing ``alpha``."""
    start = Pose2D(radius * math.cos(polar), radius * math.sin(polar), polar + math.pi - alpha)
    return Spiral(start, length, direction, alpha, (0.0, 0.0))


@pytest.mark.parametrize(("alpha", "valid"), [(0.7, True), (-0.7, True), (0.9, False), (-0.9, False),
                                              (PHI - 1e-6, True), (PHI + 1e-3, False)])
def test_spirals_are_valid_only_inside_the_fov(alpha, valid):
    world = open_map()
    path = hand_made("T", [spiral_from(3.0, 0.3, alpha, 1.0)])
    assert path_is_valid(world, 0, path) is valid


@pytest.mark.parametrize(("angle", "valid"), [(0.6, True), (-0.6, True), (1.2, False), (-1.2, False)])
def test_rotations_in_place_keep_the_landmark_in_the_fov(angle, valid):
    world = open_map()
    facing = Pose2D(3.0, 0.0, math.pi)  # bearing 0
    path = hand_made("*", [Rotation(facing, angle)])
    assert path_is_valid(world, 0, path) is valid


def backward_line() -> OptimalPath:
    """Backward from (3.5, -0.5) to (5.5, 0.9): the landmark at the origin stays within 0.76 rad."""
    dx, dy = 2.0, 1.4
    start = Pose2D(3.5, -0.5, math.atan2(dy, dx) - math.pi)
    return hand_made("S", [Line(start, math.hypot(dx, dy), -1, end_xy=(5.5, 0.9))])


@pytest.mark.parametrize(("box", "valid"), [(None, True), ([4.5, 0.2, 0.1, 0.1], False),
                                            ([2.0, 0.0, 0.2, 0.2], False), ([2.0, 2.0, 0.2, 0.2], True)])
def test_a_straight_line_is_checked_between_its_ends_not_only_at_them(box, valid):
    """Both ends free; the middle crosses a box (4.5, 0.2) or the shadow of one (2, 0), or nothing."""
    obstacles = [] if box is None else [{"type": "rectangle", "rect": box}]
    world = open_map(obstacles=obstacles)
    path = backward_line()
    line = path.segments[0]
    assert world.is_free(0, line.start.xy) and world.is_free(0, line.end.xy)
    assert path_is_valid(world, 0, path) is valid


@pytest.mark.parametrize(("range_max", "valid"), [(6.0, True), (4.5, False)])
def test_paths_beyond_the_sensing_range_are_invalid(range_max, valid):
    """An optimal path from (5, 0) to (2, 2): out of range at its start when range_max = 4.5 m."""
    world = open_map(range_max=range_max)
    path = optimal_path((5.0, 0.0), (2.0, 2.0), FOV(PHI), (0.0, 0.0))
    assert path_is_valid(world, 0, path) is valid


def test_the_synthesis_paths_of_an_open_map_are_valid_and_a_rotated_twin_is_not():
    world = open_map()
    path = optimal_path((-3.0, 2.5), (2.0, 1.0), FOV(PHI), (0.0, 0.0))
    assert path_is_valid(world, 0, path)
    first = path.segments[0]
    turned = Pose2D(first.start.x, first.start.y, first.start.yaw + math.pi / 2)
    wrong = hand_made("S", [Line(turned, 0.5, +1)])
    assert not path_is_valid(world, 0, wrong)


# ------------------------------------------------------------------ blind switches
def office_document() -> dict:
    return yaml.safe_load((EXAMPLES / "office.yaml").read_text())


@pytest.mark.parametrize("roadmap_size", [400, 800])
def test_a_blind_switch_the_scene_forces_is_counted(roadmap_size):
    """Office ``across``: where the path changes from the poster to the door sign no heading sees both."""
    document = office_document()
    query = next(item for item in document["queries"] if item["name"] == "across")
    result = plan(Map.from_dict(document), Pose2D(*query["start"]), Pose2D(*query["goal"]),
                  landmark_switch="rotate", roadmap_size=roadmap_size)
    blind, _ = switch_report(document, result)
    assert blind >= 1
    assert result.stats.blind_switches == blind


def test_blind_switch_counts_match_the_oracle_on_random_rotate_plans():
    total = 0
    for seed in range(8):
        scene = random_scene(1000 + seed, landmarks=(3, 5), obstacles=(0, 3), reach=(3.0, 7.0))
        if scene is None:
            continue
        try:
            result = plan(Map.from_dict(scene.document), Pose2D(*scene.start), Pose2D(*scene.goal),
                          landmark_switch="rotate", roadmap_size=600)
        except NoPathError:
            continue
        blind, _ = switch_report(scene.document, result)
        assert result.stats.blind_switches == blind, seed
        total += blind
    assert total >= 1


# ------------------------------------------------------------------ the recursion's split
@pytest.mark.parametrize("box", [[2.5, 0.0, 0.3, 0.6], [2.0, 0.0, 0.3, 0.3]])
def test_the_first_split_is_at_the_arc_length_middle_of_the_roadmap_path(box):
    """A box between landmark and goal: the direct path is invalid, the recursion splits the
    shortest roadmap path (one landmark: no label change) at its arc-length middle first, so
    that point, computed here from the path's vertices, is one of the plan's sub-goals."""
    world = open_map(obstacles=[{"type": "rectangle", "rect": box}])
    start = Pose2D(4.0, 2.0, math.atan2(-2.0, -4.0))
    goal = Pose2D(4.0, -2.0, math.atan2(2.0, -4.0))
    result = plan(world, start, goal, roadmap_size=400)
    assert result.stats.recursion_depth >= 1 and result.roadmap_path is not None
    points = np.asarray(result.roadmap_path.points)
    lengths = np.hypot(*np.diff(points, axis=0).T)
    walked = np.concatenate([[0.0], np.cumsum(lengths)])
    half = walked[-1] / 2.0
    leg = int(np.flatnonzero(walked <= half)[-1])
    leg = min(leg, len(lengths) - 1)
    middle = points[leg] + (half - walked[leg]) / lengths[leg] * (points[leg + 1] - points[leg])
    assert min(math.dist(subgoal.xy, middle) for subgoal in result.subgoals) < 1e-9


@given(st.floats(-50.0, 50.0), st.floats(-50.0, 50.0))
def test_heading_offset_brings_a_heading_within_pi_of_the_reference(reference, heading):
    offset = heading_offset(reference, heading)
    assert abs(heading + offset - reference) <= math.pi + 1e-9
    assert math.isclose(math.remainder(offset, 2.0 * math.pi), 0.0, abs_tol=1e-9)


# ------------------------------------------------------------------ coviewable switches
def test_a_switch_where_the_landmarks_are_up_to_2phi_apart_is_found_and_keeps_both_in_view():
    """FOV 2 x 45 degrees: one heading sees both landmarks where they are <= 90 degrees apart, i.e.
    in the lens below the circle through A and B centred at (0, 3); the planner must use that band
    (a limit of one half-angle, 45 degrees, would leave no switch point at all)."""
    world = lens_map()
    phi = world.sensor.fov_half_angle
    start = Pose2D(-4.5, 1.0, math.atan2(2.0, 1.5))
    goal = Pose2D(4.5, 1.0, math.atan2(2.0, -1.5))
    result = plan(world, start, goal, landmark_switch="fov", roadmap_size=300)
    assert [segment.landmark for segment in result.subsegments][0] == "A"
    assert result.subsegments[-1].landmark == "B"
    assert result.stats.blind_switches == 0
    switched = 0
    for before, after in zip(result.subsegments, result.subsegments[1:], strict=False):
        if before.landmark == after.landmark:
            continue
        switched += 1
        pose = before.goal
        gap = abs(math.remainder(math.atan2(3.0 - pose.y, -3.0 - pose.x)
                                 - math.atan2(3.0 - pose.y, 3.0 - pose.x), 2 * math.pi))
        assert phi < gap <= 2 * phi + 1e-9  # only such points exist in the lens
        bearings = [math.remainder(math.atan2(ly - pose.y, lx - pose.x) - pose.yaw, 2 * math.pi)
                    for lx, ly in ((-3.0, 3.0), (3.0, 3.0))]
        assert max(map(abs, bearings)) <= phi + 1e-9
        # The yaw is the arrival heading if that sees both, else the nearest heading that does:
        # then one landmark sits on the FOV border (the window of both is as wide as it can be).
        arrival = before.path.goal_heading
        if abs(math.remainder(pose.yaw - arrival, 2 * math.pi)) > 1e-9:
            assert max(map(abs, bearings)) == pytest.approx(phi, abs=1e-5)
            other = math.remainder(math.atan2(3.0 - pose.y, 3.0 - pose.x) - arrival, 2 * math.pi)
            assert abs(other) > phi  # the arrival heading did not see the next landmark
    assert switched >= 1


def test_no_fov_switch_where_the_landmarks_are_always_more_than_2phi_apart():
    """FOV 2 x 35 degrees: the lens sees A and B at least 74 degrees apart, no heading sees both."""
    world = lens_map(35.0)
    start = Pose2D(-4.5, 1.0, math.atan2(2.0, 1.5))
    goal = Pose2D(4.5, 1.0, math.atan2(2.0, -1.5))
    with pytest.raises(NoPathError):
        plan(world, start, goal, landmark_switch="fov", roadmap_size=300)
    rotated = plan(world, start, goal, landmark_switch="rotate", roadmap_size=300)
    assert rotated.stats.blind_switches >= 1


# ------------------------------------------------------------------ spirals between their samples
def _bulge_scene(penetration: float):
    """A spiral from rho 3 to 0.6 m (phi = 45 deg) and a box whose free-space boundary is a straight
    line cutting the arc by ``penetration`` (m, < 0: clear of it) halfway between two arc points
    5 cm apart near the tight end, where a 5 cm chord lies 0.34 mm inside the arc (the check must
    sample the spiral at its tightest curvature, not every 5 cm)."""
    length = 2.4 / math.cos(PHI)
    spiral = spiral_from(3.0, 0.3, PHI, length)
    count = math.ceil(length / 0.05)
    s_mid = (count - 1.5) * length / count
    before, middle, after = spiral.at(np.array([s_mid - 0.025, s_mid, s_mid + 0.025]))
    tangent = (after[:2] - before[:2]) / np.hypot(*(after[:2] - before[:2]))
    outward = np.array([tangent[1], -tangent[0]])
    if outward @ middle[:2] < 0.0:  # the convex side faces away from the landmark (origin)
        outward = -outward
    yaw = math.degrees(math.atan2(tangent[1], tangent[0]))

    def world_with_box(offset: float):
        centre = middle[:2] + (offset + 0.05) * outward
        return open_map(obstacles=[{"type": "rectangle", "rect": [*centre, 0.3, 0.05], "yaw_deg": yaw}])

    probe = world_with_box(0.5)
    face = shapely.Point(*middle[:2]).distance(probe.inflated_obstacles)  # to the box's inflated face
    world = world_with_box(0.5 - face - penetration)
    return world, hand_made("T", [spiral]), middle[:2]


@pytest.mark.parametrize(("penetration", "valid"), [(1e-4, False), (-1e-3, True)])
def test_a_spiral_leaving_the_free_space_between_two_coarse_samples_is_invalid(penetration, valid):
    world, path, middle = _bulge_scene(penetration)
    free = world.free_space(0)
    assert free.contains(shapely.Point(*middle)) is (penetration < 0)  # the oracle: the arc point itself
    dense = path.sample(1e-4)
    assert bool(shapely.contains_xy(free, dense[:, 0], dense[:, 1]).all()) is valid
    assert path_is_valid(world, 0, path) is valid
