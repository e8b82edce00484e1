"""Claim metrics on synthetic walks: each detects what it names, ignores the sway, thresholds both sides."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from visiwalk import claim_metrics as cm

T = 0.1
STEP = 0.8  # s, one step; the sway has the period of a stride (two steps)


def walk(duration=30.0, speed=0.2, yaw_rate=None, sway=0.05, yaw_sway=0.03):
    """A straight walk along x with lateral CoM sway and trunk yaw sway; yaw_rate(t) turns the trunk."""
    t = np.arange(0.0, duration + T / 2, T)
    phase = np.sin(2 * math.pi * t / (2 * STEP))
    rate = np.zeros_like(t) if yaw_rate is None else np.array([yaw_rate(v) for v in t])
    yaw = np.concatenate([[0.0], np.cumsum(rate[:-1] * T)]) + yaw_sway * phase
    speeds = np.array([speed(v) if callable(speed) else speed for v in t])
    x = np.concatenate([[0.0], np.cumsum(speeds[:-1] * T)])
    com = np.column_stack([t, x, sway * phase])
    trunk = np.column_stack([t, (yaw + math.pi) % (2 * math.pi) - math.pi])
    return com, trunk


def test_sway_alone_is_no_rotation_no_turn_back_and_low_rate():
    com, trunk = walk()
    assert cm.stride_rotations(com, trunk) == (0, 0.0)
    assert cm.turn_backs(trunk) == 0
    stats = cm.yaw_rate_statistics(trunk, 0.5)
    assert stats["time_yaw_rate_high_s"] == 0.0 and stats["fraction_at_yaw_rate_limit"] == 0.0


def test_a_turn_on_the_spot_is_one_episode_with_its_yaw():
    # walk, stop (still swaying) and turn 1.2 rad in 4 s, walk again
    def speed(t):
        return 0.0 if 10.0 <= t < 14.0 else 0.2

    def rate(t):
        return 0.3 if 10.0 <= t < 14.0 else 0.0

    com, trunk = walk(speed=speed, yaw_rate=rate)
    episodes, yaw = cm.stride_rotations(com, trunk)
    assert episodes == 1
    assert 1.1 <= yaw <= 1.5  # 1.2 rad turned plus the sway travel of the episode's windows
    # outside the span: not counted
    assert cm.stride_rotations(com, trunk, span=(15.0, 30.0)) == (0, 0.0)


@pytest.mark.parametrize("window_turn, expected", [(0.19, 0), (0.21, 1)])
def test_rotation_threshold_both_sides(window_turn, expected):
    rate = window_turn / cm.STRIDE_S
    com, trunk = walk(speed=0.0, yaw_rate=lambda t: rate if 5.0 <= t < 15.0 else 0.0, yaw_sway=0.0)
    assert cm.stride_rotations(com, trunk)[0] == expected


@pytest.mark.parametrize("speed, expected", [(0.2, 0), (0.05, 1)])
def test_a_wide_arc_is_walking_a_tight_one_is_turning(speed, expected):
    # 0.2 rad/s: over a stride 0.32 rad; 0.2 m/s moves 0.32 m (> 0.5 m/rad * 0.32), 0.05 m/s 0.08 m
    com, trunk = walk(speed=speed, yaw_rate=lambda t: 0.2 if 5.0 <= t < 15.0 else 0.0)
    assert cm.stride_rotations(com, trunk)[0] == expected


@pytest.mark.parametrize("amplitude, expected", [(0.06, 0), (0.09, 3)])
def test_turn_backs_with_hysteresis(amplitude, expected):
    # yaw zig-zag of peak-to-peak 2 * amplitude (0.12 < 0.15 < 0.18), period 4 s, 10 s of it:
    # extrema at 1, 3, 5, 7, 9 s; the first swing down sets the direction, three reversals follow
    t = np.arange(0.0, 10.0 + T / 2, T)
    yaw = amplitude * np.sin(2 * math.pi * t / 4.0)
    trunk = np.column_stack([t, yaw])
    assert cm.turn_backs(trunk) == expected


def test_turn_backs_ignore_a_steady_turn_with_sway():
    com, trunk = walk(yaw_rate=lambda t: 0.1)
    assert cm.turn_backs(trunk) == 0


@pytest.mark.parametrize("rate, high", [(0.29, 0.0), (0.31, 2.0)])
def test_time_above_the_yaw_rate_threshold_both_sides(rate, high):
    com, trunk = walk(yaw_rate=lambda t: rate if 5.0 <= t < 7.0 else 0.0, yaw_sway=0.0)
    stats = cm.yaw_rate_statistics(trunk, 0.5)
    assert stats["time_yaw_rate_high_s"] == pytest.approx(high, abs=1e-9)
    assert stats["fraction_at_yaw_rate_limit"] == 0.0


def test_fraction_at_the_rate_limit_and_percentiles():
    com, trunk = walk(duration=20.0, yaw_rate=lambda t: 0.5 if t < 4.0 else 0.0, yaw_sway=0.0)
    stats = cm.yaw_rate_statistics(trunk, 0.5)
    assert stats["fraction_at_yaw_rate_limit"] == pytest.approx(40 / 200)
    assert stats["yaw_rate_p99_rad_s"] == pytest.approx(0.5)
    assert stats["yaw_rate_p95_rad_s"] == pytest.approx(0.5)


def test_yaw_travel_split_by_the_locus():
    t = np.arange(0.0, 10.0 + T / 2, T)
    trunk = np.column_stack([t, 0.1 * t])  # 1 rad in 10 s
    distance = np.column_stack([t, np.where(t < 3.0, 0.2, 1.0)])
    near, away = cm.yaw_travel_by_locus(trunk, distance)
    assert near == pytest.approx(0.3) and away == pytest.approx(0.7)


@pytest.mark.parametrize("jump_deg, expected", [(59.0, 0), (61.0, 1), (-59.0, 0), (-61.0, 1)])
def test_reference_jumps_both_sides(jump_deg, expected):
    t = np.arange(0.0, 5.0 + T / 2, T)
    reference = np.column_stack([t, np.where(t < 2.0, 0.0, math.radians(jump_deg))])
    stats = cm.reference_statistics(reference, np.column_stack([t, reference[:, 1]]))
    assert stats["reference_jumps"] == expected


def test_reference_jump_across_the_wrap_is_its_true_size():
    t = np.arange(0.0, 2.0, T)
    reference = np.column_stack([t, np.where(t < 1.0, math.pi - 0.1, -math.pi + 0.1)])
    assert cm.reference_statistics(reference, np.column_stack([t, reference[:, 1]]))["reference_jumps"] == 0


@pytest.mark.parametrize("error_deg, high", [(29.0, 0.0), (31.0, 1.0)])
def test_heading_error_both_sides(error_deg, high):
    t = np.arange(0.0, 5.0 + T / 2, T)
    trunk = np.column_stack([t, np.zeros_like(t)])
    during = (t >= 1.0 - 1e-9) & (t < 2.0 - 1e-9)
    reference = np.column_stack([t, np.where(during, math.radians(error_deg), 0.0)])
    stats = cm.reference_statistics(reference, trunk)
    assert stats["time_heading_error_high_s"] == pytest.approx(high)
    # 50 of the 51 targets have a next trunk sample to compare with
    assert stats["mean_heading_error_rad"] == pytest.approx(math.radians(error_deg) * 10 / 50)


def steps_from(increments_left, increments_right):
    steps = [{"side": "left", "yaw": 0.0}, {"side": "right", "yaw": 0.0}]
    yaw = {"left": 0.0, "right": 0.0}
    for a, b in zip(increments_right, increments_left, strict=True):
        for side, inc in (("right", a), ("left", b)):
            yaw[side] += inc
            steps.append({"side": side, "yaw": yaw[side]})
    return steps


@pytest.mark.parametrize("swing, large", [(0.09, 0), (0.11, 8)])
def test_large_swings_both_sides(swing, large):
    stats = cm.feet_statistics(steps_from([swing] * 4, [swing] * 4), swing_cap=0.18)
    assert stats["swings_large"] == large
    assert stats["fraction_swings_large"] == large / 8
    assert stats["fraction_swings_at_cap"] == 0.0
    assert stats["increment_reversals"] == 0


def test_cap_fraction_flags_saturated_swings():
    stats = cm.feet_statistics(steps_from([0.18, 0.18, 0.05, 0.0], [0.18, 0.179, 0.1, 0.0]), swing_cap=0.18)
    assert stats["fraction_swings_at_cap"] == pytest.approx(4 / 8)


@pytest.mark.parametrize("small, reversals", [(0.019, 0), (0.03, 2)])
def test_increment_reversals_ignore_small_increments(small, reversals):
    stats = cm.feet_statistics(steps_from([0.1, -small, 0.1, 0.0], [0.1, 0.1, 0.1, 0.1]), swing_cap=0.18)
    assert stats["increment_reversals"] == reversals


@given(st.floats(-3.0, 3.0), st.floats(0.0, 0.1), st.floats(-0.05, 0.05))
def test_invariant_to_a_constant_yaw_offset_and_the_sway_amplitude(offset, sway, rate):
    com, trunk = walk(duration=12.0, sway=sway, yaw_rate=lambda t: rate)
    shifted = np.column_stack([trunk[:, 0], (trunk[:, 1] + offset + math.pi) % (2 * math.pi) - math.pi])
    assert cm.stride_rotations(com, shifted) == cm.stride_rotations(com, trunk) == (0, 0.0)
    assert cm.turn_backs(shifted) == cm.turn_backs(trunk) == 0


@given(st.floats(-0.8, 0.8).filter(lambda rate: abs(rate) > 0.05), st.floats(-math.pi, math.pi))
def test_the_target_set_at_t_is_compared_with_the_trunk_at_t_plus_T(rate, start):
    """A trunk that follows its target exactly one sample later has no heading error (and no jumps)."""
    t = np.arange(0.0, 6.0 + T / 2, T)
    yaw = start + rate * t
    wrapped = (yaw + math.pi) % (2 * math.pi) - math.pi
    trunk = np.column_stack([t, wrapped])
    # the target of iteration k (row t_k) is the trunk yaw reached at t_{k+1}
    target = (start + rate * (t + T) + math.pi) % (2 * math.pi) - math.pi
    stats = cm.reference_statistics(np.column_stack([t, target]), trunk)
    assert stats["mean_heading_error_rad"] == pytest.approx(0.0, abs=1e-9)
    assert stats["time_heading_error_high_s"] == 0.0
    assert stats["reference_jumps"] == 0
    # the trunk one sample late has the error |rate| T at every sample
    late = np.column_stack([t, (start + rate * (t - T) + math.pi) % (2 * math.pi) - math.pi])
    assert cm.reference_statistics(np.column_stack([t, target]), late)["mean_heading_error_rad"] == \
        pytest.approx(abs(rate) * T, rel=1e-6)


def test_en_route_span_runs_from_the_first_liftoff_to_the_landing_of_the_final_stance():
    """Hand values: initial stance lifts off at 0.8 s (right) and 1.6 s; the final stance lands at 7.2 s
    and 8.0 s and stays until the end of the walk (12 s)."""
    steps = [{"side": "left", "yaw": 0.0, "t_start": 0.0, "t_end": 1.6},
             {"side": "right", "yaw": 0.0, "t_start": 0.0, "t_end": 0.8}]
    for index in range(2, 12):
        steps.append({"side": "left" if index % 2 == 0 else "right", "yaw": 0.0,
                      "t_start": 0.8 * (index - 1), "t_end": 0.8 * (index + 1)})
    steps[-2]["t_end"] = steps[-1]["t_end"] = 12.0
    assert cm.en_route_span(steps) == pytest.approx((0.8, 8.0))
    # a walk that ends before it starts (one stance only) has an empty span at the lift-off
    assert cm.en_route_span(steps[:2]) == pytest.approx((0.8, 0.8))


@pytest.mark.parametrize(("distance", "near"), [(0.39, True), (0.4, True), (0.41, False), (0.79, False)])
def test_yaw_travel_near_the_locus_threshold_both_sides(distance, near):
    t = np.arange(0.0, 4.0 + T / 2, T)
    trunk = np.column_stack([t, -0.2 * t])  # 0.8 rad in 4 s, turning clockwise
    inside, outside = cm.yaw_travel_by_locus(trunk, np.column_stack([t, np.full_like(t, distance)]))
    assert (inside, outside) == pytest.approx((0.8, 0.0) if near else (0.0, 0.8))


def test_same_foot_pairs_skip_the_other_foot():
    steps = [{"side": side, "yaw": float(index)} for index, side in enumerate("LRRLL")]
    steps = [{**step, "side": "left" if step["side"] == "L" else "right"} for step in steps]
    pairs = [(a["yaw"], b["yaw"]) for a, b in cm.same_foot_pairs(steps)]
    assert pairs == [(1.0, 2.0), (0.0, 3.0), (3.0, 4.0)]


@given(st.lists(st.tuples(st.sampled_from(["left", "right"]), st.floats(-3.1, 3.1),
                          st.floats(0.0, 0.5)), min_size=2, max_size=12))
def test_swing_rates_and_increments_see_the_same_swings(rows):
    """metrics.foot_swings keeps the timed swings of claim_metrics.swing_increments, unsigned."""
    from visiwalk.maps.types import Footstep, Pose2D
    from visiwalk.metrics import foot_swings

    steps, t = [], 0.0
    for index, (side, yaw, gap) in enumerate(rows):
        steps.append(Footstep(index, side, Pose2D(0.0, 0.0, yaw), t, t + 0.4))
        t += 0.4 + gap
    increments = cm.swing_increments(steps)
    used = {"left": 0, "right": 0}
    expected = []
    for earlier, step in cm.same_foot_pairs(steps):
        value = increments[step.side][used[step.side]]
        used[step.side] += 1
        if step.t_start - earlier.t_end > 1e-9:
            expected.append((abs(value), step.t_start - earlier.t_end))
    assert used == {side: len(values) for side, values in increments.items()}
    assert foot_swings(steps) == expected


@pytest.mark.parametrize(("opening", "crossing"), [(0.3, 0.1), (0.1, 0.3), (0.25, 0.25), (0.4, 0.0)])
def test_swing_cap_is_opening_plus_crossing(opening, crossing):
    from types import SimpleNamespace

    assert cm.swing_cap(SimpleNamespace(feet_opening_max=opening, feet_crossing_max=crossing)) == \
        pytest.approx(opening + crossing, abs=1e-15)


def test_true_runs_by_hand():
    assert cm.true_runs(np.array([False, True, True, False, True])) == [(1, 2), (4, 4)]
    assert cm.true_runs(np.array([True])) == [(0, 0)]
    assert cm.true_runs(np.array([False, False])) == []
    assert cm.true_runs(np.array([True, True, True])) == [(0, 2)]


def turn_on_the_spot(rate):
    """Walk, stop and turn ``rate`` rad/s for 4 s (10 s to 14 s), walk again; no sway (mirror-exact)."""
    return walk(speed=lambda t: 0.0 if 10.0 <= t < 14.0 else 0.2,
                yaw_rate=lambda t: rate if 10.0 <= t < 14.0 else 0.0, sway=0.0, yaw_sway=0.0)


def test_a_clockwise_turn_on_the_spot_counts_like_a_counter_clockwise_one():
    left = cm.stride_rotations(*turn_on_the_spot(0.3))
    right = cm.stride_rotations(*turn_on_the_spot(-0.3))
    assert left[0] == right[0] == 1
    assert left[1] == pytest.approx(1.2) and right[1] == pytest.approx(1.2)


def test_a_wide_arc_along_y_is_walking_too():
    """The arc of test_a_wide_arc_is_walking_a_tight_one_is_turning rotated by 90°: x and y swapped."""
    for speed, expected in ((0.2, 0), (0.05, 1)):
        com, trunk = walk(speed=speed, yaw_rate=lambda t: 0.2 if 5.0 <= t < 15.0 else 0.0, sway=0.0)
        along_y = com[:, [0, 2, 1]]
        assert cm.stride_rotations(along_y, trunk)[0] == cm.stride_rotations(com, trunk)[0] == expected


@pytest.mark.parametrize("span", [(0.0, 12.0), (11.0, 30.0), (10.5, 13.0)])
def test_only_windows_inside_the_span_count(span):
    """Oracle: the same walk cut to the span, with no span."""
    com, trunk = turn_on_the_spot(0.3)
    inside = (com[:, 0] >= span[0] - 1e-9) & (com[:, 0] <= span[1] + 1e-9)
    episodes, yaw = cm.stride_rotations(com, trunk, span)
    expected = cm.stride_rotations(com[inside], trunk[inside])
    assert episodes == expected[0] and yaw == pytest.approx(expected[1], abs=1e-12)
    assert episodes == 1


def test_yaw_rates_of_a_steady_turn_across_pi():
    t = np.arange(0.0, 10.0 + T / 2, T)
    trunk = np.column_stack([t, (3.0 + 0.2 * t + math.pi) % (2 * math.pi) - math.pi])
    assert np.count_nonzero(np.abs(np.diff(trunk[:, 1])) > math.pi) == 1  # the samples do wrap
    _, rates = cm.yaw_rates(trunk)
    assert rates == pytest.approx(np.full(100, 0.2))
    stats = cm.yaw_rate_statistics(trunk, 0.5)
    assert stats["yaw_rate_p99_rad_s"] == pytest.approx(0.2) and stats["time_yaw_rate_high_s"] == 0.0


def test_yaw_rate_percentiles_time_high_and_fraction_at_the_limit_by_hand():
    """100 intervals of rates 0.005 + 0.01 k (k = 0..99), clockwise: p95 = 0.9455, p99 = 0.9851 (linear),
    70 intervals above 0.3 rad/s (7 s), 11 within 0.01 of the limit 0.9 rad/s."""
    rates = 0.005 + 0.01 * np.arange(100)
    t = np.arange(101) * T
    trunk = np.column_stack([t, np.concatenate([[0.0], -np.cumsum(rates * T)])])
    stats = cm.yaw_rate_statistics(trunk, 0.9)
    assert stats["yaw_rate_p95_rad_s"] == pytest.approx(0.9455)
    assert stats["yaw_rate_p99_rad_s"] == pytest.approx(0.9851)
    assert stats["time_yaw_rate_high_s"] == pytest.approx(7.0)
    assert stats["fraction_at_yaw_rate_limit"] == pytest.approx(0.11)


def test_an_interval_ending_after_the_span_is_left_out():
    t = np.arange(0.0, 10.0 + T / 2, T)
    trunk = np.column_stack([t, np.where(t <= 5.0 + 1e-9, 0.0, 0.5 * (t - 5.0))])  # turns from t = 5 s on
    assert cm.yaw_rate_statistics(trunk, 0.5, span=(0.0, 5.0))["time_yaw_rate_high_s"] == 0.0
    assert cm.yaw_rate_statistics(trunk, 0.5, span=(0.0, 5.1))["time_yaw_rate_high_s"] == pytest.approx(0.1)


def test_reference_jumps_and_heading_errors_outside_the_span_are_left_out():
    t = np.arange(0.0, 5.0 + T / 2, T)
    trunk = np.column_stack([t, np.zeros_like(t)])
    # the reference jumps by 1.5 rad (86°) between t = 0.9 s and 1 s, with 0.6 rad (34°) of error before
    reference = np.column_stack([t, np.where(t < 1.0 - 1e-9, 0.6, -0.9)])
    whole = cm.reference_statistics(reference, trunk)
    assert whole["reference_jumps"] == 1 and whole["time_heading_error_high_s"] == pytest.approx(5.0)
    late = cm.reference_statistics(reference, trunk, span=(1.0, 5.0))
    assert late["reference_jumps"] == 0  # the jump starts before the span
    assert late["time_heading_error_high_s"] == pytest.approx(4.0)  # 0.9 rad > 30° on rows 1.0 .. 4.9 s
    assert late["mean_heading_error_rad"] == pytest.approx(0.9)
    quiet = np.column_stack([t, np.where(t < 1.0 - 1e-9, 0.6, 0.0)])
    assert cm.reference_statistics(quiet, trunk, span=(1.0, 5.0))["time_heading_error_high_s"] == 0.0


def test_each_foot_counts_its_own_swings():
    stats = cm.feet_statistics(steps_from([0.2, 0.2, 0.2, 0.2], [0.05, 0.05, 0.05, 0.05]), swing_cap=0.2)
    assert stats["swings_large"] == 4 and stats["fraction_swings_large"] == 0.5
    assert stats["fraction_swings_at_cap"] == 0.5
    assert cm.swing_increments(steps_from([0.2, -0.1], [0.05, 0.0])) == {
        "left": [pytest.approx(0.2), pytest.approx(-0.1)], "right": [pytest.approx(0.05), 0.0]}


def test_claim_metrics_leave_the_standing_alignment_turn_out():
    """A turn on the spot from 0 to 4 s standing (first lift-off at 4 s), then a straight walk to 20 s."""
    com, trunk = walk(duration=20.0, speed=lambda t: 0.0 if t < 4.0 else 0.2,
                      yaw_rate=lambda t: 0.3 if t < 4.0 else 0.0, sway=0.0, yaw_sway=0.0)
    footsteps = [{"side": "left", "yaw": 0.0, "t_start": 0.0, "t_end": 4.8},
                 {"side": "right", "yaw": 0.0, "t_start": 0.0, "t_end": 4.0},
                 {"side": "right", "yaw": 0.0, "t_start": 4.8, "t_end": 20.0},
                 {"side": "left", "yaw": 0.0, "t_start": 5.6, "t_end": 20.0}]
    assert cm.stride_rotations(com, trunk)[0] == 1  # the turn is there when the whole walk is counted
    heading = np.column_stack([trunk[:-1, 0], trunk[1:, 1]])
    distance = np.column_stack([com[:, 0], np.full(len(com), 0.2)])
    metrics = cm.claim_metrics(com, trunk, footsteps, heading_reference=heading, locus_distance=distance,
                               rate_limit=0.5, swing_cap=0.18)
    assert metrics["stride_rotations"] == 0 and metrics["stride_rotation_yaw_rad"] == 0.0
    assert metrics["yaw_travel_near_locus_rad"] == 0.0 and metrics["yaw_travel_away_rad"] == 0.0
    assert metrics["time_yaw_rate_high_s"] == 0.0
