"""pg/obstacles.py unit by unit (issue 15): fast, against shapely and hand values.

The walks that use these rows (soles off the obstacles, the CoM at the robot
radius) are in ``tests/test_obstacle_walks.py``, which runs these tests first.
"""

from __future__ import annotations

import math

import pytest

from visiwalk.pg.obstacles import COM_ROWS, FOOT_ROWS, ObstacleAvoidance
from visiwalk.pg.walk import SimulationSettings


def test_region_rows_are_in_the_position_qp():
    from visiwalk.pg import formulation

    parameters = SimulationSettings().parameters
    plain = formulation.position_problem(parameters).qp
    with_regions = formulation.position_problem(parameters, regions=True).qp
    rows = int(with_regions.constraints.numel()) - int(plain.constraints.numel())
    assert rows == 2 * FOOT_ROWS + parameters.horizon * COM_ROWS
    assert len(with_regions.row_range("regions")) == rows



WALL_DOCUMENT = {
    "schema_version": 1, "bounds": [-2.0, -3.0, 6.0, 3.0], "robot": {"radius": 0.3},
    "sensor": {"fov_half_angle_deg": 45.0},
    "landmarks": [{"name": "L", "position": [-1.5, 0.0]}],
    "obstacles": [{"type": "rectangle", "rect": [2.0, 0.0, 0.1, 2.5]}],
}


def _views(horizon: int):
    import numpy as np

    from visiwalk.pg.obstacles import region_blocks

    return {name: np.full(size, np.nan) for name, size in region_blocks(horizon)}


def test_for_map_inflates_feet_by_the_sole_half_diagonal_and_com_by_the_radius():
    from visiwalk.maps import Map
    from visiwalk.pg.obstacles import COM_SAMPLE_MARGIN

    world = Map.from_dict(WALL_DOCUMENT)
    parameters = SimulationSettings().parameters
    avoidance = ObstacleAvoidance.for_map(world, parameters, margin=0.05)
    half = max(math.hypot(parameters.foot_length, parameters.foot_width),
               math.hypot(world.robot.foot_length, world.robot.foot_width)) / 2.0
    assert avoidance.feet.radius == pytest.approx(half + 0.05)
    assert avoidance.com.radius == pytest.approx(0.3 + 0.05 + COM_SAMPLE_MARGIN)
    assert avoidance.feet.rows == FOOT_ROWS and avoidance.com.rows == COM_ROWS
    assert avoidance.margin == 0.05
    other = ObstacleAvoidance.for_map(world, parameters, radius=0.5)
    assert other.com.radius == pytest.approx(0.5 + COM_SAMPLE_MARGIN)


def test_tracker_updates_on_a_new_slot_or_when_the_com_leaves_its_region():
    from visiwalk.maps import Map

    world = Map.from_dict(WALL_DOCUMENT)
    tracker = ObstacleAvoidance.for_map(world, SimulationSettings().parameters).start()
    tracker.update(3, (0.0, 0.1), (0.0, 0.0))
    assert tracker.updates == 1 and tracker.key == 3
    assert tracker.foot_region.contains((0.0, 0.1)) and tracker.com_region.contains((0.0, 0.0))
    tracker.update(3, (0.0, 0.1), (0.05, 0.0))  # same slot, CoM inside: kept
    assert tracker.updates == 1
    tracker.update(4, (0.0, 0.1), (0.05, 0.0))  # new slot
    assert tracker.updates == 2 and tracker.key == 4
    tracker.update(4, (0.0, 0.1), (5.0, 2.5))  # CoM outside its region
    assert tracker.updates == 3
    assert tracker.com_region.contains(tracker.com_region.seed)


def test_fill_shifts_rows_to_the_true_frame_and_pads_unused_slots():
    import numpy as np

    from visiwalk.maps import Map
    from visiwalk.maps.regions import PADDING_OFFSET
    from visiwalk.pg.obstacles import closing_offset, fill_padding

    world = Map.from_dict(WALL_DOCUMENT)
    parameters = SimulationSettings().parameters
    tracker = ObstacleAvoidance.for_map(world, parameters).start()
    tracker.update(0, (0.5, 0.1), (0.4, 0.0))
    views = _views(parameters.horizon)
    offset = np.array([0.1, -0.2, 0.3])  # estimated - true (x, y, yaw: yaw unused)
    closing = closing_offset(parameters, 0.0, "left")
    np.testing.assert_allclose(closing, [0.0, parameters.foot_separation], atol=1e-15)
    np.testing.assert_allclose(closing_offset(parameters, math.pi / 2.0, "right"),
                               [parameters.foot_separation, 0.0], atol=1e-12)
    tracker.fill(views, offset, (True, False), (closing, None))
    foot, com = tracker.foot_region, tracker.com_region
    part = slice(0, FOOT_ROWS)
    np.testing.assert_array_equal(views["foot_region_ax"][part], foot.normals[:, 0])
    np.testing.assert_array_equal(views["foot_region_ay"][part], foot.normals[:, 1])
    # A true position p satisfies the rows iff p + o is in the estimated-frame region.
    rng = np.random.default_rng(0)
    points = rng.uniform([-2.0, -3.0], [6.0, 3.0], (400, 2))
    true_rows = points @ np.column_stack([views["com_region_ax"], views["com_region_ay"]]).T
    inside = np.all(true_rows <= views["com_region_b"], axis=1)
    np.testing.assert_array_equal(inside, com.contains(points + offset[:2]))
    # Foot slot 0: the foot and its closing foot (at F + d) both in the region.
    foot_rows = points @ foot.normals.T <= views["foot_region_b"][part]
    both = foot.contains(points + offset[:2]) & foot.contains(points + offset[:2] + closing)
    np.testing.assert_array_equal(np.all(foot_rows, axis=1), both)
    # Slot 1 unused: padding rows 0 p <= 1.
    unused = slice(FOOT_ROWS, 2 * FOOT_ROWS)
    assert np.all(views["foot_region_ax"][unused] == 0.0) and np.all(views["foot_region_ay"][unused] == 0.0)
    assert np.all(views["foot_region_b"][unused] == PADDING_OFFSET)
    fill_padding(views)
    for name, values in views.items():
        assert np.all(values == (PADDING_OFFSET if name.endswith("_b") else 0.0)), name


