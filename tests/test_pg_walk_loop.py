"""pg/walk.py's closed loop, piece by piece: estimates, noise, goal turn, stop, sub-goals, replans.

Hand-made heading fields (uniform or piecewise headings on a small grid)
make the expected behaviour computable by hand; noise is either a fixed,
known estimate offset (a stand-in noise model), a spy that records what
the loop asks of it, or the shipped models with their draws re-derived from
``numpy.random.default_rng`` (the streams documented in ``pg/noise.py``).
Private steps of the loop (:class:`visiwalk.pg.walk._FieldWalk`) are also
driven directly with hand-set generator states.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np
import pytest
from pg_scenes import normal_draws

from visiwalk.errors import InputError
from visiwalk.maps.types import FOV, Pose2D
from visiwalk.pg import walk as walk_module
from visiwalk.pg.feet import SupportRegion
from visiwalk.pg.generator import PatternGenerator
from visiwalk.pg.noise import noise_model
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.support import SupportTimeline
from visiwalk.pg.walk import SimulationSettings, _FieldWalk, simulate, simulate_constant

PARAMETERS = WalkingParameters()
T = PARAMETERS.sampling_period


@dataclass
class GridField:
    """A heading field on a grid: heading ``theta(x)`` per node column, v* = ``v`` everywhere."""

    goal: Pose2D
    landmark: tuple[float, float]
    extent: tuple[float, float, float, float] = (-1.0, 6.0, -1.0, 1.0)
    heading: object = 0.0  # a number, or a function of the node x
    v_star: float = 1.0
    resolution: float = 0.05
    fov: object = field(default_factory=lambda: FOV.symmetric(math.radians(45.0)))

    def __post_init__(self):
        x0, x1, y0, y1 = self.extent
        self.x = x0 + self.resolution * np.arange(round((x1 - x0) / self.resolution) + 1)
        self.y = y0 + self.resolution * np.arange(round((y1 - y0) / self.resolution) + 1)
        shape = (len(self.y), len(self.x))
        column = np.array([self.heading(x) if callable(self.heading) else self.heading for x in self.x])
        self.theta = np.broadcast_to(column, shape).copy()
        self.dtheta_dx = np.zeros(shape)
        self.dtheta_dy = np.zeros(shape)
        self.v = np.full(shape, float(self.v_star))
        self.lateral = np.zeros(shape, dtype=bool)
        self.lateral_sign = np.zeros(shape)

    def contains(self, x, y):
        x0, x1, y0, y1 = self.extent
        return bool(x0 <= x <= x1 and y0 <= y <= y1)


class FixedOffset:
    """A noise model whose estimate is always ``offset`` away from the truth (and no process noise)."""

    def __init__(self, offset):
        self.offset = np.asarray(offset, dtype=float)

    def start(self, period):
        return SimpleNamespace(estimate=lambda landed=False: self.offset.copy(),
                               perturb_truth=lambda landed=False: None)


class Spy:
    """A noiseless noise model that records the ``landed`` flags of every call."""

    def __init__(self):
        self.estimates, self.perturbs = [], []

    def start(self, period):
        def estimate(landed=False):
            self.estimates.append(landed)
            return np.zeros(3)

        def perturb_truth(landed=False):
            self.perturbs.append(landed)

        return SimpleNamespace(estimate=estimate, perturb_truth=perturb_truth)


def _forward_field(**kwargs):
    kwargs.setdefault("goal", Pose2D(5.0, 0.0, 0.0))
    kwargs.setdefault("landmark", (8.0, 0.3))
    return GridField(**kwargs)


def _poses(calls):
    def monitor(t, pose, active):
        calls.append((t, pose, active))

    return monitor


def _same_angle(a, b, tolerance=1e-12):
    return abs(math.remainder(a - b, 2 * math.pi)) <= tolerance


def _bearings(result, landmark):
    """Bearing of ``landmark`` from the recorded trunk at every sample, wrapped to [-pi, pi)."""
    delta = np.asarray(landmark) - result.com[:, 1:]
    angles = np.arctan2(delta[:, 1], delta[:, 0]) - result.trunk_yaw[:, 1]
    return np.remainder(angles + np.pi, 2 * np.pi) - np.pi


def _assert_seen(pose, result, k, offset):
    """The monitor's pose at sample k is the recorded true CoM and trunk yaw plus the estimate offset."""
    assert pose.x == pytest.approx(result.com[k, 1] + offset[0], abs=1e-12)
    assert pose.y == pytest.approx(result.com[k, 2] + offset[1], abs=1e-12)
    assert _same_angle(pose.yaw, result.trunk_yaw[k, 1] + offset[2])


