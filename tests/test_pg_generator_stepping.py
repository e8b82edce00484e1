"""pg/generator.PatternGenerator outside its QPs: initial stance, stop requests, freezing, the slots
kept and the CoM prediction of each iteration, against hand values and a step-by-step LIPM.

Timeline of the defaults: initial double support samples 0..7, step j >= 1 lands at 8 + 8 j,
a step is frozen once it lands in fewer than 3 samples, the final double support lasts 16 samples.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from herdt_model import lipm_predict
from pg_scenes import walked

from visiwalk.maps.types import Pose2D
from visiwalk.pg.generator import PatternGenerator
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.reference import ConstantReference

PARAMETERS = WalkingParameters()
N = PARAMETERS.horizon
T = PARAMETERS.sampling_period
START = Pose2D(1.0, 2.0, 0.3)


def walker_after(steps: int, reference=None, **keywords) -> tuple[PatternGenerator, object]:
    return walked(PARAMETERS, START, steps, reference or ConstantReference(0.15, 0.02, 0.2, PARAMETERS),
                  **keywords)


@pytest.mark.parametrize("first_support", ["left", "right"])
def test_the_initial_stance_puts_step_0_on_the_first_support_side(first_support):
    walker = PatternGenerator(PARAMETERS, START, "daqp", first_support=first_support)
    across = 0.1 * np.array([-math.sin(0.3), math.cos(0.3)])  # half the feet separation to the left
    left, right = np.array([1.0, 2.0]) + across, np.array([1.0, 2.0]) - across
    first, other = (left, right) if first_support == "left" else (right, left)
    np.testing.assert_allclose(walker.known[0][:2], first, atol=1e-15)
    np.testing.assert_allclose(walker.known[-1][:2], other, atol=1e-15)
    assert walker.known[0][2] == walker.known[-1][2] == pytest.approx(0.3, abs=1e-15)
    np.testing.assert_array_equal(walker.com_x, [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(walker.com_y, [2.0, 0.0, 0.0])
    assert walker.trunk[0] == pytest.approx(0.3, abs=1e-15)
    np.testing.assert_array_equal(walker.predicted_xy, np.tile([1.0, 2.0], (N, 1)))


@pytest.mark.parametrize(("iteration", "closing", "stop_sample"), [
    (5, 0, 5 + 16),     # in the initial double support: it simply stays in it
    (7, 0, 7 + 16),     # its last sample
    (8, 2, 24 + 16),    # walking: step 1 (lands at 16) is still free, closing step 2 lands at 24
    (13, 2, 24 + 16),   # step 1 lands in exactly 3 samples: not frozen yet, still the free one
    (14, 3, 32 + 16),   # step 1 lands in 2 samples: frozen, so step 2 is the free one
])
def test_a_stop_request_closes_after_the_next_free_step(iteration, closing, stop_sample):
    walker, _ = walker_after(iteration)
    assert walker.iteration == iteration
    walker.request_stop()
    assert walker.timeline.closing_step == closing
    assert walker.stop_sample == stop_sample
    assert walker.stopping and not walker.finished
    walker.request_stop()  # a second request changes nothing
    assert (walker.timeline.closing_step, walker.stop_sample) == (closing, stop_sample)


def test_a_stopped_walk_pins_the_closing_foot_beside_the_last_free_one_and_finishes_on_time():
    walker, reference = walker_after(8)
    walker.request_stop()  # last free step 1 (right), closing step 2 (left)
    assert walker.timeline.side(1) == "right" and walker.timeline.side(2) == "left"
    while 2 not in walker.known:
        walker.step(reference)
    assert walker.iteration == 15  # pinned with step 1, frozen by iteration 14 (landing(1) - 2)
    free, closing = walker.known[1], walker.known[2]
    across = 0.2 * np.array([-math.sin(free[2]), math.cos(free[2])])  # the left foot beside it
    np.testing.assert_allclose(closing[:2], np.array(free[:2]) + across, atol=1e-12)
    assert closing[2] == free[2]
    while not walker.finished:
        walker.step(reference)
    assert walker.iteration == 40


def test_footsteps_freeze_when_they_land_in_fewer_than_freeze_samples():
    walker, reference = walker_after(14)  # iterations 0..13 done: step 1 (landing 16) 3 samples away
    assert 1 not in walker.known
    walker.step(reference)  # iteration 14: 2 samples away
    assert 1 in walker.known and 2 not in walker.known
    assert walker.known[1] == walker.last_slots[1]


def test_with_freeze_samples_zero_a_step_is_frozen_at_its_landing():
    parameters = WalkingParameters(freeze_samples=0)
    # iterations 0..15: step 1 lands at 16
    walker, reference = walked(parameters, START, 16, ConstantReference(0.15, 0.0, 0.0, parameters))
    assert 1 not in walker.known
    walker.step(reference)
    assert 1 in walker.known
    for _ in range(20):
        walker.step(reference)
    assert {1, 2, 3} <= set(walker.known)


def test_landed_step_and_support_yaw_follow_the_timeline():
    walker, reference = walker_after(0)
    assert walker.landed_step() is None  # step 0 stands from the start, it does not land
    landed = {}
    while walker.iteration < 34:
        step = walker.landed_step()
        if step is not None:
            landed[walker.iteration] = step
        walker.step(reference)
    assert landed == {16: 1, 24: 2, 32: 3}
    assert walker.support_yaw() == walker.known[3][2]  # iteration 34: single support on step 3
    walker.request_stop()
    closing = walker.timeline.closing_step
    while closing not in walker.known:
        walker.step(reference)
    while walker.timeline.phase(walker.iteration)[0][1] != closing:
        walker.step(reference)
    # the final double support turns as the closing foot (turned here by a slip of that foot alone)
    walker.displace(0.0, 0.0, 0.25, from_step=closing)
    assert walker.support_yaw() == walker.known[closing][2] != walker.known[closing - 1][2]


def test_a_push_moves_the_predicted_com_too():
    walker, _ = walker_after(10)
    before = walker.predicted_xy.copy()
    walker.displace(0.03, -0.02)
    np.testing.assert_allclose(walker.predicted_xy, before + [0.03, -0.02], atol=1e-15)


def test_each_iteration_keeps_the_slots_it_used_and_predicts_the_com_step_by_step():
    """Oracle: the slots of the accepted solutions (positions [n + s], [2n + 2 + s], yaw [n + s]) and
    the LIPM integrated sample by sample (tests/herdt_model.py) from the state before the iteration:
    the predicted CoM of samples k+2 .. k+N, the last one repeated."""
    walker, reference = walker_after(0)
    checked = 0
    for _ in range(30):
        before_x, before_y, before_trunk = walker.com_x.copy(), walker.com_y.copy(), walker.trunk.copy()
        kept = dict(walker.last_slots)
        walker.step(reference)
        position, yaw = walker.position_qp.x, walker.orientation_qp.x
        for slot, step in enumerate(walker.support.slot_steps):
            solved = (position[N + slot], position[2 * N + 2 + slot], yaw[N + slot])
            if walker.support.plan.slot_used[slot] or step not in kept:
                assert walker.last_slots[step] == solved
                checked += 1
            else:
                assert walker.last_slots[step] == kept[step]
        predicted_x = lipm_predict(before_x, position[:N], T)[0]
        predicted_y = lipm_predict(before_y, position[N + 2:2 * N + 2], T)[0]
        expected = np.column_stack([predicted_x, predicted_y])
        np.testing.assert_allclose(walker.predicted_xy[:-1], expected[1:], atol=1e-12)
        np.testing.assert_allclose(walker.predicted_xy[-1], expected[-1], atol=1e-12)
        # the position QP's velocity reference is the robot-frame one turned by the predicted trunk yaw
        trunk = lipm_predict(before_trunk, yaw[:N], T)[0]
        views = walker.packer.position
        cos, sin = np.cos(trunk), np.sin(trunk)
        np.testing.assert_allclose(views["reference_x"], 0.15 * cos - 0.02 * sin, atol=1e-12)
        np.testing.assert_allclose(views["reference_y"], 0.15 * sin + 0.02 * cos, atol=1e-12)
        # the record's heading target: the first predicted sample's (trunk + yaw rate x T)
        assert walker.log.record().heading_reference == pytest.approx(before_trunk[0] + 0.2 * T, abs=1e-12)
    assert checked > 30