@pytest.mark.parametrize(("robot", "half_diagonal"), [
    ({"foot_length": 0.10, "foot_width": 0.05}, 0.128666),  # the generator's sole 0.2172 x 0.138 is larger
    ({"foot_length": 0.30, "foot_width": 0.20}, 0.180278),  # the map's sole is larger
])
def test_feet_are_inflated_by_the_half_diagonal_of_the_larger_sole(robot, half_diagonal):
    """Hand values: sqrt(0.2172^2 + 0.138^2) / 2 and sqrt(0.3^2 + 0.2^2) / 2."""
    from visiwalk.maps import Map

    document = dict(WALL_DOCUMENT, robot={"radius": 0.3, **robot})
    parameters = SimulationSettings().parameters
    assert (parameters.foot_length, parameters.foot_width) == (0.2172, 0.138)
    avoidance = ObstacleAvoidance.for_map(Map.from_dict(document), parameters)
    assert avoidance.feet.radius == pytest.approx(half_diagonal, abs=1e-6)


def test_region_rows_act_on_each_footstep_and_each_predicted_com_position():
    """The rows of :func:`region_rows` evaluated numerically against ``a · p`` written out in numpy."""
    from types import SimpleNamespace

    import casadi as ca
    import numpy as np

    from visiwalk.pg.obstacles import region_blocks, region_rows
    from visiwalk.pg.qp import INFINITY

    parameters = SimulationSettings().parameters
    n = parameters.horizon
    block = {name: ca.SX.sym(name, size) for name, size in region_blocks(n)}
    foot_x, foot_y = ca.SX.sym("fx", 2), ca.SX.sym("fy", 2)
    com_x, com_y = ca.SX.sym("cx", n), ca.SX.sym("cy", n)
    terms = SimpleNamespace(block=block, foot_x=[foot_x[0], foot_x[1]], foot_y=[foot_y[0], foot_y[1]],
                            position_x=[com_x[i] for i in range(n)], position_y=[com_y[i] for i in range(n)])
    rows = region_rows(terms, parameters)
    symbols = [*block.values(), foot_x, foot_y, com_x, com_y]
    function = ca.Function("rows", symbols, [rows.rows, rows.lower, rows.upper])
    rng = np.random.default_rng(3)
    values = {name: rng.normal(size=size) for name, size in region_blocks(n)}
    feet = rng.normal(size=(2, 2))
    com = rng.normal(size=(2, n))
    out, lower, upper = (np.array(value).ravel() for value in function(
        *values.values(), feet[0], feet[1], com[0], com[1]))
    expected = []
    for slot in range(2):
        part = slice(slot * FOOT_ROWS, (slot + 1) * FOOT_ROWS)
        expected.append(values["foot_region_ax"][part] * feet[0, slot]
                        + values["foot_region_ay"][part] * feet[1, slot])
    for i in range(n):
        expected.append(values["com_region_ax"] * com[0, i] + values["com_region_ay"] * com[1, i])
    np.testing.assert_allclose(out, np.concatenate(expected), rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(lower, np.full(out.size, -INFINITY))
    bounds = [values["foot_region_b"], *[values["com_region_b"]] * n]
    np.testing.assert_array_equal(upper, np.concatenate(bounds))


def test_the_foot_region_grows_from_the_support_foot_and_the_com_region_from_the_com():
    import numpy as np

    from visiwalk.maps import Map

    tracker = ObstacleAvoidance.for_map(Map.from_dict(WALL_DOCUMENT), SimulationSettings().parameters).start()
    tracker.update(1, (0.6, -0.3), (0.5, 0.2))
    np.testing.assert_array_equal(tracker.foot_region.seed, [0.6, -0.3])
    np.testing.assert_array_equal(tracker.com_region.seed, [0.5, 0.2])
