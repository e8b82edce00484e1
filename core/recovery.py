"""Reactive recovery: replan from the current estimate when the walk drifts off its plan.

:class:`RecoveryMonitor` is the ``monitor`` hook of
:class:`visiwalk.pg.walk.SimulationSettings`: before every walking iteration
it sees the time, the *estimated* pose and the active sub-segment, and asks
for a new global plan from the estimate to the goal (and a fresh chain of
heading fields) when one of three triggers fires:

* ``left free space``: the estimate has been outside the active sub-segment's
  free space (:meth:`visiwalk.maps.model.Map.is_free` for its landmark) for
  :data:`OUTSIDE_S` seconds in a row;
* ``no progress``: the distance to the active sub-goal has not decreased by
  :data:`PROGRESS_M` over the last :data:`NO_PROGRESS_S` seconds plus the
  plan's longest rotation in place (at the trunk's largest yaw rate: turning
  on the spot is progress the distance does not show), not counted within
  ``approach_radius`` of the final goal, where the approach and the final turn
  take over;
* ``landmark out of view``: the active landmark has been outside the FOV of
  the estimated trunk heading for longer than the plan's own longest blind
  stretch (:func:`blind_allowance`) plus :data:`VIEW_GRACE_S`.

After a trigger the timers restart and no trigger fires for
:data:`COOLDOWN_S` seconds; at most :data:`MAX_REPLANS` replans per walk. A
replanning that finds no path (the estimate on an obstacle, say) is recorded
with its reason and the walk goes on with its current fields.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from visiwalk.errors import InputError, PlanningError
from visiwalk.maps.types import Pose2D, bearing

#: Seconds outside the sub-segment's free space before replanning.
OUTSIDE_S = 1.0
#: Window (s) over which the distance to the sub-goal must decrease.
NO_PROGRESS_S = 5.0
#: Decrease (m) of the distance to the sub-goal expected over :data:`NO_PROGRESS_S`.
PROGRESS_M = 0.1
#: Seconds the landmark may be out of view beyond the plan's own blind stretches.
VIEW_GRACE_S = 2.0
#: Seconds without a trigger after a replanning.
COOLDOWN_S = 3.0
#: Largest number of replannings of one walk.
MAX_REPLANS = 5


@dataclass(frozen=True)
class Replan:
    """One replanning.

    Attributes:
        t: Time of the trigger, s.
        pose: Estimated pose the new plan starts from.
        reason: ``left free space``, ``no progress`` or ``landmark out of view``.
        plan: The new :class:`~visiwalk.planner.plan_result.GlobalPlan` (None if planning failed).
        fields: Its heading fields (empty if planning failed).
        error: Why planning failed (empty when it succeeded).
    """

    t: float
    pose: Pose2D
    reason: str
    plan: object = field(default=None, repr=False)
    fields: tuple = field(default=(), repr=False)
    error: str = ""

    def as_dict(self) -> dict:
        """The walk JSON's ``replans`` entry: ``{t, pose, reason}`` (and ``error`` if it failed)."""
        document = {"t": round(self.t, 9), "pose": {"x": self.pose.x, "y": self.pose.y, "yaw": self.pose.yaw},
                    "reason": self.reason}
        if self.error:
            document["error"] = self.error
        return document


def longest_rotation(global_plan) -> float:
    """Largest rotation in place of the plan, rad (consecutive path rows at one position)."""
    rows = global_plan.path
    longest, current = 0.0, 0.0
    for index in range(1, len(rows)):
        if math.dist(rows[index, :2], rows[index - 1, :2]) <= 1e-9:
            current += abs(rows[index, 2] - rows[index - 1, 2])
            longest = max(longest, current)
        else:
            current = 0.0
    return longest


def turning_rate(parameters) -> float:
    """Sustained rate (rad/s) at which the robot turns on the spot, the rate the recovery's timers assume.

    The trunk may turn at ``trunk_yaw_rate_max``, but on the spot the feet lead:
    per stride (two steps) the yaw advances by at most ``feet_opening_max +
    feet_crossing_max`` (one foot opens, the other follows up to the crossing
    limit; ``docs/mpc.md``), i.e. ``(opening + crossing) / (2 step_period)``
    (0.26 rad/s with the HRP-2 defaults), the smaller of the two.

    Args:
        parameters: The walk's :class:`~visiwalk.pg.parameters.WalkingParameters`.
    """
    stride = (parameters.feet_opening_max + parameters.feet_crossing_max) / (2.0 * parameters.step_period)
    return min(parameters.trunk_yaw_rate_max, stride)


