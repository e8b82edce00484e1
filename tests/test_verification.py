"""visiwalk.verification: the independent verdict on a walk, checked against oracles of its own."""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field, replace
from types import SimpleNamespace

import numpy as np
import pytest
import shapely
from conftest import EXAMPLES
from hypothesis import given, settings
from hypothesis import strategies as st

from visiwalk.cli.main import main
from visiwalk.maps import load_map
from visiwalk.maps.types import Footstep, Pose2D
from visiwalk.pipeline import WalkSettings, walk
from visiwalk.verification import (
    GOAL_POSITION_TOLERANCE_M,
    GOAL_YAW_TOLERANCE_RAD,
    VIEW_NOISE_SCALE,
    VIEW_TOLERANCE,
    plan_view_fraction,
    position_tolerance,
    verify,
    view_promise,
    view_tolerance,
    yaw_tolerance,
)

#: The landmark of ``room`` (tests/conftest.py).
ROOM_LANDMARK = (5.0, 5.5)


@dataclass(frozen=True)
class Stats:
    reached: bool = True
    goal_turn_start_s: float | None = None


@dataclass(frozen=True)
class Walked:
    """The parts of a WalkResult the verification reads.

    ``trunk_yaw`` defaults to facing :data:`ROOM_LANDMARK` from every CoM sample;
    ``subsegment`` (per iteration) to 0.
    """

    footsteps: tuple
    com: np.ndarray
    stats: Stats = field(default_factory=Stats)
    trunk_yaw: np.ndarray | None = None
    subsegment: np.ndarray | None = None

    def __post_init__(self):
        if self.trunk_yaw is None:
            facing = np.arctan2(ROOM_LANDMARK[1] - self.com[:, 2], ROOM_LANDMARK[0] - self.com[:, 1])
            object.__setattr__(self, "trunk_yaw", np.column_stack([self.com[:, 0], facing]))
        if self.subsegment is None:
            object.__setattr__(self, "subsegment", np.zeros(len(self.com) - 1, dtype=int))

    @property
    def sample_subsegment(self) -> np.ndarray:
        return np.append(self.subsegment, self.subsegment[-1]).astype(int)

    def turned_away(self, samples, angle: float = math.radians(60)) -> Walked:
        """The same walk with the trunk turned by ``angle`` at the given sample indices."""
        yaw = self.trunk_yaw.copy()
        yaw[samples, 1] += angle
        return replace(self, trunk_yaw=yaw)


def stance(x: float, y: float, yaw: float, separation: float = 0.2) -> tuple:
    c, s = math.cos(yaw), math.sin(yaw)
    half = separation / 2
    return (Footstep(0, "left", Pose2D(x - s * half, y + c * half, yaw), 0.0, 1.0),
            Footstep(1, "right", Pose2D(x + s * half, y - c * half, yaw), 0.0, 1.0))


def metrics(position=0.0, yaw=0.0, in_view=1.0, com_error=0.0) -> dict:
    return {"final_position_error_m": position, "final_yaw_error_rad": yaw,
            "landmark_in_fov_fraction": in_view, "final_com_error_m": com_error}


def line_of_com(start, end, count=50) -> np.ndarray:
    t = np.linspace(0.0, 0.1 * (count - 1), count)
    points = np.linspace(start, end, count)
    return np.column_stack([t, points])


def check(room, room_plan, walked, values, **options):
    return verify(room, room_plan, walked, values, fov_half_angle=math.radians(45), **options)


def test_a_clean_walk_is_reached(room, room_plan):
    walked = Walked(stance(8.0, 3.0, 0.0), line_of_com((2.0, 3.0), (8.0, 3.0)))
    verdict = check(room, room_plan, walked, metrics(0.02, 0.05))
    assert verdict.outcome == "reached" and verdict.reasons == ()
    assert verdict.soles_on_obstacles == 0
    # the CoM line y = 3 passes 1.5 m above the obstacle's top edge (y = 1.5)
    assert verdict.com_clearance_m == pytest.approx(1.5)
    assert verdict.plan_view_fraction == pytest.approx(1.0)