def _monitored(noise, max_duration):
    """A walk on the forward field with ``noise``: the monitor's calls ``(t, pose, active)``, the result."""
    calls = []
    settings = SimulationSettings(noise=noise, max_duration=max_duration, monitor=_poses(calls))
    return calls, simulate([_forward_field()], Pose2D(0.0, 0.0, 0.0), settings)


# ---------------------------------------------------------------------- estimates seen by the loop


def test_the_monitor_sees_the_true_com_plus_the_tick_noise_draws():
    sigma_xy, sigma_yaw, seed = 0.01, 0.03, 5
    calls, result = _monitored(noise_model("tick", sigma_xy=sigma_xy, sigma_yaw=sigma_yaw, seed=seed), 1.5)
    # one draw before the first iteration, then one after every iteration (x, y, yaw in that order)
    offsets = normal_draws(np.random.default_rng(seed), len(calls), sigma_xy, sigma_yaw)
    assert len(calls) == 15  # the monitor is asked at the walking iterations 0 .. 14
    for k, (t, pose, active) in enumerate(calls):
        assert t == pytest.approx(k * T, abs=1e-12) and active == 0
        _assert_seen(pose, result, k, offsets[k])
    # max_duration 1.5 s: the stop is requested at sample 15 exactly
    modes = [record.mode for record in result.iterations]
    assert "stop" not in modes[:15] and modes[15] == "stop"


def test_step_noise_is_redrawn_at_every_landing_including_those_after_the_stop_request():
    spy = Spy()
    result = simulate([_forward_field()], Pose2D(0.0, 0.0, 0.0),
                      SimulationSettings(noise=spy, max_duration=2.5))
    landings = {round(step.t_start / T) for step in result.footsteps if step.index >= 2}
    stop = next(k for k, record in enumerate(result.iterations) if record.mode == "stop")
    assert max(landings) > stop  # the closing steps land after the stop request
    samples = len(result.iterations)
    # one estimate before the first iteration, then one after each, told whether a foot landed
    assert spy.estimates == [False] + [k in landings for k in range(1, samples + 1)]
    # the true robot is perturbed only while walking (never once the stop is requested)
    assert spy.perturbs == [k in landings for k in range(1, stop + 1)]


def test_step_noise_offsets_follow_the_landings():
    sigma_xy, sigma_yaw, seed = 0.01, 0.02, 3
    calls, result = _monitored(noise_model("step", sigma_xy=sigma_xy, sigma_yaw=sigma_yaw, seed=seed), 3.0)
    landings = sorted(round(step.t_start / T) for step in result.footsteps if step.index >= 2)
    draws = normal_draws(np.random.default_rng([seed, 1]), len(landings) + 1, sigma_xy, sigma_yaw)
    assert len(calls) == 30 and sum(k < 30 for k in landings) >= 2
    for k, (_, pose, _) in enumerate(calls):
        _assert_seen(pose, result, k, draws[sum(landing <= k for landing in landings)])


def _integrated(result, k):
    """The CoM position at sample k + 1 integrated from sample k with the recorded jerk."""
    x, v, a, j = (result.com[k, 1:], result.com_velocity[k, 1:], result.com_acceleration[k, 1:],
                  result.com_jerk[k, 1:])
    return x + T * v + T * T / 2 * a + T ** 3 / 6 * j


