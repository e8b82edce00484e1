"""planner.coviewability.LandmarkViews against hand computations and brute force.

Landmarks A (-3, 3) and B (3, 3) (range 5 m), sometimes a third one; points and
headings are chosen off every symmetry axis (x != y, negative and clockwise
angles). Expected bearings and directions come from ``atan2`` written out here,
split headings from a brute-force search over a fine grid of headings, and
switch rows from the definition (both free spaces, directions at most 2 phi
apart for ``"fov"``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from lens_scene import A, B, lens_map
from test_roadmap_query import roadmap

from visiwalk.maps.types import FOV, Pose2D
from visiwalk.planner.coviewability import HEADING_MARGIN, LandmarkViews
from visiwalk.planner.optimal_path import OptimalPath
from visiwalk.planner.primitives import Line


def views_of(fov_deg: float, extra=(), switch: str = "rotate") -> LandmarkViews:
    """The lens scene's views, with further landmarks ``extra`` (name, position) of range 9 m."""
    world = lens_map(fov_deg, [(name, xy, 9.0) for name, xy in extra])
    return LandmarkViews(world, [world.free_space(index) for index in range(len(world.landmarks))], switch)


def direction(landmark, xy) -> float:
    return math.atan2(landmark[1] - xy[1], landmark[0] - xy[0])


def angle_between(a: float, b: float) -> float:
    return abs(math.remainder(a - b, 2.0 * math.pi))


def brute_force_heading(xy, landmarks, phi: float, reference: float, candidates=(0.0,)) -> float:
    """The heading seeing every landmark within phi (1 - margin) nearest to ``reference`` + a candidate."""
    headings = np.linspace(-math.pi, math.pi, 400_001)
    keep = np.ones_like(headings, dtype=bool)
    for landmark in landmarks:
        bearings = np.remainder(direction(landmark, xy) - headings + math.pi, 2.0 * math.pi) - math.pi
        keep &= np.abs(bearings) <= phi * (1.0 - HEADING_MARGIN)
    best = None
    for shift in candidates:
        target = reference + shift
        distance = np.abs(np.remainder(headings[keep] - target + math.pi, 2.0 * math.pi) - math.pi)
        index = int(np.argmin(distance))
        if best is None or distance[index] < best[0] - 1e-9:
            best = (distance[index], headings[keep][index])
    return float(best[1])


# --------------------------------------------------------------- bearings and views
def test_bearing_and_direction_are_measured_from_the_pose_counter_clockwise():
    views = views_of(35.0)
    pose = Pose2D(1.0, -1.0, 0.3)
    # B from (1, -1): (2, 4) away, direction atan2(4, 2) = 1.1071; bearing 1.1071 - 0.3.
    assert views.direction(1, pose.xy) == pytest.approx(math.atan2(4.0, 2.0), abs=1e-15)
    assert views.bearing(1, pose) == pytest.approx(math.atan2(4.0, 2.0) - 0.3, abs=1e-15)
    # A from (1, -1): (-4, 4), direction 3 pi / 4; bearing wraps into [-pi, pi).
    behind = Pose2D(1.0, -1.0, -2.0)
    assert views.bearing(0, behind) == pytest.approx(0.75 * math.pi + 2.0 - 2.0 * math.pi, abs=1e-15)


@pytest.mark.parametrize(("yaw", "sees_a", "sees_b"), [
    (math.atan2(4.0, -4.0) + 0.5, True, False),   # A 0.5 rad to the right: seen
    (math.atan2(4.0, -4.0) + 0.7, False, False),  # A 0.7 rad to the right (> 35 deg): not seen
    (math.atan2(4.0, 2.0) - 0.6, False, True),    # B 0.6 rad to the left: seen
    (math.atan2(4.0, 2.0) - 0.62, False, False),  # 0.62 rad > 35 deg = 0.6109 rad
])
def test_a_landmark_is_seen_within_phi_on_either_side(yaw, sees_a, sees_b):
    views = views_of(35.0)
    pose = Pose2D(1.0, -1.0, yaw)
    assert views.sees(0, pose) is sees_a and views.sees(1, pose) is sees_b


def test_free_landmarks_are_the_free_spaces_containing_the_point():
    views = views_of(35.0)
    assert views.free_landmarks((-4.0, 1.0)) == [0]       # 2.2 m from A, 7.3 m from B
    assert views.free_landmarks((1.0, -1.5)) == [1]       # 5.7 m from A, 4.9 m from B
    assert views.free_landmarks((0.3, 0.9)) == [0, 1]
    assert views.free_landmarks((-3.0, 3.2)) == []        # inside A's keep-out disk, 6 m from B


