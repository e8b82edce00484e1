"""Properties of simulated walks, checked with independent geometry and integration."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pg_oracles import (
    CROSSING_MAX,
    OPENING_MAX,
    PARAMETERS,
    assert_at_rest_in_final_stance,
    assert_cop_in_support,
    assert_feet_yaw_within_limit,
    assert_hip_window_at_contact,
    assert_reachable,
    fov_fraction,
    integrate_jerks,
)

from visiwalk.errors import SolverError
from visiwalk.maps.types import Pose2D
from visiwalk.pg import daqp_qp
from visiwalk.pg import qp as qp_module
from visiwalk.pg.noise import LocalizationNoise
from visiwalk.pg.walk import SimulationSettings, simulate, simulate_constant


@pytest.fixture(scope="module")
def straight():
    return simulate_constant((0.2, 0.0, 0.0), 10.0)


@pytest.fixture(scope="module")
def turning():
    # 0.1 rad/s is below the sustainable 0.09 rad per 0.8 s step
    return simulate_constant((0.15, 0.0, 0.1), 8.0)


def test_no_nan_and_monotonic_time(straight):
    for name in ("com", "cop", "com_velocity", "com_acceleration", "com_jerk", "trunk_yaw",
                 "com_fine", "cop_fine"):
        assert np.all(np.isfinite(getattr(straight, name))), name
    assert np.all(np.diff(straight.com[:, 0]) > 0)
    assert np.allclose(np.diff(straight.com_fine[:, 0]), PARAMETERS.control_period)


def test_cop_inside_support_polygon(straight, turning):
    assert_cop_in_support(straight)
    assert_cop_in_support(turning)


def test_footsteps_reachable(straight, turning):
    assert_reachable(straight)
    assert_reachable(turning)


def test_jerks_reproduce_com_and_cop(straight, turning):
    ratio = PARAMETERS.com_height / PARAMETERS.gravity
    for result in (straight, turning):
        states = integrate_jerks(result)
        np.testing.assert_allclose(states[:, :, 0], result.com[:, 1:], atol=1e-9)
        np.testing.assert_allclose(states[:, :, 1], result.com_velocity[:, 1:], atol=1e-9)
        cop = states[:, :, 0] - ratio * states[:, :, 2]
        np.testing.assert_allclose(cop, result.cop[:, 1:], atol=1e-9)
        # the 5 ms interpolation passes through the samples
        fine_at_samples = result.com_fine[:: PARAMETERS.interpolation_steps]
        np.testing.assert_allclose(fine_at_samples[:, 1:], result.com[:, 1:], atol=1e-9)


def test_straight_walk_tracks_reference(straight):
    velocity = straight.com_velocity
    window = (velocity[:, 0] >= 3.2 - 1e-9) & (velocity[:, 0] < 9.6 - 1e-9)  # four full strides
    mean_vx = velocity[window, 1].mean()
    assert abs(mean_vx - 0.2) <= 0.002, mean_vx
    steps = [step for step in straight.footsteps if 3.0 <= step.t_start <= 9.6]
    lengths = np.diff([step.pose.x for step in steps])
    assert np.all(np.abs(lengths - 0.16) <= 0.005), lengths
    sway = straight.com[window, 2]
    assert np.max(np.abs(sway)) <= 0.06
    assert abs(sway.mean()) <= 0.02
    assert all(abs(step.pose.yaw) < 1e-9 for step in straight.footsteps)
    # stops in double support: the last two feet side by side
    last, before = straight.footsteps[-1], straight.footsteps[-2]
    assert last.side != before.side and abs(last.pose.x - before.pose.x) < 1e-9
    middle = ((last.pose.x + before.pose.x) / 2, (last.pose.y + before.pose.y) / 2)
    assert math.dist(straight.com[-1, 1:], middle) < 0.03  # settling above the middle of the stance


def test_turning_reference_turns(turning):
    yaw = np.unwrap(turning.trunk_yaw[:, 1])
    assert 0.7 <= yaw[80] <= 0.85  # 0.1 rad/s for 8 s, with a short lag
    assert yaw[-1] >= 0.7
    step_yaws = np.unwrap([step.pose.yaw for step in turning.footsteps])
    assert np.all(np.diff(step_yaws) >= -1e-9)
    assert_feet_yaw_within_limit(turning)
    relative = np.array([math.remainder(turning.trunk_yaw[k, 1] - step.pose.yaw, 2 * math.pi)
                         for k, step in [(int(round(s.t_start / 0.1)), s) for s in turning.footsteps]])
    assert np.all(np.abs(relative) <= math.radians(45) + 1e-6)


def test_lateral_reference_moves_sideways():
    result = simulate_constant((0.0, 0.15, 0.0), 6.0, stop=False)
    assert result.com[-1, 2] > 0.1
    assert abs(result.com[-1, 1]) < 0.02
    assert_reachable(result)
    assert_cop_in_support(result)


def test_solver_failure_is_recovered_or_raised(monkeypatch):
    # the generator solves in place: the regular QPs with DaqpQP.run, the orientation QP's
    # softened stages with ParametricQP.run; a forced failure is what each records for a failed solve
    original = daqp_qp.DaqpQP.run
    calls = {"count": 0}

    def failing_once(self):
        found = original(self)
        if self.name == "position" and calls["count"] == 0:
            calls["count"] += 1
            return self._fail("forced failure")
        return found

    monkeypatch.setattr(daqp_qp.DaqpQP, "run", failing_once)
    result = simulate_constant((0.2, 0.0, 0.0), 1.0, stop=False)
    softened = [record for record in result.iterations if record.position.softened]
    assert len(softened) == 1 and "forced failure" in softened[0].position.status
    assert result.stats.softened_solves == 1

    def always_failing(self):
        original(self)
        return self._fail("forced failure")

    original_parametric = qp_module.ParametricQP.run

    def parametric_always_failing(self):
        original_parametric(self)
        return self._fail("forced failure", 0.0, 0.0)

    monkeypatch.setattr(daqp_qp.DaqpQP, "run", always_failing)
    monkeypatch.setattr(qp_module.ParametricQP, "run", parametric_always_failing)
    with pytest.raises(SolverError) as raised:
        simulate_constant((0.2, 0.0, 0.0), 1.0)
    assert raised.value.iteration == 0 and "forced failure" in raised.value.status
    assert "com=" in raised.value.state


# ---------------------------------------------------------------------- heading field


@pytest.fixture(scope="module")
def paper_field():
    from visiwalk.maps.types import FOV
    from visiwalk.planner.field import HeadingField

    # maps/examples/garcia2013.yaml: landmark (0, 0), start (0.5, 2.5, -1.7), goal (-3, 0), FOV 45 deg.
    return HeadingField.compute(goal=(-3.0, 0.0, 0.0), fov=FOV.symmetric(math.radians(45.0)),
                                landmark=(0.0, 0.0), extent=(-4.5, 2.0, -2.0, 4.0), resolution=0.02)


@pytest.fixture(scope="module")
def paper_walk(paper_field):
    return simulate([paper_field], Pose2D(0.5, 2.5, -1.7))


def test_field_walk_reaches_goal_with_landmark_in_view(paper_walk):
    assert paper_walk.stats.reached
    final = paper_walk.com[-1, 1:]
    assert math.dist(final, (-3.0, 0.0)) <= 0.1
    delta = -paper_walk.com[:, 1:]
    bearing = np.array([math.remainder(math.atan2(dy, dx) - yaw, 2 * math.pi)
                        for (dx, dy), yaw in zip(delta, paper_walk.trunk_yaw[:, 1], strict=True)])
    assert np.mean(np.abs(bearing) <= math.radians(45.0)) >= 0.99
    modes = {record.mode for record in paper_walk.iterations}
    assert {"nonholonomic", "lateral", "stop"} <= modes
    assert_cop_in_support(paper_walk)
    assert_reachable(paper_walk)


def test_field_walk_follows_field_heading(paper_field, paper_walk):
    """Where the field is non-holonomic, the CoM velocity points along v* (cos θ*, sin θ*)."""
    agreements = []
    modes = [record.mode for record in paper_walk.iterations]
    for k in range(len(modes) - 16):
        if any(mode != "nonholonomic" for mode in modes[k:k + 16]):
            continue
        lin = paper_field.linearization(*paper_walk.com[k, 1:])
        direction = np.array([math.cos(lin.theta0), math.sin(lin.theta0)]) * lin.v
        # one stride (two steps) cancels the lateral sway
        motion = paper_walk.com[k + 16, 1:] - paper_walk.com[k, 1:]
        if np.linalg.norm(motion) > 1e-3:
            agreements.append(direction @ motion / np.linalg.norm(motion))
    assert len(agreements) > 100
    assert np.median(agreements) > 0.9


def test_noisy_walk_is_reproducible_and_finite(paper_field):
    noise = LocalizationNoise(sigma_xy=0.2, sigma_yaw=math.radians(10.0), seed=3)
    settings = SimulationSettings(noise=noise, max_duration=20.0)
    first = simulate([paper_field], Pose2D(0.5, 2.5, -1.7), settings)
    second = simulate([paper_field], Pose2D(0.5, 2.5, -1.7), settings)
    np.testing.assert_array_equal(first.com, second.com)
    assert np.all(np.isfinite(first.cop))
    assert_cop_in_support(first)
    assert_reachable(first)


def test_field_walks_end_at_rest(paper_walk, straight):
    assert_at_rest_in_final_stance(paper_walk)
    assert_at_rest_in_final_stance(straight)


def test_two_subsegments_switch_and_reach_the_last_goal():
    from visiwalk.maps.types import FOV
    from visiwalk.planner.field import HeadingField

    fov = FOV.symmetric(math.radians(45.0))
    first = HeadingField.compute(goal=(-1.5, 1.5, 0.0), fov=fov, landmark=(0.0, 0.0),
                                 extent=(-2.5, 1.5, 0.0, 3.5), resolution=0.04)
    second = HeadingField.compute(goal=(-3.0, 0.0, 0.0), fov=fov, landmark=(0.0, 0.0),
                                  extent=(-4.0, -0.5, -1.5, 2.5), resolution=0.04)
    result = simulate([first, second], Pose2D(0.5, 2.5, -1.7))
    assert result.stats.reached and result.stats.subsegments_completed == 2
    switch = int(np.argmax(result.subsegment == 1))
    assert switch > 0 and np.all(result.subsegment[switch:] == 1)
    assert math.dist(result.com[switch, 1:], (-1.5, 1.5)) <= 0.2 + 1e-9
    assert math.dist(result.com[-1, 1:], (-3.0, 0.0)) <= 0.1
    assert fov_fraction(result) >= 0.99
    assert_at_rest_in_final_stance(result)
    assert_cop_in_support(result)


@settings(max_examples=15, deadline=None)
@given(st.floats(-0.15, 0.25), st.floats(-0.1, 0.1), st.floats(-0.15, 0.15), st.floats(-3.1, 3.1))
def test_random_constant_references_keep_balance_and_kinematics(vx, vy, wz, yaw):
    result = simulate_constant((vx, vy, wz), 3.0, start=Pose2D(1.0, -2.0, yaw))
    assert_cop_in_support(result)
    assert_reachable(result)
    assert_at_rest_in_final_stance(result)
    assert_feet_yaw_within_limit(result)


def test_field_lookup_equals_field_linearization(paper_field):
    from visiwalk.pg.reference import FieldLookup, field_guidance

    lookup = FieldLookup(paper_field)
    rng = np.random.default_rng(7)
    points = np.column_stack([rng.uniform(-5.0, 2.5, 400), rng.uniform(-2.5, 4.5, 400)])
    modes = set()
    for x, y in points:
        expected = field_guidance(paper_field.linearization(x, y), paper_field.landmark, 0.2)
        assert lookup.guidance(x, y, 0.2) == expected
        modes.add(expected.mode)
    assert {"lateral", "nonholonomic"} <= modes


def test_lateral_reference_is_tracked_on_average():
    result = simulate_constant((0.0, 0.1, 0.0), 13.0, stop=False)
    window = (result.com_velocity[:, 0] >= 4.0) & (result.com_velocity[:, 0] < 12.0)  # five strides
    assert abs(result.com_velocity[window, 2].mean() - 0.1) <= 0.015
    assert abs(result.com_velocity[window, 1].mean()) <= 1e-3


@pytest.mark.parametrize("seed", [0, 6, 19])
def test_noisy_paper_walks_stay_balanced(paper_field, seed):
    """σ = 0.2 m, 10° (the paper's noise): bounded CoM speed, balance and kinematics kept."""
    noise = LocalizationNoise(sigma_xy=0.2, sigma_yaw=math.radians(10.0), seed=seed)
    result = simulate([paper_field], Pose2D(0.5, 2.5, -1.7), SimulationSettings(noise=noise))
    assert result.stats.reached
    assert np.max(np.abs(result.com_velocity[:, 1:])) < 0.8
    assert_cop_in_support(result)
    assert_reachable(result)
    assert_at_rest_in_final_stance(result)
    # Every softened solve is reported, in the per-iteration records and the metrics.
    softened = sum(record.orientation.softened + record.position.softened for record in result.iterations)
    assert result.stats.softened_solves == softened
    assert_feet_yaw_within_limit(result)


def test_softening_under_noise_relaxes_only_the_field_of_view(paper_field):
    """With the paper's noise the FOV window can be infeasible; the kinematic limits never give."""
    noise = LocalizationNoise(sigma_xy=0.2, sigma_yaw=math.radians(10.0), seed=2)
    result = simulate([paper_field], Pose2D(0.5, 2.5, -1.7), SimulationSettings(noise=noise))
    assert any(record.orientation.softened for record in result.iterations)
    assert_feet_yaw_within_limit(result)
    # Mean rate over each sample: the rate is bounded at the samples and, the
    # acceleration being bounded too, can bulge by at most a_max T / 4 in between.
    trunk = np.unwrap(result.trunk_yaw[:, 1])
    rate = np.diff(trunk) / PARAMETERS.sampling_period
    bulge = PARAMETERS.trunk_yaw_acceleration_max * PARAMETERS.sampling_period / 4
    assert np.max(np.abs(rate)) <= PARAMETERS.trunk_yaw_rate_max + bulge + 1e-6


@pytest.fixture(scope="module")
def nonholonomic_paper_walk():
    from visiwalk.maps.types import FOV
    from visiwalk.planner.field import HeadingField

    # `visiwalk walk maps/examples/garcia2013.yaml --query paper --no-lateral`
    field = HeadingField.compute(goal=(-3.0, 0.0, 0.0), fov=FOV.symmetric(math.radians(45.0)),
                                 landmark=(0.0, 0.0), extent=(-4.5, 2.0, -2.0, 4.0), resolution=0.02,
                                 lateral_width=0.0)
    return simulate([field], Pose2D(0.5, 2.5, -1.7))


def test_nonholonomic_paper_walk_turns_on_the_spot_within_the_limits(nonholonomic_paper_walk):
    """The plan's turns are performed (turning on the spot where the heading error is large), the
    landmark stays in view, and the trunk-rate, hip-window and feet-yaw limits hold."""
    result = nonholonomic_paper_walk
    assert result.stats.reached and fov_fraction(result) == 1.0
    assert "rotation" in {record.mode for record in result.iterations}
    yaw = np.unwrap(result.trunk_yaw[:, 1])
    rate = np.diff(yaw) / PARAMETERS.sampling_period
    # the rate is bounded at the samples; with |acceleration| <= a_max the mean over a
    # sample period exceeds that by at most a_max T / 4
    bulge = PARAMETERS.trunk_yaw_acceleration_max * PARAMETERS.sampling_period / 4.0
    assert np.max(np.abs(rate)) <= PARAMETERS.trunk_yaw_rate_max + bulge
    assert_hip_window_at_contact(result)
    assert_feet_yaw_within_limit(result)


@pytest.mark.parametrize("forward", [0.1, 0.0])
def test_turn_faster_than_the_feet_turns_at_their_stride_rate(forward):
    """0.4 rad/s asked: the feet alternate a full opening and a full crossing, so the trunk turns
    at (opening + crossing) per stride on average, walking or on the spot, inside the hip window."""
    result = simulate_constant((forward, 0.0, 0.4), 12.0)
    times, yaw = result.trunk_yaw[:, 0], np.unwrap(result.trunk_yaw[:, 1])
    stride = round(2 * PARAMETERS.step_period / PARAMETERS.sampling_period)
    begin = int(np.searchsorted(times, 5.0))
    strides = (yaw[begin + stride:begin + 4 * stride:stride] - yaw[begin:begin + 3 * stride:stride])
    expected = OPENING_MAX + CROSSING_MAX
    assert np.all(np.abs(strides - expected) <= 0.05 * expected), strides
    assert_hip_window_at_contact(result)
    assert_feet_yaw_within_limit(result)


@pytest.mark.parametrize(("lateral", "turn", "support"), [
    (0.2, 0.0, "right"), (-0.2, 0.0, "left"),  # motion to the left (+y): the left foot swings first
    (0.2, -1.0, "right"), (-0.2, 1.0, "left"),  # a sideways motion decides before the turn
    (0.0, 0.5, "right"), (0.0, -0.5, "left"),  # turning left (counter-clockwise): left foot opens first
    (0.0, 0.0, "left"), (5e-7, 0.0, "left"),
])
def test_the_first_swing_foot_is_on_the_side_of_the_motion(lateral, turn, support):
    from visiwalk.pg.walk import _first_support

    assert _first_support(lateral, turn) == support


@pytest.mark.parametrize("bearing_deg", [43.5, 46.5])
def test_a_goal_yaw_holding_the_landmark_only_within_the_margin_releases_it_and_is_reached(bearing_deg):
    # landmark (0, 0) seen from the goal (-3, 0) at bearing +bearing_deg: inside phi = 45 deg but
    # outside phi - margin = 42 deg, so the trunk cannot keep it in its FOV rows and reach the goal yaw
    from visiwalk.maps.types import FOV
    from visiwalk.planner.field import HeadingField

    goal_yaw = -math.radians(bearing_deg)
    field = HeadingField.compute(goal=(-3.0, 0.0, goal_yaw), fov=FOV.symmetric(math.radians(45.0)),
                                 landmark=(0.0, 0.0), extent=(-3.6, -0.6, -2.0, 0.6), resolution=0.04)
    result = simulate([field], Pose2D(-2.4, 0.0, 0.0))
    assert result.stats.reached
    assert abs(result.trunk_yaw[-1, 1] - goal_yaw) <= SimulationSettings().goal_yaw_tolerance