def test_drift_moves_the_recorded_true_com_by_its_draws_while_walking():
    seed, sigma = 4, 0.003
    calls, result = _monitored(noise_model("drift", drift_xy=sigma, drift_yaw=0.002, seed=seed), 1.0)
    draws = normal_draws(np.random.default_rng([seed, 4]), 10, sigma, 0.002)
    for k in range(len(result.com) - 1):
        residual = result.com[k + 1, 1:] - _integrated(result, k)
        expected = draws[k, :2] if k < 10 else np.zeros(2)  # pushed after iterations 0 .. 9 only
        np.testing.assert_allclose(residual, expected, atol=1e-12)
    # no measurement noise: the monitor sees the true state, which is what was recorded
    assert len(calls) == 10
    for k, (_, pose, _) in enumerate(calls):
        _assert_seen(pose, result, k, np.zeros(3))


@pytest.mark.parametrize("kind", ["slip", "drift"])
def test_process_noise_displaces_the_generator_by_its_draws(monkeypatch, kind):
    calls = []
    original = PatternGenerator.displace

    def spy(self, dx, dy, dyaw=0.0, from_step=None):
        calls.append((self.iteration, dx, dy, dyaw, from_step))
        original(self, dx, dy, dyaw, from_step)

    monkeypatch.setattr(PatternGenerator, "displace", spy)
    seed = 8
    levels = {f"{kind}_xy": 0.004, f"{kind}_yaw": 0.003}
    result = simulate([_forward_field()], Pose2D(0.0, 0.0, 0.0),
                      SimulationSettings(noise=noise_model(kind, seed=seed, **levels), max_duration=3.0))
    stop = next(k for k, record in enumerate(result.iterations) if record.mode == "stop")
    steps = {round(step.t_start / T): step.index - 1 for step in result.footsteps if step.index >= 2}
    ticks = [k for k in range(1, stop + 1) if kind == "drift" or k in steps]
    assert len(ticks) >= 2
    draws = normal_draws(np.random.default_rng([seed, 3 if kind == "slip" else 4]), len(ticks), 0.004, 0.003)
    expected = [(k, *draw, steps[k] if kind == "slip" else None)
                for k, draw in zip(ticks, draws, strict=True)]
    assert [(call[0], call[4]) for call in calls] == [(item[0], item[4]) for item in expected]
    np.testing.assert_allclose([call[1:4] for call in calls], draws, rtol=0, atol=1e-15)


def test_a_fixed_yaw_error_of_the_estimate_enters_the_slow_down_with_its_sign():
    # field heading 0, true trunk yaw -0.5: slowed (0.25 < 0.5 < 0.6); the estimate sees -0.5 + dyaw
    def first_mode(offset_yaw):
        result = simulate([_forward_field()], Pose2D(0.0, 0.0, -0.5),
                          SimulationSettings(noise=FixedOffset([0.0, 0.0, offset_yaw]), max_duration=0.2))
        return result.iterations[0].mode

    assert first_mode(0.0) == "nonholonomic"
    assert first_mode(0.15) == "nonholonomic"  # estimated error 0.35 rad
    assert first_mode(-0.15) == "rotation"  # estimated error 0.65 rad >= turn_in_place_error


# ---------------------------------------------------------------------- the first support foot


def _first_side(field_, start, noise=None):
    result = simulate([field_], start, SimulationSettings(noise=noise, max_duration=0.2))
    return next(step.side for step in result.footsteps if step.index == 1)  # step 0


@pytest.mark.parametrize(("yaw", "side"), [(-2.0, "right"), (2.0, "left"), (-0.4, "right"), (0.4, "left")])
def test_the_field_walk_steps_first_with_the_foot_on_the_side_of_the_lateral_motion(yaw, side):
    # motion along +x seen from a trunk at yaw: lateral component 0.2 sin(0 - yaw), to the left when
    # > 0, so the right foot supports and the left one swings first
    assert _first_side(_forward_field(), Pose2D(0.0, 0.0, yaw)) == side


@pytest.mark.parametrize(("yaw", "side"), [(-1.0, "right"), (1.0, "left")])
def test_turning_on_the_spot_at_the_start_steps_first_with_the_foot_away_from_the_turn(yaw, side):
    # v* = 0: no translation, the heading error 0 − yaw decides (turning left: right foot supports)
    assert _first_side(_forward_field(v_star=0.0), Pose2D(0.0, 0.0, yaw)) == side


