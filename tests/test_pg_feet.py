"""Foot geometry against shapely (independent polygon code)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import MultiPoint, Point, Polygon

from visiwalk.pg.feet import (
    double_support_region,
    halfplanes,
    reachability_halfplanes,
    reachability_vertices,
    rotation,
    single_support_region,
)
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.support import NO_STEP, SupportTimeline, horizon_layout

PARAMETERS = WalkingParameters()
# mpc.md: right foot relative to a left support.
RIGHT_POLYGON = Polygon([(-0.28, -0.2), (-0.2, -0.3), (0.0, -0.4), (0.2, -0.3), (0.28, -0.2)])


@settings(max_examples=60, deadline=None)
@given(st.floats(-0.5, 0.5), st.floats(-0.6, 0.6), st.sampled_from(["left", "right"]))
def test_reachability_halfplanes_match_polygon(x, y, side):
    normals, offsets = reachability_halfplanes(PARAMETERS, side)
    point = np.array([x, y])
    mirrored = Polygon([(px, -py) for px, py in RIGHT_POLYGON.exterior.coords])
    polygon = RIGHT_POLYGON if side == "right" else mirrored
    inside = bool(np.all(normals @ point <= offsets + 1e-12))
    distance = polygon.exterior.distance(Point(x, y))
    if distance > 1e-9:
        assert inside == polygon.contains(Point(x, y))


def test_reachability_vertices_are_mirrored():
    right = reachability_vertices(PARAMETERS, "right")
    left = reachability_vertices(PARAMETERS, "left")
    assert Polygon(right).equals(RIGHT_POLYGON)
    assert np.isclose(Polygon(left).area, RIGHT_POLYGON.area)
    assert np.all(left[:, 1] >= 0.2 - 1e-12)


def test_halfplanes_reject_clockwise():
    with pytest.raises(ValueError):
        halfplanes(np.array([[0, 0], [0, 1], [1, 1], [1, 0]]))


@settings(max_examples=40, deadline=None)
@given(st.floats(-2, 2), st.floats(-2, 2), st.floats(-3.1, 3.1))
def test_double_support_is_convex_hull_of_soles(x, y, yaw):
    left = np.array([x, y]) + rotation(yaw) @ np.array([0.0, 0.1])
    right = np.array([x, y]) - rotation(yaw) @ np.array([0.0, 0.1])
    region = double_support_region(PARAMETERS, left, right, yaw)
    soles = [single_support_region(PARAMETERS, foot, yaw).corners() for foot in (left, right)]
    hull = MultiPoint(np.vstack(soles)).convex_hull
    assert Polygon(region.corners()).symmetric_difference(hull).area < 1e-9


def test_timeline_and_layout():
    timeline = SupportTimeline(8, 8, "left")
    assert timeline.phase(0)[0] == (-1, 0)
    assert timeline.phase(8)[0][0] == 0
    assert timeline.phase(16)[0][0] == 1
    assert timeline.side(1) == "right" and timeline.side(2) == "left" and timeline.side(-1) == "right"
    layout = horizon_layout(timeline, 12, 16, {-1, 0})
    # samples 13..28: 3 on step 0 (known), 8 on step 1 (slot 0), 5 on step 2 (slot 1)
    assert layout.fixed_mask.sum() == 3
    assert layout.slot_select[:, 0].sum() == 8 and layout.slot_select[:, 1].sum() == 5
    assert list(layout.slot_step) == [1, 2]
    layout = horizon_layout(timeline, 12, 16, {-1, 0, 1})
    assert layout.fixed_mask.sum() == 11 and not layout.slot_used[1]
    closing = timeline.with_closing_step(2)
    layout = horizon_layout(closing, 12, 16, {-1, 0})
    # the final double support on (1, 2) with 2 not pinned yet is the sole of slot 0
    assert layout.slot_select[:, 0].sum() == 13 and not layout.slot_used[1]


def test_parameters_from_robot_and_validation():
    from visiwalk.maps.model import RobotSpec

    assert WalkingParameters.from_robot(RobotSpec()) == WalkingParameters()  # the same HRP-2 defaults
    spec = RobotSpec(foot_length=0.25, foot_width=0.15, foot_separation=0.22, step_period=1.0,
                     com_height=0.7)
    parameters = WalkingParameters.from_robot(spec, horizon=12)
    assert parameters.step_period == 1.0 and parameters.com_height == 0.7
    assert parameters.foot_length == 0.25 and parameters.foot_width == 0.15
    assert parameters.foot_separation == 0.22 and parameters.horizon == 12
    with pytest.raises(ValueError):
        WalkingParameters(step_period=0.85)
    with pytest.raises(ValueError):
        WalkingParameters(cop_margin_x=0.2)
    with pytest.raises(ValueError):
        WalkingParameters(horizon=17)


# ------------------------------------------------------- sole corners and drawings
def sole_world():
    from conftest import EXAMPLES

    from visiwalk.maps import load_map

    return load_map(EXAMPLES / "garcia2013.yaml")


@settings(max_examples=40, deadline=None)
@given(st.floats(-5, 5), st.floats(-5, 5), st.floats(-4, 4))
def test_sole_corners_match_the_map_foot_polygons(x, y, yaw):
    from visiwalk.maps.types import sole_corners

    world = sole_world()
    half_length, half_width = world.robot.foot_length / 2, world.robot.foot_width / 2
    corners = sole_corners((x, y, yaw), world.robot.foot_length, world.robot.foot_width)
    polygon = world.foot_polygons(np.array([[x, y, yaw]]))[0]
    assert np.allclose(corners, np.asarray(polygon.exterior.coords)[:4], atol=1e-12)
    assert Polygon(corners).exterior.is_ccw
    assert Polygon(corners).area == pytest.approx(4 * half_length * half_width, rel=1e-12)
    front = corners[[0, 3]].mean(axis=0) - np.array([x, y])
    assert front == pytest.approx(half_length * np.array([np.cos(yaw), np.sin(yaw)]), abs=1e-12)


def drawn_soles(axes):
    from matplotlib.patches import Polygon as PolygonPatch

    return [patch for patch in axes.patches if isinstance(patch, PolygonPatch)]


def test_plan_and_walk_plots_draw_the_same_soles():
    from matplotlib.colors import to_rgb
    from matplotlib.figure import Figure

    from visiwalk.cli.pg_plot import draw_walk
    from visiwalk.cli.plan_plot import draw_soles
    from visiwalk.maps.types import Pose2D, sole_corners
    from visiwalk.pg.walk import simulate_constant

    result = simulate_constant((0.2, 0.0, 0.2), 1.6)
    walk_axes = Figure().add_subplot()
    draw_walk(walk_axes, result)
    plan_axes = Figure().add_subplot()
    draw_soles(plan_axes, result.footsteps, PARAMETERS.foot_length, PARAMETERS.foot_width)
    walk_soles, plan_soles = drawn_soles(walk_axes), drawn_soles(plan_axes)
    assert len(walk_soles) == len(plan_soles) == len(result.footsteps) >= 4
    colours = {"left": to_rgb("tab:red"), "right": to_rgb("tab:blue")}
    for step, walk_patch, plan_patch in zip(result.footsteps, walk_soles, plan_soles, strict=True):
        pose: Pose2D = step.pose
        expected = sole_corners(pose, PARAMETERS.foot_length, PARAMETERS.foot_width)
        for patch in (walk_patch, plan_patch):
            assert np.allclose(patch.get_xy()[:4], expected, atol=1e-12)
            assert to_rgb(patch.get_facecolor()) == pytest.approx(colours[step.side])
    labels = walk_axes.get_legend_handles_labels()[1]
    assert "left sole" in labels and "right sole" in labels


def test_side_signs_put_the_left_foot_on_the_left():
    from visiwalk.pg.feet import other_side, side_sign

    assert side_sign("left") == 1.0 and side_sign("right") == -1.0
    assert other_side("left") == "right" and other_side("right") == "left"
    parameters = WalkingParameters()
    # Reachable positions of the left foot (relative to the right one) lie on its left, and mirrored.
    assert np.all(reachability_vertices(parameters, "left")[:, 1] > 0.0)
    assert np.all(reachability_vertices(parameters, "right")[:, 1] < 0.0)


@pytest.mark.parametrize(("double", "single"), [(8, 8), (2, 5), (10, 3)])
def test_landings_liftoffs_and_phases_agree(double, single):
    timeline = SupportTimeline(double, single, "right")
    for step in range(1, 6):
        landing = timeline.landing_sample(step)
        assert landing == double + single * step
        assert timeline.phase(landing)[0] == (step, NO_STEP)
        assert timeline.phase(landing - 1)[0][0] == step - 1
        assert timeline.liftoff_sample(step) == timeline.landing_sample(step + 1)
        assert timeline.phase(landing)[1] == timeline.liftoff_sample(step)
    assert timeline.liftoff_sample(-1) == double and timeline.landing_sample(0) == 0


@given(st.floats(-3, 3), st.floats(-3, 3), st.floats(-3.2, 3.2))
def test_initial_and_closing_feet_sit_beside_each_other_across_the_yaw(x, y, yaw):
    """Oracle: the lateral unit (-sin yaw, cos yaw) written out; left = +, right = -."""
    from visiwalk.pg.feet import closing_foot, initial_feet

    lateral = np.array([-np.sin(yaw), np.cos(yaw)])
    separation = PARAMETERS.foot_separation
    feet = initial_feet(PARAMETERS, (x, y), yaw)
    np.testing.assert_allclose(feet["left"], np.array([x, y]) + separation / 2 * lateral, atol=1e-12)
    np.testing.assert_allclose(feet["right"], np.array([x, y]) - separation / 2 * lateral, atol=1e-12)
    # Closing a stance: the landing foot goes one full separation beside the support foot.
    np.testing.assert_allclose(closing_foot(PARAMETERS, feet["right"], yaw, "left"), feet["left"], atol=1e-12)
    np.testing.assert_allclose(closing_foot(PARAMETERS, feet["left"], yaw, "right"), feet["right"],
                               atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.floats(-2, 2), st.floats(-2, 2), st.floats(-3.2, 3.2), st.floats(0.02, 0.2), st.floats(0.01, 0.1))
def test_support_region_contains_exactly_its_rotated_rectangle(x, y, yaw, half_length, half_width):
    """Oracle: shapely's rectangle built from the body axes (cos, sin) and (-sin, cos) by hand."""
    from visiwalk.pg.feet import SupportRegion

    region = SupportRegion((x, y), yaw, half_length, half_width)
    ahead, left = np.array([np.cos(yaw), np.sin(yaw)]), np.array([-np.sin(yaw), np.cos(yaw)])
    centre = np.array([x, y])
    rectangle = Polygon([centre + sa * half_length * ahead + sl * half_width * left
                         for sa, sl in ((1, 1), (-1, 1), (-1, -1), (1, -1))])
    rng = np.random.default_rng(int(1000 * abs(x + y)) % 2**32)
    points = centre + rng.uniform(-0.25, 0.25, (200, 2))
    for point in points:
        if abs(rectangle.exterior.distance(Point(point))) < 1e-9:
            continue
        assert region.contains(point) == rectangle.contains(Point(point))
    assert region.contains(centre + 0.99 * half_length * ahead + 0.99 * half_width * left)
    assert Polygon(region.corners()).symmetric_difference(rectangle).area < 1e-12


@pytest.mark.parametrize("closing", [1, 2, 5])
def test_after_a_stop_the_closing_step_and_the_foot_before_it_never_lift_off(closing):
    """Hand timeline: D = 4, S = 6; the stance closes with step ``closing``: steps closing - 1 and
    closing stand to the end, every earlier foot lifts off when the next step lands."""
    timeline = SupportTimeline(4, 6, "left").with_closing_step(closing)
    assert timeline.liftoff_sample(closing) is None and timeline.liftoff_sample(closing - 1) is None
    assert timeline.liftoff_sample(closing + 3) is None
    for step in range(0, closing - 1):
        assert timeline.liftoff_sample(step) == 4 + 6 * (step + 1)
    if closing > 1:
        assert timeline.liftoff_sample(-1) == 4
    final = timeline.phase(4 + 6 * closing + 50)
    assert final == ((closing - 1, closing), None)
