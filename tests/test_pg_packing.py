"""pg/packing.QPPacker: blocks written into the QP parameter vectors, against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pg_scenes import walked

from visiwalk.maps.types import Pose2D
from visiwalk.pg.generator import PatternGenerator
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.reference import ConstantReference

PHI = math.radians(45.0)


@pytest.mark.parametrize("margin_deg", [0.0, 3.0, 10.0])
def test_fov_rows_are_the_landmark_direction_plus_minus_phi_minus_margin(margin_deg):
    parameters = WalkingParameters(fov_margin=math.radians(margin_deg))
    landmark = np.array([3.0, 1.0])
    walker = PatternGenerator(parameters, Pose2D(0.0, 0.0, 0.3), "daqp", landmark=landmark,
                              fov_half_angle=PHI)
    walker.step(ConstantReference(0.1, 0.0, 0.0, parameters))
    low, high = walker.packer.orientation["fov_low"], walker.packer.orientation["fov_high"]
    half_width = PHI - math.radians(margin_deg)
    assert np.allclose(high - low, 2.0 * half_width, atol=1e-12)
    # centred on the landmark direction seen from the CoM (which stays within 0.5 m of the start)
    centre = 0.5 * (low + high)
    assert np.all(np.abs(centre - math.atan2(1.0, 3.0)) < math.atan2(0.5, 2.5))


def test_without_a_landmark_the_fov_rows_are_unbounded():
    parameters = WalkingParameters()
    walker = PatternGenerator(parameters, Pose2D(0.0, 0.0, 0.0), "daqp")
    walker.step(ConstantReference(0.1, 0.0, 0.0, parameters))
    assert np.all(walker.packer.orientation["fov_low"] < -1e9)
    assert np.all(walker.packer.orientation["fov_high"] > 1e9)


# ---------------------------------------------------------------------------
# The element functions (interpreted: same operations as the compiled ones) against numpy.
# ---------------------------------------------------------------------------


def test_heading_target_is_the_clipped_linear_correction_minus_the_yaw_error():
    from visiwalk.pg.packing import angle_functions
    from visiwalk.pg.reference import MAX_LINEAR_CORRECTION

    heading, _ = angle_functions(5, compiled=False)
    points = np.array([[0.4, -0.3], [1.2, 0.5], [-2.0, 0.1], [0.0, 3.0], [5.0, -4.0]])
    x0, y0, gx, gy, base, delta = 0.3, -0.5, 0.7, -0.2, 1.1, 0.05
    correction = np.clip((points[:, 0] - x0) * gx + (points[:, 1] - y0) * gy, -MAX_LINEAR_CORRECTION,
                         MAX_LINEAR_CORRECTION)
    assert correction.min() == -MAX_LINEAR_CORRECTION and correction.max() == MAX_LINEAR_CORRECTION
    result = np.asarray(heading(points.reshape(-1), [x0, y0, gx, gy, base, delta])).ravel()
    np.testing.assert_allclose(result, base + correction - delta, atol=1e-15)


def test_fov_window_unwraps_near_the_reference_and_shifts_both_bounds_back():
    """Oracle: wrap_angles (maps.types), whose [-pi, pi) convention maps the ulp below -pi to -pi."""
    from visiwalk.maps.types import wrap_angles
    from visiwalk.pg.packing import angle_functions

    _, window = angle_functions(6, compiled=False)
    reference, width, delta = 0.0, 0.6, -0.04
    psi = np.array([0.3, -2.9, 3.1, np.nextafter(-math.pi, -np.inf), math.pi, 7.0])
    bounds = np.asarray(window(psi, [reference, width, delta])).ravel()
    unwrapped = reference + wrap_angles(psi - reference)
    np.testing.assert_allclose(bounds[:6], unwrapped - width - delta, atol=1e-15)
    np.testing.assert_allclose(bounds[6:], unwrapped + width - delta, atol=1e-15)
    shifted = np.asarray(window(psi + 10.0, [10.0, width, delta])).ravel()  # a reference far from 0
    np.testing.assert_allclose(shifted[:6], 10.0 + wrap_angles(psi) - width - delta, atol=1e-12)


def test_support_trig_is_the_known_yaw_plus_the_selected_slot_yaw():
    from visiwalk.pg.packing import support_function

    n = 4
    function = support_function(n, compiled=False)
    fixed_yaw = np.array([0.2, 0.0, 0.0, 0.0])
    select0, select1, mask = np.array([0, 1, 0, 0.0]), np.array([0, 0, 1, 1.0]), np.array([1, 0, 0, 0.0])
    slot_yaw = np.array([0.4, -0.7])
    center = np.array([[1.5, -2.5], [9.0, 9.0], [9.0, 9.0], [9.0, 9.0]])
    out = np.asarray(function(fixed_yaw, np.concatenate([select0, select1, mask]), slot_yaw,
                              center.reshape(-1))).ravel()
    yaw = np.array([0.2, 0.4, -0.7, -0.7])
    expected = np.concatenate([[1.5, 0, 0, 0], [-2.5, 0, 0, 0], np.cos(yaw), np.sin(yaw)])
    np.testing.assert_allclose(out, expected, atol=1e-15)


# ---------------------------------------------------------------------------
# The blocks a generator's iteration writes, by hand (start at (1, 2), yaw 0.3, left foot first).
# ---------------------------------------------------------------------------

START = Pose2D(1.0, 2.0, 0.3)


def _walker(steps: int, **keywords):
    return walked(WalkingParameters(), START, steps, **keywords)


def _left_foot():
    return (1.0 - 0.1 * math.sin(0.3), 2.0 + 0.1 * math.cos(0.3))


def test_the_first_iteration_writes_the_hand_orientation_blocks():
    """k = 0: samples 1..7 in the initial double support, 8..15 on step 0 (left), 16 on step 1
    (right, slot 0); slot 1 (step 2, left) unused. Both-leg hip window +-30 deg, shrunk by
    feet_yaw_step_max / 2 = 0.16 on single support."""
    walker, _ = _walker(1)
    o = walker.packer.orientation
    window = math.radians(30.0)
    np.testing.assert_allclose(o["hip_low"], [-window] * 7 + [-window + 0.16] * 9, atol=1e-15)
    np.testing.assert_allclose(o["hip_high"], [window] * 7 + [window - 0.16] * 9, atol=1e-15)
    assert o["previous_yaw"][0] == pytest.approx(0.3, abs=1e-15)
    np.testing.assert_allclose(o["slot_nominal"], [0.3, 0.3], atol=1e-15)
    np.testing.assert_allclose(o["feet_low"], [-0.32, -1e20])
    np.testing.assert_allclose(o["feet_high"], [0.09, 1e20])
    np.testing.assert_array_equal(o["slot_weight"], [0.0, 1.0])
    np.testing.assert_array_equal(o["select"], [0.0] * 15 + [1.0] + [0.0] * 16)
    np.testing.assert_allclose(o["fixed_yaw"], [0.3] * 15 + [0.0], atol=1e-15)
    p = walker.packer.position
    np.testing.assert_array_equal(p["kin_enable"], [1.0, 0.0])
    np.testing.assert_array_equal(p["slot_weight"], [0.0, 1.0])
    np.testing.assert_array_equal(p["kin_mirror"], [1.0, -1.0])  # a right foot as given, a left one mirrored
    np.testing.assert_allclose(p["previous_xy"], _left_foot(), atol=1e-15)


def test_slot_nominal_yaws_are_each_slots_last_solution():
    walker, reference = _walker(12)
    steps = walker.support.slot_steps
    walker.last_slots[steps[0]] = (0.0, 0.0, -0.25)
    walker.last_slots[steps[1]] = (0.0, 0.0, 0.45)
    walker.packer.fill_orientation(walker.support, walker.trunk, walker.predicted_xy, reference,
                                   walker.last_slots, None, None, np.zeros(3))
    np.testing.assert_array_equal(walker.packer.orientation["slot_nominal"], [-0.25, 0.45])


def test_fill_position_writes_the_supports_the_reachability_frames_and_the_guesses():
    """After 12 iterations (support of iteration 11: samples 12..15 on step 0, 16..23 on step 1 =
    slot 0, 24..27 on step 2 = slot 1), for slot yaws (0.4, -0.7)."""
    walker, reference = _walker(12)
    packer, support = walker.packer, walker.support
    assert support.slot_steps == (1, 2)
    slot_yaw = np.array([0.4, -0.7])
    x0, y0 = _left_foot()

    def fill(last_slots):
        packer.fill_position(support, walker.com_x, walker.com_y, reference, slot_yaw,
                             lambda: np.full(16, 0.3), last_slots)
        return packer.position

    v = fill({})
    yaw = np.array([0.3] * 4 + [0.4] * 8 + [-0.7] * 4)
    np.testing.assert_allclose(v["cos"], np.cos(yaw), atol=1e-15)
    np.testing.assert_allclose(v["sin"], np.sin(yaw), atol=1e-15)
    np.testing.assert_allclose(v["fixed_x"], [x0] * 4 + [0.0] * 12, atol=1e-15)
    np.testing.assert_allclose(v["fixed_y"], [y0] * 4 + [0.0] * 12, atol=1e-15)
    np.testing.assert_allclose(v["previous_xy"], [x0, y0], atol=1e-15)
    np.testing.assert_allclose(v["kin_cos"], [math.cos(0.3), math.cos(0.4)], atol=1e-15)
    np.testing.assert_allclose(v["kin_sin"], [math.sin(0.3), math.sin(0.4)], atol=1e-15)
    np.testing.assert_array_equal(v["kin_enable"], [1.0, 1.0])
    np.testing.assert_array_equal(v["slot_weight"], [0.0, 0.0])
    # no previous solution: each guess one feet separation beside the foot before it (right, then left)
    across = np.array([-math.sin(0.3), math.cos(0.3)])
    foot = np.array([x0, y0])
    guesses = np.column_stack([v["slot_nominal_x"], v["slot_nominal_y"]])
    np.testing.assert_allclose(guesses, [foot - 0.2 * across, foot + 0.2 * across], atol=1e-15)
    # slot 0 solved before: its solution, and slot 1 beside it (across its yaw -0.5)
    v = fill({1: (1.3, 1.7, -0.5)})
    np.testing.assert_allclose([v["slot_nominal_x"][0], v["slot_nominal_y"][0]], [1.3, 1.7], atol=1e-15)
    np.testing.assert_allclose([v["slot_nominal_x"][1], v["slot_nominal_y"][1]],
                               [1.3 - 0.2 * math.sin(-0.5), 1.7 + 0.2 * math.cos(-0.5)], atol=1e-15)


def test_the_final_stance_centre_is_offset_across_the_free_slots_yaw():
    walker, reference = _walker(20)
    walker.request_stop()
    closing = walker.timeline.closing_step
    lateral = (0.1 if walker.timeline.side(closing) == "left" else -0.1)
    for _ in range(8):
        walker.step(reference)
        if walker.support.plan.closing:
            break
    plan = walker.support.plan
    assert plan.closing
    slot_yaw = np.array([0.4, -0.7])
    walker.packer.fill_position(walker.support, walker.com_x, walker.com_y, reference, slot_yaw,
                                lambda: np.full(16, 0.3), walker.last_slots)
    v = walker.packer.position
    for begin, end, slot, run_lateral in plan.closing:
        assert run_lateral == lateral
        np.testing.assert_allclose(v["fixed_x"][begin:end], -math.sin(slot_yaw[slot]) * lateral, atol=1e-15)
        np.testing.assert_allclose(v["fixed_y"][begin:end], math.cos(slot_yaw[slot]) * lateral, atol=1e-15)


@pytest.mark.parametrize("behind", [False, True])
def test_the_fov_rows_of_an_estimate_are_fov_bounds_shifted_back_into_the_true_frame(behind):
    """Oracle: pg.orientation.fov_bounds (numpy) at the estimated positions and trunk yaw, minus the
    estimate's yaw error. Behind: the landmark 0.3 rad short of pi from the estimated trunk yaw, so
    the directions are unwrapped near the estimated yaw (trunk + 0.2), not the true one (or trunk - 0.2)."""
    from visiwalk.pg.orientation import fov_bounds

    walker, reference = _walker(6)
    offset = np.array([0.05, -0.03, 0.2])
    if behind:
        direction = walker.trunk[0] + offset[2] + math.pi - 0.3
        centre = walker.predicted_xy.mean(axis=0) + offset[:2]
        landmark = centre + 3.0 * np.array([math.cos(direction), math.sin(direction)])
    else:
        landmark = np.array([4.0, 3.0])  # in view from the start (bearing 0.32 rad, trunk 0.3)
    walker.packer.fill_orientation(walker.support, walker.trunk, walker.predicted_xy, reference,
                                   walker.last_slots, landmark, PHI, offset)
    low, high = fov_bounds(walker.predicted_xy + offset[:2], landmark, PHI, walker.parameters.fov_margin,
                           walker.trunk[0] + offset[2])
    np.testing.assert_allclose(walker.packer.orientation["fov_low"], low - offset[2], atol=1e-12)
    np.testing.assert_allclose(walker.packer.orientation["fov_high"], high - offset[2], atol=1e-12)
    centre = (low + high) / 2.0
    assert np.all(np.abs(centre - (walker.trunk[0] + offset[2])) < math.pi)


def test_fill_regions_moves_the_known_foot_and_the_com_into_the_estimate():
    from visiwalk.pg.obstacles import closing_offset

    walker, reference = _walker(20)
    walker.request_stop()
    for _ in range(8):
        walker.step(reference)
        if any(side is not None for side in walker.support.plan.closing_slots):
            break
    calls = {}

    class Regions:
        def update(self, step, previous_xy, com_xy):
            calls["update"] = (step, np.array(previous_xy), np.array(com_xy))

        def fill(self, views, offset, used, offsets):
            calls["fill"] = (views, np.array(offset), np.array(used), offsets)

    offset = (0.1, -0.2, 0.05)
    slot_yaw = np.array([0.4, -0.7])
    com = np.array([0.7, 0.9])
    walker.packer.fill_regions(Regions(), walker.support, com, slot_yaw, offset)
    step, previous_xy, com_xy = calls["update"]
    assert step == walker.support.slot_steps[0]
    np.testing.assert_allclose(previous_xy, np.array(walker.support.previous[:2]) + [0.1, -0.2], atol=1e-15)
    np.testing.assert_allclose(com_xy, [0.8, 0.7], atol=1e-15)
    views, written_offset, used, offsets = calls["fill"]
    assert views is walker.packer.position
    np.testing.assert_allclose(written_offset, [0.1, -0.2])
    np.testing.assert_array_equal(used, walker.support.plan.slot_used)
    sides = walker.support.plan.closing_slots
    assert any(side is not None for side in sides)
    for slot, side in enumerate(sides):
        if side is None:
            assert offsets[slot] is None
        else:
            np.testing.assert_allclose(offsets[slot], closing_offset(walker.parameters, slot_yaw[slot], side))