def test_a_sole_on_the_obstacle_is_a_collision(room, room_plan):
    steps = stance(5.0, 1.6, 0.0)  # the right sole (y = 1.5) straddles the obstacle's top edge
    walked = Walked(steps, line_of_com((2.0, 3.0), (8.0, 3.0)))
    verdict = check(room, room_plan, walked, metrics(0.02))
    assert verdict.outcome == "collided" and verdict.soles_on_obstacles == 1
    assert "footstep 1" in verdict.reasons[0]


def test_a_collision_outranks_a_miss_and_a_lost_view_and_every_reason_is_kept(room, room_plan):
    """Precedence collided > missed > lost_view (module docstring); the reasons follow that order."""
    steps = stance(5.0, 1.6, 0.0)  # the right sole straddles the obstacle's top edge
    walked = Walked(steps, line_of_com((2.0, 3.0), (8.0, 3.0))).turned_away(range(5, 30))
    verdict = check(room, room_plan, walked, metrics(0.5, 0.0, 0.5))
    assert verdict.outcome == "collided"
    assert [reason.split()[1] for reason in verdict.reasons[:1]] == ["sole(s)"]
    assert "final position error" in verdict.reasons[1] and "in view" in verdict.reasons[2]
    missed = check(room, room_plan, Walked(stance(8, 3, 0), walked.com, trunk_yaw=walked.trunk_yaw),
                   metrics(0.5, 0.0, 0.5))
    assert missed.outcome == "missed" and len(missed.reasons) == 2


def test_a_com_inside_the_robot_radius_is_a_collision(room, room_plan):
    walked = Walked(stance(8.0, 3.0, 0.0), line_of_com((2.0, 1.75), (8.0, 1.75)))  # 0.25 m < 0.3 m
    verdict = check(room, room_plan, walked, metrics(0.02))
    assert verdict.outcome == "collided"
    assert verdict.com_clearance_m == pytest.approx(0.25)
    assert "0.050 m inside the robot radius" in verdict.reasons[0]


def test_goal_errors_and_not_reaching_are_a_miss_and_every_reason_is_listed(room, room_plan):
    com = line_of_com((2.0, 3.0), (8.0, 3.0))
    assert check(room, room_plan, Walked(stance(8, 3, 0), com), metrics(0.2)).outcome == "missed"
    assert check(room, room_plan, Walked(stance(8, 3, 0), com), metrics(0.0, 0.3)).outcome == "missed"
    blind = Walked(stance(8, 3, 0), com, Stats(reached=False)).turned_away(range(5, 30))
    stopped = check(room, room_plan, blind, metrics(0.2, 0.3, 0.5, com_error=1.0))
    assert stopped.outcome == "missed" and len(stopped.reasons) == 4  # not reached, position, yaw, view
    assert "lost_view" not in stopped.outcome
    assert any("view" in reason for reason in stopped.reasons)


def test_tolerances_grow_with_the_noise(room, room_plan):
    assert position_tolerance() == GOAL_POSITION_TOLERANCE_M and yaw_tolerance() == GOAL_YAW_TOLERANCE_RAD
    com = line_of_com((2.0, 3.0), (8.0, 3.0))
    values = metrics(0.3, 0.3)
    assert check(room, room_plan, Walked(stance(8, 3, 0), com), values).outcome == "missed"
    noisy = check(room, room_plan, Walked(stance(8, 3, 0), com), values, noise_xy=0.2,
                  noise_yaw=math.radians(10))
    assert noisy.outcome == "reached"
    assert noisy.position_tolerance_m == pytest.approx(0.5)


