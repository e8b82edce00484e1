"""pg/recorder.py on a hand-made generator: every array and statistic against hand values.

The recorder only reads the generator's state (``time``, ``com_x``, ``com_y``,
``trunk``, ``last_jerk``), its log, timeline, known footsteps and parameters,
so a plain namespace with chosen values stands in for it: the expected arrays
are written out by hand or re-derived in numpy (the triple integrator
``x + v t + a t²/2 + j t³/6``, the CoP ``x − (h/g) ẍ``, the bearing
``atan2(l − p) − θ`` wrapped), never with the helpers of the module under test.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.recorder import WalkRecorder
from visiwalk.pg.records import IterationLog
from visiwalk.pg.support import SupportTimeline

PARAMETERS = WalkingParameters()
RATIO = PARAMETERS.com_height / PARAMETERS.gravity


def _generator(timeline=None, known=None):
    return SimpleNamespace(
        parameters=PARAMETERS, log=IterationLog(), time=0.0,
        com_x=np.array([1.0, 0.2, 0.3]), com_y=np.array([-2.0, -0.1, 0.05]),
        trunk=np.array([3.0, 0.0, 0.0]), last_jerk=np.zeros(3),
        timeline=timeline or SupportTimeline(1, 1, "right"),
        known=known if known is not None else {-1: (1.0, -1.9, 3.0), 0: (1.0, -2.1, 3.0)})


def _row(iteration, total, orientation_softened=False, position_softened=False):
    return (iteration, 0.1 * iteration, "constant", 0.001, 0.002, "ok", True, orientation_softened,
            0.003, 0.004, "ok", True, position_softened, 0.0005, total, 0.25)


def _step(generator, time, com_x, com_y, trunk, jerk):
    """Apply ``jerk`` (written into the generator's buffer in place) and move to the next state."""
    generator.last_jerk[:] = jerk
    generator.time = time
    generator.com_x = np.array(com_x, dtype=float)
    generator.com_y = np.array(com_y, dtype=float)
    generator.trunk = np.array(trunk, dtype=float)


@pytest.fixture
def recorded():
    generator = _generator()
    generator.log.rows.append(_row(99, 5.0, True, True))  # run before the recorder: not the walk's
    recorder = WalkRecorder(generator)
    _step(generator, 0.1, [1.1, 0.4, -0.2], [-2.05, 0.3, 0.6], [3.5, 0.1, 0.0], [0.5, -0.7, 0.1])
    generator.log.rows.append(_row(0, 0.1, True, True))
    recorder.add(0)
    _step(generator, 0.2, [1.2, 0.5, -0.4], [-1.9, 0.2, -0.9], [-1.0, 0.0, 0.0], [-1.5, 2.5, 0.0])
    generator.log.rows.append(_row(1, 0.2))
    recorder.add(1)
    generator.log.rows.append(_row(2, 0.3, False, True))
    generator.log.rows.append(_row(3, 0.7))
    return generator, recorder


def test_the_sample_arrays_are_the_recorded_states_column_by_column(recorded):
    _, recorder = recorded
    result = recorder.result("solver")
    np.testing.assert_array_equal(result.com, [[0.0, 1.0, -2.0], [0.1, 1.1, -2.05], [0.2, 1.2, -1.9]])
    np.testing.assert_array_equal(result.com_velocity, [[0.0, 0.2, -0.1], [0.1, 0.4, 0.3], [0.2, 0.5, 0.2]])
    np.testing.assert_array_equal(result.com_acceleration,
                                  [[0.0, 0.3, 0.05], [0.1, -0.2, 0.6], [0.2, -0.4, -0.9]])
    np.testing.assert_allclose(result.cop, [
        [0.0, 1.0 - RATIO * 0.3, -2.0 - RATIO * 0.05],
        [0.1, 1.1 + RATIO * 0.2, -2.05 - RATIO * 0.6],
        [0.2, 1.2 + RATIO * 0.4, -1.9 + RATIO * 0.9]], atol=1e-15)
    # the jerk applied on [t, t + T) carries the time t; each row is the jerk of its own iteration
    # (the generator's buffer is overwritten in place between the two)
    np.testing.assert_array_equal(result.com_jerk, [[0.0, 0.5, -0.7], [0.1, -1.5, 2.5]])
    np.testing.assert_allclose(result.trunk_yaw, [[0.0, 3.0], [0.1, 3.5 - 2 * math.pi], [0.2, -1.0]])
    np.testing.assert_array_equal(result.subsegment, [0, 1])
    assert result.solver == "solver" and result.parameters is PARAMETERS


def test_the_fine_trajectories_integrate_each_sample_with_its_constant_jerk(recorded):
    _, recorder = recorded
    result = recorder.result("solver")
    steps = PARAMETERS.interpolation_steps
    dt = PARAMETERS.control_period
    starts = [((1.0, 0.2, 0.3), (-2.0, -0.1, 0.05), (0.5, -0.7), 0.0),
              ((1.1, 0.4, -0.2), (-2.05, 0.3, 0.6), (-1.5, 2.5), 0.1)]
    com, cop = [], []
    for (x, vx, ax), (y, vy, ay), (jx, jy), t0 in starts:
        for m in range(steps):
            s = m * dt
            px = x + vx * s + ax * s * s / 2 + jx * s ** 3 / 6
            py = y + vy * s + ay * s * s / 2 + jy * s ** 3 / 6
            com.append((t0 + s, px, py))
            cop.append((t0 + s, px - RATIO * (ax + jx * s), py - RATIO * (ay + jy * s)))
    com.append((0.2, 1.2, -1.9))
    cop.append((0.2, 1.2 + RATIO * 0.4, -1.9 + RATIO * 0.9))
    assert result.com_fine.shape == (2 * steps + 1, 3)
    np.testing.assert_allclose(result.com_fine, com, atol=1e-12)
    np.testing.assert_allclose(result.cop_fine, cop, atol=1e-12)


def test_refresh_replaces_the_last_sample(recorded):
    generator, recorder = recorded
    generator.com_x = np.array([1.25, 0.5, -0.4])
    recorder.refresh()
    result = recorder.result("solver")
    assert len(result.com) == 3
    np.testing.assert_array_equal(result.com[-1], [0.2, 1.25, -1.9])


def test_stats_count_this_walks_iterations_and_every_softened_solve(recorded):
    _, recorder = recorded
    stats = recorder.result("solver", reached=True, subsegments_completed=2, samples_outside_field=3,
                            goal_turn_start_s=1.5).stats
    # the row logged before the recorder existed (5 s, both softened) is not the walk's
    result = recorder.result("solver")
    assert [record.iteration for record in result.iterations] == [0, 1, 2, 3]
    assert stats.softened_solves == 3  # both solves of iteration 0, the position solve of iteration 2
    assert stats.iteration_median_s == pytest.approx(0.25)  # of 0.1, 0.2, 0.3, 0.7
    assert stats.iteration_p90_s == pytest.approx(0.3 + 0.7 * 0.4)  # rank 0.9 * 3 = 2.7
    assert (stats.reached, stats.subsegments_completed, stats.samples_outside_field) == (True, 2, 3)
    assert stats.goal_turn_start_s == 1.5 and stats.max_abs_bearing_rad is None


def _bearing(point, yaw, landmark):
    return math.remainder(math.atan2(landmark[1] - point[1], landmark[0] - point[0]) - yaw, 2 * math.pi)


def test_the_largest_bearing_is_absolute_and_each_sample_uses_its_sub_segment_landmark(recorded):
    _, recorder = recorded
    # samples (1, -2) yaw 3, (1.1, -2.05) yaw 3.5, (1.2, -1.9) yaw -1; sub-segments 0, 1 and (last) 1
    landmarks = [(-4.0, -4.0), (-4.0, -1.0)]
    stats = recorder.result("solver", landmarks=landmarks).stats
    points = [((1.0, -2.0), 3.0, landmarks[0]), ((1.1, -2.05), 3.5, landmarks[1]),
              ((1.2, -1.9), -1.0, landmarks[1])]
    bearings = [_bearing(*sample) for sample in points]
    # the largest is the last sample's, on the right (negative), against landmark 1 (not landmark 0)
    assert bearings[2] < 0 and abs(bearings[2]) == max(abs(b) for b in bearings)
    assert abs(_bearing((1.2, -1.9), -1.0, landmarks[0])) < abs(bearings[2]) - 0.1
    assert max(bearings) < abs(bearings[2]) - 0.1
    assert stats.max_abs_bearing_rad == pytest.approx(abs(bearings[2]), abs=1e-12)
    # a sub-segment without landmark: no statistic
    assert recorder.result("solver", landmarks=[landmarks[0], None]).stats.max_abs_bearing_rad is None


def test_footsteps_up_to_the_last_sample_with_their_support_intervals():
    # D = 1, S = 1, first support right: step 1 lands at sample 2 = the last sample, step 2 at 3
    known = {2: (1.6, -2.2, 0.3), -1: (1.0, -1.9, 0.1), 1: (1.4, -1.8, 0.2), 0: (1.05, -2.1, -0.1)}
    generator = _generator(known=known)
    recorder = WalkRecorder(generator)
    for k in (1, 2):
        _step(generator, 0.1 * k, [1.0, 0.0, 0.0], [-2.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        recorder.add(0)
    steps = recorder.result("solver").footsteps
    assert [(s.index, s.side) for s in steps] == [(0, "left"), (1, "right"), (2, "left")]
    np.testing.assert_allclose([(s.pose.x, s.pose.y, s.pose.yaw, s.t_start, s.t_end) for s in steps], [
        (1.0, -1.9, 0.1, 0.0, 0.1),
        (1.05, -2.1, -0.1, 0.0, 0.2),
        (1.4, -1.8, 0.2, 0.2, 0.2),
    ], atol=1e-12)


def test_the_closing_feet_support_until_the_last_sample():
    # closing step 2: steps 1 and 2 never lift off; step 2 lands at sample 3, the walk ends at sample 4
    known = {-1: (1.0, -1.9, 0.1), 0: (1.05, -2.1, -0.1), 1: (1.4, -1.8, 0.2), 2: (1.4, -2.0, 0.2)}
    generator = _generator(timeline=SupportTimeline(1, 1, "right", closing_step=2), known=known)
    recorder = WalkRecorder(generator)
    for k in (1, 2, 3, 4):
        _step(generator, 0.1 * k, [1.0, 0.0, 0.0], [-2.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        recorder.add(0)
    steps = recorder.result("solver").footsteps
    np.testing.assert_allclose([(s.t_start, s.t_end) for s in steps],
                               [(0.0, 0.1), (0.0, 0.2), (0.2, 0.4), (0.3, 0.4)], atol=1e-12)