@pytest.mark.parametrize(("offset_x", "side"), [(0.3, "right"), (-0.3, "left")])
def test_the_first_guidance_is_read_at_the_estimated_start(offset_x, side):
    # heading +0.6 rad east of x = 0.15, -0.6 rad west of x = -0.15: the estimate picks the column
    def heading(x):
        return 0.6 if x > 0.15 else -0.6 if x < -0.15 else 0.0

    walk_field = _forward_field(heading=heading)
    assert _first_side(walk_field, Pose2D(0.0, 0.0, 0.0), FixedOffset([offset_x, 0.0, 0.0])) == side


# ---------------------------------------------------------------------- goal alignment, turn and stop


def _walk(settings=None, fields=None):
    start = Pose2D(0.0, 0.0, 0.0)
    fields = fields or [_forward_field(goal=Pose2D(-0.5, 0.25, 0.5))]
    return _FieldWalk(fields, start, settings or SimulationSettings())


def _aligned(known, iteration, trunk, offset_yaw, turn_target=None):
    tolerance = (0.0625 + math.pi) % (2.0 * math.pi) - math.pi  # |0.375 − 0.3125| as wrap_angle computes it
    walk = _walk(SimulationSettings(goal_yaw_tolerance=tolerance))
    walk.generator = SimpleNamespace(known=known, timeline=SupportTimeline(3, 4), iteration=iteration,
                                     trunk=np.array([trunk, 0.0, 0.0]))
    walk.offset = np.array([0.0, 0.0, offset_yaw])
    walk.turn_target = turn_target
    return walk._aligned_with_goal()


def test_alignment_compares_the_trunk_and_the_last_two_landed_feet_with_the_true_goal_yaw():
    # goal yaw 0.5 estimated, 0.125 yaw error: 0.375 in the true frame; step 1 lands at sample 7
    known = {-1: (0, 0, 2.0), 0: (0, 0, 0.3125), 1: (0, 0, 0.375), 2: (0, 0, 2.0)}
    assert _aligned(known, 7, 0.375, 0.125)  # step 0 exactly at the tolerance; -1 and 2 (not landed) ignored
    assert not _aligned(known, 7, 0.375, -0.125)  # true goal yaw 0.625
    assert not _aligned(known, 6, 0.375, 0.125)  # before step 1 lands: steps -1 and 0 count
    assert not _aligned({**known, 0: (0, 0, 0.5)}, 7, 0.375, 0.125)  # step 0 too far
    assert not _aligned(known, 7, 0.5, 0.125)  # the trunk too far
    # during the goal turn the averaged target's yaw is used instead of the estimate's
    assert _aligned(known, 7, 0.375, 1.0, turn_target=(0.0, 0.0, 0.375))
    assert not _aligned(known, 7, 0.375, 0.125, turn_target=(0.0, 0.0, 0.5))


@pytest.mark.parametrize(("approach_radius", "gain"), [(0.5, 0.2 / 0.5), (0.0, 0.2 / 0.05)])
def test_the_goal_turn_targets_the_goal_minus_the_mean_estimate_error(approach_radius, gain):
    walk = _walk(SimulationSettings(approach_radius=approach_radius))
    first, second = np.array([0.1, -0.04, 0.2]), np.array([-0.3, 0.08, 0.1])
    walk.offset = first
    reference = walk._goal_turn()
    assert walk.turning and walk.turn_start == 0.0
    assert walk.turn_target == pytest.approx((-0.6, 0.29, 0.3))
    walk.offset = second
    reference = walk._goal_turn()
    assert walk.turn_target == pytest.approx((-0.5 + 0.1, 0.25 - 0.02, 0.5 - 0.15))
    assert reference.mode == "turn" and reference.gain == pytest.approx(gain)
    np.testing.assert_allclose(reference.goal_true, [-0.4, 0.23])  # true frame already: no second shift
    assert reference.heading == pytest.approx(0.35)
    np.testing.assert_allclose(reference.orientation(np.zeros((PARAMETERS.horizon, 2)), 0.3),
                               np.full(PARAMETERS.horizon, 0.35))