def blind_allowance(world, global_plan, fov_half_angle: float, speed: float, yaw_rate: float) -> float:
    """Longest stretch of the plan without the landmark in view, as a walking time (s).

    Along the plan's sampled path, each maximal run of rows out of the FOV of
    its sub-segment's landmark takes ``length / speed + turn / yaw_rate`` (its
    translation at the walking speed, its rotation at the trunk's largest yaw
    rate); the longest run is the allowance (0 for a plan always in view).
    """
    rows = global_plan.path
    landmarks = np.array([world.landmark(segment.landmark).position for segment in global_plan.subsegments])
    alpha = bearing(rows[:, :2], rows[:, 2], landmarks[global_plan.path_segment])
    hidden = np.abs(alpha) > fov_half_angle + 1e-9
    longest, current = 0.0, 0.0
    for index in range(1, len(rows)):
        if hidden[index] or hidden[index - 1]:
            step = math.dist(rows[index, :2], rows[index - 1, :2])
            current += step / speed + abs(rows[index, 2] - rows[index - 1, 2]) / yaw_rate
            longest = max(longest, current)
        else:
            current = 0.0
    return longest


class RecoveryMonitor:
    """The recovery hook of one walk (see the module docstring).

    Args:
        world: The map.
        goal: The final goal pose.
        first_plan: The plan the walk starts with.
        replan: ``replan(estimate) -> (plan, fields)``: a new plan from the estimate
            to the goal and its heading fields; raises a planning or input error
            when there is none.
        fov_half_angle: FOV half-angle, rad.
        speed: Walking speed, m/s.
        yaw_rate: Largest trunk yaw rate, rad/s.
        approach_radius: Distance to the final goal within which no-progress is not checked, m.
    """

    def __init__(self, world, goal: Pose2D, first_plan, replan: Callable, *, fov_half_angle: float,
                 speed: float, yaw_rate: float, approach_radius: float):
        self.world = world
        self.goal = goal
        self.replan = replan
        self.fov_half_angle = fov_half_angle
        self.speed = speed
        self.yaw_rate = yaw_rate
        self.approach_radius = approach_radius
        self.replans: list[Replan] = []
        self._use(first_plan)
        self._restart(0.0)
        self.quiet_until = 0.0

    def _use(self, global_plan) -> None:
        self.plan = global_plan
        self.allowance = blind_allowance(self.world, global_plan, self.fov_half_angle, self.speed,
                                         self.yaw_rate) + VIEW_GRACE_S
        self.window = NO_PROGRESS_S + longest_rotation(global_plan) / self.yaw_rate

    def _restart(self, t: float) -> None:
        self.outside_since: float | None = None
        self.hidden_since: float | None = None
        self.progress: list[tuple[float, float]] = []
        self.last_active = -1

    def __call__(self, t: float, estimate: Pose2D, active: int):
        """The hook: None to go on, or the new chain of heading fields."""
        if len(self.replans) >= MAX_REPLANS:
            return None
        reason = self._trigger(t, estimate, active)
        if reason is None:
            return None
        self._restart(t)
        self.quiet_until = t + COOLDOWN_S
        try:
            fresh_plan, fields = self.replan(estimate)
        except (PlanningError, InputError) as error:
            self.replans.append(Replan(t, estimate, reason, error=str(error)))
            return None
        self.replans.append(Replan(t, estimate, reason, fresh_plan, tuple(fields)))
        self._use(fresh_plan)
        return fields

    def _trigger(self, t: float, estimate: Pose2D, active: int) -> str | None:
        segment = self.plan.subsegments[active]
        landmark = self.world.landmark(segment.landmark)
        if active != self.last_active:  # a new sub-segment: fresh progress window
            self.progress = []
            self.last_active = active
        if t < self.quiet_until:
            return None
        free = bool(self.world.is_free(segment.landmark, estimate.xy))
        self.outside_since = None if free else (t if self.outside_since is None else self.outside_since)
        if self.outside_since is not None and t - self.outside_since >= OUTSIDE_S:
            return "left free space"
        visible = abs(bearing(np.array(estimate.xy), estimate.yaw, landmark.position)) <= self.fov_half_angle
        self.hidden_since = None if visible else (t if self.hidden_since is None else self.hidden_since)
        if self.hidden_since is not None and t - self.hidden_since > self.allowance:
            return "landmark out of view"
        final = active == len(self.plan.subsegments) - 1
        distance = math.dist(estimate.xy, segment.goal.xy)
        if final and math.dist(estimate.xy, self.goal.xy) <= self.approach_radius:
            self.progress = []
            return None
        self.progress.append((t, distance))
        while len(self.progress) > 1 and self.progress[1][0] <= t - self.window + 1e-9:
            self.progress.pop(0)  # keep the newest sample at least one window old
        oldest_t, oldest_distance = self.progress[0]
        if t - oldest_t >= self.window - 1e-9 and oldest_distance - distance < PROGRESS_M:
            return "no progress"
        return None