@pytest.mark.parametrize(("noise_xy", "noise_yaw"), [(0.3, 0.0), (0.0, 0.3), (0.05, 0.2), (0.2, 0.05)])
def test_each_tolerance_grows_with_its_own_noise_only(room, room_plan, noise_xy, noise_yaw):
    """Oracle: 0.10 m + 2 sigma_xy and 0.10 rad + 2 sigma_yaw, each tested just inside and just outside."""
    com = line_of_com((2.0, 3.0), (8.0, 3.0))
    walked = Walked(stance(8, 3, 0), com)
    accepted_xy, accepted_yaw = 0.10 + 2.0 * noise_xy, 0.10 + 2.0 * noise_yaw
    inside = check(room, room_plan, walked, metrics(accepted_xy - 1e-3, accepted_yaw - 1e-3),
                   noise_xy=noise_xy, noise_yaw=noise_yaw)
    assert inside.outcome == "reached", inside.reasons
    assert inside.position_tolerance_m == pytest.approx(accepted_xy)
    assert inside.yaw_tolerance_rad == pytest.approx(accepted_yaw)
    for errors, word in (((accepted_xy + 1e-3, 0.0), "position"), ((0.0, accepted_yaw + 1e-3), "yaw")):
        outside = check(room, room_plan, walked, metrics(*errors), noise_xy=noise_xy, noise_yaw=noise_yaw)
        assert outside.outcome == "missed"
        assert len(outside.reasons) == 1 and f"final {word} error" in outside.reasons[0]


def test_view_kept_below_98_percent_where_promised_is_lost_view(room, room_plan):
    """Both sides of the threshold: 3 of 200 promised samples out of view pass, 5 do not."""
    walked = Walked(stance(8, 3, 0), line_of_com((2.0, 3.0), (8.0, 3.0), count=200))
    clean = check(room, room_plan, walked, metrics())
    assert clean.outcome == "reached" and clean.landmark_in_fov_promised_fraction == 1.0
    assert clean.view_promised_fraction == 1.0  # room_plan keeps the landmark in view throughout
    just = check(room, room_plan, walked.turned_away([50, 51, 52]), metrics())
    lost = check(room, room_plan, walked.turned_away([50, 51, 52, 53, 54]), metrics())
    assert just.landmark_in_fov_promised_fraction == pytest.approx(197 / 200)
    assert lost.landmark_in_fov_promised_fraction == pytest.approx(195 / 200)
    assert just.outcome == "reached" and lost.outcome == "lost_view"
    assert "97.5 %" in lost.reasons[0]
    # the trunk turned by less than the margin left to the FOV edge stays in view (bearing 0 -> 40° < 45°)
    inside = walked.turned_away(range(100), math.radians(40))
    assert check(room, room_plan, inside, metrics()).outcome == "reached"


def test_the_start_alignment_before_the_landmark_is_first_seen_is_not_promised(room, room_plan):
    walked = Walked(stance(8, 3, 0), line_of_com((2.0, 3.0), (8.0, 3.0), count=200))
    aligning = walked.turned_away(range(30), math.radians(120))  # 15 % of the walk turning towards L
    verdict = check(room, room_plan, aligning, metrics(in_view=0.85))
    assert verdict.outcome == "reached"
    assert verdict.view_promised_fraction == pytest.approx(170 / 200)
    # once seen, losing it again counts: the same 30 samples out of view after sample 0 saw L
    verdict = check(room, room_plan, walked.turned_away(range(1, 31), math.radians(120)), metrics())
    assert verdict.outcome == "lost_view" and verdict.view_promised_fraction == pytest.approx(1.0)


def handover_case(turn_at: float):
    """Two sub-segments: walk east facing A, turn on the spot at (5, 0) to face B (north), walk north.

    The plan's turn from yaw 0 to π/2 is blind for B while yaw < π/4 (FOV 45°). The walk turns at
    ``(5, turn_at)`` with 20 samples (the first 10 blind), after 50 samples east and before 50 north.
    """
    world = SimpleNamespace(landmark=lambda name: SimpleNamespace(position={"A": (20.0, 0.0),
                                                                            "B": (5.0, 20.0)}[name]))
    east = np.column_stack([np.linspace(0, 5, 51), np.zeros(51), np.zeros(51)])
    turn = np.column_stack([np.full(19, 5.0), np.zeros(19), np.linspace(0, math.pi / 2, 19)])
    north = np.column_stack([np.full(51, 5.0), np.linspace(0, 5, 51), np.full(51, math.pi / 2)])
    plan = SimpleNamespace(subsegments=(SimpleNamespace(landmark="A"), SimpleNamespace(landmark="B")),
                           path=np.vstack([east, turn, north]),
                           path_segment=np.array([0] * 51 + [1] * 70), goal=Pose2D(5.0, 5.0, math.pi / 2))
    xy = np.vstack([np.column_stack([np.linspace(0, 5, 50), np.zeros(50)]),
                    np.tile([5.0, turn_at], (20, 1)),
                    np.column_stack([np.full(50, 5.0), np.linspace(turn_at + 0.1, 5, 50)])])
    yaw = np.concatenate([np.zeros(50), np.linspace(0, math.pi / 2, 20), np.full(50, math.pi / 2)])
    t = 0.1 * np.arange(len(xy))
    walked = SimpleNamespace(com=np.column_stack([t, xy]), trunk_yaw=np.column_stack([t, yaw]),
                             sample_subsegment=np.array([0] * 50 + [1] * 70), stats=Stats())
    return world, plan, walked