def _stop(reached, turn_target=None):
    walk = _walk(fields=[_forward_field(goal=Pose2D(-3.0, 0.5, -3.0))])
    advanced, added = [], []
    walk.generator = SimpleNamespace(support_yaw=lambda: 3.0, final_stance=lambda: None,
                                     advance=lambda reference, offset: advanced.append(offset))
    walk.recorder = SimpleNamespace(add=added.append)
    walk.reached, walk.turn_target = reached, turn_target
    walk.offset = np.array([0.1, -0.2, 0.3])
    walk.segment_offset, walk.active = 3, 1
    walk._stop_iteration()
    assert added == [4] and len(advanced) == 1 and advanced[0] is walk.offset
    hold = walk.hold
    hold.settle_inside(SupportRegion((-2.0, 0.0), 0.0, 10.0, 10.0))  # a core holding every target
    velocity = hold.velocity(np.zeros(PARAMETERS.horizon))
    return hold.yaw, (velocity.reference_x[0], velocity.reference_y[0])


def test_the_stop_turns_to_the_true_goal_yaw_and_settles_on_the_true_goal_when_reached():
    yaw, target = _stop(True)
    # goal yaw -3.0 - 0.3 = -3.3 true; from the support yaw 3.0 the short way: 3.0 + wrap(-6.3)
    assert yaw == pytest.approx(3.0 + (2 * math.pi - 6.3))
    assert target == pytest.approx((-3.1, 0.7))
    yaw, target = _stop(True, turn_target=(1.0, 2.0, 2.5))
    assert yaw == pytest.approx(2.5) and target == pytest.approx((1.0, 2.0))
    yaw, target = _stop(False)  # given up: hold the support yaw, settle in the middle of the stance
    assert yaw == 3.0 and target == pytest.approx((-2.0, 0.0))


# ---------------------------------------------------------------------- sub-goals, approach, field


def test_a_sub_goal_switches_at_the_first_sample_within_its_tolerance_to_the_next_landmark():
    first = _forward_field(goal=Pose2D(0.6, 0.0, 0.0), landmark=(8.0, 0.3))
    second = _forward_field(goal=Pose2D(5.0, 0.0, 0.0), landmark=(2.0, -2.0))
    result = simulate([first, second], Pose2D(0.0, 0.0, 0.0), SimulationSettings(max_duration=7.0))
    switch = int(np.argmax(result.subsegment == 1))
    assert switch > 0 and np.all(result.subsegment[switch:] == 1)
    distance = np.hypot(result.com[:, 1] - 0.6, result.com[:, 2])
    assert distance[switch] <= 0.2 < distance[switch - 1]
    assert {record.mode for record in result.iterations[:switch]} == {"nonholonomic"}
    # the first landmark, straight ahead, lets the trunk follow the field heading until the switch
    assert np.all(np.abs(result.trunk_yaw[:switch, 1]) <= 0.05)
    # the second landmark (55 deg to the right at the switch) is brought into the FOV
    bearings = _bearings(result, (2.0, -2.0))[switch + 25:]
    assert np.all(np.abs(bearings) <= math.radians(45.0) + 1e-6)


def test_the_final_approach_starts_within_its_radius_and_holds_its_heading(monkeypatch):
    gains = []
    original = walk_module.ApproachReference

    def spy(goal_xy, estimate_xy, gain, *args):
        gains.append(gain)
        return original(goal_xy, estimate_xy, gain, *args)

    monkeypatch.setattr(walk_module, "ApproachReference", spy)
    goal = (1.2, 0.1)
    result = simulate([_forward_field(goal=Pose2D(*goal, 0.0), landmark=(4.0, 0.1))], Pose2D(0.0, 0.0, 0.0))
    assert result.stats.reached
    modes = [record.mode for record in result.iterations]
    approach = [k for k, mode in enumerate(modes) if mode == "approach"]
    assert len(approach) > 5 and approach == list(range(approach[0], approach[-1] + 1))
    distance = np.hypot(result.com[:, 1] - goal[0], result.com[:, 2] - goal[1])
    assert distance[approach[0]] <= 0.5 < distance[approach[0] - 1]
    headings = [result.iterations[k].heading_reference for k in approach]
    assert all(_same_angle(h, headings[0], 1e-9) for h in headings)
    assert gains and all(g == pytest.approx(0.2 / 0.5) for g in gains)


