"""pg/support.py: phases, segments and horizon layouts written out by hand on a small timeline.

Timeline D = 3, S = 4: double support on samples 0..2, step j >= 0 supports
samples 3 + 4 j .. 6 + 4 j (step 1 lands at 7, step 2 at 11, step 3 at 15).
"""

from __future__ import annotations

import numpy as np
import pytest

from visiwalk.pg.support import NO_STEP, SupportTimeline, horizon_layout

TIMELINE = SupportTimeline(3, 4, "right")


@pytest.mark.parametrize(("sample", "expected"), [
    (0, ((-1, 0), 3)), (2, ((-1, 0), 3)), (3, ((0, NO_STEP), 7)), (6, ((0, NO_STEP), 7)),
    (7, ((1, NO_STEP), 11)), (10, ((1, NO_STEP), 11)), (11, ((2, NO_STEP), 15)),
])
def test_phases_while_walking(sample, expected):
    assert TIMELINE.phase(sample) == expected


def test_phases_after_a_stop():
    closing = TIMELINE.with_closing_step(2)
    assert closing.phase(10) == ((1, NO_STEP), 11)  # still single support on step 1
    assert closing.phase(11) == ((1, 2), None)  # the closing step lands: final double support
    assert closing.phase(40) == ((1, 2), None)
    assert closing.liftoff_sample(0) == 7 and closing.liftoff_sample(1) is None
    stopped = TIMELINE.with_closing_step(0)  # stop during the initial double support: it never ends
    assert stopped.phase(2) == ((-1, 0), None)
    assert TIMELINE.with_closing_step(1).phase(2) == ((-1, 0), 3)


def test_segments_split_at_phase_ends_and_stop_at_the_horizon():
    assert TIMELINE.segments(5, 8) == [(0, 2, (0, NO_STEP)), (2, 6, (1, NO_STEP)), (6, 8, (2, NO_STEP))]
    assert TIMELINE.segments(1, 2) == [(0, 2, (-1, 0))]
    assert TIMELINE.with_closing_step(2).segments(9, 6) == [(0, 2, (1, NO_STEP)), (2, 6, (1, 2))]


def test_layout_fixes_the_known_support_and_puts_the_free_steps_in_the_slots():
    layout = horizon_layout(TIMELINE, 4, 12, {-1, 0, 1})  # samples 5 .. 16
    np.testing.assert_array_equal(layout.slot_step, [2, 3])
    np.testing.assert_array_equal(layout.fixed_mask, [1] * 6 + [0] * 6)
    expected = np.zeros((12, 2))
    expected[6:10, 0] = 1.0
    expected[10:12, 1] = 1.0
    np.testing.assert_array_equal(layout.slot_select, expected)
    np.testing.assert_array_equal(layout.slot_used, [True, True])
    assert layout.segments == ((0, 2, (0, NO_STEP)), (2, 6, (1, NO_STEP)), (6, 10, (2, NO_STEP)),
                               (10, 12, (3, NO_STEP)))
    short = horizon_layout(TIMELINE, 4, 8, {-1, 0, 1})  # samples 5 .. 12: only the first slot is used
    np.testing.assert_array_equal(short.slot_used, [True, False])
    np.testing.assert_array_equal(short.fixed_mask, [1] * 6 + [0] * 2)


def test_layout_of_the_final_double_support_moves_with_the_free_step():
    closing = TIMELINE.with_closing_step(2)
    layout = horizon_layout(closing, 8, 6, {-1, 0})  # samples 9 .. 14: step 1 free, then (1, 2)
    np.testing.assert_array_equal(layout.slot_step, [1, 2])
    np.testing.assert_array_equal(layout.fixed_mask, np.zeros(6))
    np.testing.assert_array_equal(layout.slot_select[:, 0], np.ones(6))
    pinned = horizon_layout(closing, 8, 6, {-1, 0, 1, 2})
    np.testing.assert_array_equal(pinned.fixed_mask, np.ones(6))
    np.testing.assert_array_equal(pinned.slot_used, [False, False])


def test_a_support_neither_known_nor_in_a_slot_is_an_error():
    with pytest.raises(ValueError, match="neither known"):
        horizon_layout(TIMELINE, 4, 12, {-1, 1})  # step 0 unknown: no slot can hold it


def test_landing_and_liftoff_samples():
    assert [TIMELINE.landing_sample(step) for step in (-1, 0, 1, 2)] == [0, 0, 7, 11]
    assert [TIMELINE.liftoff_sample(step) for step in (-1, 0, 1, 2)] == [3, 7, 11, 15]
    assert [TIMELINE.side(step) for step in (-1, 0, 1, 2)] == ["left", "right", "left", "right"]