@pytest.mark.parametrize(("xy", "gap_deg"), [((0.3, 0.9), 109.65), ((0.0, -0.5), 81.2), ((1.0, 0.2), 90.5)])
def test_two_landmarks_are_coviewable_up_to_two_phi_apart(xy, gap_deg):
    views = views_of(50.0)
    gap = angle_between(direction(A, xy), direction(B, xy))
    assert math.degrees(gap) == pytest.approx(gap_deg, abs=0.05)
    assert views.coview_gap == pytest.approx(2.0 * math.radians(50.0) * (1.0 - HEADING_MARGIN), rel=1e-15)
    assert views.coviewable(xy, 0, 1) is (gap_deg <= 100.0)
    assert views.coviewable(xy, 1, 0) is (gap_deg <= 100.0)


# ------------------------------------------------------------------ split headings
@pytest.mark.parametrize("tangent", [0.0, 0.4, -2.5, 2.0, math.pi - 0.1])
def test_a_split_heading_sees_both_landmarks_nearest_the_tangent_or_its_reverse(tangent):
    """(0, -0.5), FOV 2 x 45 deg: A at 130.6 deg, B at 49.4 deg, a window of 2 x 4.4 deg about 90."""
    views = views_of(45.0)
    xy = np.array([0.0, -0.5])
    heading = views.split_heading(xy, tangent, [0, 1])
    expected = brute_force_heading(xy, [A, B], math.radians(45.0), tangent, (0.0, math.pi))
    assert angle_between(heading, expected) < 2e-5
    assert views.split_heading(xy, tangent, [1, 0]) == pytest.approx(heading, abs=1e-12)


@pytest.mark.parametrize(("tangent", "reversible"), [
    (math.radians(20.0), True),     # inside the window, clockwise of B: kept
    (math.radians(-30.0), True),    # clockwise of the window: its border 45 - 35 = 10 deg
    (math.radians(100.0), True),    # counter-clockwise: the border 80 deg
    (math.radians(180.0), True),    # pointing away: walking backward, the reverse 0 -> 10 deg
    (math.radians(180.0), False),   # not reversible: the border 80 deg
    (math.radians(-170.0), False),  # not reversible: 145 deg counter-clockwise of B: 80 deg
])
def test_a_split_heading_on_one_landmark_is_the_tangent_clipped_to_its_fov(tangent, reversible):
    """B seen from (0, 0) at 45 deg, FOV 2 x 35 deg."""
    views = views_of(35.0)
    heading = views.split_heading(np.zeros(2), tangent, [1], reversible=reversible)
    shifts = (0.0, math.pi) if reversible else (0.0,)
    expected = brute_force_heading((0.0, 0.0), [B], math.radians(35.0), tangent, shifts)
    assert angle_between(heading, expected) < 2e-5


def test_with_a_wide_fov_the_tangent_wins_a_tie_with_its_reverse():
    """FOV 2 x 100 deg, B at 45 deg from (0, 0): both -40 deg and its reverse 140 deg see B."""
    views = views_of(100.0)
    tangent = math.radians(-40.0)
    assert views.split_heading(np.zeros(2), tangent, [1]) == pytest.approx(tangent, abs=1e-15)


def test_coviewable_subset_keeps_the_required_and_the_pairwise_coviewable():
    """At (0, -0.5), FOV 2 x 45 deg: A 130.6, B 49.4 deg; C at 175 deg (44 deg from A, 126 deg from
    B: out), D at 90 deg (coviewable with both: in)."""
    c = (-5.0, -0.5 + 5.0 * math.tan(math.radians(5.0)))
    views = views_of(45.0, [("C", c), ("D", (0.0, 5.0))])
    xy = (0.0, -0.5)
    assert math.degrees(direction(c, xy)) == pytest.approx(175.0)
    assert views.coviewable_subset(xy, [0, 1], [2, 3]) == [0, 1, 3]
    assert views.coviewable_subset(xy, [0, 1], [1, 3, 0, 2]) == [0, 1, 3]
    assert views.coviewable_subset(xy, [0], [2, 1]) == [0, 2]  # C kept first, then B (126 deg) out


# ------------------------------------------------------------------------- chain
def line_to(goal, heading: float, length: float = 1.0) -> OptimalPath:
    """A straight path of ``length`` arriving at ``goal`` with body heading ``heading`` (forward)."""
    start = Pose2D(goal[0] - length * math.cos(heading), goal[1] - length * math.sin(heading), heading)
    segment = Line(start, length, +1, end_xy=tuple(goal))
    return OptimalPath(word="S", segments=(segment,), length=length, start=start.xy, goal=tuple(goal),
                       landmark=A, fov=FOV(math.radians(45.0)))


def test_chain_keeps_an_arrival_heading_that_sees_the_next_landmark():
    views = views_of(45.0)
    xy = (0.0, -0.5)  # A at 130.6, B at 49.4 deg: arrival 92 deg sees both
    start, goal = Pose2D(-1.0, -0.5, 0.3), Pose2D(1.5, 0.5, -0.4)
    pieces = [(0, line_to(xy, math.radians(92.0))), (1, line_to(goal.xy, 0.2))]
    subsegments, blind = views.chain(start, goal, pieces)
    assert blind == 0
    assert subsegments[0].start == start and subsegments[-1].goal == goal
    assert subsegments[0].goal == subsegments[1].start
    assert subsegments[0].goal.xy == xy
    assert subsegments[0].goal.yaw == pytest.approx(math.radians(92.0), abs=1e-12)
    assert [segment.landmark for segment in subsegments] == ["A", "B"]