def test_the_plans_blind_handover_is_not_promised_but_a_late_turn_is_lost():
    fov = math.radians(45)
    world, plan, walked = handover_case(turn_at=0.0)
    promised, in_view = view_promise(world, [plan], walked, fov)
    oracle_blind = np.abs(np.pi / 2 - walked.trunk_yaw[:, 1]) > fov  # B is straight north of (5, y)
    assert oracle_blind[50:70].sum() >= 10 and not oracle_blind[70:].any()
    assert not promised[50:70].any()  # turning where the plan turns blind: not promised
    assert promised[:50].all() and promised[70:].all()
    assert in_view[promised].all()
    # the same turn 0.5 m past the plan's turning point: the plan walks in view there, the walk is blind
    world, plan, walked = handover_case(turn_at=0.5)
    promised, in_view = view_promise(world, [plan], walked, fov)
    assert promised[50:70].all()
    assert (~in_view[promised]).sum() == oracle_blind[50:70].sum()


def _blind_goal_turn() -> Walked:
    """A walk along y = 3 m from x = 2 m to 8 m (200 samples) whose goal turn starts at sample 180
    and whose final 20 samples look 120 degrees away."""
    walked = Walked(stance(8, 3, 0), line_of_com((2.0, 3.0), (8.0, 3.0), count=200),
                    stats=Stats(goal_turn_start_s=0.1 * 180))
    return walked.turned_away(range(180, 200), math.radians(120))


def test_the_goal_turn_is_promised_only_when_the_goal_yaw_sees_the_landmark(room, room_plan):
    """room_plan's goal yaw 2.4 faces L; with the final 20 samples blind the walk loses view."""
    blind_end = _blind_goal_turn()
    assert check(room, room_plan, blind_end, metrics()).outcome == "lost_view"
    looking_away = replace(room_plan, goal=Pose2D(8.0, 3.0, -math.pi / 2))  # L is behind that goal yaw
    verdict = check(room, looking_away, blind_end, metrics())
    assert verdict.outcome == "reached" and verdict.view_promised_fraction == pytest.approx(180 / 200)


def test_the_view_tolerance_grows_with_the_yaw_noise_relative_to_the_fov():
    assert view_tolerance(0.0, math.radians(45)) == VIEW_TOLERANCE
    assert view_tolerance(math.radians(10), math.radians(45)) == pytest.approx(
        VIEW_TOLERANCE + VIEW_NOISE_SCALE * 10 / 45)
    sigma = math.radians(10)
    assert view_tolerance(sigma, math.radians(30)) > view_tolerance(sigma, math.radians(45))


def mirrored(world, plan, walked):
    """The handover case mirrored in the x axis: every y and yaw negated (the turn goes clockwise)."""
    positions = {"A": (20.0, 0.0), "B": (5.0, -20.0)}
    mirror_world = SimpleNamespace(landmark=lambda name: SimpleNamespace(position=positions[name]))
    path = plan.path * np.array([1.0, -1.0, -1.0])
    mirror_plan = SimpleNamespace(subsegments=plan.subsegments, path=path, path_segment=plan.path_segment,
                                  goal=Pose2D(plan.goal.x, -plan.goal.y, -plan.goal.yaw))
    mirror_walked = SimpleNamespace(com=walked.com * np.array([1.0, 1.0, -1.0]),
                                    trunk_yaw=walked.trunk_yaw * np.array([1.0, -1.0]),
                                    sample_subsegment=walked.sample_subsegment, stats=walked.stats)
    return mirror_world, mirror_plan, mirror_walked


