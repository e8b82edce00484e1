"""visiwalk.recovery: the triggers of a replanning, and a walk that replans."""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace

import jsonschema
import numpy as np
import pytest
from conftest import EXAMPLES

from visiwalk.errors import NoPathError
from visiwalk.maps.types import Pose2D
from visiwalk.pipeline import WalkSettings, walk
from visiwalk.planner.global_planner import plan
from visiwalk.recovery import (
    COOLDOWN_S,
    MAX_REPLANS,
    NO_PROGRESS_S,
    OUTSIDE_S,
    VIEW_GRACE_S,
    RecoveryMonitor,
    Replan,
    blind_allowance,
    longest_rotation,
    turning_rate,
)
from visiwalk.results import walk_schema

START, GOAL = Pose2D(2.0, 3.0, 0.7), Pose2D(8.0, 3.0, 2.4)
T = 0.1


@dataclass
class FakeReplanner:
    """Records the estimates it is asked to plan from; answers with a marker chain (or fails)."""

    answer: object = None  # the plan it returns
    fail: bool = False

    def __post_init__(self):
        self.calls: list[Pose2D] = []

    def __call__(self, estimate):
        self.calls.append(estimate)
        if self.fail:
            raise NoPathError("start invalid", "on an obstacle")
        return self.answer, ["new field"]


def monitor(room, room_plan, replanner, yaw_rate=0.3):
    return RecoveryMonitor(room, GOAL, room_plan, replanner, fov_half_angle=math.radians(45), speed=0.2,
                           yaw_rate=yaw_rate, approach_radius=0.5)


def facing(x, y):
    """A pose at (x, y) whose heading points at the landmark."""
    return Pose2D(x, y, math.atan2(5.5 - y, 5.0 - x))


def test_plan_allowances(room, room_plan):
    assert longest_rotation(room_plan) >= 0.0
    # both end yaws face the landmark: the plan is never blind
    assert blind_allowance(room, room_plan, math.radians(45), 0.2, 0.3) == 0.0
    blind = plan(room, Pose2D(2.0, 3.0, -2.0), GOAL)  # starts facing away, turns in place out of view
    assert blind_allowance(room, blind, math.radians(45), 0.2, 0.3) > 1.0


def test_walking_towards_the_goal_in_view_never_replans(room, room_plan):
    replanner = FakeReplanner(room_plan)
    hook = monitor(room, room_plan, replanner)
    for k, x in enumerate(np.linspace(2.0, 7.4, 120)):
        assert hook(k * T, facing(x, 3.0), len(room_plan.subsegments) - 1) is None
    assert hook.replans == [] and replanner.calls == []


def test_leaving_the_free_space_replans_after_the_delay(room, room_plan):
    replanner = FakeReplanner(room_plan)
    hook = monitor(room, room_plan, replanner)
    inside_inflation = facing(5.0, 1.7)  # 0.2 m above the obstacle: the robot disk overlaps it
    assert not room.is_free(room_plan.subsegments[0].landmark, inside_inflation.xy)
    answers = [hook(k * T, inside_inflation, 0) for k in range(round(OUTSIDE_S / T) + 1)]
    assert answers[:-1] == [None] * (len(answers) - 1) and answers[-1] == ["new field"]
    assert [replan.reason for replan in hook.replans] == ["left free space"]
    assert replanner.calls == [inside_inflation] and hook.replans[0].t == pytest.approx(OUTSIDE_S)


def test_standing_still_replans_for_no_progress(room, room_plan):
    replanner = FakeReplanner(room_plan)
    hook = monitor(room, room_plan, replanner, yaw_rate=1e9)  # no rotation allowance
    still = facing(3.0, 3.0)
    answers = [hook(k * T, still, 0) for k in range(round((NO_PROGRESS_S + 1.0) / T))]
    first = next(k for k, answer in enumerate(answers) if answer is not None)
    assert first * T == pytest.approx(NO_PROGRESS_S, abs=1.5 * T)
    assert hook.replans[0].reason == "no progress"