def test_chain_turns_a_sub_goal_to_the_nearest_heading_that_sees_both_without_reversing():
    """FOV 2 x 60 deg at (0.3, 0.9): A at 147.5, B at 37.9 deg, window 92.7 +- 5.2 deg. Arriving at
    202.5 deg (A 55 deg to the right) misses B; the yaw is the window's border 97.9 deg (turning
    back through 180 deg to 87.5 deg would be nearer the reversed heading, but is not allowed)."""
    views = views_of(60.0)
    xy = (0.3, 0.9)
    arrival = direction(A, xy) + math.radians(55.0)
    pieces = [(0, line_to(xy, arrival)), (1, line_to((1.5, 0.5), 0.2))]
    subsegments, blind = views.chain(Pose2D(-1.0, 0.0, 0.0), Pose2D(1.5, 0.5, 0.2), pieces)
    yaw = subsegments[0].goal.yaw
    assert blind == 0
    expected = brute_force_heading(xy, [A, B], math.radians(60.0), arrival)
    assert angle_between(yaw, expected) < 2e-5
    assert math.degrees(yaw) == pytest.approx(97.9, abs=0.05)


def test_chain_tests_the_arrival_view_at_the_sub_goal_itself():
    """FOV 2 x 60 deg at (-0.7, 0): arriving at 102 deg, B (39.0 deg) is 63 deg to the right:
    missed (it would be seen from the mirrored point (0, -0.7)), so the yaw is clipped to the
    window 83.2 +- 15.8 deg: 99.0 deg."""
    views = views_of(60.0)
    xy = (-0.7, 0.0)
    arrival = math.radians(102.0)
    pieces = [(0, line_to(xy, arrival)), (1, line_to((1.5, 0.5), 0.2))]
    subsegments, blind = views.chain(Pose2D(-1.0, -1.0, 0.0), Pose2D(1.5, 0.5, 0.2), pieces)
    expected = brute_force_heading(xy, [A, B], math.radians(60.0), arrival)
    assert blind == 0 and angle_between(subsegments[0].goal.yaw, expected) < 2e-5
    assert math.degrees(subsegments[0].goal.yaw) == pytest.approx(99.0, abs=0.05)


def test_chain_counts_a_blind_switch_and_keeps_the_arrival_heading():
    """FOV 2 x 35 deg at (0, 1): A at 146.3, B at 33.7 deg, 112.6 deg apart: no heading sees both.
    Three pieces A, B, A: two blind switches."""
    views = views_of(35.0)
    first, second = (0.0, 1.0), (-0.4, 1.2)
    pieces = [(0, line_to(first, 2.7)), (1, line_to(second, 0.6)), (0, line_to((-1.0, 0.5), 2.5))]
    subsegments, blind = views.chain(Pose2D(-1.0, 0.0, 0.0), Pose2D(-1.0, 0.5, 2.5), pieces)
    assert blind == 2
    assert [segment.goal.yaw for segment in subsegments[:2]] == pytest.approx([2.7, 0.6], abs=1e-12)
    assert subsegments[1].start.xy == first and subsegments[2].start.xy == second


# ---------------------------------------------------------------------- switches
def test_switch_rows_by_policy():
    """Five hand-placed vertices with hand-set free-space memberships (A, B, C):
    v0 (0, -0.5) in A, B (81.2 deg apart); v1 (0.3, 0.9) in A, B (109.6 deg); v2 (-4, 1) in A only;
    v3 (1, 1) in B, C; v4 (-1, 0) in A, C. C at (2, -1)."""
    c = (2.0, -1.0)
    vertices = np.array([[0.0, -0.5], [0.3, 0.9], [-4.0, 1.0], [1.0, 1.0], [-1.0, 0.0]])
    member = np.array([[1, 1, 0], [1, 1, 0], [1, 0, 0], [0, 1, 1], [1, 0, 1]], dtype=bool)
    built = roadmap(vertices, [], np.zeros((0, 3)), member)
    rotate = views_of(45.0, [("C", c)], "rotate").switches(built)
    assert rotate.tolist() == [[0, 0, 1], [1, 0, 1], [4, 0, 2], [3, 1, 2]]
    fov = views_of(45.0, [("C", c)], "fov").switches(built)
    expected = [[vertex, a, b] for vertex, a, b in rotate.tolist()
                if angle_between(direction((A, B, c)[a], vertices[vertex]),
                                 direction((A, B, c)[b], vertices[vertex])) <= math.radians(90.0)]
    assert fov.tolist() == expected
    assert [0, 0, 1] in expected and [1, 0, 1] not in expected
    assert rotate.dtype == np.int64 and fov.dtype == np.int64
