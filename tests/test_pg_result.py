"""pg/result.py: the walk value's checks and its per-sample sub-segment, on hand-made arrays."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.result import WalkResult, WalkStats

ARRAYS = ("com", "cop", "com_velocity", "com_acceleration", "com_jerk", "trunk_yaw", "com_fine", "cop_fine")


def _result(subsegment=(2, 0, 1)):
    rows = np.arange(12.0).reshape(4, 3)
    stats = WalkStats(reached=None, subsegments_completed=0, samples_outside_field=0, softened_solves=0,
                      iteration_median_s=0.0, iteration_p90_s=0.0)
    return WalkResult(footsteps=(), com=rows, cop=rows, com_velocity=rows, com_acceleration=rows,
                      com_jerk=rows[:3], trunk_yaw=rows[:, :2], com_fine=rows, cop_fine=rows, iterations=(),
                      subsegment=np.array(subsegment), parameters=WalkingParameters(), solver="s",
                      stats=stats)


def test_every_sample_has_a_sub_segment_and_the_last_keeps_the_last_one():
    np.testing.assert_array_equal(_result((2, 0, 1)).sample_subsegment, [2, 0, 1, 1])
    np.testing.assert_array_equal(_result(()).sample_subsegment, [0])


@pytest.mark.parametrize("name", ARRAYS)
@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_one_non_finite_value_in_any_array_is_an_internal_error(name, bad):
    result = _result()
    values = getattr(result, name).copy()
    values[-1, -1] = bad
    with pytest.raises(ValueError, match=name):
        dataclasses.replace(result, **{name: values})


def test_stats_as_dict_names_every_fact():
    stats = WalkStats(True, 2, 3, 4, 0.5, 0.75, max_abs_bearing_rad=0.25, goal_turn_start_s=1.5)
    assert stats.as_dict() == {"reached": True, "subsegments_completed": 2, "samples_outside_field": 3,
                               "softened_solves": 4, "iteration_median_s": 0.5, "iteration_p90_s": 0.75,
                               "max_abs_bearing_rad": 0.25, "goal_turn_start_s": 1.5}
