"""Global planner: independent geometric checks of every plan it returns."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from conftest import EXAMPLES, SHIPPED_MAPS
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy import ndimage

from visiwalk.errors import InputError, MapError, NoPathError, PlanningError
from visiwalk.maps import Map, load_map
from visiwalk.maps.types import FOV, Pose2D
from visiwalk.planner import global_planner
from visiwalk.planner.footprints import STEP_YAW_MAX, footsteps_along, step_centres
from visiwalk.planner.global_planner import plan
from visiwalk.planner.optimal_path import optimal_path

SMALL_ROADMAP = 400
LARGE_ROADMAP = 3000
SAMPLE_STEP = 0.01


# ------------------------------------------------------------ independent oracle
def raw_obstacles(world: Map):
    """Union of the obstacles as given (not inflated, not from the free space)."""
    return shapely.union_all([obstacle.polygon for obstacle in world.obstacles])


def point_problems(world: Map, landmark_name: str, rows: np.ndarray) -> list[str]:
    """Everything wrong with samples [x, y, theta] for a landmark, from raw geometry."""
    landmark = world.landmark(landmark_name)
    obstacles = raw_obstacles(world)
    radius = world.robot.radius
    xmin, ymin, xmax, ymax = world.bounds
    points = rows[:, :2]
    problems = []
    inside = (
        (points[:, 0] >= xmin + radius - 1e-9)
        & (points[:, 0] <= xmax - radius + 1e-9)
        & (points[:, 1] >= ymin + radius - 1e-9)
        & (points[:, 1] <= ymax - radius + 1e-9)
    )
    if not inside.all():
        problems.append(f"disk leaves the bounds at {points[~inside][0]}")
    if world.obstacles:
        clearance = shapely.distance(obstacles, shapely.points(points))
        if clearance.min() < radius - 1e-9:
            problems.append(f"disk hits an obstacle: clearance {clearance.min():.6f} < {radius}")
        sight = shapely.linestrings(
            np.stack([np.broadcast_to(landmark.position, points.shape), points], axis=1)
        )
        hidden = shapely.intersects(obstacles, sight)
        if hidden.any():
            problems.append(f"landmark hidden from {points[hidden][0]}")
    distance = np.hypot(points[:, 0] - landmark.position[0], points[:, 1] - landmark.position[1])
    if distance.min() < max(landmark.range_min, radius) - 1e-9:
        problems.append(f"too close to the landmark: {distance.min():.4f}")
    if distance.max() > landmark.range_max + 1e-9:
        problems.append(f"out of range: {distance.max():.4f}")
    direction = np.arctan2(landmark.position[1] - points[:, 1], landmark.position[0] - points[:, 0])
    bearing = (direction - rows[:, 2] + np.pi) % (2 * np.pi) - np.pi
    if np.abs(bearing).max() > world.sensor.fov_half_angle + 1e-7:
        problems.append(f"bearing {np.abs(bearing).max():.6f} > fov {world.sensor.fov_half_angle}")
    return problems


def sole_rectangles(world: Map, poses: np.ndarray):
    half_length, half_width = world.robot.foot_length / 2, world.robot.foot_width / 2
    rectangles = []
    for x, y, yaw in poses:
        corners = [(half_length, half_width), (-half_length, half_width),
                   (-half_length, -half_width), (half_length, -half_width)]
        c, s = math.cos(yaw), math.sin(yaw)
        rectangles.append(shapely.Polygon([(x + c * u - s * v, y + s * u + c * v) for u, v in corners]))
    return rectangles


def assert_plan_valid(world: Map, result, start: Pose2D, goal: Pose2D) -> None:
    segments = result.subsegments
    assert segments, "a plan has at least one sub-segment"
    assert segments[0].start == start
    assert segments[-1].goal == goal
    for before, after in zip(segments, segments[1:], strict=False):
        assert before.goal == after.start, "sub-goals must chain (q_s = p_{s+1})"
    for segment in segments:
        assert segment.path.word != "S(O)S"
        rows = segment.path.sample(SAMPLE_STEP)
        assert np.allclose(rows[0, :2], segment.start.xy, atol=1e-9)
        assert np.allclose(rows[-1, :2], segment.goal.xy, atol=1e-9)
        problems = point_problems(world, segment.landmark, rows)
        assert not problems, f"{segment.word} for {segment.landmark}: {problems}"
    assert result.length == pytest.approx(sum(segment.path.length for segment in segments))
    assert np.allclose(result.path[0, :2], start.xy) and np.allclose(result.path[-1, :2], goal.xy)
    poses = np.array([[step.pose.x, step.pose.y, step.pose.yaw] for step in result.footprints])
    soles = sole_rectangles(world, poses)
    bounds = shapely.box(*world.bounds)
    for step, sole in zip(result.footprints, soles, strict=True):
        assert bounds.contains(sole), f"footstep {step.index} leaves the map"
        if world.obstacles:
            assert not raw_obstacles(world).intersects(sole), f"footstep {step.index} hits"
    sides = [step.side for step in result.footprints]
    assert all(a != b for a, b in zip(sides[2:], sides[3:], strict=False)), "sides alternate"


def plans_equal(first, second) -> bool:
    return (
        [(s.start, s.goal, s.landmark, s.word, s.length) for s in first.subsegments]
        == [(s.start, s.goal, s.landmark, s.word, s.length) for s in second.subsegments]
        and np.array_equal(first.path, second.path)
    )


def free_grids(world: Map, spacing: float):
    """Per-landmark grids of the free space from raw geometry, for flood fills."""
    xmin, ymin, xmax, ymax = world.bounds
    xs = np.arange(xmin, xmax + spacing / 2, spacing)
    ys = np.arange(ymin, ymax + spacing / 2, spacing)
    grid_x, grid_y = np.meshgrid(xs, ys, indexing="ij")
    points = np.column_stack([grid_x.ravel(), grid_y.ravel()])
    radius = world.robot.radius
    free = (
        (points[:, 0] >= xmin + radius) & (points[:, 0] <= xmax - radius)
        & (points[:, 1] >= ymin + radius) & (points[:, 1] <= ymax - radius)
    )
    obstacles = raw_obstacles(world)
    if world.obstacles:
        free &= shapely.distance(obstacles, shapely.points(points)) >= radius
    grids = []
    for landmark in world.landmarks:
        distance = np.hypot(points[:, 0] - landmark.position[0], points[:, 1] - landmark.position[1])
        candidate = free & (distance >= max(landmark.range_min, radius)) & (distance <= landmark.range_max)
        if world.obstacles and candidate.any():
            sight = shapely.linestrings(np.stack(
                [np.broadcast_to(landmark.position, points[candidate].shape), points[candidate]], axis=1))
            visible = ~shapely.intersects(obstacles, sight)
            indices = np.flatnonzero(candidate)
            candidate[indices[~visible]] = False
        grids.append(candidate.reshape(grid_x.shape))
    return grids, xs, ys


def free_grid(world: Map, spacing: float):
    """Grid of the free space of any landmark, for flood fills."""
    grids, xs, ys = free_grids(world, spacing)
    return np.logical_or.reduce(grids), xs, ys


def grid_cell(xs, ys, spacing: float):
    """Index ``(ix, iy)`` of the grid node nearest to a point, as a function of the point."""
    return lambda p: (int(round((p[0] - xs[0]) / spacing)), int(round((p[1] - ys[0]) / spacing)))


def grid_connected(world: Map, a, b, spacing: float = 0.04) -> bool:
    free, xs, ys = free_grid(world, spacing)
    labels, _ = ndimage.label(free)
    cell = grid_cell(xs, ys, spacing)
    la, lb = labels[cell(a)], labels[cell(b)]
    return bool(la and lb and la == lb)


def grid_connected_with_clearance(world: Map, a, b, spacing: float = 0.04, margin_cells: int = 2) -> bool:
    """Whether a and b are joined in the planner's own terms, with some clearance.

    A path stays in one landmark's free space and may change landmark only
    where both free spaces overlap; each free space is eroded by
    ``margin_cells`` cells so that only passages a sampling planner can be
    expected to find count (PRM is probabilistically complete, not exact).
    The start and goal cells are kept.
    """
    grids, xs, ys = free_grids(world, spacing)
    cell = grid_cell(xs, ys, spacing)
    labelled = []
    for grid in grids:
        eroded = ndimage.binary_erosion(grid, iterations=margin_cells) if margin_cells else grid.copy()
        for point in (a, b):
            eroded[cell(point)] |= grid[cell(point)]
        labelled.append(ndimage.label(eroded)[0])
    parent: dict = {}

    def find(node):
        while parent.setdefault(node, node) != node:
            node = parent[node]
        return node

    for first in range(len(labelled)):
        for second in range(first + 1, len(labelled)):
            both = (labelled[first] > 0) & (labelled[second] > 0)
            pairs = zip(labelled[first][both].tolist(), labelled[second][both].tolist(), strict=True)
            for left, right in set(pairs):
                parent[find((first, left))] = find((second, right))
    starts = {find((index, int(labels[cell(a)]))) for index, labels in enumerate(labelled) if labels[cell(a)]}
    goals = {find((index, int(labels[cell(b)]))) for index, labels in enumerate(labelled) if labels[cell(b)]}
    return bool(starts & goals)


# --------------------------------------------------------------------- strategies
@st.composite
def random_worlds(draw):
    obstacles = []
    for _ in range(draw(st.integers(2, 6))):
        if draw(st.booleans()):
            obstacles.append({
                "type": "rectangle",
                "rect": [draw(st.floats(1.0, 7.0)), draw(st.floats(1.0, 5.0)),
                         draw(st.floats(0.1, 0.8)), draw(st.floats(0.1, 0.8))],
                "yaw": draw(st.floats(-1.5, 1.5)),
            })
        else:
            obstacles.append({"type": "circle", "center": [draw(st.floats(1.0, 7.0)),
                              draw(st.floats(1.0, 5.0))], "radius": draw(st.floats(0.1, 0.6))})
    landmarks = [
        {"name": f"L{index}", "position": [draw(st.floats(0.5, 7.5)), draw(st.floats(0.5, 5.5))],
         "range_min": 0.4, "range_max": draw(st.floats(4.0, 12.0))}
        for index in range(draw(st.integers(1, 2)))
    ]
    document = {
        "schema_version": 1, "name": "random", "bounds": [0.0, 0.0, 8.0, 6.0],
        "robot": {"radius": 0.3}, "sensor": {"fov_half_angle_deg": draw(st.sampled_from([30, 45, 60]))},
        "landmarks": landmarks, "obstacles": obstacles, "queries": [],
    }
    try:
        world = Map.from_dict(document)
        world.build_geometry()
    except MapError:
        assume(False)
    rng = np.random.default_rng(draw(st.integers(0, 2**16)))
    points = rng.uniform([0, 0], [8, 6], (4000, 2))
    free = points[world.is_free_any(points)]
    west, east = free[free[:, 0] < 3.0], free[free[:, 0] > 5.0]
    assume(len(west) and len(east))
    start_xy, goal_xy = west[0], east[0]
    start = Pose2D(*start_xy, draw(st.floats(-math.pi, math.pi)))
    goal = Pose2D(*goal_xy, draw(st.floats(-math.pi, math.pi)))
    return world, start, goal


# --------------------------------------------------------------------------- tests
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow,
          HealthCheck.filter_too_much])
@given(case=random_worlds(), seed=st.integers(0, 1000))
def test_random_plans_are_valid_and_reproducible(case, seed):
    world, start, goal = case
    try:
        result = plan(world, start, goal, seed=seed, roadmap_size=SMALL_ROADMAP)
    except NoPathError as error:
        assert error.reason in ("no roadmap connection", "recursion limit")
        if grid_connected_with_clearance(world, start.xy, goal.xy):
            # The free spaces join them with clearance: a small roadmap may
            # miss a narrow passage, a large one must find it (a planner that
            # always says "no path" fails here).
            result = plan(world, start, goal, seed=seed, roadmap_size=LARGE_ROADMAP)
            assert_plan_valid(world, result, start, goal)
        return
    assert_plan_valid(world, result, start, goal)
    again = plan(world, start, goal, seed=seed, roadmap_size=SMALL_ROADMAP)
    assert plans_equal(result, again)


def blocked_world(wall_x: float, gap: float, left: float, right: float) -> Map:
    """A wall across the map at x = wall_x with a gap (0: closed), a landmark on each side.

    ``left`` and ``right`` in [0, 1] place the landmarks along the top wall.
    """
    obstacles = []
    if gap <= 0:
        obstacles.append({"type": "rectangle", "rect": [wall_x, 3.0, 0.1, 3.0]})
    else:
        low = 3.0 - gap / 2
        high = 3.0 + gap / 2
        obstacles.append({"type": "rectangle", "rect": [wall_x, low / 2, 0.1, low / 2]})
        obstacles.append({"type": "rectangle", "rect": [wall_x, (6.0 + high) / 2, 0.1, (6.0 - high) / 2]})
    return Map.from_dict({
        "schema_version": 1, "name": "wall", "bounds": [0.0, 0.0, 8.0, 6.0],
        "robot": {"radius": 0.3}, "sensor": {"fov_half_angle_deg": 45},
        "landmarks": [
            {"name": "west", "position": [0.5 + left * (wall_x - 1.0), 5.7], "range_max": 20.0},
            {"name": "east", "position": [wall_x + 0.5 + right * (7.0 - wall_x), 5.7], "range_max": 20.0},
        ],
        "obstacles": obstacles, "queries": [],
    }).build_geometry()


@settings(max_examples=8, deadline=None)
@given(wall_x=st.floats(3.0, 5.0), gap=st.sampled_from([0.0, 0.4]),
       left=st.floats(0, 1), right=st.floats(0, 1), seed=st.integers(0, 100))
def test_unreachable_maps_report_no_path_and_the_grid_agrees(wall_x, gap, left, right, seed):
    world = blocked_world(wall_x, gap, left, right)
    start, goal = Pose2D(1.0, 3.0, 0.0), Pose2D(7.0, 3.0, 0.0)
    assume(world.is_free_any(start.xy) and world.is_free_any(goal.xy))
    with pytest.raises(NoPathError) as raised:
        plan(world, start, goal, seed=seed, roadmap_size=SMALL_ROADMAP)
    assert raised.value.reason == "no roadmap connection"
    assert not grid_connected(world, start.xy, goal.xy, 0.02)


def test_a_wide_gap_is_found_and_the_grid_agrees():
    world = blocked_world(4.0, 2.0, 0.5, 0.5)
    start, goal = Pose2D(1.0, 3.0, 0.0), Pose2D(7.0, 3.0, 0.0)
    assert grid_connected(world, start.xy, goal.xy, 0.02)
    result = plan(world, start, goal, seed=1, roadmap_size=SMALL_ROADMAP)
    assert_plan_valid(world, result, start, goal)
    assert len(result.subsegments) >= 2


@pytest.mark.parametrize("map_path", SHIPPED_MAPS, ids=lambda path: path.stem)
def test_every_shipped_query_is_solved_except_the_blocked_ones(map_path):
    world = load_map(map_path).build_geometry()
    for query in world.queries:
        if not query.reachable:
            with pytest.raises(NoPathError):
                plan(world, query.start, query.goal, seed=0, roadmap_size=1000)
            continue
        result = plan(world, query.start, query.goal, seed=0, roadmap_size=1000)
        assert_plan_valid(world, result, query.start, query.goal)


def test_the_paper_scene_is_one_optimal_path():
    world = load_map(EXAMPLES / "garcia2013.yaml")
    query = world.query("paper")
    result = plan(world, query.start, query.goal)
    assert len(result.subsegments) == 1 and result.roadmap is None
    expected = optimal_path(query.start.xy, query.goal.xy, FOV.symmetric(world.sensor.fov_half_angle),
                            world.landmarks[0].position)
    assert result.subsegments[0].word == expected.word == "S T*T S"
    assert result.length == pytest.approx(expected.length, rel=1e-12)
    assert result.stats.recursion_depth == 0 and result.stats.roadmap_size == 0


def test_endpoints_where_the_robot_does_not_fit_are_bad_input():
    world = load_map(EXAMPLES / "office.yaml")
    with pytest.raises(InputError, match="bad start pose.*obstacle") as raised:
        plan(world, Pose2D(4.0, 6.0, 0.0), Pose2D(11.0, 4.0, 0.0))
    assert not isinstance(raised.value, PlanningError)
    with pytest.raises(InputError, match="bad goal pose.*border"):
        plan(world, Pose2D(1.5, 4.0, 0.0), Pose2D(0.1, 4.0, 0.0))
    with pytest.raises(InputError, match="bad goal pose.*outside the map bounds"):
        plan(world, Pose2D(1.5, 4.0, 0.0), Pose2D(40.0, 4.0, 0.0))


def test_invalid_endpoints_are_reported():
    world = load_map(EXAMPLES / "office.yaml")
    with pytest.raises(NoPathError) as raised:
        plan(world, Pose2D(1.5, 4.0, math.pi), Pose2D(11.0, 4.0, 0.0), strict_headings=True)
    assert raised.value.reason == "start invalid" and "FOV" in raised.value.detail


def test_strict_headings_keep_the_landmark_in_view_at_the_ends():
    world = load_map(EXAMPLES / "corridor.yaml")
    start, goal = Pose2D(1.5, 1.5, 3.0), Pose2D(14.5, 1.5, 0.2)  # facing west_end, east_end
    with pytest.raises(NoPathError) as raised:
        plan(world, Pose2D(1.5, 1.5, 0.0), goal, strict_headings=True, roadmap_size=800)
    assert raised.value.reason == "start invalid"
    result = plan(world, start, goal, strict_headings=True, roadmap_size=800)
    assert_plan_valid(world, result, start, goal)
    assert result.stats.start_heading_sees_landmark and result.stats.goal_heading_sees_landmark
    assert result.subsegments[0].landmark == "west_end"
    assert result.subsegments[-1].landmark == "east_end"


def test_fov_switching_never_loses_sight_and_opposite_landmarks_cannot_switch():
    world = load_map(EXAMPLES / "office.yaml")
    phi = world.sensor.fov_half_angle
    for query in world.queries:
        try:
            result = plan(world, query.start, query.goal, landmark_switch="fov", roadmap_size=1500)
        except NoPathError as error:
            assert error.reason == "no roadmap connection"
            continue
        assert_plan_valid(world, result, query.start, query.goal)
        assert result.stats.blind_switches == 0
        for before, after in zip(result.subsegments, result.subsegments[1:], strict=False):
            pose = before.goal
            for name in {before.landmark, after.landmark}:
                lx, ly = world.landmark(name).position
                bearing = math.remainder(math.atan2(ly - pose.y, lx - pose.x) - pose.yaw, 2 * math.pi)
                assert abs(bearing) <= phi + 1e-9
    corridor = load_map(EXAMPLES / "corridor.yaml")
    query = corridor.query("end_to_end")
    with pytest.raises(NoPathError):
        plan(corridor, query.start, query.goal, landmark_switch="fov", roadmap_size=800)


def test_the_recursion_guard_reports_instead_of_looping(monkeypatch):
    world = load_map(EXAMPLES / "office.yaml")
    query = world.query("diagonal")
    monkeypatch.setattr(global_planner, "MAX_DEPTH", 1)
    with pytest.raises(NoPathError) as raised:
        plan(world, query.start, query.goal, roadmap_size=800)
    assert raised.value.reason == "recursion limit"


def test_path_checker_rejects_a_path_through_an_obstacle():
    world = Map.from_dict({
        "schema_version": 1, "name": "pillar", "bounds": [-5.0, -5.0, 5.0, 5.0],
        "robot": {"radius": 0.3}, "sensor": {"fov_half_angle_deg": 45},
        "landmarks": [{"name": "L", "position": [0.0, 0.0], "range_min": 0.4, "range_max": 20.0}],
        "obstacles": [{"type": "circle", "center": [2.0, 2.0], "radius": 0.3}], "queries": [],
    }).build_geometry()
    fov = FOV.symmetric(world.sensor.fov_half_angle)
    clear = optimal_path((4.0, 0.0), (0.0, 4.0), fov, (0.0, 0.0))
    assert clear.word != "S" and global_planner.path_is_valid(world, 0, clear) == (
        not point_problems(world, "L", clear.sample(0.005)))
    blocked = optimal_path((3.0, 3.0), (1.0, 1.0), fov, (0.0, 0.0))
    assert blocked.word == "S" and not global_planner.path_is_valid(world, 0, blocked)


# ------------------------------------------------------------------- footprints
@settings(max_examples=40, deadline=None)
@given(start=st.tuples(st.floats(-3, 3), st.floats(-3, 3)),
       goal=st.tuples(st.floats(-3, 3), st.floats(-3, 3)),
       phi=st.sampled_from([math.radians(30), math.radians(45)]))
def test_footprints_alternate_and_respect_the_step_limits(start, goal, phi):
    # Sub-millimetre queries are the synthesis' business (see its own tests).
    assume(math.dist(start, goal) > 1e-3)
    landmark = (5.0, 5.0)
    path = optimal_path(start, goal, FOV.symmetric(phi), landmark).sample(0.02)
    step_length, separation, period = 0.2, 0.2, 0.8
    steps = footsteps_along(path, separation, step_length, period)
    sides = [step.side for step in steps]
    assert sides[:2] == ["right", "left"]
    assert all(a != b for a, b in zip(sides[1:], sides[2:], strict=False))
    centres = step_centres(path, step_length)
    travelled = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path[:, :2], axis=0).T))])
    turned = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(path[:, 2])))])
    assert centres[0] == 0 and centres[-1] == len(path) - 1
    assert np.all(np.diff(travelled[centres]) <= step_length + 1e-12)
    assert np.all(np.diff(turned[centres]) <= STEP_YAW_MAX + 1e-12)
    for before, after in zip(steps[1:], steps[2:], strict=False):
        # The swing foot lands on its own side of the support foot (no crossing).
        dx, dy = after.pose.x - before.pose.x, after.pose.y - before.pose.y
        c, s = math.cos(before.pose.yaw), math.sin(before.pose.yaw)
        lateral = -s * dx + c * dy
        forward = c * dx + s * dy
        sign = 1.0 if after.side == "left" else -1.0
        lateral_min = separation * math.cos(STEP_YAW_MAX) - step_length * math.sin(STEP_YAW_MAX)
        assert sign * lateral >= lateral_min - 1e-9
        assert abs(forward) <= step_length + separation / 2 * math.sin(STEP_YAW_MAX) + 1e-9
    times = [(step.t_start, step.t_end) for step in steps]
    assert all(t0 <= t1 for t0, t1 in times)
    assert all(b[0] >= a[0] for a, b in zip(times, times[1:], strict=False))
    assert steps[-1].t_end == steps[-2].t_end == pytest.approx((len(steps) - 1) * period)
    final = steps[-2:]
    mid = ((final[0].pose.x + final[1].pose.x) / 2, (final[0].pose.y + final[1].pose.y) / 2)
    assert np.allclose(mid, goal, atol=1e-9)


# ------------------------------------------------ direct step: the shortest landmark wins
@pytest.mark.parametrize("ahead_first", [True, False])
def test_direct_step_keeps_the_shortest_valid_path_among_landmarks(ahead_first):
    # "ahead" lies on the start-goal line beyond the goal: the straight segment (length 4 m, the
    # shortest of all paths) keeps it dead ahead. "beside" sits 1 m off the middle of that line:
    # walking straight past it would put it at 90 deg, so its optimal path is strictly longer.
    ahead = {"name": "ahead", "position": [4.5, 0.0]}
    beside = {"name": "beside", "position": [0.0, -1.0]}
    world = Map.from_dict({"schema_version": 1, "bounds": [-3, -3, 5, 3], "robot": {"radius": 0.2},
                           "landmarks": [ahead, beside] if ahead_first else [beside, ahead]})
    start, goal = Pose2D(-2.0, 0.0, 0.0), Pose2D(2.0, 0.0, 0.0)
    assert optimal_path(start.xy, goal.xy, FOV.symmetric(world.sensor.fov_half_angle),
                        (0.0, -1.0)).length > 4.0 + 1e-3
    alone = Map.from_dict({"schema_version": 1, "bounds": [-3, -3, 5, 3], "robot": {"radius": 0.2},
                           "landmarks": [beside]})
    other = plan(alone, start, goal, roadmap_size=50)  # "beside" alone: a valid, longer direct path
    assert other.roadmap is None and other.length > 4.0 + 1e-3
    result = plan(world, start, goal, roadmap_size=50)
    assert [segment.landmark for segment in result.subsegments] == ["ahead"]
    assert result.length == pytest.approx(4.0, abs=1e-9)
    assert result.roadmap is None
    # the recursion's direct step on its own: the shorter path's landmark, then the other's longer path
    solver = global_planner._Recursion(world, 0, 100, 10, "rotate")
    landmark, path = solver.try_direct(start, [0, 1], goal, [0, 1])
    assert landmark == (0 if ahead_first else 1)
    assert path.length == pytest.approx(4.0, abs=1e-12) and path.word == "S"
    other, longer = solver.try_direct(start, [1 - landmark], goal, [1 - landmark])
    assert other == 1 - landmark and longer.length > 4.0 + 1e-3
    assert solver.optimal_paths == 3
