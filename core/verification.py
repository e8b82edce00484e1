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
* ``lost_view``: where the plan promises the landmark in view, the true
  trunk heading kept it in the FOV for a smaller share of the CoM samples than
  ``1 −`` :func:`view_tolerance` (see "The view promise" below);
* ``infeasible``: the whole-body check (``--wholebody``) found a sample the
  robot cannot reach;
* ``reached``: none of the above.

When several apply, ``outcome`` is the first of collided, missed, lost_view,
infeasible, and ``reasons`` lists every one (one sentence each, with the
numbers). Tolerances grow with the localisation noise: the robot stops when
its *estimate* is at the goal, so a truthful check cannot ask for better than
the estimate (2 σ, about 95 % of the draws).

The view promise
----------------
The plan (``GlobalPlan.path``: the sampled DDR path with its in-place
rotations, each row owned by a sub-segment and so by a landmark) keeps its
landmark in view except where it turns blind: at the start alignment, at a
landmark handover (the rotation from one landmark to the next) and in the
final turn to a goal yaw that cannot see the landmark. The walk is checked
per CoM sample ``k`` (position ``p_k``, true trunk yaw ``θ_k``, active
sub-segment ``s_k``, i.e. the heading field driving the iteration; fields of a
replanning belong to the replanned plan) at the *corresponding progress* of
the plan: the rows of ``s_k``'s plan segment nearest to ``p_k`` (all rows
within :data:`PROGRESS_MATCH_M` of the nearest distance, so that an in-place
rotation counts as one place). Sample ``k`` is *promised* unless

1. it comes before the first sample with the landmark in view (the start
   alignment turn, standing);
2. one of those corresponding plan rows has the landmark outside the FOV
   (the plan itself turns blind there: a handover or an alignment rotation);
3. it belongs to the final turn on the spot (``t >= stats.goal_turn_start_s``)
   and the goal yaw cannot see the last landmark.