@pytest.mark.parametrize("turn_at", [0.0, 0.5])
def test_a_clockwise_handover_is_judged_like_its_mirror_image(turn_at):
    """Bearings on the right (negative) count by their size: the mirrored walk has the same promise."""
    fov = math.radians(45)
    world, plan, walked = handover_case(turn_at)
    expected_promised, expected_in_view = view_promise(world, [plan], walked, fov)
    mirror = mirrored(world, plan, walked)
    promised, in_view = view_promise(mirror[0], [mirror[1]], mirror[2], fov)
    # oracle: B is straight south of (5, -y) in the mirror; the trunk sees it within 45° of yaw -pi/2
    oracle_in_view = np.ones(len(in_view), dtype=bool)
    oracle_in_view[50:70] = np.abs(-np.pi / 2 - mirror[2].trunk_yaw[50:70, 1]) <= fov + 1e-9
    assert np.array_equal(in_view, oracle_in_view) and np.array_equal(in_view, expected_in_view)
    assert np.array_equal(promised, expected_promised)
    if turn_at == 0.0:
        assert not promised[50:70].any()  # the plan's own blind turn, clockwise
    else:
        assert promised[50:70].all()


def test_the_plans_view_fraction_counts_a_landmark_beyond_the_fov_on_either_side():
    """Hand count: the 19 turn rows of yaw k·pi/36 (k = 0..18) see B for k >= 9: 9 of 121 rows are blind."""
    fov = math.radians(45)
    world, plan, _ = handover_case(0.0)
    assert plan_view_fraction(world, plan, fov) == pytest.approx(112 / 121, abs=1e-12)
    mirror_world, mirror_plan, _ = mirrored(*handover_case(0.0))
    assert plan_view_fraction(mirror_world, mirror_plan, fov) == pytest.approx(112 / 121, abs=1e-12)


def two_landmark_goal_turn():
    """The handover case with a goal turn from t = 11 s on: the goal yaw pi/2 at (5, 5) sees B, not A."""
    world, plan, walked = handover_case(0.0)
    walked = SimpleNamespace(com=walked.com, trunk_yaw=walked.trunk_yaw,
                             sample_subsegment=walked.sample_subsegment, stats=Stats(goal_turn_start_s=11.0))
    return world, plan, walked


def test_the_goal_turn_is_judged_on_the_last_landmark_of_the_last_plan():
    fov = math.radians(45)
    world, plan, walked = two_landmark_goal_turn()
    promised, _ = view_promise(world, [plan], walked, fov)
    assert promised[110:].all()  # the goal yaw faces B (bearing 0): the final turn stays promised
    # A at (20, 0) from the goal (5, 5) at yaw pi/2 is at -108°: a plan ending with A is blind there
    ending_with_a = SimpleNamespace(subsegments=(SimpleNamespace(landmark="B"),
                                                 SimpleNamespace(landmark="A")),
                                    path=plan.path, path_segment=plan.path_segment, goal=plan.goal)
    promised, _ = view_promise(world, [ending_with_a], walked, fov)
    assert not promised[110:].any()
    # two plans (a replanning after sample 50): the goal turn belongs to the second one's last landmark
    first = SimpleNamespace(subsegments=(SimpleNamespace(landmark="A"),), path=plan.path[:51],
                            path_segment=np.zeros(51, dtype=int), goal=plan.goal)
    second = SimpleNamespace(subsegments=(SimpleNamespace(landmark="B"),), path=plan.path[51:],
                             path_segment=np.zeros(70, dtype=int), goal=plan.goal)
    promised, _ = view_promise(world, [first, second], walked, fov)
    assert promised[110:].all()