def _walk_east(hook, yaw_of) -> list:
    """The hook's answers over VIEW_GRACE_S + 1 s of progress along y = 3 m in free space, heading
    ``yaw_of(x)``."""
    answers = []
    for k in range(round((VIEW_GRACE_S + 1.0) / T)):
        x = 3.0 + 0.02 * k
        answers.append(hook(k * T, Pose2D(x, 3.0, yaw_of(x)), 0))
    return answers


def _assert_replans_once_out_of_view_for_the_grace_time(room, room_plan, yaw_of) -> None:
    hook = monitor(room, room_plan, FakeReplanner(room_plan))
    answers = _walk_east(hook, yaw_of)
    first = next(k for k, answer in enumerate(answers) if answer is not None)
    assert first * T > VIEW_GRACE_S - 1e-9 and first * T <= VIEW_GRACE_S + T + 1e-9
    assert hook.replans[0].reason == "landmark out of view"


def test_a_hidden_landmark_replans_after_the_plans_blind_time(room, room_plan):
    # progressing, in free space, but looking away from the landmark
    _assert_replans_once_out_of_view_for_the_grace_time(room, room_plan, lambda x: -math.pi / 2)


def test_a_failed_replan_is_recorded_and_the_walk_goes_on_after_a_cooldown(room, room_plan):
    replanner = FakeReplanner(fail=True)
    hook = monitor(room, room_plan, replanner)
    inside_inflation = facing(5.0, 1.7)
    steps = round((OUTSIDE_S + COOLDOWN_S + OUTSIDE_S) / T) + 2
    assert all(hook(k * T, inside_inflation, 0) is None for k in range(steps))
    assert len(hook.replans) == 2 and all(replan.plan is None for replan in hook.replans)
    assert "start invalid" in hook.replans[0].error
    assert hook.replans[1].t - hook.replans[0].t >= COOLDOWN_S
    document = hook.replans[0].as_dict()
    assert set(document) == {"t", "pose", "reason", "error"}


def test_replans_are_bounded(room, room_plan):
    hook = monitor(room, room_plan, FakeReplanner(fail=True))
    for k in range(2000):
        hook(k * T, facing(5.0, 1.7), 0)
    assert len(hook.replans) == MAX_REPLANS


def test_a_replanning_as_json():
    done = Replan(1.2345678901234, Pose2D(1.0, 2.0, 0.5), "no progress", plan=object(), fields=("f",))
    assert done.as_dict() == {"t": 1.23456789, "pose": {"x": 1.0, "y": 2.0, "yaw": 0.5},
                              "reason": "no progress"}
    failed = Replan(2.0, Pose2D(1.0, 2.0, 0.5), "left free space", error="start invalid")
    assert failed.as_dict()["error"] == "start invalid"


def blind_plan():
    """A hand-made plan towards a landmark at (10, 0): turn on the spot to yaw 1 (the landmark at -1 rad,
    beyond a 45° FOV on the right), walk 0.5 m blind, turn back to yaw -0.2, walk 1 m, turn +0.6 on the
    spot."""
    world = SimpleNamespace(landmark=lambda name: SimpleNamespace(position=(10.0, 0.0)))
    rows = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.5], [0.0, 0.0, 1.0], [0.5, 0.0, 1.0], [0.5, 0.0, -0.2],
                     [1.5, 0.0, -0.2], [1.5, 0.0, 0.1], [1.5, 0.0, 0.4]])
    plan_ = SimpleNamespace(path=rows, path_segment=np.zeros(len(rows), dtype=int),
                            subsegments=(SimpleNamespace(landmark="L"),))
    return world, plan_


def test_the_longest_rotation_is_the_largest_single_turn_on_the_spot():
    _, plan_ = blind_plan()
    # the turn back, 1.2 rad clockwise (not the 1 rad before it, nor 1 + 1.2 + 0.6 for the whole plan)
    assert longest_rotation(plan_) == pytest.approx(1.2)
    mirror = SimpleNamespace(path=plan_.path * np.array([1.0, 1.0, -1.0]))
    assert longest_rotation(mirror) == pytest.approx(1.2)


