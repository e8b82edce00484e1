"""Independent check of a finished walk against the plan's promises: the walk's ``outcome``.

The pattern generator reports what it believes (``WalkResult.stats.reached``);
this module re-checks the walk from its arrays with the project's own
geometry, using the *true* poses, and classifies it:

* ``collided``: a sole rectangle touches an obstacle or leaves the map
  (:meth:`visiwalk.maps.model.Map.feet_collide`, exact shapely test), or a CoM
  sample passes closer to an obstacle than the robot radius
  (:meth:`~visiwalk.maps.model.Map.clearance` of the CoM rows, less than
  ``robot.radius - CLEARANCE_TOLERANCE_M``);
* ``missed``: the generator did not reach the goal, or the final position
  error (midpoint of the last two footsteps to the goal) exceeds
  :func:`position_tolerance`, or the final yaw error (mean yaw of the last
  two footsteps to the goal yaw) exceeds :func:`yaw_tolerance`;
* ``lost_view``: the landmark of the active sub-segment was in the FOV of the
  true trunk heading for a smaller fraction of the CoM samples than the plan
  promised, by more than :data:`VIEW_TOLERANCE`. The plan's promise is the
  fraction of its own sampled DDR path (``GlobalPlan.path``, the landmark of
  each row's sub-segment) with ``|bearing| <= phi``: 1 for a plan that keeps
  the landmark in view throughout, less when it turns in place out of view at
  a landmark switch;
* ``infeasible``: the whole-body check (``--wholebody``) found a sample the
  robot cannot reach;
* ``reached``: none of the above.

When several apply, ``outcome`` is the first of collided, missed, lost_view,
infeasible, and ``reasons`` lists every one (one sentence each, with the
numbers). Tolerances grow with the localisation noise: the robot stops when
its *estimate* is at the goal, so a truthful check cannot ask for better than
the estimate (2 σ, about 95 % of the draws).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from visiwalk.maps.types import bearing

#: Final position error accepted without noise, m (the midpoint of the final stance to the goal).
GOAL_POSITION_TOLERANCE_M = 0.10
#: Final yaw error accepted without noise, rad (mean yaw of the final stance to the goal yaw).
GOAL_YAW_TOLERANCE_RAD = 0.10
#: Fraction of the CoM samples by which the time in view may fall short of the plan's promise.
VIEW_TOLERANCE = 0.02
#: How far (m) a CoM sample may enter the robot-radius disk around the obstacles (rounding only).
CLEARANCE_TOLERANCE_M = 1e-6
#: Outcomes, in the order of precedence.
OUTCOMES = ("collided", "missed", "lost_view", "infeasible", "reached")


def position_tolerance(noise_xy: float = 0.0) -> float:
    """Accepted final position error, m: :data:`GOAL_POSITION_TOLERANCE_M` + 2 σ_xy."""
    return GOAL_POSITION_TOLERANCE_M + 2.0 * noise_xy


def yaw_tolerance(noise_yaw: float = 0.0) -> float:
    """Accepted final yaw error, rad: :data:`GOAL_YAW_TOLERANCE_RAD` + 2 σ_yaw."""
    return GOAL_YAW_TOLERANCE_RAD + 2.0 * noise_yaw


@dataclass(frozen=True)
class Verification:
    """The independent verdict on a walk.

    Attributes:
        outcome: One of :data:`OUTCOMES`.
        reasons: One sentence per failed check (empty when ``reached``).
        soles_on_obstacles: Footsteps whose sole touches an obstacle or leaves the map.
        com_clearance_m: Smallest distance from a CoM sample to an obstacle, m
            (None on a map without obstacles).
        robot_radius_m: The radius the CoM clearance is compared with, m.
        landmark_in_view_fraction: Share of the CoM samples with the active
            landmark within the FOV of the true trunk heading.
        plan_view_fraction: The plan's promise (share of its path samples in view).
        final_position_error_m: Midpoint of the final stance to the goal, m.
        final_yaw_error_rad: Mean yaw of the final stance to the goal yaw, rad.
        position_tolerance_m: Accepted final position error, m.
        yaw_tolerance_rad: Accepted final yaw error, rad.
        generator_reached: Whether the generator stopped at the goal.
    """

    outcome: str
    reasons: tuple[str, ...]
    soles_on_obstacles: int
    com_clearance_m: float | None
    robot_radius_m: float
    landmark_in_view_fraction: float
    plan_view_fraction: float
    final_position_error_m: float
    final_yaw_error_rad: float
    position_tolerance_m: float
    yaw_tolerance_rad: float
    generator_reached: bool

    def as_dict(self) -> dict:
        """JSON-ready dict (the walk JSON's ``verification``)."""
        document = asdict(self)
        document["reasons"] = list(self.reasons)
        return document


def plan_view_fraction(world, global_plan, fov_half_angle: float) -> float:
    """Share of the plan's sampled path rows whose sub-segment landmark is in the FOV."""
    landmarks = np.array([world.landmark(segment.landmark).position for segment in global_plan.subsegments])
    rows = global_plan.path
    alpha = bearing(rows[:, :2], rows[:, 2], landmarks[global_plan.path_segment])
    return float(np.mean(np.abs(alpha) <= fov_half_angle + 1e-9))


def verify(world, global_plan, result, metrics: dict, *, fov_half_angle: float, noise_xy: float = 0.0,
           noise_yaw: float = 0.0, wholebody=None) -> Verification:
    """Check a walk after the fact (see the module docstring).

    Args:
        world: The :class:`~visiwalk.maps.model.Map` walked on.
        global_plan: The plan the walk followed.
        result: The :class:`~visiwalk.pg.result.WalkResult` (true poses).
        metrics: Its :func:`visiwalk.metrics.walk_metrics` (final errors, time in view).
        fov_half_angle: FOV half-angle used, rad.
        noise_xy: Standard deviation of the localisation noise on x, y, m.
        noise_yaw: Standard deviation of the localisation noise on the yaw, rad.
        wholebody: The whole-body report, if the walk was checked.

    Returns:
        The :class:`Verification`.
    """
    reasons: dict[str, list[str]] = {outcome: [] for outcome in OUTCOMES}
    poses = np.array([[step.pose.x, step.pose.y, step.pose.yaw] for step in result.footsteps])
    on_obstacles = np.flatnonzero(world.feet_collide(poses))
    if on_obstacles.size:
        indices = ", ".join(str(result.footsteps[i].index) for i in on_obstacles[:5])
        reasons["collided"].append(f"{on_obstacles.size} sole(s) on an obstacle or outside the map "
                                   f"(footstep {indices}{', ...' if on_obstacles.size > 5 else ''})")
    clearance = None
    if world.obstacles:
        distances = np.atleast_1d(world.clearance(result.com[:, 1:3]))
        clearance = float(np.min(distances))
        if clearance < world.robot.radius - CLEARANCE_TOLERANCE_M:
            worst = int(np.argmin(distances))
            reasons["collided"].append(
                f"CoM {world.robot.radius - clearance:.3f} m inside the robot radius "
                f"{world.robot.radius:g} m at t = {result.com[worst, 0]:.1f} s")
    reached = bool(result.stats.reached)
    position_error = float(metrics["final_position_error_m"])
    yaw_error = float(metrics["final_yaw_error_rad"])
    accepted_position, accepted_yaw = position_tolerance(noise_xy), yaw_tolerance(noise_yaw)
    if not reached:
        reasons["missed"].append(f"the walk stopped {metrics['final_com_error_m']:.3f} m from the goal "
                                 f"without reaching it")
    if position_error > accepted_position:
        reasons["missed"].append(f"final position error {position_error:.3f} m > {accepted_position:.3f} m")
    if yaw_error > accepted_yaw:
        reasons["missed"].append(f"final yaw error {yaw_error:.3f} rad > {accepted_yaw:.3f} rad")
    in_view = float(metrics["landmark_in_fov_fraction"])
    promised = plan_view_fraction(world, global_plan, fov_half_angle)
    if in_view < promised - VIEW_TOLERANCE:
        reasons["lost_view"].append(f"landmark in view {100 * in_view:.1f} % of the time, "
                                    f"the plan promised {100 * promised:.1f} %")
    if wholebody is not None and not wholebody.feasible:
        reasons["infeasible"].append(f"{wholebody.infeasible_samples} whole-body sample(s) infeasible "
                                     f"for {wholebody.robot}, first at "
                                     f"{wholebody.first_infeasible.describe()}")
    failed = [outcome for outcome in OUTCOMES[:-1] if reasons[outcome]]
    return Verification(
        outcome=failed[0] if failed else "reached",
        reasons=tuple(reason for outcome in failed for reason in reasons[outcome]),
        soles_on_obstacles=int(on_obstacles.size),
        com_clearance_m=clearance if clearance is None or math.isfinite(clearance) else None,
        robot_radius_m=float(world.robot.radius),
        landmark_in_view_fraction=in_view,
        plan_view_fraction=promised,
        final_position_error_m=position_error,
        final_yaw_error_rad=yaw_error,
        position_tolerance_m=accepted_position,
        yaw_tolerance_rad=accepted_yaw,
        generator_reached=reached,
    )