``landmark_in_fov_promised_fraction`` is the share of the promised samples
with ``|bearing| <= phi`` (:func:`visiwalk.maps.types.bearing`, as in the
metrics). The walk is
``lost_view`` when that share is below ``1 −`` :func:`view_tolerance`:
:data:`VIEW_TOLERANCE` (the 98 % target of the noiseless walk) plus
:data:`VIEW_NOISE_SCALE` ``× σ_yaw / phi`` with localisation noise (the trunk
follows the *estimated* heading; a yaw error of σ moves a bearing near the FOV
edge out of view, so the share lost grows with σ_yaw relative to the
half-angle; the scale is the measurement in ``README.md``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from visiwalk.maps.types import bearing
from visiwalk.metrics import sole_polygons

#: Final position error accepted without noise, m (the midpoint of the final stance to the goal).
GOAL_POSITION_TOLERANCE_M = 0.10
#: Final yaw error accepted without noise, rad (mean yaw of the final stance to the goal yaw).
GOAL_YAW_TOLERANCE_RAD = 0.10
#: Share of the promised CoM samples that may be out of view without noise (the 98 % target).
VIEW_TOLERANCE = 0.02
#: Extra share of promised samples out of view per unit of σ_yaw / FOV half-angle (measured, README).
VIEW_NOISE_SCALE = 0.5
#: Plan rows within this distance (m) of the nearest one are the same progress (an in-place turn).
PROGRESS_MATCH_M = 0.02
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


def view_tolerance(noise_yaw: float = 0.0, fov_half_angle: float = math.pi / 4) -> float:
    """Accepted share of promised samples out of view: :data:`VIEW_TOLERANCE` + scale × σ_yaw / phi."""
    return VIEW_TOLERANCE + VIEW_NOISE_SCALE * noise_yaw / fov_half_angle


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
        plan_view_fraction: Share of the plan's path samples with the landmark in view.
        landmark_in_fov_promised_fraction: Share of the promised CoM samples
            (module docstring) with the landmark in view; 1 when none is promised.
        view_promised_fraction: Share of the CoM samples where the plan promises view.
        view_tolerance: Accepted share of promised samples out of view.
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
    landmark_in_fov_promised_fraction: float
    view_promised_fraction: float
    view_tolerance: float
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


def view_promise(world, plans, result, fov_half_angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Per CoM sample: is view promised there, and is the landmark in view (module docstring).

    Args:
        world: The map (landmark positions).
        plans: The plans whose sub-segments the walk's heading fields follow, in
            field order (the global plan, then each successful replanning's plan).
        result: The :class:`~visiwalk.pg.result.WalkResult` (true poses).
        fov_half_angle: FOV half-angle, rad.

    Returns:
        ``(promised, in_view)``: two boolean arrays, one entry per CoM sample.
    """
    owners = [(plan, index) for plan in plans for index in range(len(plan.subsegments))]
    com = np.asarray(result.com, dtype=float)
    yaw = np.asarray(result.trunk_yaw, dtype=float)[:, 1]
    active = np.asarray(result.sample_subsegment, dtype=int)
    active = np.clip(active, 0, len(owners) - 1)
    landmarks = np.array([world.landmark(plan.subsegments[index].landmark).position
                          for plan, index in owners])
    in_view = np.abs(bearing(com[:, 1:3], yaw, landmarks[active])) <= fov_half_angle + 1e-9
    promised = np.ones(len(com), dtype=bool)
    for field_index in np.unique(active):
        plan, index = owners[field_index]
        rows = plan.path[plan.path_segment == index]
        target = np.broadcast_to(landmarks[field_index], (len(rows), 2))
        rows_in_view = np.abs(bearing(rows[:, :2], rows[:, 2], target)) <= fov_half_angle + 1e-9
        indices = np.flatnonzero(active == field_index)
        for samples in np.array_split(indices, max(1, len(indices) // 256)):
            distances = np.hypot(com[samples, None, 1] - rows[None, :, 0],
                                 com[samples, None, 2] - rows[None, :, 1])
            corresponding = distances <= distances.min(axis=1, keepdims=True) + PROGRESS_MATCH_M
            promised[samples] = ~np.any(corresponding & ~rows_in_view[None, :], axis=1)
    seen = np.flatnonzero(in_view)
    promised[:seen[0] if seen.size else len(promised)] = False
    turn_start = result.stats.goal_turn_start_s
    if turn_start is not None:
        last_plan = plans[-1]
        goal = last_plan.goal
        landmark = np.array([world.landmark(last_plan.subsegments[-1].landmark).position])
        goal_bearing = bearing(np.array([[goal.x, goal.y]]), np.array([goal.yaw]), landmark)[0]
        if abs(goal_bearing) > fov_half_angle + 1e-9:
            promised[com[:, 0] >= turn_start - 1e-9] = False
    return promised, in_view


def verify(world, global_plan, result, metrics: dict, *, fov_half_angle: float, noise_xy: float = 0.0,
           noise_yaw: float = 0.0, wholebody=None, replans=(), soles=None) -> Verification:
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
        replans: The walk's :class:`~visiwalk.recovery.Replan` records (their
            plans own the heading fields after the global plan's).
        soles: The footsteps' :func:`visiwalk.metrics.sole_polygons`, if
            already built (None: built here).

    Returns:
        The :class:`Verification`.
    """
    reasons: dict[str, list[str]] = {outcome: [] for outcome in OUTCOMES}
    soles = sole_polygons(world, result.footsteps) if soles is None else soles
    on_obstacles = np.flatnonzero(world.soles_collide(soles))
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
    promised_plan = plan_view_fraction(world, global_plan, fov_half_angle)
    plans = [global_plan] + [replan.plan for replan in replans if replan.plan is not None and replan.fields]
    promised, sample_in_view = view_promise(world, plans, result, fov_half_angle)
    kept = float(np.mean(sample_in_view[promised])) if promised.any() else 1.0
    accepted_view = view_tolerance(noise_yaw, fov_half_angle)
    if kept < 1.0 - accepted_view:
        reasons["lost_view"].append(
            f"landmark in view {100 * kept:.1f} % of the {100 * np.mean(promised):.0f} % of the walk where "
            f"the plan keeps it in view (< {100 * (1 - accepted_view):.1f} %)")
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
        plan_view_fraction=promised_plan,
        landmark_in_fov_promised_fraction=kept,
        view_promised_fraction=float(np.mean(promised)),
        view_tolerance=accepted_view,
        final_position_error_m=position_error,
        final_yaw_error_rad=yaw_error,
        position_tolerance_m=accepted_position,
        yaw_tolerance_rad=accepted_yaw,
        generator_reached=reached,
    )