def test_the_blind_allowance_by_hand():
    """Rows 2 and 3 are blind (bearing -1 rad; row 1 at -0.5 rad is in view): the steps 1->2 (0.5 rad),
    2->3 (0.5 m) and 3->4 (1.2 rad, out of the blind stretch) take 0.5/0.5 + 0.5/0.2 + 1.2/0.5 = 5.9 s."""
    world, plan_ = blind_plan()
    assert blind_allowance(world, plan_, math.radians(45), 0.2, 0.5) == pytest.approx(5.9)
    mirror_world = SimpleNamespace(landmark=lambda name: SimpleNamespace(position=(10.0, 0.0)))
    mirror = SimpleNamespace(path=plan_.path * np.array([1.0, -1.0, -1.0]), path_segment=plan_.path_segment,
                             subsegments=plan_.subsegments)
    assert blind_allowance(mirror_world, mirror, math.radians(45), 0.2, 0.5) == pytest.approx(5.9)


def test_the_monitor_windows_follow_the_plan():
    world, plan_ = blind_plan()
    hook = RecoveryMonitor(world, Pose2D(1.5, 0.0, 0.4), plan_, FakeReplanner(),
                           fov_half_angle=math.radians(45), speed=0.2, yaw_rate=0.5, approach_radius=0.5)
    assert hook.window == pytest.approx(NO_PROGRESS_S + 1.2 / 0.5)
    assert hook.allowance == pytest.approx(5.9 + VIEW_GRACE_S)


def test_a_landmark_hidden_on_the_right_replans_too(room, room_plan):
    """The mirror of test_a_hidden_landmark_replans_after_the_plans_blind_time: the landmark at -100°."""
    _assert_replans_once_out_of_view_for_the_grace_time(
        room, room_plan, lambda x: facing(x, 3.0).yaw + math.radians(100))
    # at -30° the landmark is in view: no replanning
    calm = monitor(room, room_plan, FakeReplanner(room_plan))
    assert all(answer is None for answer in _walk_east(calm, lambda x: facing(x, 3.0).yaw + math.radians(30)))


@pytest.fixture(scope="module")
def grid_across():
    """office_from_grid 'across': its CoM leaves the grid map's free space, so it replans noiselessly."""
    from visiwalk.maps import load_map

    world = load_map(EXAMPLES / "office_from_grid.yaml").build_geometry()
    query = world.query("across")
    return world, walk(world, query.start, query.goal), walk(world, query.start, query.goal,
                                                             WalkSettings(recovery=False))


def test_turning_rate_is_what_the_feet_allow_on_the_spot():
    from visiwalk.pg.parameters import WalkingParameters

    # HRP-2 defaults: opening min(0.4 rad/s x 0.8 s, 45°, 30°) = 0.32 rad, crossing 0.09 rad; stride 1.6 s
    assert turning_rate(WalkingParameters()) == pytest.approx((0.32 + 0.09) / 1.6)
    fast_feet = WalkingParameters(hip_yaw_rate_max=5.0, feet_crossing_max=0.5)
    assert turning_rate(fast_feet) == fast_feet.trunk_yaw_rate_max  # then the trunk limit binds


def test_the_plans_own_blind_handover_does_not_replan():
    """office 'across' turns blind at its landmark switch as the plan does, only at the feet's pace."""
    from visiwalk.maps import load_map

    world = load_map(EXAMPLES / "office.yaml")
    query = world.query("across")
    walked = walk(world, query.start, query.goal)
    assert [replan.reason for replan in walked.replans] == []
    assert walked.outcome == "reached"
    assert walked.verification.landmark_in_fov_promised_fraction >= 0.98


def test_a_walk_that_replans_records_it(grid_across):
    world, recovered, plain = grid_across
    assert plain.replans == () and recovered.replans, "office_from_grid 'across' leaves its free space"
    document = recovered.to_json()
    jsonschema.validate(document, walk_schema())
    first = len(recovered.plan.subsegments)
    assert len(document["segments"]) == len(recovered.fields) > first
    replan = recovered.replans[0]
    assert document["replans"][0]["reason"] == replan.reason and replan.plan is not None
    # from the replanning on, the walk follows the new plan's fields
    segment = np.array(document["com_segment"])
    times = np.array(document["com"])[:, 0]
    assert np.all(segment[times > replan.t + 0.2] >= first)
    assert np.all(segment[times < replan.t - 0.2] < first)
    # the new plan starts at the estimated pose of the trigger
    assert recovered.replans[0].plan.start.xy == pytest.approx(replan.pose.xy)