def test_the_collision_reason_names_the_depth_and_the_time_of_the_deepest_sample(room, room_plan):
    """The CoM line y = 1.75 first comes 0.25 m from the box (x in [4.5, 5.5]) at sample 21 (x = 4.571 m,
    t = 2.1 s)."""
    walked = Walked(stance(8.0, 3.0, 0.0), line_of_com((2.0, 1.75), (8.0, 1.75)))
    verdict = check(room, room_plan, walked, metrics(0.02))
    assert verdict.reasons == ("CoM 0.050 m inside the robot radius 0.3 m at t = 2.1 s",)
    assert verdict.robot_radius_m == 0.3


@pytest.mark.parametrize(("count", "suffix"), [(5, ")"), (6, ", ...)")])
def test_the_sole_reason_names_the_footsteps_own_indices(room, room_plan, count, suffix):
    """Footsteps numbered from 10 (a walk's tail): the reason names their index, at most five."""
    on_box = tuple(Footstep(10 + i, "left" if i % 2 == 0 else "right", Pose2D(4.7 + 0.1 * i, 1.0, 0.0),
                            0.0, 1.0)
                   for i in range(count))
    walked = Walked(on_box + stance(8.0, 3.0, 0.0), line_of_com((2.0, 3.0), (8.0, 3.0)))
    verdict = check(room, room_plan, walked, metrics())
    assert verdict.soles_on_obstacles == count
    assert verdict.reasons[0] == (f"{count} sole(s) on an obstacle or outside the map "
                                  f"(footstep 10, 11, 12, 13, 14{suffix}")


def test_a_failed_replanning_owns_no_field(room, room_plan):
    walked = Walked(stance(8, 3, 0), line_of_com((2.0, 3.0), (8.0, 3.0), count=200))
    failed = SimpleNamespace(plan=None, fields=(), t=1.0, reason="no progress")
    plain = check(room, room_plan, walked.turned_away([50, 51, 52, 53, 54]), metrics())
    with_failure = check(room, room_plan, walked.turned_away([50, 51, 52, 53, 54]), metrics(),
                         replans=(failed,))
    assert with_failure == plain and plain.outcome == "lost_view"


def test_a_replanning_without_fields_does_not_own_the_goal_turn(room, room_plan):
    """The goal turn belongs to the last plan that drives fields: a plan with no field is not it."""
    blind_end = _blind_goal_turn()
    looking_away = replace(room_plan, goal=Pose2D(8.0, 3.0, -math.pi / 2))  # its goal yaw cannot see L
    unused = SimpleNamespace(plan=looking_away, fields=(), t=5.0, reason="no progress")
    assert check(room, room_plan, blind_end, metrics(), replans=(unused,)).outcome == "lost_view"
    used = SimpleNamespace(plan=looking_away, fields=("field",), t=5.0, reason="no progress")
    assert check(room, room_plan, blind_end, metrics(), replans=(used,)).outcome == "reached"


def test_a_walk_that_never_sees_the_landmark_promised_nothing_and_keeps_it(room, room_plan):
    walked = Walked(stance(8, 3, 0), line_of_com((2.0, 3.0), (8.0, 3.0), count=200))
    blind = walked.turned_away(range(200), math.radians(120))
    verdict = check(room, room_plan, blind, metrics(in_view=0.0))
    assert verdict.view_promised_fraction == 0.0 and verdict.landmark_in_fov_promised_fraction == 1.0
    assert verdict.outcome == "reached"


def test_exactly_98_percent_in_view_where_promised_is_kept(room, room_plan):
    walked = Walked(stance(8, 3, 0), line_of_com((2.0, 3.0), (8.0, 3.0), count=200))
    verdict = check(room, room_plan, walked.turned_away([50, 51, 52, 53]), metrics())
    assert verdict.landmark_in_fov_promised_fraction == 196 / 200
    assert verdict.outcome == "reached"


def test_the_view_tolerance_follows_the_yaw_noise_not_the_position_noise(room, room_plan):
    """5 of 200 out of view (97.5 %) are lost with sigma_xy = 0.2 m alone, kept with sigma_yaw = 10°."""
    walked = Walked(stance(8, 3, 0), line_of_com((2.0, 3.0), (8.0, 3.0), count=200))
    walked = walked.turned_away(range(50, 55))
    position_noise = check(room, room_plan, walked, metrics(), noise_xy=0.2)
    assert position_noise.view_tolerance == VIEW_TOLERANCE and position_noise.outcome == "lost_view"
    yaw_noise = check(room, room_plan, walked, metrics(), noise_yaw=math.radians(10))
    assert yaw_noise.view_tolerance == pytest.approx(0.02 + 0.5 * 10 / 45) and yaw_noise.outcome == "reached"