def test_samples_outside_the_active_field_are_counted():
    extent = (-0.2, 0.6, -0.3, 0.3)
    result = simulate([_forward_field(extent=extent)], Pose2D(0.0, 0.0, 0.0),
                      SimulationSettings(max_duration=4.0))
    walking = [k for k, record in enumerate(result.iterations) if record.mode != "stop"]
    x0, x1, y0, y1 = extent
    outside = sum(not (x0 <= result.com[k, 1] <= x1 and y0 <= result.com[k, 2] <= y1) for k in walking)
    assert 0 < outside < len(walking)
    assert result.stats.samples_outside_field == outside


def test_a_replan_numbers_its_fields_after_the_whole_first_chain():
    chain = [_forward_field(goal=Pose2D(2.0, 0.0, 0.0)), _forward_field(goal=Pose2D(4.0, 0.0, 0.0))]
    fresh = [_forward_field(goal=Pose2D(5.0, 0.0, 0.0), landmark=(6.0, -1.0))]
    asked = []

    def monitor(t, pose, active):
        asked.append(active)
        return fresh if abs(t - 1.0) < 1e-9 else None

    result = simulate(chain, Pose2D(0.0, 0.0, 0.0), SimulationSettings(max_duration=2.0, monitor=monitor))
    np.testing.assert_array_equal(result.subsegment, [0] * 10 + [2] * (len(result.subsegment) - 10))
    assert asked == [0] * 20
    bearings = _bearings(result, (6.0, -1.0))[10:]
    assert result.stats.max_abs_bearing_rad >= float(np.max(np.abs(bearings))) - 1e-12


# ---------------------------------------------------------------------- constant walks and inputs


def test_progress_is_clipped_at_one():
    reports = []
    simulate([_forward_field()], Pose2D(0.0, 0.0, 0.0), SimulationSettings(max_duration=1.0),
             progress=reports.append)
    assert reports[:10] == pytest.approx([k / 10 for k in range(1, 11)])
    assert len(reports) > 10 and reports[10:] == [1.0] * (len(reports) - 10)


def test_a_constant_walk_runs_round_of_duration_over_t_iterations():
    result = simulate_constant((0.1, 0.0, 0.0), 0.3, stop=False)
    assert len(result.iterations) == 3 and len(result.com) == 4


@pytest.mark.parametrize(("velocity", "side"), [((0.2, -0.1, 0.0), "left"), ((-0.1, 0.1, 0.0), "right")])
def test_a_constant_walk_steps_first_with_the_foot_on_the_side_of_its_lateral_speed(velocity, side):
    result = simulate_constant(velocity, 0.3, stop=False)
    assert next(step.side for step in result.footsteps if step.index == 1) == side


def test_bad_inputs_are_input_errors():
    with pytest.raises(InputError, match="duration"):
        simulate_constant((0.1, 0.0, 0.0), 0.0)
    with pytest.raises(InputError, match="speed"):
        SimulationSettings(speed=0.0)
    for duration in (0.0, math.inf, math.nan):  # an infinite limit used to fail in round() at the start
        with pytest.raises(InputError, match="max_duration"):
            SimulationSettings(max_duration=duration)
    with pytest.raises(InputError, match="goal_tolerance"):
        SimulationSettings(goal_tolerance=-0.01)
    SimulationSettings(approach_radius=0.0, goal_tolerance=0.0, subgoal_tolerance=0.0)  # 0 is allowed
    with pytest.raises(InputError, match="turn_in_place_error"):
        SimulationSettings(full_speed_error=0.5, turn_in_place_error=0.5)
    SimulationSettings(full_speed_error=0.0, turn_in_place_error=0.01)
    with pytest.raises(InputError, match="FOV"):
        simulate([_forward_field(fov=SimpleNamespace(half_angle=math.pi))], Pose2D(0.0, 0.0, 0.0))


