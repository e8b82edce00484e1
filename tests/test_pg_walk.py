"""Properties of simulated walks, checked with independent geometry and integration."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import MultiPoint, Point, Polygon

from visiwalk.errors import SolverError
from visiwalk.maps.types import Pose2D
from visiwalk.pg import qp as qp_module
from visiwalk.pg.noise import LocalizationNoise
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.walk import SimulationSettings, simulate, simulate_constant

PARAMETERS = WalkingParameters()
RIGHT_POLYGON = Polygon([(-0.28, -0.2), (-0.2, -0.3), (0.0, -0.4), (0.2, -0.3), (0.28, -0.2)])
LEFT_POLYGON = Polygon([(x, -y) for x, y in RIGHT_POLYGON.exterior.coords])


def shrunk_sole(step, parameters=PARAMETERS) -> np.ndarray:
    half_length = parameters.foot_length / 2 - parameters.cop_margin_x
    half_width = parameters.foot_width / 2 - parameters.cop_margin_y
    local = np.array([[half_length, half_width], [-half_length, half_width],
                      [-half_length, -half_width], [half_length, -half_width]])
    c, s = math.cos(step.pose.yaw), math.sin(step.pose.yaw)
    return local @ np.array([[c, s], [-s, c]]) + np.array([step.pose.x, step.pose.y])


def fov_fraction(result, landmark=(0.0, 0.0), half_angle=0.25 * math.pi) -> float:
    """Share of CoM samples whose landmark bearing from the trunk is within ±φ."""
    delta = np.asarray(landmark) - result.com[:, 1:]
    bearing = np.array([math.remainder(math.atan2(dy, dx) - yaw, 2 * math.pi)
                        for (dx, dy), yaw in zip(delta, result.trunk_yaw[:, 1], strict=True)])
    return float(np.mean(np.abs(bearing) <= half_angle + 1e-9))


def contact_feet(result, t: float):
    end = result.com[-1, 0]
    feet = [step for step in result.footsteps
            if step.t_start - 1e-9 <= t < step.t_end - 1e-9
            or (abs(step.t_end - end) < 1e-9 and t >= step.t_start - 1e-9)]
    return feet


def assert_cop_in_support(result, parameters=PARAMETERS, tolerance=1e-6):
    worst = 0.0
    for t, x, y in result.cop:
        feet = contact_feet(result, t)
        assert 1 <= len(feet) <= 2, f"{len(feet)} feet in contact at t={t}"
        hull = MultiPoint(np.vstack([shrunk_sole(step, parameters) for step in feet])).convex_hull
        distance = hull.distance(Point(x, y))
        worst = max(worst, distance)
        assert distance <= tolerance, f"CoP ({x:.4f}, {y:.4f}) {distance:.2e} m outside at t={t}"
    return worst


def assert_reachable(result, tolerance=1e-6):
    steps = sorted(result.footsteps, key=lambda step: step.index)
    for previous, step in zip(steps[1:], steps[2:], strict=False):
        assert previous.side != step.side
        c, s = math.cos(previous.pose.yaw), math.sin(previous.pose.yaw)
        dx, dy = step.pose.x - previous.pose.x, step.pose.y - previous.pose.y
        local = Point(c * dx + s * dy, -s * dx + c * dy)
        polygon = RIGHT_POLYGON if step.side == "right" else LEFT_POLYGON
        assert polygon.distance(local) <= tolerance, f"footstep {step.index} unreachable: {local}"


def integrate_jerks(result, parameters=PARAMETERS):
    """Independent integration of the applied jerks from the initial state."""
    period = parameters.sampling_period
    state = np.zeros((2, 3))
    state[:, 0] = result.com[0, 1:]
    rows = [state.copy()]
    for _, jx, jy in result.com_jerk:
        for axis, jerk in enumerate((jx, jy)):
            c, v, a = state[axis]
            state[axis] = (c + v * period + a * period**2 / 2 + jerk * period**3 / 6,
                           v + a * period + jerk * period**2 / 2, a + jerk * period)
        rows.append(state.copy())
    return np.array(rows)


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
    assert np.all(np.abs(np.diff(step_yaws)) <= PARAMETERS.feet_yaw_max + 1e-6)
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
    original = qp_module.ParametricQP.solve
    calls = {"count": 0}

    def failing_once(self, parameters=None):
        solution = original(self, parameters)
        if self.name == "position" and not self.softened and calls["count"] == 0:
            calls["count"] += 1
            return qp_module.Solution(x=np.zeros(self.size), found=False, status="forced failure",
                                objective=math.nan, build_time=0.0, solve_time=0.0)
        return solution

    monkeypatch.setattr(qp_module.ParametricQP, "solve", failing_once)
    result = simulate_constant((0.2, 0.0, 0.0), 1.0, stop=False)
    softened = [record for record in result.iterations if record.position.softened]
    assert len(softened) == 1 and "forced failure" in softened[0].position.status
    assert result.stats.softened_solves == 1

    def always_failing(self, parameters=None):
        original(self, parameters)
        return qp_module.Solution(x=np.zeros(self.size), found=False, status="forced failure",
                            objective=math.nan, build_time=0.0, solve_time=0.0)

    monkeypatch.setattr(qp_module.ParametricQP, "solve", always_failing)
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


def assert_at_rest_in_final_stance(result, parameters=PARAMETERS):
    """The walk ends standing: slow CoM whose capture point lies in the last double support."""
    assert np.max(np.abs(result.com_velocity[-1, 1:])) < 0.02
    omega = math.sqrt(parameters.gravity / parameters.com_height)
    capture = result.com[-1, 1:] + result.com_velocity[-1, 1:] / omega
    last = [step for step in result.footsteps if abs(step.t_end - result.com[-1, 0]) < 1e-9]
    assert len(last) == 2
    hull = MultiPoint(np.vstack([shrunk_sole(step, parameters) for step in last])).convex_hull
    assert hull.distance(Point(*capture)) <= 1e-6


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


def assert_feet_yaw_within_limit(result, parameters=PARAMETERS, tolerance=1e-6):
    """Every footstep turns at most ``feet_yaw_max`` from the previous foot (a hard limit)."""
    steps = sorted(result.footsteps, key=lambda step: step.index)
    for previous, step in zip(steps[1:], steps[2:], strict=False):
        turn = abs(math.remainder(step.pose.yaw - previous.pose.yaw, 2 * math.pi))
        assert turn <= parameters.feet_yaw_max + tolerance, f"footstep {step.index} turns {turn:.4f} rad"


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


def test_trunk_turns_smoothly_while_the_feet_lag_the_heading(nonholonomic_paper_walk):
    """From 13 s to 26 s the heading is far ahead of the feet, which turn at feet_yaw_max a
    step: the trunk, held at its hip limit, turns at a steady rate, not in one jerk per step
    (it used to jump to 0.35 rad/s and back to 0 every 0.8 s), and the support-foot hip window
    and the yaw-rate limit still hold."""
    result = nonholonomic_paper_walk
    assert result.stats.reached and fov_fraction(result) == 1.0
    times, yaw = result.trunk_yaw[:, 0], np.unwrap(result.trunk_yaw[:, 1])
    rate = np.diff(yaw) / PARAMETERS.sampling_period
    window = (times[:-1] >= 13.0) & (times[:-1] <= 26.0)
    turning = rate[window]
    feet_rate = PARAMETERS.feet_yaw_max / PARAMETERS.step_period
    assert abs(np.mean(turning) - feet_rate) <= 0.1 * feet_rate  # the feet do lag at their limit
    assert np.all(turning > 0.0)
    assert np.max(np.abs(np.diff(turning))) / PARAMETERS.sampling_period <= 0.5  # rad/s²
    # the rate is bounded at the samples; with |acceleration| <= a_max the mean over a
    # sample period exceeds that by at most a_max T / 4
    bulge = PARAMETERS.trunk_yaw_acceleration_max * PARAMETERS.sampling_period / 4.0
    assert np.max(np.abs(rate)) <= PARAMETERS.trunk_yaw_rate_max + bulge
    low = max(PARAMETERS.hip_yaw_min, -PARAMETERS.hip_yaw_max)
    high = min(PARAMETERS.hip_yaw_max, -PARAMETERS.hip_yaw_min)
    for t, trunk in result.trunk_yaw[1:]:
        for foot in contact_feet(result, t):
            relative = math.remainder(foot.pose.yaw - trunk, 2 * math.pi)
            assert low - 1e-6 <= relative <= high + 1e-6, f"hip window left at t={t}: {relative}"


def test_turn_faster_than_the_feet_turns_the_trunk_at_their_rate():
    """0.4 rad/s asked, the feet turn 0.09 rad a step: once the trunk reaches its hip limit it
    follows the feet at their average rate, steadily, and stays inside the hip window."""
    result = simulate_constant((0.1, 0.0, 0.4), 12.0)
    times, yaw = result.trunk_yaw[:, 0], np.unwrap(result.trunk_yaw[:, 1])
    rate = np.diff(yaw) / PARAMETERS.sampling_period
    turning = rate[(times[:-1] >= 6.0) & (times[:-1] <= 11.0)]
    feet_rate = PARAMETERS.feet_yaw_max / PARAMETERS.step_period
    assert np.all(np.abs(turning - feet_rate) <= 0.05 * feet_rate)
    high = min(PARAMETERS.hip_yaw_max, -PARAMETERS.hip_yaw_min)
    for t, trunk in result.trunk_yaw[1:]:
        for foot in contact_feet(result, t):
            assert abs(math.remainder(foot.pose.yaw - trunk, 2 * math.pi)) <= high + 1e-6