def test_only_an_infeasible_whole_body_check_makes_the_walk_infeasible(room, room_plan):
    walked = Walked(stance(8, 3, 0), line_of_com((2.0, 3.0), (8.0, 3.0)))
    first = SimpleNamespace(describe=lambda: "t = 1.5 s (left knee)")
    feasible = SimpleNamespace(feasible=True, infeasible_samples=0, robot="talos", first_infeasible=None)
    infeasible = SimpleNamespace(feasible=False, infeasible_samples=3, robot="talos", first_infeasible=first)
    assert check(room, room_plan, walked, metrics(), wholebody=feasible).outcome == "reached"
    verdict = check(room, room_plan, walked, metrics(), wholebody=infeasible)
    assert verdict.outcome == "infeasible"
    assert verdict.reasons == ("3 whole-body sample(s) infeasible for talos, first at t = 1.5 s (left knee)",)
    # below a miss in precedence: the miss is the outcome, both reasons are kept, the miss first
    missed = check(room, room_plan, walked, metrics(0.5), wholebody=infeasible)
    assert missed.outcome == "missed" and "whole-body" in missed.reasons[1]


def oracle_sole_hits(world, poses) -> int:
    """Soles as shapely boxes rotated about their centre (independent of Map.foot_polygons)."""
    obstacles = shapely.union_all([obstacle.polygon for obstacle in world.obstacles])
    inside = shapely.box(*world.bounds)
    hits = 0
    for x, y, yaw in poses:
        sole = shapely.box(x - world.robot.foot_length / 2, y - world.robot.foot_width / 2,
                           x + world.robot.foot_length / 2, y + world.robot.foot_width / 2)
        sole = shapely.affinity.rotate(sole, yaw, origin=(x, y), use_radians=True)
        hits += bool(sole.intersects(obstacles) or not inside.contains(sole))
    return hits


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.floats(3.5, 6.5), st.floats(-0.2, 2.2), st.floats(-math.pi, math.pi)),
                min_size=2, max_size=8))
def test_sole_count_matches_an_independent_oracle(room, room_plan, poses):
    steps = tuple(Footstep(i, "left" if i % 2 == 0 else "right", Pose2D(*pose), 0.0, 1.0)
                  for i, pose in enumerate(poses))
    walked = Walked(steps, line_of_com((2.0, 3.0), (8.0, 3.0)))
    verdict = check(room, room_plan, walked, metrics())
    expected = oracle_sole_hits(room, [(s.pose.x, s.pose.y, s.pose.yaw) for s in steps])
    assert verdict.soles_on_obstacles == expected
    assert (verdict.outcome == "collided") == (expected > 0)


def test_a_real_walk_records_its_verdict(tmp_path):
    walked = walk(EXAMPLES / "kitchen.yaml", (1.5, 4.0, 2.25), (7.0, 1.0, 2.55))
    assert walked.verification is not None and walked.outcome == walked.verification.outcome
    document = walked.to_json()
    assert document["outcome"] == walked.outcome
    assert document["outcome_reasons"] == list(walked.outcome_reasons)
    assert document["verification"]["plan_view_fraction"] == pytest.approx(1.0)
    assert walked.summary().startswith(f"{walked.outcome}: ")
    assert " rad, " in walked.summary() and "landmark in FOV" in walked.summary()
    # the summary line: position and yaw error, clearance, time in view (whole walk and where promised)
    line = walked.summary()
    assert re.search(r"final error \d+\.\d{3} m / \d+\.\d{3} rad, clearance soles \d+\.\d{3} m", line), line
    assert re.search(r"landmark in FOV \d+\.\d % of [\d.]+ s \(\d+\.\d % where the plan keeps it", line), line
    # the real walk keeps its promise (target: >= 98 % where the plan keeps the landmark in view)
    verdict = document["verification"]
    assert verdict["landmark_in_fov_promised_fraction"] >= 0.98
    kept = verdict["landmark_in_fov_promised_fraction"]
    assert document["metrics"]["landmark_in_fov_promised_fraction"] == kept
    # an independent recount from the JSON's rows (facing the kitchen's landmark, FOV of the map)
    world = load_map(EXAMPLES / "kitchen.yaml")
    com, yaw = np.array(document["com"]), np.array(document["trunk_yaw"])
    landmark = np.array(world.landmarks[0].position)
    direction = np.degrees(np.arctan2(landmark[1] - com[:, 2], landmark[0] - com[:, 1]) - yaw[:, 1])
    inside = np.abs((direction + 180.0) % 360.0 - 180.0) <= math.degrees(world.sensor.fov_half_angle) + 1e-7
    assert document["metrics"]["landmark_in_fov_fraction"] == pytest.approx(inside.mean())