def test_the_start_must_lie_in_the_first_field_only():
    near = _forward_field(extent=(-1.0, 2.0, -1.0, 1.0))
    far = _forward_field(extent=(3.0, 6.0, -1.0, 1.0))
    with pytest.raises(InputError, match="outside the first heading field"):
        simulate([far, near], Pose2D(0.0, 0.0, 0.0))
    result = simulate([near, far], Pose2D(0.0, 0.0, 0.0), SimulationSettings(max_duration=0.1))
    assert not result.stats.reached


# ---------------------------------------------------------------------- the estimate offset in the MPC


def test_a_fixed_yaw_error_turns_the_true_trunk_away_from_the_field_heading():
    # the estimate believes the trunk 0.1 rad left of the truth: following heading 0, the true trunk
    # ends at -0.1
    result = simulate([_forward_field()], Pose2D(0.0, 0.0, 0.0),
                      SimulationSettings(noise=FixedOffset([0.0, 0.0, 0.1]), max_duration=4.0))
    late = result.trunk_yaw[25:40, 1]
    assert np.all(np.abs(late + 0.1) <= 0.02), late


def test_the_field_of_view_holds_for_the_estimated_pose():
    # landmark on the right: the FOV bound binds; it holds for the estimate (trunk + 0.1 rad), which
    # sees the landmark 0.1 rad further right than the true trunk does
    landmark = (3.0, -3.0)
    result = simulate([_forward_field(landmark=landmark)], Pose2D(0.0, 0.0, 0.0),
                      SimulationSettings(noise=FixedOffset([0.0, 0.0, 0.1]), max_duration=6.0))
    bound = math.radians(45.0) - PARAMETERS.fov_margin
    estimated = _bearings(result, landmark) - 0.1
    # (the start sees it at -45 deg - 0.1 rad: the trunk needs a few samples to turn)
    assert np.min(estimated[10:]) >= -bound - 0.002
    assert np.min(estimated[10:]) <= -bound + 0.002  # the bound is reached


def test_the_goal_turn_holds_until_the_goal_yaw_is_reached():
    goal = Pose2D(1.2, 0.1, 1.0)
    result = simulate([_forward_field(goal=goal, landmark=(4.0, 0.1))], Pose2D(0.0, 0.0, 0.0))
    assert result.stats.reached
    modes = [record.mode for record in result.iterations]
    first = modes.index("turn")
    assert set(modes[first:]) == {"turn", "stop"} and modes[-1] == "stop"
    assert modes[first:].index("stop") > 5
    assert result.stats.goal_turn_start_s == pytest.approx(first * T)
    assert abs(result.trunk_yaw[-1, 1] - 1.0) <= SimulationSettings().goal_yaw_tolerance


@pytest.mark.parametrize(("settings", "speed"), [
    (SimulationSettings(), 0.2 * (0.6 - 0.5) / (0.6 - 0.25)),
    (SimulationSettings(speed=0.3, full_speed_error=0.1, turn_in_place_error=0.9), 0.3 * (0.9 - 0.5) / 0.8),
])
def test_the_field_speed_is_slowed_by_the_heading_error_with_the_settings_thresholds(monkeypatch, settings,
                                                                                     speed):
    speeds = []
    original = walk_module.FieldReference

    def spy(guidance, offset, horizon):
        speeds.append(guidance.speed)
        return original(guidance, offset, horizon)

    monkeypatch.setattr(walk_module, "FieldReference", spy)
    # field heading 0, trunk at -0.5 rad: heading error 0.5 rad at the first iteration
    simulate([_forward_field()], Pose2D(0.0, 0.0, -0.5), SimulationSettings(
        speed=settings.speed, full_speed_error=settings.full_speed_error,
        turn_in_place_error=settings.turn_in_place_error, max_duration=0.1))
    assert speeds[0] == pytest.approx(speed)