def test_a_missed_walk_still_writes_its_outputs_and_exits_5(tmp_path, capsys):
    """A walk that cannot reach its goal in time: the JSON and figures are what the user needs."""
    output, plot = tmp_path / "walk.json", tmp_path / "walk.png"
    code = main(["walk", str(EXAMPLES / "garcia2013.yaml"), "--query", "paper", "--quiet",
                 "-o", str(output), "--plot", str(plot), "--max-duration", "5"])
    err = capsys.readouterr().err
    assert code == 5, err
    document = json.loads(output.read_text())
    assert document["outcome"] == "missed" and document["metrics"]["reached"] is False
    assert "missed:" in err.strip().splitlines()[-1] and "without reaching it" in err
    assert plot.read_bytes()[:4] == b"\x89PNG"


def test_settings_tolerances_use_the_walks_noise():
    settings_ = WalkSettings(noise_xy=0.2, noise_yaw=math.radians(10))
    assert position_tolerance(settings_.noise_xy) == pytest.approx(GOAL_POSITION_TOLERANCE_M + 0.4)


def shipped_queries() -> list[tuple[str, str]]:
    """``(map file name, query)`` of every reachable shipped query (read with yaml, not the map loader)."""
    import yaml

    found = []
    for path in sorted(EXAMPLES.glob("*.yaml")):
        for query in yaml.safe_load(path.read_text()).get("queries", []) or []:
            if query.get("reachable", True):
                found.append((path.name, query["name"]))
    return found


@pytest.mark.parametrize(("name", "query"), shipped_queries(),
                         ids=[f"{name[:-5]}-{query}" for name, query in shipped_queries()])
def test_every_shipped_query_keeps_the_plans_promises_without_noise(name, query):
    """#10 targets on the shipped maps: reached, >= 98 % in view where promised, goal pose in tolerance."""
    world = load_map(EXAMPLES / name)
    chosen = world.query(query)
    walked = walk(world, chosen.start, chosen.goal)
    assert walked.outcome == "reached", walked.outcome_reasons
    verdict = walked.verification
    assert verdict.landmark_in_fov_promised_fraction >= 0.98
    # the promise excludes only the plan's blind parts: at least half of every shipped walk is promised
    assert verdict.view_promised_fraction >= 0.5
    assert verdict.final_position_error_m <= 0.05 and verdict.final_yaw_error_rad <= 0.1


@pytest.mark.parametrize("seed", [3001, 3004, 3007])
def test_random_maps_keep_the_view_promise_without_noise(seed):
    """Seeded random scenes (tests/random_maps.py): the verification's promised share >= 98 %."""
    from random_maps import random_scene

    from visiwalk.maps.model import Map

    scene = random_scene(seed)
    world = Map.from_dict(scene.document)
    # The three seeds all have a plan (measured): a PlanningError here is a failure, not a skip
    # (skipping let a planner that fails everywhere pass this test).
    walked = walk(world, Pose2D(*scene.start), Pose2D(*scene.goal), WalkSettings(seed=seed))
    verdict = walked.verification
    assert verdict.landmark_in_fov_promised_fraction >= 0.98, walked.summary()
    assert verdict.outcome in ("reached", "collided"), verdict.reasons  # collisions are obs's (#10 item 1)
